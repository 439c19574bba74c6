"""How much of the ice sheet is exactly at rest as the base case runs: the share of points with
u == 0 and of bonds with u_j == u_i, bit for bit (their stretch is then exactly 0, which the
bond kernels spare the division: kernels/bonds.py).

    python benchmarks/bonds_at_rest.py [--device cpu] [--layers 3] [--steps 100 200 300 1000]
"""

from __future__ import annotations

import argparse

import numpy as np
import warp as wp

from warp_pd.warp_start import quiet_warp

quiet_warp()
wp.init()

from warp_pd.bench import ice_scenario  # noqa: E402
from warp_pd.model import build_model  # noqa: E402
from warp_pd.solver import Solver  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--layers", type=int, default=3, help="points through the ice's thickness (bench --ice-layers)")
    ap.add_argument("--steps", type=int, nargs="+", default=[100, 200, 300, 500, 1000, 2000])
    args = ap.parse_args()
    cfg = ice_scenario("float32", layout="explicit", layers=args.layers)
    model = build_model(cfg, args.device)
    slots = model.bond_partner.numpy()  # (max_bonds, n): slot k of point i at [k, i]
    if slots.shape[1] != model.n_points:
        slots = slots.T
    count = model.bond_count.numpy()
    valid = np.arange(slots.shape[0])[:, None] < count[None, :]
    partner = np.where(valid, slots, 0)
    print(f"{model.n_points:,} points, {int(valid.sum()):,} directed bonds, dt {cfg.time.dt_s:g} s")
    with Solver(model, cfg.numerics, 1) as solver:
        state = solver.new_state(1)
        done = 0
        for target in sorted(args.steps):
            for _ in range(target - done):
                solver.step(state, cfg.time.dt_s)
            done = target
            u = state.u.numpy()
            resting = np.all(u[partner] == u[None, :, :], axis=2) & valid
            print(f"step {done:>6} (t = {done * cfg.time.dt_s:.4f} s): points with u == 0 "
                  f"{np.mean(np.all(u == 0, axis=1)):.3f}, bonds with u_j == u_i {resting.sum() / valid.sum():.3f}",
                  flush=True)


if __name__ == "__main__":
    main()
