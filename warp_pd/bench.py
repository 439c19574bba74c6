"""`warp-pd bench`: throughput of the step on lattice blocks and on the paper's ice case.

Every case is built, compiled and warmed up first (reported as warmup_s), then timed over
whole blocks of steps (CUDA graphs on the GPU). A bond update is one directed bond evaluated
once: bond_updates_per_s = directed bonds x steps / wall seconds.
"""

from __future__ import annotations

import gc
import math
import resource
import time

import numpy as np
import warp as wp

from .bench_baselines import PRECOMPRESSION, lammps_baseline, numpy_baseline
from .config import Scenario, load_scenario
from .model import Model, build_model
from .schema import parse
from .solver import Solver, Stepper
from .state import State

# Peak DRAM bandwidth by card name [bytes/s] (vendor data sheets); --peak-bandwidth overrides.
PEAK_BANDWIDTH = {"H200": 4.8e12, "H100 NVL": 3.9e12, "H100 PCIe": 2.0e12, "H100": 3.35e12,
                  "A100-SXM4-80GB": 2.039e12, "A100": 1.555e12, "L40S": 0.864e12, "RTX 4090": 1.008e12}

ICE_MATERIAL = {"density_kg_m3": 920.0, "youngs_modulus_Pa": 0.89e9, "yield_strength_Pa": 2.12e6,
                "compressive_strength_Pa": 3.07e6}
DX_M = 0.0867


def block_scenario(points: int, precision: str, lanes: int = 0, layout: str = "auto",
                   evaluation: str = "auto", fast_math: bool = False) -> Scenario:
    """A free cube of about `points` points of the paper's ice with the full MP + damage law."""
    n = max(3, round(points ** (1.0 / 3.0)))
    return parse(Scenario, {
        "scenario": {"name": f"block-{n}^3"}, "material": ICE_MATERIAL,
        "body": {"points": [n, n, n], "spacing_m": DX_M, "horizon_ratio": 3.0},
        "time": {"dt_s": 5e-5, "duration_s": 1.0},
        "numerics": {"precision": precision, "bond_lanes": lanes, "bond_layout": layout,
                     "bond_evaluation": evaluation, "fast_math": fast_math},
        "output": {"snapshot_interval_s": 0.0}})


ICE_LAYERS = 3  # the paper's base case: 90 x 90 x 3 points


def ice_scenario(precision: str, lanes: int = 0, layout: str = "auto", evaluation: str = "auto",
                 fast_math: bool = False, layers: int = ICE_LAYERS) -> Scenario:
    """The paper's base case; with other `layers` (points through the ice's thickness), the same
    sheet at that resolution: 30 x layers points a side, the time step scaled with the spacing
    (1e-4 s x 3 / layers, 0.71-0.76 of the sharp limit). From 10 layers on, the bench's timing
    ends before the cylinder reaches the ice: the approach, with the sheet at rest."""
    overrides = [f"numerics.precision=\"{precision}\"", f"numerics.bond_lanes={lanes}",
                 f"numerics.bond_layout=\"{layout}\"", f"numerics.bond_evaluation=\"{evaluation}\"",
                 f"numerics.fast_math={str(fast_math).lower()}"]
    if layers != ICE_LAYERS:
        side = 30 * layers
        overrides += [f"body.points=[{side}, {side}, {layers}]", f"time.dt_s={1e-4 * ICE_LAYERS / layers!r}"]
    return load_scenario("ice_column", overrides).config


def ice_case_name(layers: int) -> str:
    return "ice_column" if layers == ICE_LAYERS else f"ice-{layers}lay"


def bytes_per_step(model: Model, lanes: int) -> float:
    """DRAM traffic of one step from the layout, assuming neighbour gathers hit the caches.

    Bond force kernel: per directed bond slot the partner index (4 B, explicit layout only: the
    stencil's come from tables that stay in cache), the plastic stretch (read, sizeof scalar; it
    also marks broken bonds) or, without plasticity, a 1 B broken flag, and the surface
    correction's factor (sizeof scalar) where it is on; per point x0 and u read, acc written
    (one partial sum per lane), the count. Integration: u, v and
    the partial sums read, u, v written. Contact and the oscillator touch the points once
    more (u read, written where relocated: counted as one read of u).
    """
    s = np.dtype(np.float32 if model.scalar is wp.float32 else np.float64).itemsize
    flag = 1 if model.damage and not model.broken_in_stretch else 0
    factor = s if model.bond_factor is not None else 0  # the surface correction's factor, streamed per bond
    partner = 4 if model.stencil is None else 0
    bonds = model.n_bonds * (partner + flag + factor + (s if model.plastic else 0))
    lanes_acc = 3 * s * lanes  # one partial acceleration per lane, written then read
    points = model.n_points * (6 * s + lanes_acc + 4 + 12 * s + lanes_acc + (3 * s if model.cylinders.count else 0))
    return float(bonds + points)


def nbytes(a: wp.array) -> int:
    """The bytes an array's entries take (a transposed view's `capacity` is not its size)."""
    return a.size * wp.types.type_size_in_bytes(a.dtype)


def stored_bytes(model: Model, state: State) -> tuple[float, float]:
    """(bytes of bond arrays per directed bond, bytes of every array per directed bond); the
    stencil's tables count with all arrays."""
    bond = nbytes(model.explicit_partner) if model.explicit_partner is not None else 0
    for arr in (state.bond_alive, state.plastic_stretch):
        if arr is not None:
            bond += nbytes(arr)
    total = sum(nbytes(a) for a in state.arrays().values())
    for name in ("x0", "explicit_partner", "bond_count", "bc_index", "bc_velocity", "bc_mask", "unbreakable"):
        a = getattr(model, name)
        if a is not None:
            total += nbytes(a)
    if model.stencil is not None:
        total += sum(nbytes(a) for a in model.stencil.device_arrays)
    return bond / max(model.n_bonds, 1), total / max(model.n_bonds, 1)


def peak_bandwidth(device_name: str) -> float | None:
    for key, bw in PEAK_BANDWIDTH.items():
        if key in device_name:
            return bw
    return None


def _precompress(model: Model, state: State) -> None:
    if model.cylinders.count:
        return  # the ice case starts at rest and loads itself through contact
    x = model.x0_host
    u = -PRECOMPRESSION * (x - x.mean(axis=0))
    state.u.assign(u.astype(np.float32 if model.scalar is wp.float32 else np.float64))


def bench_case(case: str, config: Scenario, device: str, min_time_s: float = 1.0,
               bandwidth: float | None = None, settle_s: float = 0.0) -> dict:
    """One case's record; `settle_s`: simulated seconds stepped after the warm-up and before the
    timing (an ice case past its contact: the sheet in motion, not at rest)."""
    t0 = time.perf_counter()
    timings = {}
    model = build_model(config, device, timings)
    build_s = time.perf_counter() - t0
    with Solver(model, config.numerics, config.output.series_every_steps) as solver:
        return _bench_model(case, config, device, model, solver, build_s, timings["neighbor_build_s"], min_time_s,
                            bandwidth, settle_s)


def _bench_model(case: str, config: Scenario, device: str, model: Model, solver: Solver, build_s: float,
                 neighbor_s: float, min_time_s: float, bandwidth: float | None, settle_s: float = 0.0) -> dict:
    state = solver.new_state(history_rows=200)
    _precompress(model, state)
    is_cuda = wp.get_device(device).is_cuda
    stepper = Stepper(solver, state, config.time.dt_s, block=100 if is_cuda else 10)
    t0 = time.perf_counter()
    stepper.run(stepper.block)  # compiles the kernels and captures the graph
    wp.synchronize_device(device)
    warmup_s = time.perf_counter() - t0
    settle = int(round(settle_s / config.time.dt_s))
    if settle:
        stepper.run(settle)
        wp.synchronize_device(device)
    # bonds exactly at rest spare the kernels their divisions: whether the timing saw a body at rest
    at_rest = float(np.mean(np.all(state.u.numpy() == 0, axis=1)))
    steps, wall = stepper.timed(stepper.block, min_time_s)
    step_s = wall / steps
    bond_b, all_b = stored_bytes(model, state)
    dev = wp.get_device(device)
    rec = {
        "device": str(dev), "device_name": dev.name, "case": case, "precision": config.numerics.precision,
        "particles": model.n_points, "bonds": model.n_bonds, "bonds_per_point": model.n_bonds / model.n_points,
        "neighbor_build_s": neighbor_s, "model_build_s": build_s, "warmup_s": warmup_s,
        "steps": steps, "step_s": step_s, "settled_s": settle * config.time.dt_s, "at_rest_share": at_rest,
        "bond_updates_per_s": model.n_bonds / step_s,
        "simulated_s_per_wall_s": config.time.dt_s / step_s, "dt_s": config.time.dt_s,
        "bytes_per_bond_bond_arrays": bond_b, "bytes_per_bond_all_arrays": all_b,
        "cpu_threads": solver.plan.cpu_threads,
        "bond_evaluation": solver.plan.evaluation,
        "bond_lanes": solver.plan.lanes, "bond_layout": model.bond_layout,
        "math": "fast" if solver.plan.fast_math else "exact",
        "peak_memory_bytes": (wp.get_mempool_used_mem_high(dev) if is_cuda
                              else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024),
        "broken_fraction": (float(state.broken_total.numpy().sum()) / model.n_bonds if model.damage else 0.0),
        "finite": bool(np.isfinite(state.u.numpy()).all()),
        "kernels_per_step": stepper.kernels_per_step(),  # the CUDA graph's kernel nodes; None on the CPU
        "programmatic_edges": stepper.overlapped_edges,  # launched while the kernel before finishes (CUDA)
    }
    if is_cuda:
        moved = bytes_per_step(model, solver.plan.lanes)
        bw = bandwidth or peak_bandwidth(dev.name)
        rec["bytes_moved_per_step"] = moved
        rec["achieved_bandwidth_B_per_s"] = moved / step_s
        rec["peak_bandwidth_B_per_s"] = bw
        rec["bandwidth_fraction"] = moved / step_s / bw if bw else None
    del stepper, state, model
    gc.collect()
    return rec


def largest_block(precision: str, layout: str, device: str) -> tuple[int, str]:
    """(side, what binds it): the largest cube of the bench's blocks that the device holds in
    `layout`, by the memory estimate (warp_pd/memory.py) and the per-slot arrays' 32-bit row
    stride (kernels/slots.py: n x 8 B)."""
    from .kernels.slots import MAX_ROW_BYTES
    from .memory import SHARE_OF_FREE, estimate_bytes, free_bytes

    free = free_bytes(device)
    usable = SHARE_OF_FREE * free if free is not None else math.inf
    points = MAX_ROW_BYTES // 8
    side_points = int(round(points ** (1 / 3))) + 1
    while side_points**3 > points:
        side_points -= 1
    lo, hi = 3, side_points
    if estimate_bytes(block_scenario(hi**3, precision, layout=layout), layout) <= usable:
        return hi, "32-bit array strides"
    while hi - lo > 1:  # estimate(lo) fits, estimate(hi) does not
        mid = (lo + hi) // 2
        if estimate_bytes(block_scenario(mid**3, precision, layout=layout), layout) <= usable:
            lo = mid
        else:
            hi = mid
    return lo, "memory"


def capacity_sizes(precision: str, layout: str, device: str) -> list[int]:
    """A size sweep in decades from 1e4 points up to the largest block the device holds."""
    side, _ = largest_block(precision, layout, device)
    sizes = [10**k for k in range(4, 12) if 10**k < side**3]
    return sizes + [side**3]


def default_sizes(device: str) -> list[int]:
    return [10_000, 100_000, 1_000_000, 10_000_000] if wp.get_device(device).is_cuda else [10_000, 100_000]


def run_bench(device: str, sizes: list[int], precisions: list[str], ice: bool = True, numpy_max: int = 100_000,
              lammps_max: int = 0, min_time_s: float = 1.0, bandwidth: float | None = None, say=print,
              lanes: tuple[int, ...] = (0,), layouts: tuple[str, ...] = ("auto",),
              to_capacity: bool = False, evaluations: tuple[str, ...] = ("auto",),
              maths: tuple[str, ...] = ("exact",), ice_layers: tuple[int, ...] = (ICE_LAYERS,),
              settle_s: float = 0.0) -> list[dict]:
    """Every case at each precision, bond-lane count (0: the automatic choice), bond layout,
    bond evaluation (numerics.bond_evaluation) and math ('fast': numerics.fast_math, CUDA only);
    the baselines once per case, beside its first timing. `to_capacity`: the sizes are decades
    up to the largest block the device holds in each layout ('auto': the stencil's). With `ice`,
    the ice sheet at each of `ice_layers` points through its thickness (`ice_scenario`), timed
    after `settle_s` simulated seconds (`bench_case`)."""
    records = []
    for precision, lane, layout, evaluation, math_ in ((p, n, y, e, f) for p in precisions for n in lanes
                                                       for y in layouts for e in evaluations for f in maths):
        if to_capacity:
            held = "stencil" if layout == "auto" else layout
            side, bound = largest_block(precision, held, device)
            say(f"# largest {precision} block in the {held} layout: {side}^3 = {side**3:,} points, bound by {bound}")
            sizes = capacity_sizes(precision, held, device)
        fast = math_ == "fast"
        cases = [(f"block-{n:.0e}", block_scenario(n, precision, lane, layout, evaluation, fast)) for n in sizes]
        if ice:
            cases += [(ice_case_name(k), ice_scenario(precision, lane, layout, evaluation, fast, k)) for k in ice_layers]
        baselines = (lane == lanes[0] and layout == layouts[0] and evaluation == evaluations[0]
                     and math_ == maths[0])
        for case, config in cases:
            ice_case = not case.startswith("block")
            rec = bench_case(case, config, device, min_time_s, bandwidth, settle_s if ice_case else 0.0)
            records.append(rec)
            say(format_record(rec))
            if ice_case:
                say(f"#   {case}: {rec['at_rest_share']:.1%} of the points exactly at rest when timed, "
                    f"after {rec['settled_s']:g} s of ice")
            if not baselines:  # against the baselines timed beside this case's first timing, in this run
                for base in (b for b in records if "baseline" in b and b["case"] == rec["case"]
                             and b["particles"] == rec["particles"]):
                    rec[f"speedup_over_{base['baseline']}"] = base["step_s"] / rec["step_s"]
                    say(f"#   {rec['bond_evaluation']}, {rec['bond_layout']}, {rec['bond_lanes']} lanes, "
                        f"{rec['math']} math: "
                        f"{base['step_s'] / rec['step_s']:.2f}x {base['baseline']} (timed above)")
                continue
            if precision == "float32" and case.startswith("block") and rec["particles"] <= numpy_max:
                base = numpy_baseline(config, min_time_s)
                base["ratio_warp_pd_over_this"] = base["step_s"] / rec["step_s"]
                records.append(base)
                say(format_record(base))
            if precision == "float32" and case.startswith("block") and rec["particles"] <= lammps_max:
                base = lammps_baseline(config, rec["bonds"], min_time_s)
                if base is not None:
                    base["ratio_warp_pd_over_this"] = base["step_s"] / rec["step_s"]
                    records.append(base)
                    say(format_record(base))
    _precision_ratios(records)
    return records


def _precision_ratios(records: list[dict]) -> None:
    """fp64 step time over fp32 step time, per case, on each fp64 record."""
    fp32 = {(r["case"], r["device"], r["bond_lanes"], r["bond_layout"]): r for r in records
            if r["precision"] == "float32" and "baseline" not in r}
    for r in records:
        base = fp32.get((r["case"], r["device"], r.get("bond_lanes"), r.get("bond_layout")))
        if r["precision"] == "float64" and base is not None and "baseline" not in r:
            r["fp64_over_fp32_step_time"] = r["step_s"] / base["step_s"]


HEADER = (f"{'engine':<10}{'case':<12}{'prec':<8}{'eval':<9}{'math':<6}{'layout':<9}{'lanes':>5}{'points':>11}{'bonds':>14}{'b/pt':>6}{'nbr s':>8}"
          f"{'warm s':>8}{'ms/step':>10}{'G bond/s':>10}{'sim s/s':>9}{'B/bond':>8}{'peak MiB':>9}{'BW frac':>8}{'kern/st':>8}")


def format_record(r: dict) -> str:
    bw = r.get("bandwidth_fraction")
    return (f"{r.get('baseline', 'warp-pd'):<10}{r['case']:<12}{r['precision'][:7]:<8}"
            f"{r.get('bond_evaluation', '-'):<9}{r.get('math', '-'):<6}{r.get('bond_layout', '-'):<9}"
            f"{r.get('bond_lanes', '-'):>5}"
            f"{r['particles']:>11,}{r['bonds']:>14,}{r['bonds_per_point']:>6.0f}"
            f"{r.get('neighbor_build_s', math.nan):>8.3f}"
            f"{r.get('warmup_s', math.nan):>8.2f}{r['step_s'] * 1e3:>10.4g}{r['bond_updates_per_s'] / 1e9:>10.3f}"
            f"{r.get('simulated_s_per_wall_s', math.nan):>9.3g}{r.get('bytes_per_bond_all_arrays', math.nan):>8.2f}"
            f"{r.get('peak_memory_bytes', 0) / 2**20:>9.0f}{(bw if bw is not None else math.nan):>8.3f}"
            f"{r.get('kernels_per_step') or math.nan:>8.3g}")  # None on the CPU
