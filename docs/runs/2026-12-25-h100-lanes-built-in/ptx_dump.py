"""The bond kernel of the installed warp_pd as three configurations compile it (sm_90 PTX), each
written to ARGV1_NAME.ptx with parameter and kernel names normalized; takes either factory
signature (the lanes as `fixed_lanes` or as `lanes`)."""
import re, sys, tempfile, inspect
import warp as wp
wp.config.quiet = True
wp.init()
import warp_pd
from warp_pd.kernels.bonds import bond_force_kernel

print("warp_pd from", warp_pd.__file__)
out = sys.argv[1]
new = "lanes" in inspect.signature(bond_force_kernel.__wrapped__).parameters
for name, kw in {"explicit4_beside": dict(stencil=False, beside=True), "stencil1": dict(stencil=True, references=True),
                 "stencil4": dict(stencil=True, references=True)}.items():
    lanes = 4 if name.endswith(("4", "4_beside")) else 1
    kw |= ({"lanes": lanes} if new else {"fixed_lanes": lanes})
    k = bond_force_kernel(wp.float32, True, True, True, True, False, max_registers=64, **kw)
    p = wp.compile_aot_module(k.module, arch=90, use_ptx=True, module_dir=tempfile.mkdtemp())[0].read_text()
    body = p[p.index(".entry"):]
    body = body[body.index("{"):]
    body = re.sub(r"_param_\d+", "_param_N", body)
    body = re.sub(r"bond_forces_[0-9a-f]+", "K", body)
    open(f"{out}_{name}.ptx", "w").write(body)
    print(name, len(body.splitlines()))
