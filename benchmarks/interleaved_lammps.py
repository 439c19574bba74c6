"""warp-pd against LAMMPS `peri/pmb` on the bench's blocks with the two timings interleaved:
both engines hold the block at once and take turns, in ABBA order, for `--rounds` rounds, so
that the machine's drift (up to 2x within minutes on a shared 2-core machine,
benchmarks/timing_drift.py) falls on both alike. In each round both take the same number of
steps (as many as LAMMPS takes in `--min-time` seconds in its first timing, rounded to whole
blocks), so both have advanced the block through the same simulated time when a round ends:
the precompressed block breaks as it expands, and broken bonds are cheaper. Prints each
round's ms/step and the ratio LAMMPS / warp-pd, then the median ratio and the ratio of the
minima.

    python benchmarks/interleaved_lammps.py --sizes 10000 --sizes 100000 --rounds 10
"""
import argparse
import dataclasses
import os
import statistics

import warp as wp

from warp_pd.warp_start import quiet_warp

quiet_warp()
wp.init()
from warp_pd.bench import _precompress, block_scenario  # noqa: E402
from warp_pd.bench_baselines import lammps_block, time_lammps  # noqa: E402
from warp_pd.model import build_model  # noqa: E402
from warp_pd.solver import Solver, Stepper  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--sizes", type=int, action="append", default=[], help="block sizes [points] (default 1e4)")
ap.add_argument("--rounds", type=int, default=10)
ap.add_argument("--min-time", type=float, default=0.5, help="least wall time of each timing [s]")
ap.add_argument("--evaluation", default="auto", help="numerics.bond_evaluation")
ap.add_argument("--threads", type=int, default=0, help="threads of both engines (0: every core)")
args = ap.parse_args()
threads = args.threads or os.cpu_count() or 1

print(f"CPU threads {threads}; rounds of equal steps (about {args.min_time} s of LAMMPS), ABBA order")
for size in args.sizes or [10_000]:
    config = block_scenario(size, "float32", evaluation=args.evaluation)
    config = dataclasses.replace(config, numerics=dataclasses.replace(config.numerics, cpu_threads=threads))
    model = build_model(config, "cpu")
    lmp = lammps_block(config, threads)
    if lmp is None:
        raise SystemExit("LAMMPS is not installed or does not load (pip install 'lammps[mpi]')")
    with Solver(model, config.numerics) as solver:
        state = solver.new_state(history_rows=200)
        _precompress(model, state)
        stepper = Stepper(solver, state, config.time.dt_s, block=10)
        stepper.run(stepper.block)  # compiles

        probe, probe_s = time_lammps(lmp, args.min_time)  # sets the steps a round; LAMMPS runs ahead by these
        per_round = max(stepper.block, round(probe * args.min_time / probe_s / stepper.block) * stepper.block)
        stepper.run(probe)  # warp-pd to the same simulated time (LAMMPS's setup also ran 10 steps)

        def ours():
            steps, wall = stepper.timed(stepper.block, float("inf"), max_steps=per_round)
            return wall / steps

        def theirs():
            steps, wall = time_lammps(lmp, steps=per_round)
            return wall / steps

        print(f"\nblock {size:.0e}: {model.n_points:,} points, {model.n_bonds:,} directed bonds, "
              f"{solver.plan.evaluation}; "
              f"{per_round} steps a round")
        print("| round | warp-pd ms/step | LAMMPS ms/step | LAMMPS / warp-pd |")
        print("|---|---|---|---|")
        w, l_ = [], []
        for r in range(args.rounds):
            if r % 2 == 0:
                a, b = ours(), theirs()
            else:
                b, a = theirs(), ours()
            w.append(a)
            l_.append(b)
            print(f"| {r + 1} | {a * 1e3:.3f} | {b * 1e3:.3f} | {b / a:.2f} |", flush=True)
        ratios = [b / a for a, b in zip(w, l_)]
        print(f"median ratio {statistics.median(ratios):.2f} (range {min(ratios):.2f}-{max(ratios):.2f}); "
              f"ratio of the minima {min(l_) / min(w):.2f} ({min(l_) * 1e3:.3f} / {min(w) * 1e3:.3f} ms)")
    lmp.close()
