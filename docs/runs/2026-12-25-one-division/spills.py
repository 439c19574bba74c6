"""Registers and spills of the installed warp_pd's float32 bond kernel in the ice case's
configuration (explicit, 4 lanes, the update beside, one reciprocal), by slots a batch and register
cap: Warp's NVRTC PTX for sm_90, assembled by `ptxas -v` (CUDA toolkit; no GPU needed; the PTX's
.version is lowered to 9.0 for an older ptxas). python spills.py"""
import re
import subprocess
import tempfile

import warp as wp

wp.config.quiet = True
wp.init()
import warp_pd  # noqa: E402
from warp_pd.kernels.bonds import bond_force_kernel  # noqa: E402

print("warp_pd from", warp_pd.__file__)
for unroll in (2, 3):
    for cap in (64, 80):
        k = bond_force_kernel(wp.float32, True, True, True, True, False, unroll=unroll, max_registers=cap,
                              one_division=True, lanes=4, beside=True)
        ptx = wp.compile_aot_module(k.module, arch=90, use_ptx=True, module_dir=tempfile.mkdtemp())[0].read_text()
        with tempfile.TemporaryDirectory() as d:
            open(f"{d}/k.ptx", "w").write(re.sub(r"\.version \d+\.\d+", ".version 9.0", ptx))
            r = subprocess.run(["ptxas", "-arch=sm_90", "-v", f"{d}/k.ptx", "-o", f"{d}/k.cubin"],
                               capture_output=True, text=True)
        info = [line.split(":", 1)[-1].strip() for line in (r.stdout + r.stderr).splitlines()
                if "spill" in line or "Used" in line]
        print(f"{unroll} slots a batch, cap {cap}: " + "; ".join(info))
