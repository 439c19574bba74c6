"""The launch strategy of the bond forces as the kernels' launchers take it (planned on the
host by warp_pd/launch_plan.py), and launching from several CPU threads at once."""

from __future__ import annotations

import threading
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import warp as wp

from .packets import PacketPlan
from .pairs import PairPlan

BLOCK_THREADS = 256  # Warp's default block


@dataclass
class LaunchPlan:
    """The bond forces' launch strategy, and the thread pool it owns (shut down by `close`)."""

    lanes: int  # threads sharing each point's bond slots (CUDA); 1 on the CPU
    partition_bounds: list[int]  # directed bond-force ranges of points: [0, ..., n_points]
    pair_plan: PairPlan | None  # CPU: bands for evaluating each bond once
    cpu_threads: int  # threads sharing the bond forces (1 on CUDA)
    pool: ThreadPoolExecutor | None  # threads launching the CPU ranges or bands; None on CUDA or one range
    deterministic: bool  # the energy series' float atomics in Warp's deterministic mode (numerics.deterministic)
    fast_math: bool = False  # CUDA bond forces with approximate sqrt and division (numerics.fast_math)
    packet_plan: PacketPlan | None = None  # CPU: packets of points for SIMD bond forces
    overlap: bool = False  # CUDA graphs: each step kernel launched while the one before finishes (numerics)

    @property
    def evaluation(self) -> str:
        """How the bond forces are evaluated: 'packets', 'pairs' (each bond once) or 'directed'."""
        if self.packet_plan is not None:
            return "packets"
        return "pairs" if self.pair_plan is not None else "directed"

    @property
    def partitions(self) -> int:
        """Slots of the broken-bond counters: one per band or range of points."""
        if self.packet_plan is not None:
            return self.packet_plan.n_chunks
        return self.pair_plan.n_bands if self.pair_plan is not None else len(self.partition_bounds) - 1

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True)
            self.pool = None


def launch_together(pool: ThreadPoolExecutor | None, launch, items) -> None:
    """launch(item) for every item, from the pool's threads at once (Warp releases the GIL
    while a CPU launch runs), or one after another without a pool; returns when all are done."""
    items = list(items)
    if pool is None or len(items) == 1:
        for item in items:
            launch(item)
        return
    for future in [pool.submit(launch, item) for item in items]:
        future.result()


_VALUES = (int, float, bool)  # argument types keyed by value; arrays and structs by identity, the rest by str()


class RecordedLaunches:
    """CPU launches recorded once and replayed. Packing the arguments of a launch costs Python
    about 69 us for the pair kernel's 34 arguments, finding and replaying its recording 23 us
    (2-core CPU, 2026-12-17, benchmarks/step_launches.py), and a small body's step makes 6 to
    10 launches. An entry is keyed by the
    kernel, the size and every argument (arrays by identity); it keeps its arrays alive, so an
    identity in a key is never reused by another array while the entry exists."""

    LIMIT = 64  # entries at most, the oldest dropped first

    def __init__(self):
        self.entries: OrderedDict = OrderedDict()
        self.lock = threading.Lock()  # the CPU ranges launch from several threads

    def launch(self, kernel, dim: int, inputs: list, outputs: list, device: str) -> None:
        args = [*inputs, *outputs]
        # A kernel takes an array or a value at each position, so ids and values cannot collide.
        key = (kernel, dim, *(a if type(a) in _VALUES else id(a) if isinstance(a, wp.array) or wp.types.is_struct(a)
                                               else str(a) for a in args))
        with self.lock:  # recording is not safe from two threads at once
            entry = self.entries.get(key)
            if entry is None:
                entry = (wp.launch(kernel, dim=dim, inputs=inputs, outputs=outputs, device=device, record_cmd=True),
                         args)
                self.entries[key] = entry
                while len(self.entries) > self.LIMIT:
                    self.entries.popitem(last=False)
        entry[0].launch()


def launch(kernel, dim: int, inputs: list, outputs: list, device: str, state, block: int = BLOCK_THREADS) -> None:
    """wp.launch (on CUDA in blocks of `block` threads), but on the CPU replayed from a recording
    kept with `state` (the step's arguments are the same every step). On CUDA, blocks of steps
    are CUDA graphs already."""
    if device != "cpu":
        wp.launch(kernel, dim=dim, inputs=inputs, outputs=outputs, device=device, block_dim=block)
        return
    state.recorded_launches.launch(kernel, dim, inputs, outputs, device)
