"""The bond forces through tiles in shared memory (kernels/tiles.py, each bond once) against the
directed kernel (both layouts), evaluation by evaluation on one device, with their agreement.

    python benchmarks/tile_forces.py --device cuda --sizes 0,1000000,10000000 --rounds 2 [--caps 0,64,48]

Size 0 is the ice_column case. Each evaluation is timed at the same displacements (a small
strain field that yields some bonds; after the first evaluation nothing more changes), over at
least --min-time seconds, launches only (no graph). G bond/s counts directed bonds, as the bench.
--caps: each kernel also with at most that many registers a thread (0: the compiler's choice).
"""
import argparse
import functools
import time

import numpy as np
import warp as wp

from warp_pd.bench import block_scenario, ice_scenario
from warp_pd.kernels import bonds, tiles
from warp_pd.kernels.bonds import eval_bond_forces
from warp_pd.kernels.tiles import eval_tile_forces, plan_tiles
from warp_pd.model import build_model
from warp_pd.solver import Solver
from warp_pd.warp_start import quiet_warp

ap = argparse.ArgumentParser()
ap.add_argument("--device", default="cuda")
ap.add_argument("--sizes", default="0,1000000")
ap.add_argument("--rounds", type=int, default=2)
ap.add_argument("--min-time", type=float, default=0.3)
ap.add_argument("--caps", default="0")
args = ap.parse_args()
quiet_warp()
wp.init()


def strained(x0: np.ndarray) -> np.ndarray:
    """u = 3e-4 sin(7 x) [m]: stretches of order 1e-4 (some bonds past yield in compression)."""
    return (3e-4 * np.sin(7.0 * x0)).astype(x0.dtype)


def timed(evaluate, device) -> float:
    evaluate()
    wp.synchronize_device(device)
    runs, t0 = 0, time.perf_counter()
    while True:
        for _ in range(10):
            evaluate()
        runs += 10
        wp.synchronize_device(device)
        if time.perf_counter() - t0 >= args.min_time:
            return (time.perf_counter() - t0) / runs


SHIPPED = bonds.bond_force_kernel, tiles.tiled_pair_kernel
VARIANTS = [(name, layout, cap) for cap in (int(c) for c in args.caps.split(","))
            for name, layout in (("directed, explicit", "explicit"), ("directed, stencil", "stencil"), ("tiles", "stencil"))]
for n in (int(s) for s in args.sizes.split(",")):
    case = "ice_column" if n == 0 else f"block-{n:.0e}"
    results = {}
    for name, layout, cap in VARIANTS:
        # the factories are looked up at each launch
        bonds.bond_force_kernel = functools.partial(SHIPPED[0], max_registers=cap)
        tiles.tiled_pair_kernel = functools.partial(SHIPPED[1], max_registers=cap)
        lanes = 1 if name == "tiles" else 0
        cfg = ice_scenario("float32", lanes, layout, "directed") if n == 0 else \
            block_scenario(n, "float32", lanes, layout, "directed")
        model = build_model(cfg, args.device)
        with Solver(model, cfg.numerics, cfg.output.series_every_steps) as solver:
            state = solver.new_state(1)
            state.u.assign(strained(model.x0_host))
            if name == "tiles":
                plan = plan_tiles(model.stencil, model.scalar, args.device)
                evaluate = lambda: eval_tile_forces(model, state, plan)  # noqa: E731
            else:
                evaluate = lambda: eval_bond_forces(model, state, solver.plan)  # noqa: E731
            seconds = [timed(evaluate, args.device) for _ in range(args.rounds)]
            n_bonds = int(model.bond_count.numpy().sum())
            results[name] = (state.acceleration().copy(), state.plastic_stretch.numpy().copy())
            extra = f" tiles {plan.tiles} {plan.shape.ta}x{plan.shape.tb}x{plan.shape.tc}" if name == "tiles" else \
                f" lanes {solver.plan.lanes}"
            print(f"{case:<12} {name:<20} cap {cap:>2} {', '.join(f'{s * 1e3:.4f}' for s in seconds)} ms/evaluation, "
                  f"{n_bonds / min(seconds) / 1e9:7.1f} G bond/s (best){extra}", flush=True)
    acc_d, sp_d = results["directed, stencil"]  # the last cap's
    acc_t, sp_t = results["tiles"]
    scale = np.linalg.norm(acc_d, axis=1).max()
    print(f"{case:<12} tiles against directed stencil: plastic stretch equal {np.array_equal(sp_d, sp_t)}, "
          f"largest force difference {np.linalg.norm(acc_d - acc_t, axis=1).max() / scale:.2e} of the largest", flush=True)
