"""How the solver launches the bond forces: threads per point (lanes) on CUDA; on the CPU,
bands of points for evaluating each bond once (kernels/pairs.py) or contiguous ranges of
points, shared by a pool of threads. None of it changes the physics: every plan gives the
same forces to the last bit on a given device (tests/test_damage.py)."""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import warp as wp

from .config import Numerics
from .errors import ConfigError
from .kernels.launch import LaunchPlan
from .kernels.pairs import PairPlan

# Bands of points at most: enough for the cores of one machine, few enough that each band
# keeps its launch's overhead small against its work.
MAX_BANDS = 64
# Bands per phase (and the packets' chunks) come in multiples of this where the body allows, so
# that 2 or 4 threads share them evenly (the layout itself may not depend on the thread count).
BANDS_PER_PHASE_STEP = 4


def choose_bands(n: int, reach: int) -> tuple[int, int]:
    """(q, bands per phase): the fewest phases q + 1 (q <= 3) that give BANDS_PER_PHASE_STEP
    bands per phase, bands of at least reach / q points; where none does, as many bands as
    q = 3 allows, and for a body too small for that, two bands run one after the other (one
    band a phase needs no spacing)."""
    per_phase = 1
    for q in (1, 2, 3):
        per_phase = min(n // max(-(-reach // q), 1) // (q + 1), MAX_BANDS // (q + 1))
        if per_phase >= BANDS_PER_PHASE_STEP:
            return q, per_phase - per_phase % BANDS_PER_PHASE_STEP
    return (3, per_phase) if per_phase >= 1 else (1, 1)


def reverse_slots(partner: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """For a point-major slot list (n x max_bonds, each row sorted, -1 past its count): for the
    slot k of i holding bond (i, j), the slot number k' at j of bond (j, i); -1 in unused slots.
    (n, max_bonds) int32."""
    n, width = partner.shape
    valid = np.arange(width)[None, :] < counts[:, None]
    i = np.repeat(np.arange(n, dtype=np.int64), counts)
    j = partner[valid].astype(np.int64)
    keys = i * n + j  # ascending: rows in order, each row sorted
    where = np.searchsorted(keys, j * n + i)
    if not np.array_equal(keys[where], j * n + i):
        raise ValueError("the bond list is not symmetric")
    slot_of = np.flatnonzero(valid.ravel())
    out = np.full(n * width, -1, dtype=np.int32)
    partner_slot = slot_of[where]
    np.remainder(partner_slot, width, out=partner_slot)  # in place: no second int64 copy per slot
    out[slot_of] = partner_slot
    return out.reshape(n, width)


def plan_pairs(partner: np.ndarray | None, counts: np.ndarray, threads: int, device, reach: int = 0) -> PairPlan:
    """Bands and phases for evaluating each bond once. With a partner grid (explicit layout) also
    the reverse slots and first upper slots; without one (stencil layout, whose tables give them)
    `reach` = max(j - i) and placeholders."""
    n = len(counts)
    if partner is not None:
        valid = np.arange(partner.shape[1])[None, :] < counts[:, None]
        rows = np.repeat(np.arange(n), counts)
        reach = int((partner[valid] - rows).max()) if rows.size else 0
    q, per_phase = choose_bands(n, reach)
    band_size = max(-(-n // (per_phase * (q + 1))), 1)
    n_bands = -(-n // band_size)
    phases = []
    for phase in range(q + 1):
        bands = list(range(phase, n_bands, q + 1))
        use = max(1, min(threads, len(bands)))
        launches = []
        for t in range(use):
            mine = bands[t * len(bands) // use:(t + 1) * len(bands) // use]
            order = np.concatenate([np.arange(b * band_size, min(n, (b + 1) * band_size)) for b in mine] or [[]])
            if order.size:
                launches.append(wp.array(order.astype(np.int32), dtype=wp.int32, device=device))
        phases.append(launches)
    if partner is None:
        rev, lower = np.zeros((1, 1), dtype=np.int32), np.zeros(1, dtype=np.int32)
    else:
        rev = reverse_slots(partner, counts)
        lower = ((partner < np.arange(n)[:, None]) & valid).sum(axis=1).astype(np.int32)  # rows are sorted
    rev = wp.array(rev, dtype=wp.int32, device=device).transpose()  # (max_bonds, n), point-major in memory
    return PairPlan(reverse=rev, first_upper=wp.array(lower, dtype=wp.int32, device=device), band_size=band_size,
                    n_bands=n_bands, phases=phases)
# Threads a CUDA step should have in flight to hide the latency of the neighbour gathers, and
# the fewest bond slots each should walk (H100 lane sweep, docs/performance.md: 1e4 points do
# best with 8 lanes, the ice case and 1e5 points with 4, 1e6 points with 1 or 2).
CUDA_THREADS_WANTED = 1 << 18
MIN_SLOTS_PER_THREAD = 12
# Below this many points the directed kernel runs on one CPU thread: a range's launch would
# cost more than its share of the work.
MIN_POINTS_TO_SHARE = 2 * 1024


def choose_bond_lanes(requested: int, n_points: int, max_bonds: int, device: str) -> int:
    """Threads per point for the bond forces: `requested` if given (on any device), else one on
    the CPU and on CUDA the smallest power of two that gives CUDA_THREADS_WANTED threads,
    keeping MIN_SLOTS_PER_THREAD slots a thread."""
    if requested:
        return requested
    if not wp.get_device(device).is_cuda:
        return 1
    lanes = 1
    while lanes < 32 and n_points * lanes < CUDA_THREADS_WANTED and max_bonds >= MIN_SLOTS_PER_THREAD * 2 * lanes:
        lanes *= 2
    return lanes


def evaluates_pairs(numerics: Numerics, lanes: int, device: str) -> bool:
    """Whether each bond is evaluated once for both ends (numerics.bond_evaluation)."""
    mode = numerics.bond_evaluation
    if wp.get_device(device).is_cuda:
        if mode in ("pairs", "packets"):
            raise ConfigError("numerics.bond_evaluation", f"'{mode}' runs on the CPU only; use 'auto' or 'directed'")
        return False
    if mode in ("pairs", "packets") and lanes > 1:
        raise ConfigError("numerics.bond_evaluation", f"'{mode}' takes one thread a point: set numerics.bond_lanes "
                                                      "to 0 or 1")
    return mode in ("pairs", "packets") or (mode == "auto" and lanes == 1)


def plan_launches(model, numerics: Numerics) -> LaunchPlan:
    """The plan for `model` (a warp_pd.model.Model) on its device."""
    m, device = model, model.device
    lanes = choose_bond_lanes(numerics.bond_lanes, m.n_points, m.max_bonds, device)
    threads = numerics.cpu_threads or (os.cpu_count() or 1)
    common = {"lanes": lanes, "deterministic": numerics.deterministic,
              "fast_math": numerics.fast_math and wp.get_device(device).is_cuda,
              "overlap": numerics.launch_overlap and wp.get_device(device).is_cuda}
    mode = numerics.bond_evaluation
    # 'auto' takes the packets wherever they carry the model: the same forces as pairs' to
    # round-off, 1.8-2.0x faster on the ice case (docs/performance.md)
    packets = None
    if evaluates_pairs(numerics, lanes, device) and mode in ("auto", "packets"):
        from .packet_plan import plan_packets  # which builds on this module's band planner
        packets = plan_packets(m, threads, required=mode == "packets")
    if packets is not None:
        pool = ThreadPoolExecutor(max_workers=threads) if threads > 1 and packets.n_chunks > 1 else None
        return LaunchPlan(partition_bounds=[0, m.n_points], pair_plan=None, packet_plan=packets, pool=pool,
                          cpu_threads=threads if pool is not None else 1, **common)
    if evaluates_pairs(numerics, lanes, device):
        n = m.n_points
        if m.stencil is not None:
            reach = int(m.stencil.offsets_host[:, 3].max(initial=0))
            plan = plan_pairs(None, m.bond_count.numpy(), threads, device, reach)
        else:
            grid = np.ascontiguousarray(m.bond_partner.numpy().T) if m.max_bonds else np.zeros((n, 1), np.int32)
            plan = plan_pairs(grid, m.bond_count.numpy(), threads, device)
        pool = ThreadPoolExecutor(max_workers=threads) if threads > 1 and plan.n_bands > 1 else None
        return LaunchPlan(partition_bounds=[0, n], pair_plan=plan, pool=pool,
                          cpu_threads=threads if pool is not None else 1, **common)
    if wp.get_device(device).is_cuda or threads <= 1 or m.n_points < MIN_POINTS_TO_SHARE:
        return LaunchPlan(partition_bounds=[0, m.n_points], pair_plan=None, pool=None, cpu_threads=1, **common)
    bounds = [round(k * m.n_points / threads) for k in range(threads + 1)]
    return LaunchPlan(partition_bounds=bounds, pair_plan=None, pool=ThreadPoolExecutor(max_workers=threads),
                      cpu_threads=threads, **common)
