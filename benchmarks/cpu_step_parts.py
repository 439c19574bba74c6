"""Where a CPU step of the bench's block goes: the solver's calls (bond forces, integrator with
the relocation contact, the structure's advance, ...) and, inside the bond forces, the launches
(summed over threads: above the bond forces' wall where threads share it; in all and by kernel)
and the phases' walls,
each wrapped in a timer for `--steps` steps after 50 to settle.

    python benchmarks/cpu_step_parts.py --size 10000 --threads 1 --threads 2
"""
import argparse
import collections
import dataclasses
import time

import warp as wp

from warp_pd.warp_start import quiet_warp

quiet_warp()
wp.init()
import warp_pd.kernels.bonds as bonds  # noqa: E402
import warp_pd.solver as solver_module  # noqa: E402
from warp_pd.bench import _precompress, block_scenario  # noqa: E402
from warp_pd.model import build_model  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--size", type=int, default=10000, help="block size [points]")
ap.add_argument("--threads", type=int, action="append", default=[], help="CPU threads (several to compare)")
ap.add_argument("--steps", type=int, default=300, help="steps timed [-]")
args = ap.parse_args()

spent = collections.defaultdict(float)


def timed(module, name: str, label: str):
    f = getattr(module, name)

    def wrapper(*a, **k):
        t0 = time.perf_counter()
        try:
            return f(*a, **k)
        finally:
            spent[label] += time.perf_counter() - t0
    setattr(module, name, wrapper)


for name in ("eval_bond_forces", "eval_contact_forces", "update_pair_list", "integrate", "relocate_into_cylinders",
             "advance", "check_skin"):
    if hasattr(solver_module, name):
        timed(solver_module, name, f"solver: {name}")
timed(bonds, "launch", "bond forces: every launch, summed over threads")
every_launch = bonds.launch


def launch_by_kernel(kernel, *a, **k):
    t0 = time.perf_counter()
    try:
        return every_launch(kernel, *a, **k)
    finally:
        name = kernel.key.split("__locals__")[-1]
        spent[f"bond forces: {name} launches, summed over threads"] += time.perf_counter() - t0


bonds.launch = launch_by_kernel
timed(bonds, "launch_together", "bond forces: the phases' walls")

for threads in args.threads or [2]:
    config = block_scenario(args.size, "float32")
    config = dataclasses.replace(config, numerics=dataclasses.replace(config.numerics, cpu_threads=threads))
    model = build_model(config, "cpu")
    with solver_module.Solver(model, config.numerics, config.output.series_every_steps) as solver:
        state = solver.new_state(history_rows=200)
        _precompress(model, state)
        stepper = solver_module.Stepper(solver, state, config.time.dt_s, block=10)
        stepper.run(50)
        spent.clear()
        t0 = time.perf_counter()
        stepper.run(args.steps)
        wall = time.perf_counter() - t0
        phases = 1 if solver.plan.packet_plan is not None else len(solver.plan.pair_plan.phases)
    print(f"{model.n_points:,} points, {threads} threads ({solver.plan.evaluation}, {phases} phases): "
          f"{wall / args.steps * 1e3:.3f} ms/step")
    for label, s in sorted(spent.items(), key=lambda kv: -kv[1]):
        print(f"  {label:<56} {s / args.steps * 1e3:8.3f} ms/step")
