"""The bond kernel of the installed warp_pd as a cubin for sm_90 (Warp's NVRTC, no GPU), the ice
case's configuration (explicit, 4 lanes, the update beside) or the block's stencil (1 lane), with
the 64-register cap: python bond_kernel_cubin.py explicit|stencil LANES OUT.cubin. On a machine with
the CUDA toolkit, `cuobjdump -sass OUT.cubin > OUT.sass`; then `python sass_loop.py OUT.sass`."""
import shutil
import sys
import tempfile

import warp as wp

wp.config.quiet = True
wp.init()
from warp_pd.kernels.bonds import CUDA_REGISTERS, bond_force_kernel  # noqa: E402

stencil, lanes = sys.argv[1] == "stencil", int(sys.argv[2])
k = bond_force_kernel(wp.float32, True, True, True, True, False, stencil=stencil, references=stencil, lanes=lanes,
                      max_registers=CUDA_REGISTERS[wp.float32], beside=not stencil, **({"one_division": True} if len(sys.argv) > 4 else {}))
shutil.copy(wp.compile_aot_module(k.module, arch=90, use_ptx=False, module_dir=tempfile.mkdtemp())[0], sys.argv[3])
