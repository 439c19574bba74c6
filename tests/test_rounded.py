"""The branchless float32 length and reciprocal (kernels/rounded.py) are CUDA's exactly rounded
ones, bit for bit, over the range a bond's geometry can take and beyond it; the estimates are
within PTX's bounds of the exact values. On the CPU these are Warp's own length and division, so
there is nothing to compare: CUDA only."""

import numpy as np
import pytest
import warp as wp

from warp_pd.kernels.rounded import (SMALLEST_FAST_SQUARE, length32, reciprocal32, reciprocal_estimate32,
                                     root_inverse_estimate32)


@wp.kernel
def both_lengths(a: wp.array(dtype=wp.vec3f), ours: wp.array(dtype=wp.float32), warps: wp.array(dtype=wp.float32)):
    i = wp.tid()
    ours[i] = length32(a[i])
    warps[i] = wp.length(a[i])


@wp.kernel
def both_reciprocals(x: wp.array(dtype=wp.float32), ours: wp.array(dtype=wp.float32),
                     warps: wp.array(dtype=wp.float32)):
    i = wp.tid()
    ours[i] = reciprocal32(x[i])
    warps[i] = wp.float32(1.0) / x[i]


@wp.kernel
def estimates(x: wp.array(dtype=wp.float32), roots: wp.array(dtype=wp.vec2f),
              reciprocals: wp.array(dtype=wp.float32)):
    i = wp.tid()
    roots[i] = root_inverse_estimate32(x[i])
    reciprocals[i] = reciprocal_estimate32(x[i])


def run(kernel, values, device):
    if not device.startswith("cuda"):
        pytest.skip("on the CPU kernels/rounded.py is Warp's own length and division")
    values = wp.array(values, dtype=wp.vec3f if values.ndim == 2 else wp.float32, device=device)
    ours = wp.zeros(values.shape[0], dtype=wp.float32, device=device)
    warps = wp.zeros_like(ours)
    wp.launch(kernel, dim=values.shape[0], inputs=[values], outputs=[ours, warps], device=device)
    return ours.numpy(), warps.numpy()


def test_length_is_warps_exactly_rounded_length(device):
    rng = np.random.default_rng(5)
    n = 1 << 18
    # components of every sign, lengths from 1e-15 to 1e15 m (squares above the fast path's
    # 2^-101 = 3.9e-31), and exact zeros
    a = rng.standard_normal((n, 3)) * 10.0 ** rng.uniform(-15, 15, (n, 1))
    a[:16] = 0.0
    a[16:32, 1:] = 0.0  # axis-aligned: the length is the component's magnitude
    a = a.astype(np.float32)
    a = a[(a[:, 0] == 0.0) | ((a.astype(np.float64) ** 2).sum(axis=1) >= 2.0 * SMALLEST_FAST_SQUARE)]
    ours, warps = run(both_lengths, a, device)
    assert np.array_equal(ours.view(np.uint32), warps.view(np.uint32))
    assert np.all(ours[:16] == 0.0)


def test_length_of_a_vanishing_vector_is_zero(device):
    # below the fast path's range, a squared length under 2^-101 (a length under 6.3e-16 m), the
    # length is taken as 0
    rng = np.random.default_rng(7)
    a = (rng.standard_normal((4096, 3)) * 10.0 ** rng.uniform(-25, -16, (4096, 1))).astype(np.float32)
    a = a[(a.astype(np.float64) ** 2).sum(axis=1) < 0.5 * SMALLEST_FAST_SQUARE]
    ours, warps = run(both_lengths, a, device)
    assert a.shape[0] > 1000 and np.all(warps < np.sqrt(SMALLEST_FAST_SQUARE))
    assert np.all(ours == 0.0)


def test_reciprocal_is_warps_exactly_rounded_division(device):
    rng = np.random.default_rng(6)
    n = 1 << 18
    # magnitudes from 2^-120 to 2^120, both signs: inside [2^-125, 2^126), where it is exact
    x = rng.choice([-1.0, 1.0], n) * 2.0 ** rng.uniform(-120, 120, n)
    ours, warps = run(both_reciprocals, x.astype(np.float32), device)
    assert np.array_equal(ours.view(np.uint32), warps.view(np.uint32))


def test_the_estimates_are_within_ptxs_bounds(device):
    # sqrt(x) ~ x rs and 1/sqrt(x) ~ rs from rsqrt.approx, whose relative error PTX bounds by
    # 2^-22.9, x rs with one rounding more (2^-24); 1/x from rcp.approx, within 1 ulp (2^-23
    # relative). Squares below 2^-101, and below 0 (round-off's), give a root of 0.
    if not device.startswith("cuda"):
        pytest.skip("on the CPU kernels/rounded.py is Warp's own square root and division")
    rng = np.random.default_rng(8)
    x = (10.0 ** rng.uniform(-29, 29, 1 << 16)).astype(np.float32)
    x[:64] = -x[:64]
    x[64:128] = x[64:128] * np.float32(1e-5)
    x[64:128] = np.minimum(x[64:128], np.float32(0.5 * SMALLEST_FAST_SQUARE))
    x_dev = wp.array(x, dtype=wp.float32, device=device)
    roots = wp.zeros(x.shape[0], dtype=wp.vec2f, device=device)
    reciprocals = wp.zeros(x.shape[0], dtype=wp.float32, device=device)
    wp.launch(estimates, dim=x.shape[0], inputs=[x_dev, roots, reciprocals], device=device)
    r, inverse = roots.numpy()[:, 0].astype(np.float64), roots.numpy()[:, 1].astype(np.float64)
    x64 = x.astype(np.float64)
    assert np.all(r[:128] == 0.0)
    big = x64 >= SMALLEST_FAST_SQUARE
    assert big.sum() > 60_000
    assert np.max(np.abs(r[big] / np.sqrt(x64[big]) - 1.0)) <= 2.0**-22.9 + 2.0**-24
    assert np.max(np.abs(inverse[big] * np.sqrt(x64[big]) - 1.0)) <= 2.0**-22.9
    assert np.max(np.abs(reciprocals.numpy().astype(np.float64) * x64 - 1.0)) <= 2.0**-23
