"""Registers and spills a thread of the float32 point update (the ice case's: boundary sets,
integration, relocation, the row's counts, 4 lanes) takes on sm_90 for a number of cylinders:
Warp's NVRTC compiles it to PTX, and the CUDA toolkit's ptxas (13.0 here, which reads PTX up to
9.0, so the header's version is lowered) assembles it. No GPU needed.
    python point_update_registers.py 1 2 3 8 32"""
import re
import subprocess
import sys
import tempfile

import warp as wp

wp.config.quiet = True
wp.init()
from warp_pd.kernels.integrate import point_update_kernel  # noqa: E402

for n in [int(a) for a in sys.argv[1:]]:
    try:
        k = point_update_kernel(wp.float32, True, True, True, True, 4, n)
    except TypeError:  # a version before the cylinders' count was built in: one kernel for any count
        k = point_update_kernel(wp.float32, True, True, True, True, 4)
    ptx = wp.compile_aot_module(k.module, arch=90, use_ptx=True, module_dir=tempfile.mkdtemp())[0]
    path = f"{tempfile.mkdtemp()}/k.ptx"
    open(path, "w").write(re.sub(r"^\.version \d+\.\d+", ".version 9.0", ptx.read_text(), flags=re.M))
    r = subprocess.run(["ptxas", "-arch=sm_90", "-v", path, "-o", "/dev/null"], capture_output=True, text=True)
    print(n, "cylinders:", " | ".join(l.split(": ", 1)[-1].strip() for l in r.stderr.splitlines()
                                      if "registers" in l or "spill" in l))
