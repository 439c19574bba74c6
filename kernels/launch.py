"""The launch strategy of the bond forces as the kernels' launchers take it (planned on the
host by warp_pd/launch_plan.py), and launching from several CPU threads at once."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

from .pairs import PairPlan


@dataclass
class LaunchPlan:
    """The bond forces' launch strategy, and the thread pool it owns (shut down by `close`)."""

    lanes: int  # threads sharing each point's bond slots (CUDA); 1 on the CPU
    partition_bounds: list[int]  # directed bond-force ranges of points: [0, ..., n_points]
    pair_plan: PairPlan | None  # CPU: bands for evaluating each bond once
    cpu_threads: int  # threads sharing the bond forces (1 on CUDA)
    pool: ThreadPoolExecutor | None  # threads launching the CPU ranges or bands; None on CUDA or one range
    deterministic: bool  # the energy series' float atomics in Warp's deterministic mode (numerics.deterministic)

    @property
    def partitions(self) -> int:
        """Slots of the broken-bond counters: one per band or range of points."""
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
