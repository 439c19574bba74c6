"""Step time of the CPU's bond forces by evaluation (each bond once for both ends, or from
each end) and thread count (numerics.bond_evaluation, numerics.cpu_threads), on the bench's
blocks and the ice case, all in one run.

    python benchmarks/cpu_sharing.py --evaluations pairs,directed --threads 1,2 --sizes 10000,100000,0

Size 0 is the ice_column case.
"""
import argparse
import dataclasses

from warp_pd.bench import bench_case, block_scenario, ice_scenario

ap = argparse.ArgumentParser()
ap.add_argument("--evaluations", default="pairs,directed")
ap.add_argument("--threads", default="1,2")
ap.add_argument("--sizes", default="10000,100000,0")
ap.add_argument("--min-time", type=float, default=1.0)
args = ap.parse_args()

threads = [int(t) for t in args.threads.split(",")]
print("| case | evaluation | " + " | ".join(f"{t} thread{'s' * (t > 1)} ms/step" for t in threads) + " | speedup |")
print("|---|---|" + "---|" * (len(threads) + 1))
for n in (int(s) for s in args.sizes.split(",")):
    for evaluation in args.evaluations.split(","):
        times = []
        for t in threads:
            config = ice_scenario("float32") if n == 0 else block_scenario(n, "float32")
            numerics = dataclasses.replace(config.numerics, cpu_threads=t, bond_evaluation=evaluation)
            rec = bench_case("ice_column" if n == 0 else f"block-{n:.0e}", dataclasses.replace(config, numerics=numerics),
                             "cpu", args.min_time)
            times.append(rec["step_s"] * 1e3)
        print(f"| {rec['case']} | {evaluation} | " + " | ".join(f"{x:.3g}" for x in times)
              + f" | {times[0] / times[-1]:.2f}x |", flush=True)
