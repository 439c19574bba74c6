"""The step counts of a run: its length, and the periods of its series rows, flushes and
snapshots, with the device block that divides them."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .config import Scenario
from .errors import WarpPdError


@dataclass(frozen=True)
class Schedule:
    """Step counts of the run and its triggers."""

    n_steps: int
    every: int  # record a series row every this many steps
    flush_steps: int  # steps between flushes (a multiple of `every`)
    snapshot_steps: int  # steps between VTK snapshots, 0 for none
    block: int  # steps per device block (a CUDA graph), dividing both trigger intervals


MAX_STEPS = 2**31 - 1


def schedule(config: Scenario) -> Schedule:
    dt = config.time.dt_s
    n_steps = max(1, int(round(config.time.duration_s / dt)))
    if n_steps > MAX_STEPS:  # the device's step counter is an int32
        raise WarpPdError(f"time.duration_s = {config.time.duration_s:g} s is {n_steps:.3g} steps of {dt:g} s; "
                          f"a run takes at most {MAX_STEPS:,}")
    every = config.output.series_every_steps
    flush = max(1, int(round(config.output.flush_interval_s / dt)))
    flush = every * math.ceil(flush / every)
    snap = int(round(config.output.snapshot_interval_s / dt)) if config.output.snapshot_interval_s > 0 else 0
    g = math.gcd(flush, snap) if snap else flush
    block = max(d for d in range(1, min(g, 200) + 1) if g % d == 0)
    return Schedule(n_steps=n_steps, every=every, flush_steps=flush, snapshot_steps=snap, block=block)
