"""Fixed-point sums: totals that do not depend on the order their terms arrive in.

CUDA's float atomics add in whatever order the threads reach them, so two runs of one scene
summed the contact force differently in the last bits, and the difference grew through the
oscillator and the cracks (0.6% in F_mean after 10 s of ice). Integers add exactly in any
order: each term is rounded once to a quantum, then the sum is exact.

- Damage (Eq 9): one broken bond of a point with `count` bonds adds round(2^32 / count);
  a point's index 1 is 2^32 to within count/2 quanta. The sum over n points stays below
  n (2^32 + count) < 2^63 for n <= MAX_POINTS = 2^30 (a card holds ~1e8 points).
- Contact (Eq 15-16): each relocation adds round(-m d / q) per component (m d [kg m], the
  point's mass times its shift), F = (sum) q / dt^2. A shift is at most the radius R, so with
  q = n m R_max / 2^62 the sum over every point of the body stays below 2^62, whatever the
  scene: no overflow is possible. Each term is off by at most q / 2, so a force summed over
  k relocated points is within k q / (2 dt^2) of the float64 sum: for the paper's ice case
  (24,300 points of 0.60 kg, R = 1.0 m, dt = 1e-4 s) 1.6e-7 N per point, 3e-15 of the
  largest force one point can exert (m R / dt^2 = 6e7 N).
"""

import warp as wp

MAX_POINTS = 2**30  # bodies with more points would let the damage sums overflow
DAMAGE_ONE = 4294967296.0  # 2^32: a point's damage index 1 in the damage sums [quanta]
PUSH_RANGE = 4611686018427387904.0  # 2^62: the contact sums' bound [quanta]


@wp.func
def damage_quanta(newly: wp.int32, count: wp.int32) -> wp.int64:
    """`newly` broken bonds of a point with `count` bonds, in damage quanta."""
    return wp.int64(newly) * wp.int64(wp.round(wp.float64(DAMAGE_ONE) / wp.float64(count)))


@wp.func
def push_quanta(value: wp.float64, inv_quantum: wp.float64) -> wp.int64:
    """One component of a relocated point's m d [kg m], in contact quanta (nearest)."""
    return wp.int64(wp.round(value * inv_quantum))


def push_quantum_kg_m(n_points: int, point_mass_kg: float, largest_radius_m: float) -> float:
    """The contact sums' quantum q = n m R_max / 2^62 [kg m] (1.0 where there is no cylinder)."""
    bound = n_points * point_mass_kg * largest_radius_m
    return bound / PUSH_RANGE if bound > 0.0 else 1.0
