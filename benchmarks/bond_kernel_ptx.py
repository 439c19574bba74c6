"""The bond-force kernel as the CUDA compiler sees it, without a GPU: Warp's NVRTC compiles it
to PTX for one architecture, and this counts its instructions, the 64-bit integer ones apart
(index arithmetic), and the most frequent opcodes. Put another commit's wheel first on
PYTHONPATH to compare two versions of the kernel.

    python benchmarks/bond_kernel_ptx.py [--arch 90] [--stencil [--positions]] [--fast-math] [--lanes 4]
"""
import argparse
import tempfile
from collections import Counter

import warp as wp

from warp_pd.warp_start import quiet_warp

quiet_warp()
wp.init()
from warp_pd.kernels.bonds import bond_force_kernel  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--arch", type=int, default=90, help="CUDA compute capability x 10 (90: H100)")
ap.add_argument("--stencil", action="store_true", help="the stencil layout's kernel")
ap.add_argument("--positions", action="store_true",
                help="with --stencil: xi from the positions' tables (the CPU's), not the references per offset (CUDA's)")
ap.add_argument("--fast-math", action="store_true", help="compiled as with numerics.fast_math")
ap.add_argument("--lanes", type=int, default=1, help="threads a point, built into the kernel (the ice case: 4)")
args = ap.parse_args()

# the bench's blocks and the ice: float32, parabolic micromodulus, yield, breaks in tension and compression
kernel = bond_force_kernel(wp.float32, True, True, True, True, False, stencil=args.stencil, fast_math=args.fast_math,
                           references=not args.positions, lanes=args.lanes)
path = wp.compile_aot_module(kernel.module, arch=args.arch, use_ptx=True, module_dir=tempfile.mkdtemp())[0]
ptx = path.read_text()
body = ptx[ptx.index(".entry"):]
lines = [line.strip() for line in body.splitlines()]
instructions = [line for line in lines if line and not line.startswith(("//", ".", "$", "{", "}", ")", "("))]
opcodes = Counter((i.split()[1] if i.startswith("@") else i.split()[0]).split(".")[0].rstrip(";") for i in instructions)
wide = sum(any(t in i for t in (".wide", ".s64", ".u64", ".b64")) for i in instructions)
layout = ("stencil, " + ("positions" if args.positions else "references")) if args.stencil else "explicit"
print(f"sm_{args.arch} {layout} bond kernel: {len(instructions)} PTX instructions, "
      f"{wide} of them 64-bit integer")
rounding = Counter(i.split()[0] for i in instructions if i.split()[0].startswith(("sqrt.", "div.", "rcp.")))
print("square roots, divisions, reciprocals:", ", ".join(f"{op} {n}" for op, n in sorted(rounding.items())))
print("most frequent:", ", ".join(f"{op} {n}" for op, n in opcodes.most_common(10)))
