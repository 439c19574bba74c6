"""The bond kernel of the installed warp_pd as the built-in scenes and the bench's blocks compile it
on CUDA (sm_90 PTX, Warp's NVRTC, no GPU needed), each written to ARGV1_NAME.ptx with parameter
and kernel names normalized."""
import re, sys, tempfile
import warp as wp
wp.config.quiet = True
wp.init()
import warp_pd
from warp_pd.kernels.bonds import bond_force_kernel

print("warp_pd from", warp_pd.__file__)
f32, out = wp.float32, sys.argv[1]
# (parabolic, plastic, damage, breaks in compression, protected points), keywords
CONFIGS = {
    "ice_column": ((True, True, True, True, False), dict(lanes=4, beside=True)),
    "ice_column_crushing_beside": ((True, True, True, True, False), dict(lanes=4, capped=True, beside=True)),
    "ice_column_crushing": ((True, True, True, True, False), dict(lanes=4, capped=True)),
    "bar": ((True, False, False, False, False), dict(lanes=8, beside=True)),
    "three_point_bending": ((True, True, True, True, True), dict(lanes=8, beside=True)),
    "block_explicit": ((True, True, True, True, False), dict(lanes=1)),
    "block_stencil": ((True, True, True, True, False), dict(lanes=1, stencil=True, references=True)),
}
for name, (flags, kw) in CONFIGS.items():
    k = bond_force_kernel(f32, *flags, max_registers=64, **kw)
    p = wp.compile_aot_module(k.module, arch=90, use_ptx=True, module_dir=tempfile.mkdtemp())[0].read_text()
    body = p[p.index(".entry"):]
    body = body[body.index("{"):]
    body = re.sub(r"_param_\d+", "_param_N", body)
    body = re.sub(r"bond_forces_[0-9a-f]+", "K", body)
    open(f"{out}_{name}.ptx", "w").write(body)
    print(name, len(body.splitlines()))
