"""A float32 vector length and reciprocal, exactly rounded, without the branches of CUDA's own.

CUDA's exactly rounded sqrt and 1/x are each a fast path (a hardware estimate and two fused
refinement steps, exactly rounded for every input in its range) behind a range check that
branches to a slow path for zero, denormal, huge or non-finite inputs, under a convergence
barrier. These are the same fast paths, the same instructions in the same order, without the
check: a bond's squared length and the reciprocal it takes are always inside their range
(tests/test_rounded.py compares them with CUDA's own over the range, bit for bit). Outside:
length32 is 0 for a squared length below 2^-101 (a length under 6e-16 m); reciprocal32 is not
finite for 0, for |x| >= 2^126 and for denormals, where 1/x would be inf, tiny or huge, and the
caller must not use it there. On the CPU both are Warp's own length and division.

Beside them, `root_funcs` gives a square root with its inverse and a reciprocal from the
hardware's estimates alone (PTX rsqrt.approx and rcp.approx), for the stencil's stretch, whose
few ulp more docs/accuracy.md measures.
"""

import functools
from typing import Any

import warp as wp

# Where CUDA's sqrt.rn.f32 takes its fast path: x >= 2^-101 (bits 0x0d000000) up to the largest
# finite float.
SMALLEST_FAST_SQUARE = 2.0**-101

# The same test in C, on the bits: x >= 2^-101, where a square root is taken as 0 below.
_IN_FAST_RANGE = "x >= __int_as_float(0x0d000000)"

# x = |a|^2 as wp::length contracts it, its reciprocal square root's estimate rs, and the
# exactly rounded r = sqrt(x) from one refinement of x rs (CUDA's fast path).
_LENGTH = f"""
#if defined(__CUDA_ARCH__)
    float x = __fmaf_rn(a[2], a[2], __fmaf_rn(a[0], a[0], __fmul_rn(a[1], a[1])));  // as wp::length contracts
    float rs;
    asm("rsqrt.approx.ftz.f32 %0, %1;" : "=f"(rs) : "f"(x));
    float r = __fmul_rn(x, rs);
    float e = __fmaf_rn(-r, r, x);
    r = __fmaf_rn(e, __fmul_rn(rs, 0.5f), r);
    return {_IN_FAST_RANGE} ? r : 0.0f;
#else
    return wp::length(a);
#endif
"""

_RECIPROCAL = """
#if defined(__CUDA_ARCH__)
    float r;
    asm("rcp.approx.ftz.f32 %0, %1;" : "=f"(r) : "f"(x));
    float e = __fmaf_rn(x, r, -1.0f);
    return __fmaf_rn(r, -e, r);
#else
    return 1.0f / x;
#endif
"""


# The stencil's stretch takes r only in r0 (r + r0), where r's relative error is halved, and its
# quotient only through s itself: the hardware estimates, within 2^-22.9 (rsqrt) and 1 ulp (rcp)
# relative, without the refinements that make them exactly rounded. r comes from its square,
# which the stencil has without the vector's own: r^2 = r0^2 + (r^2 - r0^2).
_ROOT_INVERSE_ESTIMATE = f"""
#if defined(__CUDA_ARCH__)
    float rs;
    asm("rsqrt.approx.ftz.f32 %0, %1;" : "=f"(rs) : "f"(x));
    return wp::vec2f({_IN_FAST_RANGE} ? __fmul_rn(x, rs) : 0.0f, rs);
#else
    float r = x > 0.0f ? wp::sqrt(x) : 0.0f;
    return wp::vec2f(r, 1.0f / r);
#endif
"""

_RECIPROCAL_ESTIMATE = """
#if defined(__CUDA_ARCH__)
    float r;
    asm("rcp.approx.ftz.f32 %0, %1;" : "=f"(r) : "f"(x));
    return r;
#else
    return 1.0f / x;
#endif
"""


@wp.func_native(_ROOT_INVERSE_ESTIMATE)
def root_inverse_estimate32(x: wp.float32) -> wp.vec2f:
    """(about sqrt(x), about 1 / sqrt(x)) on CUDA from the reciprocal square root's estimate rs:
    x rs, within 2^-22.9 relative; 0 below 2^-101 and for x < 0 (a square that round-off took
    below 0), as length32."""
    ...


@wp.func_native(_RECIPROCAL_ESTIMATE)
def reciprocal_estimate32(x: wp.float32) -> wp.float32:
    """About 1 / x on CUDA: the hardware estimate, within 1 ulp (PTX rcp.approx)."""
    ...


@wp.func_native(_LENGTH)
def length32(a: wp.vec3f) -> wp.float32: ...


@wp.func_native(_RECIPROCAL)
def reciprocal32(x: wp.float32) -> wp.float32: ...


@wp.func
def plain_length(a: Any):
    return wp.length(a)


@wp.func
def plain_reciprocal(x: Any):
    return type(x)(1.0) / x


@functools.cache
def rounded_funcs(scalar, branchless: bool = True):
    """(length, reciprocal) of a kernel in `scalar`: the branchless float32 ones, or Warp's own
    (float64, or `branchless` off: for fast math, which makes Warp's own approximate)."""
    if scalar == wp.float32 and branchless:
        return length32, reciprocal32
    return plain_length, plain_reciprocal


@functools.cache
def root_funcs(scalar, estimates: bool):
    """(root_inverse, reciprocal) of a kernel in `scalar`: root_inverse(x) = (sqrt(x), 1 /
    sqrt(x)), 0 and inf for x <= 0, and 1 / x; with `estimates` in float32 the hardware's (on
    CUDA), else Warp's own, exactly rounded."""
    if scalar == wp.float32 and estimates:
        return root_inverse_estimate32, reciprocal_estimate32
    vec2 = wp.types.vector(2, scalar)

    @wp.func
    def plain_root_inverse(x: scalar):
        r = wp.sqrt(wp.max(x, scalar(0.0)))
        return vec2(r, scalar(1.0) / r)

    return plain_root_inverse, plain_reciprocal
