"""The point update's sm_90 PTX (lanes 4, the row's counts, a boundary set) with 1, 2 and 3 cylinders, module
hashes taken out, from the warp_pd on the path: python ptx_point.py PREFIX writes PREFIX_N.ptx."""
import re, sys, tempfile, warp as wp
wp.config.quiet = True
wp.init()
from warp_pd.kernels.integrate import point_update_kernel
for cyl in (1, 2, 3):
    k = point_update_kernel(wp.float32, True, True, True, True, 4, cyl)
    f = wp.compile_aot_module(k.module, arch=90, use_ptx=True, module_dir=tempfile.mkdtemp())[0]
    t = re.sub(r"_[0-9a-f]{7,8}(?=_|\b)|_cu_[0-9a-f]{8}", "_H", open(f).read())
    open(f"{sys.argv[1]}_{cyl}.ptx", "w").write(t)
