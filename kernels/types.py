"""Scalar and vector types for the two supported precisions, and the shapes of the model and
state the launchers take (structural types, so that kernels/ depends on Warp alone)."""

from typing import Protocol

import warp as wp

SCALARS = {"float32": wp.float32, "float64": wp.float64}

# Where a material both yields and breaks, a broken bond is marked by this plastic stretch
# (no bond lives with a stretch near it), so one word per bond slot carries both: a byte less
# of traffic per bond than a separate flag.
BROKEN_STRETCH = 1.0e30
BROKEN_BELOW = 1.0e29  # a stored plastic stretch at or above this marks a broken bond

# A point's mark in a no-failure zone: its bonds never break; held elastic, they never yield either.
UNBROKEN = 1
HELD_ELASTIC = 2


@wp.func
def held_elastic(mark: wp.array(dtype=wp.uint8), i: int, j: int, zones: bool) -> bool:
    """Whether the bond i-j may not yield: either end in an elastic no-failure zone (`mark` is
    read only where the scene has zones)."""
    if not zones:
        return False
    return mark[i] == wp.uint8(HELD_ELASTIC) or mark[j] == wp.uint8(HELD_ELASTIC)


def vec3_of(scalar):
    """The 3-vector type whose components are `scalar`."""
    return wp.types.vector(3, scalar)


def atomics_mode(deterministic: bool) -> dict:
    """Module options for kernels with float atomics: Warp's deterministic mode sorts the
    contributions to each target before adding them, so sums come out bit-identical run to run."""
    return {"deterministic": wp.DeterministicMode.RUN_TO_RUN if deterministic
            else wp.DeterministicMode.NOT_GUARANTEED}


class CylinderArrays(Protocol):
    """The rigid cylinders as the launchers read them (warp_pd.model.Cylinders)."""

    count: int
    center0: wp.array  # vec3d, axis point at t = 0 [m]
    velocity: wp.array  # vec3d, prescribed velocity [m/s]
    axis: wp.array  # vec3d, unit axis [-]
    radius: wp.array  # float64 [m]
    load_direction: wp.array  # vec3d, unit direction of the load and of the SDOF motion [-]
    sdof_cylinder: int  # the cylinder on the oscillator, -1 for none
    mass_kg: float
    stiffness_N_m: float
    damping_N_s_m: float


class ShortRangeLaw(Protocol):
    """Short-range contact constants (warp_pd.model.ShortRange)."""

    distance_m: float
    stiffness_s2: float
    stiffness_N_m6: float
    friction: float
    skin_m: float


class ModelArrays(Protocol):
    """What the launchers read from the static model (warp_pd.model.Model satisfies it)."""

    device: str
    scalar: type
    n_points: int
    x0: wp.array  # reference positions [m]
    volume_m3: float
    density_kg_m3: float
    point_mass_kg: float
    push_quantum_kg_m: float  # the contact sums' fixed-point quantum (kernels/fixed_point.py)
    bond_partner: wp.array  # int32 (max_bonds, n) (kernels/slots.py)
    bond_count: wp.array
    max_bonds: int
    c0: float
    inv_delta2: float
    parabolic: bool
    plastic: bool
    damage: bool
    breaks_in_compression: bool
    broken_bonds_push: bool
    s0: float
    sc: float
    s_yield: float
    s_cap: float
    unbreakable: wp.array | None  # uint8 per point: 0, UNBROKEN or HELD_ELASTIC
    bond_factor: wp.array | None  # per bond slot, the surface correction's factor on c; None when off
    bc_index: wp.array | None
    bc_velocity: wp.array | None
    bc_mask: wp.array | None
    cylinders: CylinderArrays
    probe_index: wp.array
    probe_direction: wp.array
    short_range: ShortRangeLaw | None


class StateArrays(Protocol):
    """What the launchers read and write in the state (warp_pd.state.State satisfies it)."""

    u: wp.array
    v: wp.array
    acc: wp.array
    bond_alive: wp.array | None
    plastic_stretch: wp.array | None
    broken_count: wp.array | None
    broken_total: wp.array
    damage_sum: wp.array
    step: wp.array
    nonfinite: wp.array
    sdof_state: wp.array
    cylinder_center: wp.array
    cylinder_push: wp.array
    contacts: wp.array
    history: wp.array
    pairs: object | None  # kernels.short_range.PairList
    recorded_launches: object  # kernels.launch.RecordedLaunches: the CPU step's launches, replayed
    structures: object | None  # kernels.structure.Structures pointing at this state's arrays, once made
    packet_stretch: object | None  # kernels.packets.PacketStretch: the CPU packet kernel's copy of the stretch
