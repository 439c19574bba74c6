"""Device values read by the host behind the queued steps: copies into host memory enqueued
on the device's stream (page-locked on CUDA, so the copy is asynchronous), and an event the
host waits on. The host loop takes a step's readings this way and enqueues the next block
of steps before it looks at them, so that the device does not wait while the host writes
and checks (warp_pd/runner.py)."""

from __future__ import annotations

from typing import Callable

import numpy as np
import warp as wp


class Readback:
    """Host copies of `sources` (name -> device array), taken by `start` at the point of the
    device's stream where it is called and read by `values`; `fill`, if given, is enqueued
    before the copies (a kernel that computes what they read)."""

    def __init__(self, sources: dict[str, wp.array], fill: Callable[[], None] | None = None):
        self.sources, self.fill = sources, fill
        self.device = wp.get_device(next(iter(sources.values())).device)
        pinned = self.device.is_cuda
        self.host = {name: wp.empty(shape=a.shape, dtype=a.dtype, device="cpu", pinned=pinned)
                     for name, a in sources.items()}
        self.event = None
        self.pending = False

    def start(self) -> None:
        """Enqueue `fill` and the copies (on the CPU they are done at once)."""
        if self.fill is not None:
            self.fill()
        for name, src in self.sources.items():
            wp.copy(self.host[name], src)
        if self.device.is_cuda:
            self.event = wp.get_stream(self.device).record_event(self.event)
        self.pending = True

    def values(self) -> dict[str, np.ndarray]:
        """The values as of the last `start` (started now if none is pending): views into the
        host buffers, valid until the next `start`; copy what is kept."""
        if not self.pending:
            self.start()
        if self.event is not None:
            wp.synchronize_event(self.event)
        self.pending = False
        return {name: h.numpy() for name, h in self.host.items()}
