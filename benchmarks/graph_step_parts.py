"""The ice case's 200-step CUDA graph timed whole, with the structures' update apart and beside
the bonds (the default), then with the update, the point update, or both left out. The first
two are the same run; the others are other runs (timing only: without the update the cylinder
never reaches the ice, without the point update nothing moves), and the bond kernel costs less
at rest (it skips the divisions of bonds at rest), so their differences are not a kernel's
share of the step.

    python benchmarks/graph_step_parts.py --rounds 2
"""
import argparse

import warp as wp

from warp_pd.warp_start import quiet_warp

quiet_warp()
wp.init()
import warp_pd.solver as solver_module  # noqa: E402
from warp_pd.bench import ice_scenario  # noqa: E402
from warp_pd.model import build_model  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--device", default="cuda:0")
ap.add_argument("--rounds", type=int, default=2)
ap.add_argument("--min-time", type=float, default=0.3, help="least wall time of each timing [s]")
args = ap.parse_args()
if not wp.get_device(args.device).is_cuda:
    ap.error("the graph's step is a CUDA measurement")

real = {"advance": solver_module.advance, "integrate": solver_module.integrate}
# variant -> (where the update runs, the solver's functions left out)
VARIANTS = {"whole step, update apart": ("apart", ()), "whole step, update beside": ("beside", ()),
            "without the update": ("apart", ("advance",)), "without the point update": ("apart", ("integrate",)),
            "bond forces only": ("apart", ("advance", "integrate"))}
cfg = ice_scenario("float32")
model = build_model(cfg, args.device)
print(f"device: {wp.get_device(args.device).name}, Warp {wp.__version__}; ice_column, 200-step graphs")
for r in range(args.rounds):
    for variant, (update, left_out) in VARIANTS.items():
        for name, func in real.items():
            setattr(solver_module, name, (lambda *a, **k: None) if name in left_out else func)
        with solver_module.Solver(model, cfg.numerics, cfg.output.series_every_steps, update=update) as solver:
            state = solver.new_state(history_rows=200)
            stepper = solver_module.Stepper(solver, state, cfg.time.dt_s, 200)
            stepper.run(200)  # compiles, captures
            wp.synchronize_device(args.device)
            steps, wall = stepper.timed(200, args.min_time)
            print(f"round {r + 1} {variant:28s} kernels/step {stepper.kernels_per_step()}  "
                  f"{wall / steps * 1e3:.5f} ms/step", flush=True)
for name, func in real.items():
    setattr(solver_module, name, func)
