"""Where the structure's work goes in a reading of crushed ice: the kinetic energy after a
stretch of crushing, how much of it the fastest points carry, how fast they fly and where.

    python benchmarks/ejecta.py --duration 0.15 --set 'material.broken_bond_compression="capped"' --set contact.short_range=true
"""

import argparse

import numpy as np

from warp_pd.config import load_scenario
from warp_pd.model import build_model
from warp_pd.warp_start import quiet_warp
from warp_pd.solver import Solver, Stepper

ap = argparse.ArgumentParser()
ap.add_argument("--device", default="cpu")
ap.add_argument("--duration", type=float, default=0.15, help="simulated seconds of ice [s]")
ap.add_argument("--set", dest="sets", action="append", default=[], help="section.key=value, as for warp-pd")
ap.add_argument("--top", type=int, default=50, help="how many of the fastest points to single out")
args = ap.parse_args()
quiet_warp()
config = load_scenario("ice_column", args.sets).config
model = build_model(config, args.device)
solver = Solver(model, config.numerics)
state = solver.new_state(1000)
steps = int(round(args.duration / config.time.dt_s))
Stepper(solver, state, config.time.dt_s, 100).run(steps)
solver.close()
v, u = state.v.numpy().astype(float), state.u.numpy().astype(float)
ke = 0.5 * model.point_mass_kg * (v**2).sum(axis=1)
fastest = np.argsort(ke)[::-1][:args.top]
speed = np.linalg.norm(v, axis=1)
z = model.x0_host[:, 2] + u[:, 2]
h = config.body.shape[2] * config.body.dx
print(f"{' '.join(args.sets) or 'as shipped'}; {args.duration:g} s of ice, {args.device}")
print(f"kinetic energy {ke.sum():.4g} J; the {args.top} fastest points carry {ke[fastest].sum() / ke.sum():.1%} of it, "
      f"at {speed[fastest].min():.3g}-{speed[fastest].max():.3g} m/s, |v_z| / |v| {np.median(np.abs(v[fastest, 2]) / speed[fastest]):.2f} (median)")
print(f"points outside the sheet's thickness [0, {h:.3g}] m: {int(((z < 0) | (z > h)).sum())}; "
      f"faster than 2 m/s: {int((speed > 2.0).sum())} of {model.n_points}")
