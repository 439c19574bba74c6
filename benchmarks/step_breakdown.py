"""Where a CUDA step's time goes: each kernel's device time per step (CUDA events around every
launch, `wp.timing_begin`), the steps launched one by one, against the same step replayed as
a captured graph. The difference between the graph's step and the kernels' sum is what the
kernels do not cover (gaps between graph nodes, launch latency).

    python benchmarks/step_breakdown.py --device cuda --sizes 1000000 --steps 400
"""
import argparse
import collections
import time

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
ap.add_argument("--steps", type=int, default=400, help="steps timed kernel by kernel")
ap.add_argument("--min-time", type=float, default=0.5, help="least wall time of the graph's timing [s]")
args = ap.parse_args()
if not wp.get_device(args.device).is_cuda:
    ap.error("kernel timing uses CUDA events: run it on a CUDA device")

cases = {"ice_column": ice_scenario("float32")}
cases.update({f"block {n:.0e}": block_scenario(n, "float32") for n in args.sizes})
block = 100
print(f"device: {wp.get_device(args.device).name}, Warp {wp.__version__}")
for case, cfg in cases.items():
    model = build_model(cfg, args.device)
    with Solver(model, cfg.numerics, cfg.output.series_every_steps) as solver:
        state = solver.new_state(history_rows=200)
        _precompress(model, state)
        stepper = Stepper(solver, state, cfg.time.dt_s, block)
        stepper.run(block)  # compiles, captures
        wp.synchronize_device(args.device)
        steps, wall = stepper.timed(block, args.min_time)
        graph_ms = wall / steps * 1e3
        for _ in range(10):  # warm the plain launches
            solver.step(state, cfg.time.dt_s)
        wp.timing_begin(cuda_filter=wp.TIMING_KERNEL | wp.TIMING_MEMSET | wp.TIMING_MEMCPY)
        t0 = time.perf_counter()
        for _ in range(args.steps):
            solver.step(state, cfg.time.dt_s)
        results = wp.timing_end()
        plain_ms = (time.perf_counter() - t0) / args.steps * 1e3
    per_kernel = collections.defaultdict(lambda: [0.0, 0])
    for r in results:
        per_kernel[r.name][0] += r.elapsed
        per_kernel[r.name][1] += 1
    total = sum(ms for ms, _ in per_kernel.values()) / args.steps
    print(f"\n{case}: {model.n_points:,} points; graph {graph_ms:.4f} ms/step, plain launches "
          f"{plain_ms:.4f} ms/step (wall), kernels' sum {total:.4f} ms/step")
    print("| kernel | launches/step | device ms/step | share of the graph's step |")
    print("|---|---|---|---|")
    for name, (ms, count) in sorted(per_kernel.items(), key=lambda kv: -kv[1][0]):
        print(f"| {name} | {count / args.steps:g} | {ms / args.steps:.4f} | {ms / args.steps / graph_ms:.2f} |")
    del stepper, state, solver, model
