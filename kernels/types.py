"""Scalar and vector types for the two supported precisions."""

import warp as wp

SCALARS = {"float32": wp.float32, "float64": wp.float64}


def vec3_of(scalar):
    """The 3-vector type whose components are `scalar`."""
    return wp.types.vector(3, scalar)
