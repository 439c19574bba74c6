"""Step time against the number of bond slots a thread loads before evaluating them
(`kernels/bonds.py: UNROLL`), on the bench's blocks and the ice case, in one run.

    python benchmarks/unroll_cost.py --device cuda --sizes 0,100000,1000000,10000000 --unrolls 1,2,4

Size 0 is the ice_column case; lanes are chosen automatically. This times the directed kernel
(CUDA); the CPU evaluates pairs by default, which this switch does not touch.
"""
import argparse
import functools

import warp_pd.kernels.bonds as bonds
from warp_pd.bench import bench_case, block_scenario, ice_scenario

ap = argparse.ArgumentParser()
ap.add_argument("--device", default="cuda")
ap.add_argument("--sizes", default="0,100000,1000000,10000000")
ap.add_argument("--unrolls", default="1,2,4")
ap.add_argument("--min-time", type=float, default=0.5)
args = ap.parse_args()

shipped = bonds.bond_force_kernel
for n in (int(s) for s in args.sizes.split(",")):
    for unroll in (int(u) for u in args.unrolls.split(",")):
        bonds.bond_force_kernel = functools.partial(shipped, unroll=unroll)  # looked up at each launch
        config = ice_scenario("float32") if n == 0 else block_scenario(n, "float32")
        rec = bench_case("ice_column" if n == 0 else f"block-{n:.0e}", config, args.device, args.min_time)
        print(f"unroll {unroll} {rec['case']:<12} lanes {rec['bond_lanes']:>2} {rec['step_s'] * 1e3:9.4f} ms/step "
              f"{rec['bond_updates_per_s'] / 1e9:8.2f} G bond/s", flush=True)
bonds.bond_force_kernel = shipped
