"""numerics.fast_math: the CUDA bond forces with approximate square roots and divisions stay
within a few float32 round-offs of the exact-rounding kernel; on the CPU the option changes
nothing."""

import re
import tempfile

import numpy as np
import pytest
import warp as wp

from warp_pd.kernels.bonds import bond_force_kernel

from .strained_block import strained_block_accelerations


def accelerations(device, precision, fast_math):
    return strained_block_accelerations(device, {"precision": precision, "fast_math": fast_math})


def test_fast_math_stays_within_a_few_round_offs(device):
    exact = accelerations(device, "float64", False)  # the reference: float64, exact rounding
    ieee = accelerations(device, "float32", False)
    fast = accelerations(device, "float32", True)
    if device == "cpu":
        assert np.array_equal(fast, ieee)  # ignored there
        return
    # float32's error in a bond's stretch s = (r - r0)/r0 is the cancellation in r - r0: about
    # 2 eps r0 / |r - r0| relative, eps = 2^-24 for exact rounding; the approximate square
    # root and division (~2 ulp each) make it a few times that, so the error against float64
    # may grow by a small factor, not by orders of magnitude.
    rms = lambda a: float(np.sqrt(np.mean((a - exact) ** 2)))  # noqa: E731
    scale = float(np.abs(exact).max())
    assert rms(ieee) > 0.0 and not np.array_equal(fast, ieee)  # the approximate kernel did run
    assert rms(fast) <= 8.0 * rms(ieee)
    assert float(np.abs(fast - exact).max()) <= 1e-2 * scale


def test_fast_math_compiles_to_approximate_instructions():
    # The kernel as NVRTC compiles it for the H100 (sm_90), no GPU needed, as CUDA runs it (one
    # reciprocal a bond): with the option the float32 square roots and the reciprocal are the
    # approximate PTX instructions; without it the hardware estimates refined to exact rounding
    # (kernels/rounded.py), with neither the exactly rounded instructions' slow paths nor
    # unrefined approximations.
    def ptx(fast_math):
        kernel = bond_force_kernel(wp.float32, True, True, True, True, False, fast_math=fast_math, one_division=True)
        try:
            path = wp.compile_aot_module(kernel.module, arch=90, use_ptx=True, module_dir=tempfile.mkdtemp())[0]
        except Exception as e:  # a Warp build without NVRTC
            pytest.skip(f"no CUDA compiler in this Warp: {e}")
        return path.read_text()

    exact, fast = ptx(False), ptx(True)
    for p in (exact, fast):
        assert "sqrt.rn.f32" not in p and "div.rn.f32" not in p and "rcp.rn.f32" not in p
    assert exact.count("rsqrt.approx.ftz.f32") == 4 and exact.count("rcp.approx.ftz.f32") == 2  # 2 slots a batch
    plain_sqrt = re.compile(r"(?<![r\w])sqrt\.approx")  # not rsqrt
    assert not plain_sqrt.search(exact)
    assert "rsqrt.approx" not in fast and plain_sqrt.search(fast)
