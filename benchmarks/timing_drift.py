"""How much one CPU timing of the bench drifts within a process: the same case timed in turn
(bench_case, as `warp-pd bench` times it), a LAMMPS run of the block in the middle, the
process's CPU affinity printed before and after (LAMMPS's OpenMP runtime could pin it).

    python benchmarks/timing_drift.py --size 10000 --evaluation packets --repeats 3
"""
import argparse
import os

import warp as wp

from warp_pd.warp_start import quiet_warp

quiet_warp()
wp.init()
from warp_pd.bench import bench_case, block_scenario  # noqa: E402
from warp_pd.bench_baselines import lammps_baseline  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--size", type=int, default=10000, help="block size [points]")
ap.add_argument("--evaluation", default="packets", help="numerics.bond_evaluation")
ap.add_argument("--repeats", type=int, default=3, help="timings before and after the LAMMPS run")
ap.add_argument("--min-time", type=float, default=2.0, help="least wall time of each timing [s]")
args = ap.parse_args()

config = block_scenario(args.size, "float32", evaluation=args.evaluation)


def timings() -> str:
    return ", ".join(f"{bench_case('block', config, 'cpu', args.min_time, None)['step_s'] * 1e3:.2f}"
                     for _ in range(args.repeats))


print(f"{args.evaluation}, {args.size} points; CPU affinity {sorted(os.sched_getaffinity(0))}")
print(f"  ms/step before: {timings()}")
base = lammps_baseline(config, 0, args.min_time)
if base is not None:
    print(f"  LAMMPS ms/step: {base['step_s'] * 1e3:.2f}; CPU affinity {sorted(os.sched_getaffinity(0))}")
print(f"  ms/step after: {timings()}")
