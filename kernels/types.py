"""Scalar and vector types for the two supported precisions."""

import warp as wp

SCALARS = {"float32": wp.float32, "float64": wp.float64}

# Where a material both yields and breaks, a broken bond is marked by this plastic stretch
# (no bond lives with a stretch near it), so one word per bond slot carries both: a byte less
# of traffic per bond than a separate flag.
BROKEN_STRETCH = 1.0e30
BROKEN_BELOW = 1.0e29  # a stored plastic stretch at or above this marks a broken bond


def vec3_of(scalar):
    """The 3-vector type whose components are `scalar`."""
    return wp.types.vector(3, scalar)


def atomics_mode(deterministic: bool) -> dict:
    """Module options for kernels with float atomics: Warp's deterministic mode sorts the
    contributions to each target before adding them, so sums come out bit-identical run to run."""
    return {"deterministic": wp.DeterministicMode.RUN_TO_RUN if deterministic
            else wp.DeterministicMode.NOT_GUARANTEED}
