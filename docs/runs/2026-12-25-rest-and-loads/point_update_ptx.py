"""The point update's sm_90 PTX (NVRTC, no GPU) in four configurations, register numbers, labels and names
normalized, written to ARGV1_NAME.ptx: diff two versions' files (point_update_ptx_same.txt)."""
import sys, tempfile, re, warp as wp
wp.config.quiet = True
wp.init()
from warp_pd.kernels.integrate import point_update_kernel
for name, args in {"ice": (wp.float32, True, True, True, True, 4, 1), "two": (wp.float32, True, True, True, True, 4, 2),
                   "alone": (wp.float32, True, False, True, False, 1, 1), "nocyl": (wp.float32, True, True, False, True, 8, 0)}.items():
    k = point_update_kernel(*args)
    p = wp.compile_aot_module(k.module, arch=90, use_ptx=True, module_dir=tempfile.mkdtemp())[0].read_text()
    body = p[p.index(".entry"):]; body = body[body.index("{"):]
    body = re.sub(r"_param_\d+", "_param_N", body); body = re.sub(r"integrate_[0-9a-f]+", "K", body)
    body = re.sub(r"%[a-z]+[0-9]+", "%R", body); body = re.sub(r"\$L__BB[0-9_]+", "L", body)
    open(f"{sys.argv[1]}_{name}.ptx", "w").write(body)
