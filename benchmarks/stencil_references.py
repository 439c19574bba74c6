"""The directed kernel's reference vectors: gathered positions (explicit layout), the stencil's
per-axis position tables (x0_j - x0_i, the CPU's stencil arithmetic) and its table per offset
(xi and |xi|, the CUDA default), on the bench's blocks and the ice case, in one run, each
variant timed in turn for `--rounds` rounds.

    python benchmarks/stencil_references.py --device cuda --sizes 0,1000000,10000000 --unrolls 2,4 [--caps 0,64,48]

Size 0 is the ice_column case; lanes are chosen automatically unless --lanes. --caps: each variant
with at most that many registers a thread in place of the shipped cap (kernels/bonds.py:
CUDA_REGISTERS; 0: the compiler's choice); without it, the shipped kernel. --no-positions leaves
out the stencil with positions (the CPU's arithmetic).
"""
import argparse

import warp_pd.kernels.bonds as bonds
from warp_pd.bench import bench_case, block_scenario, ice_scenario

ap = argparse.ArgumentParser()
ap.add_argument("--device", default="cuda")
ap.add_argument("--sizes", default="0,1000000,10000000")
ap.add_argument("--unrolls", default="2")
ap.add_argument("--rounds", type=int, default=2)
ap.add_argument("--fast-math", action="store_true")
ap.add_argument("--min-time", type=float, default=0.3)
ap.add_argument("--caps", default="", help="register caps to compare (0: the compiler's choice); default the shipped")
ap.add_argument("--precision", default="float32")
ap.add_argument("--lanes", default="0", help="threads a point (0: the automatic choice); several to compare")
ap.add_argument("--no-positions", action="store_true")
args = ap.parse_args()

shipped = bonds.bond_force_kernel


def variant(unroll: int, references: bool, cap: int | None):
    """The kernel factory with these fixed (the explicit layout ignores `references`; cap None
    keeps the cap the solver asks for)."""
    def factory(*a, **k):
        fixed = {"unroll": unroll, "references": references}
        if cap is not None:
            fixed["max_registers"] = cap
        return shipped(*a, **{**k, **fixed})
    return factory


CAPS = [int(c) for c in args.caps.split(",")] if args.caps else [None]


VARIANTS = tuple(v for v in (("explicit", "explicit", False), ("stencil, positions", "stencil", False),
                              ("stencil, references", "stencil", True))
                 if not (args.no_positions and v[0] == "stencil, positions"))
for n in (int(s) for s in args.sizes.split(",")):
    for round_ in range(args.rounds):
        for name, layout, references in VARIANTS:
            for unroll, cap, lanes in ((int(u), c, int(w)) for u in args.unrolls.split(",")
                                       for c in CAPS for w in args.lanes.split(",")):
                bonds.bond_force_kernel = variant(unroll, references, cap)  # looked up at each launch
                config = (ice_scenario(args.precision, lanes, layout=layout, fast_math=args.fast_math) if n == 0 else
                          block_scenario(n, args.precision, lanes, layout=layout, fast_math=args.fast_math))
                rec = bench_case("ice_column" if n == 0 else f"block-{n:.0e}", config, args.device, args.min_time)
                print(f"round {round_ + 1} {rec['case']:<12} {name:<20} unroll {unroll} cap {'shipped' if cap is None else cap} "
                      f"lanes {rec['bond_lanes']:>2} "
                      f"{rec['step_s'] * 1e3:9.4f} ms/step {rec['bond_updates_per_s'] / 1e9:8.2f} G bond/s", flush=True)
bonds.bond_force_kernel = shipped
