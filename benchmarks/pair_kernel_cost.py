"""What the CPU's pair kernel (kernels/pairs.py) spends its time on: the shipped kernel against
copies with one part of its work taken out, timed in turn on one state of the bench's block.
The copies compute wrong forces; they exist only to be timed.

    python benchmarks/pair_kernel_cost.py --size 10000 --threads 1 --rounds 15

- no scatter: the partner's half of the force is not added (acc[j] is neither read nor written);
- no square roots: |xi| and |y| replaced by their squares;
- no divisions: the two divisions by r0 and r replaced by products;
- dead evaluated: broken bonds are evaluated like intact ones instead of skipped.

The state is the block after `--settle` steps from the bench's precompression, where it no
longer breaks or yields, so every launch does the same work. Each round also times ten whole
steps with the shipped kernel, for the pair launch's share of a step.
"""
import argparse
import dataclasses
import importlib.util
import pathlib
import sys
import tempfile
import time

import numpy as np
import warp as wp

from warp_pd.warp_start import quiet_warp

quiet_warp()
wp.init()
import warp_pd.kernels.cpu_bonds as cpu_bonds  # noqa: E402
from warp_pd.bench import _precompress, block_scenario  # noqa: E402
from warp_pd.kernels.types import BROKEN_BELOW  # noqa: E402
from warp_pd.model import build_model  # noqa: E402
from warp_pd.solver import Solver  # noqa: E402

EDITS = {
    "no scatter": [("                        acc[j] = acc[j] - fb * inv_density\n                    continue",
                    "                    continue"),
                   ("                acc[j] = acc[j] - fb * inv_density\n        acc[i]", "        acc[i]")],
    "no square roots": [("            r0 = wp.length(xi)\n            r = wp.length(y)",
                         "            r0 = wp.dot(xi, xi)\n            r = wp.dot(y, y)")],
    "no divisions": [("            s = (r - r0) / r0", "            s = (r - r0) * r0"),
                     ("                fb = (c * elastic * volume / r) * y\n                f += fb\n                acc",
                      "                fb = (c * elastic * volume * r) * y\n                f += fb\n                acc")],
    "dead evaluated": [("                if dead:\n                    continue",
                        "                if sp > scalar(1e35):  # never\n                    continue")],
}

ap = argparse.ArgumentParser()
ap.add_argument("--size", type=int, default=10000, help="block size [points]")
ap.add_argument("--threads", type=int, default=1, help="numerics.cpu_threads")
ap.add_argument("--rounds", type=int, default=15)
ap.add_argument("--settle", type=int, default=300, help="steps before timing")
args = ap.parse_args()

source = pathlib.Path(cpu_bonds.__file__).with_name("pairs.py").read_text()
source = source.replace("from .", "from warp_pd.kernels.")  # the copies live outside the package
tmp = pathlib.Path(tempfile.mkdtemp())
variants = {"shipped": cpu_bonds.pair_force_kernel}
for name, edits in EDITS.items():
    text = source
    for old, new in edits:
        if old not in text:
            sys.exit(f"{name}: kernels/pairs.py no longer has the line this variant edits: {old.strip()[:60]}")
        text = text.replace(old, new)
    path = tmp / f"pairs_{name.replace(' ', '_')}.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[path.stem] = module  # its dataclass looks itself up there
    spec.loader.exec_module(module)
    variants[name] = module.pair_force_kernel

config = block_scenario(args.size, "float32", evaluation="pairs")  # the pair kernel, not the default packets
config = dataclasses.replace(config, numerics=dataclasses.replace(config.numerics, cpu_threads=args.threads))
model = build_model(config, "cpu")
times = {name: [] for name in variants}
step_ms = []  # the whole step, shipped kernel, timed in the same rounds
with Solver(model, config.numerics, config.output.series_every_steps) as solver:
    state = solver.new_state(history_rows=200)
    _precompress(model, state)
    for _ in range(args.settle):
        solver.step(state, config.time.dt_s)
    counts = model.bond_count.numpy()
    stretch = state.plastic_stretch.numpy()
    real = np.arange(stretch.shape[0])[:, None] < counts[None, :]
    dead = int((real & (stretch >= BROKEN_BELOW)).sum())
    for name, kernel in variants.items():  # compile each
        cpu_bonds.pair_force_kernel = kernel
        cpu_bonds.eval_pair_forces(model, state, solver.plan)
    for _ in range(args.rounds):
        for name, kernel in variants.items():
            cpu_bonds.pair_force_kernel = kernel  # looked up at each launch
            t0 = time.perf_counter()
            for _ in range(10):
                cpu_bonds.eval_pair_forces(model, state, solver.plan)
            times[name].append((time.perf_counter() - t0) / 10 * 1e3)
        cpu_bonds.pair_force_kernel = variants["shipped"]
        t0 = time.perf_counter()
        for _ in range(10):
            solver.step(state, config.time.dt_s)  # the settled block: the same work every step
        step_ms.append((time.perf_counter() - t0) / 10 * 1e3)

print(f"block of {model.n_points:,} points, {model.n_bonds:,} directed bonds, {dead:,} of them broken; "
      f"{args.threads} thread(s), {args.rounds} rounds of 10 launches each in turn")
print(f"whole step with the shipped kernel: min {min(step_ms):.3f} ms, median {np.median(step_ms):.3f} ms; "
      f"the shipped pair launch is {min(times['shipped']) / min(step_ms):.0%} of it (mins)")
print("| kernel | ms per launch, min | median | min against shipped |")
print("|---|---|---|---|")
base = min(times["shipped"])
for name, t in times.items():
    print(f"| {name} | {min(t):.3f} | {np.median(t):.3f} | {min(t) / base:.3f} |")
