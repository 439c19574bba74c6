"""Where a CPU step of the bench's block goes: the solver's calls (bond forces, integrator with
the relocation contact, the structure's advance, ...) and, inside the bond forces, the launches
(summed over threads: above the bond forces' wall where threads share it; in all and by kernel)
and the phases' walls
(and, where threads share a phase, when each thread's launch starts and how long it runs),
each wrapped in a timer for `--steps` steps after `--settle` to settle.

    python benchmarks/cpu_step_parts.py --size 10000 --threads 1 --threads 2
    python benchmarks/cpu_step_parts.py --scenario ice_column --settle 2000 --steps 1000
"""
import argparse
import collections
import dataclasses
import statistics
import time

import warp as wp

from warp_pd.warp_start import quiet_warp

quiet_warp()
wp.init()
import warp_pd.kernels.bonds as bonds  # noqa: E402
import warp_pd.solver as solver_module  # noqa: E402
from warp_pd.bench import _precompress, block_scenario  # noqa: E402
from warp_pd.config import load_scenario  # noqa: E402
from warp_pd.model import build_model  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--size", type=int, default=10000, help="block size [points]")
ap.add_argument("--threads", type=int, action="append", default=[], help="CPU threads (several to compare)")
ap.add_argument("--steps", type=int, default=300, help="steps timed [-]")
ap.add_argument("--scenario", default="", help="a built-in scenario in place of the block (e.g. ice_column)")
ap.add_argument("--settle", type=int, default=50, help="steps before the timed ones [-] (the ice meets the "
                "structure after 200)")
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


# Each launch_together of several launches: (its wall, [(start, end) of each launch from its start]) [s].
together_spans = []
open_together = []
every_together = bonds.launch_together


def launch_by_kernel(kernel, *a, **k):
    t0 = time.perf_counter()
    try:
        return every_launch(kernel, *a, **k)
    finally:
        t1 = time.perf_counter()
        name = kernel.key.split("__locals__")[-1]
        spent[f"bond forces: {name} launches, summed over threads"] += t1 - t0
        if open_together:
            start, launches = open_together[-1]
            launches.append((t0 - start, t1 - start))


def together(*a, **k):
    open_together.append((time.perf_counter(), []))
    try:
        return every_together(*a, **k)
    finally:
        start, launches = open_together.pop()
        wall = time.perf_counter() - start
        spent["bond forces: the phases' walls"] += wall
        if len(launches) > 1:
            together_spans.append((wall, sorted(launches)))


def print_threads(spans) -> None:
    """Medians over the phases of: when the last launch starts, the shortest and longest launch,
    the wall; where the wall exceeds the mean launch, the threads wait."""
    def median_ms(values):
        return statistics.median(values) * 1e3
    last_start = median_ms([launches[-1][0] for _, launches in spans])
    shortest = median_ms([min(e - s for s, e in launches) for _, launches in spans])
    longest = median_ms([max(e - s for s, e in launches) for _, launches in spans])
    mean = median_ms([sum(e - s for s, e in launches) / len(launches) for _, launches in spans])
    wall = median_ms([w for w, _ in spans])
    print(f"  threads (medians over phases): the last launch starts {last_start:.3f} ms after the phase, launches "
          f"{shortest:.3f}-{longest:.3f} ms (mean {mean:.3f}), the phase's wall {wall:.3f} ms")


bonds.launch = launch_by_kernel
bonds.launch_together = together

for threads in args.threads or [2]:
    config = load_scenario(args.scenario).config if args.scenario else block_scenario(args.size, "float32")
    config = dataclasses.replace(config, numerics=dataclasses.replace(config.numerics, cpu_threads=threads))
    model = build_model(config, "cpu")
    with solver_module.Solver(model, config.numerics, config.output.series_every_steps) as solver:
        state = solver.new_state(history_rows=200)
        if not args.scenario:
            _precompress(model, state)  # the bench's block; a scenario starts as it says
        stepper = solver_module.Stepper(solver, state, config.time.dt_s, block=10)
        stepper.run(args.settle)
        spent.clear()
        together_spans.clear()
        t0 = time.perf_counter()
        stepper.run(args.steps)
        wall = time.perf_counter() - t0
        plan = solver.plan
        phases = len(plan.pair_plan.phases) if plan.pair_plan is not None else 1  # packets, directed: one
    print(f"{model.n_points:,} points, {threads} threads ({solver.plan.evaluation}, {phases} phases): "
          f"{wall / args.steps * 1e3:.3f} ms/step")
    for label, s in sorted(spent.items(), key=lambda kv: -kv[1]):
        print(f"  {label:<56} {s / args.steps * 1e3:8.3f} ms/step")
    if together_spans:
        print_threads(together_spans)
