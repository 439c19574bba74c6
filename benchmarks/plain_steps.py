"""The ice sheet stepped by plain launches of `Solver.step`, no CUDA graph: the target for
Nsight Compute, which profiles plain launches, not a graph's nodes. Prints the solver's
choices; times nothing.

    ncu --clock-control none -k regex:"bond_forces|point_update" -s 1000 -c 2 --set full -o OUT \\
        python benchmarks/plain_steps.py --steps 600
    python benchmarks/plain_steps.py --layers 10 --steps 1010   # the ten-layer sheet in motion
"""
import argparse

import warp as wp

from warp_pd.warp_start import quiet_warp

quiet_warp()
wp.init()
from warp_pd.bench import ice_scenario  # noqa: E402
from warp_pd.model import build_model  # noqa: E402
from warp_pd.solver import Solver  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--device", default="cuda:0")
ap.add_argument("--layers", type=int, default=3, help="points through the ice's thickness (bench --ice-layers)")
ap.add_argument("--steps", type=int, default=600)
args = ap.parse_args()
cfg = ice_scenario("float32", layers=args.layers)
model = build_model(cfg, args.device)
with Solver(model, cfg.numerics, cfg.output.series_every_steps) as solver:
    state = solver.new_state(history_rows=1000)
    for _ in range(args.steps):
        solver.step(state, cfg.time.dt_s)
    wp.synchronize_device(args.device)
    print(f"{model.n_points:,} points, {args.steps} steps of {cfg.time.dt_s:g} s; update {solver.update}, "
          f"lanes {solver.plan.lanes}, layout {model.bond_layout}")
