"""Where the structures' update runs (warp_pd/solver.py, `update`): beside the bonds in a warp
of the bond-force launch (the default on CUDA), at the end of that launch in its last thread,
or apart in a launch of its own, each with the integrator and the relocation contact in one
kernel; and the step as four launches. Rounds interleaved in one process: ms per step and
kernels per step of the captured graph, for the ice case and lattice blocks.

    python benchmarks/fused_step.py --device cuda --sizes 1000000 --sizes 10000000 --rounds 3
"""
import argparse

import warp as wp

from warp_pd.warp_start import quiet_warp

quiet_warp()
wp.init()
from warp_pd.bench import _precompress, block_scenario, ice_scenario  # noqa: E402
from warp_pd.model import build_model  # noqa: E402
from warp_pd.solver import Solver, Stepper  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--device", default="cuda")
ap.add_argument("--sizes", type=int, action="append", default=[], help="block sizes [points]")
ap.add_argument("--rounds", type=int, default=3)
ap.add_argument("--min-time", type=float, default=0.5, help="least wall time of each timing [s]")
args = ap.parse_args()
# variant -> (fused, where the structures' update runs)
VARIANTS = {"update beside": (True, "beside"), "update last": (True, "last"), "update apart": (True, "apart"),
            "four launches": (False, "apart")}

cases = {"ice_column": ice_scenario("float32")}
cases.update({f"block {n:.0e}": block_scenario(n, "float32") for n in args.sizes})
if not wp.get_device(args.device).is_cuda:  # the CPU's bond forces are bands on several launches
    ap.error("the two-kernel step needs the bond forces in one launch: run it on a CUDA device")
block = 100
rows = {}
for case, cfg in cases.items():
    model = build_model(cfg, args.device)
    for _ in range(args.rounds):
        for variant, (fused, update) in VARIANTS.items():
            with Solver(model, cfg.numerics, cfg.output.series_every_steps, fused=fused, update=update) as solver:
                state = solver.new_state(history_rows=200)
                _precompress(model, state)
                stepper = Stepper(solver, state, cfg.time.dt_s, block)
                stepper.run(block)  # compiles, captures the graph
                wp.synchronize_device(args.device)
                steps, wall = stepper.timed(block, args.min_time)
                row = rows.setdefault((case, variant), {"ms": [], "kernels": stepper.kernels_per_step()})
                row["ms"].append(wall / steps * 1e3)
                del stepper, state
    del model

print(f"device: {wp.get_device(args.device).name}")
print("| case | " + " | ".join(f"{v}: ms/step (rounds; min) | kernels/step" for v in VARIANTS) + " |")
print("|---|" + "---|---|" * len(VARIANTS))
for case in cases:
    cells = []
    for variant in VARIANTS:
        r = rows[(case, variant)]
        kernels = "-" if r["kernels"] is None else f"{r['kernels']:g}"
        cells += [", ".join(f"{x:.4f}" for x in r["ms"]) + f"; **{min(r['ms']):.4f}**", kernels]
    print(f"| {case} | " + " | ".join(cells) + " |")
