"""SASS instructions in the bond kernel's slot loop (the smallest loop holding the square root's
MUFU.RSQ; two slots a trip) for sm_90, in three configurations, from the warp_pd on the path, at
the register caps that version gives a multi-wave float32 grid (CUDA_BLOCK where it has one,
else CUDA_REGISTERS): Warp's NVRTC writes the PTX (no GPU needed), ptxas assembles it, nvdisasm
(PyPI's nvidia-cuda-nvdisasm) prints it. python slot_loop.py"""
import re
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

import warp as wp

wp.config.quiet = True
wp.init()
from warp_pd.kernels import bonds  # noqa: E402
from warp_pd.kernels.bonds import bond_force_kernel  # noqa: E402

CAP = getattr(bonds, "CUDA_BLOCK", {wp.float32: (bonds.CUDA_REGISTERS[wp.float32],)})[wp.float32][0]

NVDISASM = next((p for prefix in {sys.prefix, sys.base_prefix}
                 for p in Path(prefix).glob("lib/python3*/site-packages/nvidia/cu*/bin/nvdisasm")), "nvdisasm")
CONFIGS = {  # the kernels of the bench's stencil and explicit 1e7 blocks and of the ice case
    "stencil 1e7 block": dict(stencil=True, references=True, lanes=1, max_registers=CAP, one_division=True),
    "explicit 1e7 block": dict(lanes=1, max_registers=CAP, one_division=True),
    "ice case (explicit, 4 lanes)": dict(lanes=4, max_registers=80, beside=True, one_division=True, loads_ahead=True),
}


def slot_loop(sass: str) -> Counter:
    lines = sass.splitlines()
    labels = {l.strip()[:-1]: n for n, l in enumerate(lines) if re.match(r"^\.L_x_\d+:", l.strip())}
    best = None
    for n, l in enumerate(lines):
        m = re.search(r"BRA `\((\.L_x_\d+)\)", l)
        if m and labels.get(m.group(1), n) < n:
            a = labels[m.group(1)]
            if any("MUFU.RSQ" in x for x in lines[a:n]) and (best is None or n - a < best[1] - best[0]):
                best = (a, n)
    ops = Counter()
    for l in lines[best[0]:best[1] + 1]:
        if re.search(r"/\*[0-9a-f]{4}\*/", l):
            words = re.sub(r"^\s*/\*[0-9a-f]+\*/\s*", "", l).split(";")[0].split()
            ops[(words[1] if words[0].startswith("@") else words[0]).split(".")[0]] += 1
    return ops


for name, options in CONFIGS.items():
    kernel = bond_force_kernel(wp.float32, True, True, True, True, False, **options)
    ptx = wp.compile_aot_module(kernel.module, arch=90, use_ptx=True, module_dir=tempfile.mkdtemp())[0]
    with tempfile.TemporaryDirectory() as d:
        Path(d, "k.ptx").write_text(re.sub(r"\.version \d+\.\d+", ".version 9.0", Path(ptx).read_text()))
        log = subprocess.run(["ptxas", "-arch=sm_90", "-v", "-warn-spills", f"{d}/k.ptx", "-o", f"{d}/k.cubin"], check=True,
                             capture_output=True, text=True)
        sass = subprocess.run([str(NVDISASM), "-c", f"{d}/k.cubin"], check=True, capture_output=True, text=True).stdout
    regs = re.search(r"Used (\d+) registers", log.stdout + log.stderr).group(1)
    spills = re.search(r"(\d+) bytes spill stores", log.stdout + log.stderr).group(1)
    ops = slot_loop(sass)
    print(f"{name}: {sum(ops.values())} instructions a trip of two slots, {regs} registers, {spills} bytes spilled; "
          + ", ".join(f"{k} {v}" for k, v in ops.most_common()))
