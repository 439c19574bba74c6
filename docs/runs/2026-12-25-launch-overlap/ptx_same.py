"""The bond kernel's PTX for sm_90 (Warp's NVRTC, no GPU needed) in two configurations, with the
module hashes taken out, from the warp_pd on the path: the ice case's (explicit, 4 lanes, the
update beside, 80 registers, a one-wave grid) and the stencil 1e7 block's (references, 1 lane, 64
registers, several waves). python ptx_same.py PREFIX writes PREFIX_ice.ptx and PREFIX_stencil.ptx;
diff two versions' files. Versions before `loads_ahead` existed build the form they had."""
import inspect
import re
import sys
import tempfile

import warp as wp

wp.config.quiet = True
wp.init()
from warp_pd.kernels.bonds import bond_force_kernel  # noqa: E402

has = "loads_ahead" in inspect.signature(bond_force_kernel).parameters
configs = {"ice": dict(lanes=4, max_registers=80, beside=True, one_division=True, **({"loads_ahead": True} if has else {})),
           "stencil": dict(stencil=True, references=True, lanes=1, max_registers=64, one_division=True,
                           **({"loads_ahead": False} if has else {}))}
for name, options in configs.items():
    kernel = bond_force_kernel(wp.float32, True, True, True, True, False, **options)
    path = wp.compile_aot_module(kernel.module, arch=90, use_ptx=True, module_dir=tempfile.mkdtemp())[0]
    text = re.sub(r"_[0-9a-f]{7,8}(?=_|\b)|_cu_[0-9a-f]{8}", "_H", open(path).read())
    open(f"{sys.argv[1]}_{name}.ptx", "w").write(text)
    print(name, len(text.splitlines()), "lines")
