"""The static, device-resident Model: what the physics needs, and nothing of how a run is
controlled or launched. The reference lattice of the body, its bonds, the material constants,
masks, probes and the rigid cylinders. Built once by `build_model(config, device)`; never
changed by a step."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np
import warp as wp

from .config import Scenario
from .geometry import boundary_sets, lattice_points, start_center, unit
from .errors import WarpPdError
from .kernels.fixed_point import MAX_POINTS, push_quantum_kg_m
from .kernels.neighbors import build_bond_list, slot_strides
from .kernels.slots import check_slot_shape, new_slot_array
from .kernels.types import HELD_ELASTIC, SCALARS, UNBROKEN, vec3_of
from .memory import choose_layout
from .kernels.stencil import fill_partners, partner_tables
from .stencil import Stencil, build_stencil
from .surface import bond_factors

# Bonds join points with |xi| <= delta (1 + BOND_TOLERANCE): lattice distances that equal the
# horizon in exact arithmetic stay bonds whatever the rounding.
BOND_TOLERANCE = 1e-9


@dataclass
class Cylinders:
    """Rigid cylinders (device arrays, float64) and the one SDOF oscillator, if any."""

    names: list[str]
    center0: wp.array  # axis point at t = 0 [m]
    velocity: wp.array  # prescribed velocity [m/s]
    axis: wp.array  # unit axis [-]
    radius: wp.array  # [m]
    load_direction: wp.array  # unit direction of the reported load and of the SDOF motion [-]
    radius_m: list[float]
    speed_m_s: list[float]
    axis_host: np.ndarray
    motion_host: np.ndarray  # unit direction of the prescribed motion, zero for a cylinder at rest [-]
    load_direction_host: np.ndarray
    sdof_cylinder: int = -1
    mass_kg: float = 1.0
    stiffness_N_m: float = 0.0
    damping_N_s_m: float = 0.0

    @property
    def count(self) -> int:
        return len(self.names)


@dataclass(frozen=True)
class ShortRange:
    """Short-range contact between points (kernels/short_range.py)."""

    distance_m: float  # d_max: contact distance of pairs that were never bonded [m]
    stiffness_s2: float  # acceleration per metre of overlap, stiffness_ratio c V / (delta rho) [1/s^2]
    stiffness_N_m6: float  # the spring as a bond micromodulus over length, stiffness_ratio c / delta [N/m^7]
    friction: float  # Coulomb coefficient [-]
    skin_m: float  # Verlet skin [m]
    capacity: int  # candidates per point in the pair list

    @property
    def list_radius_m(self) -> float:
        return self.distance_m + self.skin_m


def short_range_of(config: Scenario) -> ShortRange | None:
    c = config.contact
    if not c.short_range:
        return None
    dx, delta = config.body.dx, config.body.horizon_ratio * config.body.dx
    pmb = 18.0 * config.material.bulk_modulus_Pa / (math.pi * delta**4)  # EMU/LAMMPS's c, any profile
    k = c.stiffness_ratio * pmb / delta
    return ShortRange(distance_m=c.distance_ratio * dx, stiffness_s2=k * dx**3 / config.material.density_kg_m3,
                      stiffness_N_m6=k, friction=c.friction, skin_m=c.skin_ratio * dx, capacity=c.pair_capacity)


@dataclass
class Model:
    device: str
    body_name: str  # the ice (or beam, bar) lattice's name in the scenario
    scalar: type
    n_points: int
    dx_m: float
    horizon_m: float
    volume_m3: float
    density_kg_m3: float
    point_mass_kg: float
    push_quantum_kg_m: float  # fixed-point quantum of the contact sums (kernels/fixed_point.py)
    x0: wp.array  # reference positions [m]
    x0_host: np.ndarray  # float64 copy [m]
    explicit_partner: wp.array | None  # int32 (max_bonds, n): [k, i] the partner of slot k of point i (kernels/slots.py)
    stencil: Stencil | None  # the stencil layout's tables (partners from the index); None: explicit
    slot_stride: int  # memory order of the per-slot arrays: slot k of point i is entry
    point_stride: int  # k * slot_stride + i * point_stride (bond-major on CUDA), as checkpoints store them
    bond_count: wp.array  # int32 per point
    max_bonds: int
    n_bonds: int  # directed bonds (each bond counted from both ends)
    c0: float  # micromodulus scale [N/m^6]
    inv_delta2: float  # 1/delta^2 [1/m^2]
    parabolic: bool
    plastic: bool
    damage: bool
    breaks_in_compression: bool  # material.compressive_failure = 'total_stretch' (with damage)
    s0: float  # critical tensile stretch [-]; inf where bonds cannot break
    sc: float  # critical compressive stretch [-] (< 0); used only where breaks_in_compression
    s_yield: float
    broken_bonds_push: bool  # broken bonds resist compression (material.broken_bond_compression = 'capped')
    s_cap: float  # the cap of that push, min(s_Y, |s_c|) [-]
    short_range: ShortRange | None  # contact between points without an intact bond; None when off
    bc_index: wp.array | None  # int32 per point: -1 free, else its boundary set
    bc_velocity: wp.array | None  # prescribed velocity per boundary set [m/s]
    bc_mask: wp.array | None  # per boundary set: 1 for each prescribed velocity component, else 0
    held_host: np.ndarray  # bool per point, in a boundary set
    unbreakable: wp.array | None  # uint8 per point: 1 where bonds may not break (no-failure zones)
    bond_factor: wp.array | None  # per bond slot (max_bonds, n), the surface correction's factor on c (None: off)
    cylinders: Cylinders
    probe_names: list[str]
    probe_index: wp.array  # int32 per probe: the watched point
    probe_direction: wp.array  # vec3d per probe: unit direction of the recorded displacement
    _unread: list | None = None  # the placeholder arguments, made once (placeholders)

    @property
    def bond_layout(self) -> str:
        """'stencil' (partners and x0_j from the lattice index) or 'explicit' (stored per bond)."""
        return "stencil" if self.stencil is not None else "explicit"

    @property
    def bond_partner(self) -> wp.array:
        """The partner of every slot, stored: the explicit layout's own array, or in the stencil
        layout one made on the device from the tables the first time something asks (the energy
        series, the contact pair list); the bond forces, the stability estimate and the surface
        factors never need it (kernels/stencil.py: partner_funcs)."""
        if self.explicit_partner is None:
            partner = self.slot_array(wp.int32, -1)
            wp.launch(fill_partners, dim=self.n_points, inputs=[partner_tables(self), self.bond_count],
                      outputs=[partner], device=self.device)
            self.explicit_partner = partner
        return self.explicit_partner

    @property
    def partner_input(self) -> wp.array:
        """The stored partners as the bond kernels take them; a placeholder with the stencil,
        whose kernels do not read them (and must not make them)."""
        return self.explicit_partner if self.stencil is None else self.placeholders()[0]

    @property
    def layout_inputs(self) -> list:
        """The stencil tables as the bond kernels take them; placeholders in the explicit layout."""
        return self.stencil.inputs if self.stencil is not None else self.placeholders()[1:7]

    @property
    def reference_input(self) -> wp.array:
        """The stencil's record per offset: its reference vector, length, bond stiffness and squared
        length (CUDA's directed kernel; warp_pd/stencil.py); a placeholder in the explicit layout."""
        return self.stencil.references if self.stencil is not None else self.placeholders()[10]

    @property
    def class_slot_input(self) -> wp.array:
        """The stencil's (offset number, index offset) per class slot (CUDA's directed kernel with
        the table; warp_pd/stencil.py); a placeholder in the explicit layout."""
        return self.stencil.class_slots if self.stencil is not None else self.placeholders()[11]

    @property
    def pair_layout_inputs(self) -> list:
        """The stencil's further tables for the pair kernel; placeholders in the explicit layout."""
        return self.stencil.pair_inputs if self.stencil is not None else self.placeholders()[7:10]

    def placeholders(self) -> list:
        """One-entry arrays of each table's type, for the arguments a layout does not read."""
        if self._unread is None:
            d = self.device

            def one(dtype):
                return wp.zeros(1, dtype=dtype, device=d)

            self._unread = [wp.zeros((1, 1), dtype=wp.int32, device=d), wp.vec3i(1, 1, 1), 0, one(wp.vec4i), one(wp.int16), one(wp.int32),
                            one(self.vec3), one(wp.int32), one(wp.int16), one(wp.int32),
                            one(wp.types.vector(4, self.scalar)), one(wp.vec2i)]
        return self._unread

    @property
    def broken_in_stretch(self) -> bool:
        """Broken bonds are marked in the plastic stretch (kernels/types.BROKEN_STRETCH), with no
        separate flag array."""
        return self.plastic and self.damage

    def slot_array(self, dtype, fill=0) -> wp.array:
        """A new per-slot array, (max_bonds, n) in this device's memory order, filled with `fill`."""
        return new_slot_array(self.max_bonds, self.n_points, dtype, self.device, fill)

    @property
    def bond_major(self) -> bool:
        """Slots stored bond-major (CUDA: k * n + i) rather than point-major (CPU)."""
        return self.slot_stride == self.n_points

    @property
    def vec3(self):
        return vec3_of(self.scalar)


def micromodulus_scale(config: Scenario) -> float:
    """c (Eq 3) or the parabolic profile's peak c(0) (Eq 4) [N/m^6].

    Both give the classical strain energy density (9/2) K s^2 of a bulk point under an
    isotropic stretch s: constant c = 18 K/(pi delta^4); parabolic 54 K/(pi delta^4)
    = 36 E/(pi delta^4) at nu = 1/4.
    """
    K = config.material.bulk_modulus_Pa
    delta = config.body.horizon_ratio * config.body.dx
    if config.body.micromodulus == "constant":
        return 18.0 * K / (math.pi * delta**4)
    return 54.0 * K / (math.pi * delta**4)


def bond_stiffness(c0: float, inv_delta2: float, volume_m3: float, parabolic: bool):
    """c(r0) V [N/m^3] of a bond of reference length r0 [m]: the micromodulus (Eq 3's c0, or
    Eq 4's parabola c0 (1 - r0^2 / delta^2)) times the point volume, as the bond kernels take it."""
    if parabolic:
        return lambda r0: c0 * (1.0 - r0 * r0 * inv_delta2) * volume_m3
    return lambda r0: np.full_like(r0, c0 * volume_m3)


def _cylinders(config: Scenario, points: np.ndarray, device: str) -> Cylinders:
    names, c0, vel, axes, radii, load, motions = [], [], [], [], [], [], []
    sdof_cylinder, mass, stiff, damp = -1, 1.0, 0.0, 0.0
    for i, (name, cyl) in enumerate(config.cylinders.items()):
        names.append(name)
        c0.append(start_center(points, name, cyl))
        motion = unit(cyl.direction) if cyl.direction is not None else np.zeros(3)
        vel.append(cyl.speed_m_s * motion)
        motions.append(motion)
        axes.append(unit(cyl.axis))
        radii.append(cyl.radius_m)
        # Load (and oscillator motion) along the drift: opposite to the cylinder's motion.
        drift = -motion
        if cyl.sdof is not None:
            if cyl.sdof.direction is not None:
                drift = unit(cyl.sdof.direction)
            sdof_cylinder, mass, stiff = i, cyl.sdof.mass_kg, cyl.sdof.stiffness_N_m
            damp = 2.0 * cyl.sdof.damping_ratio * math.sqrt(stiff * mass)
        load.append(drift)

    def arr(rows, dtype=wp.vec3d):
        return wp.array(np.asarray(rows, dtype=np.float64).reshape(-1, 3) if dtype is wp.vec3d
                        else np.asarray(rows, dtype=np.float64), dtype=dtype, device=device)

    return Cylinders(names=names, center0=arr(c0), velocity=arr(vel), axis=arr(axes),
                     radius=arr(radii, wp.float64), load_direction=arr(load), radius_m=radii,
                     speed_m_s=[c.speed_m_s for c in config.cylinders.values()],
                     axis_host=np.asarray(axes).reshape(-1, 3), motion_host=np.asarray(motions).reshape(-1, 3),
                     load_direction_host=np.asarray(load).reshape(-1, 3),
                     sdof_cylinder=sdof_cylinder, mass_kg=mass, stiffness_N_m=stiff, damping_N_s_m=damp)


def _no_failure_zones(config: Scenario, points: np.ndarray, cylinders: Cylinders, device: str):
    """uint8 per point within `no_failure_depth_m` of a cylinder's starting surface: UNBROKEN, or
    HELD_ELASTIC for an 'elastic' zone (the stricter mark where zones overlap); None if no zones."""
    specs = [config.cylinders[n] for n in cylinders.names]
    if not any(c.no_failure_depth_m > 0 for c in specs):
        return None
    mark = np.zeros(len(points), dtype=np.uint8)
    centers = cylinders.center0.numpy()
    for i, cyl in enumerate(specs):
        if cyl.no_failure_depth_m > 0:
            a = cylinders.axis_host[i]
            rel = points - centers[i]
            radial = np.linalg.norm(rel - np.outer(rel @ a, a), axis=1)
            inside = radial - cylinders.radius_m[i] <= cyl.no_failure_depth_m
            kind = HELD_ELASTIC if cyl.no_failure_zone == "elastic" else UNBROKEN
            mark[inside] = np.maximum(mark[inside], kind)
    return wp.array(mark, dtype=wp.uint8, device=device)


def build_model(config: Scenario, device: str, timings: dict | None = None) -> Model:
    """Lay out the lattice, find the bonds and upload everything the kernels need. The
    neighbour search's wall time goes into `timings["neighbor_build_s"]` if given."""
    scalar = SCALARS[config.numerics.precision]
    body, mat = config.body, config.material
    n = int(np.prod(body.shape))
    if n > MAX_POINTS:
        raise WarpPdError(f"{body.name}: {n:,} points; at most {MAX_POINTS:,} keep the damage sums exact "
                          "(kernels/fixed_point.py)")
    layout = choose_layout(config, device)  # refuses a model too large before anything is allocated
    points = lattice_points(body)
    dx = body.dx
    delta = body.horizon_ratio * dx
    c0, inv_delta2, volume = micromodulus_scale(config), 1.0 / delta**2, dx**3
    parabolic = body.micromodulus == "parabolic"

    t0 = time.perf_counter()
    stencil, partner = None, None
    try:
        if layout == "stencil":
            stencil = build_stencil(body.shape, body.origin_m, dx, body.horizon_ratio, BOND_TOLERANCE, scalar, device,
                                    stiffness=bond_stiffness(c0, inv_delta2, volume, parabolic))
            counts = stencil.class_count_host[stencil.point_class_host]
            max_bonds = int(counts.max())
            slot_stride, point_stride = slot_strides(n, max_bonds, device)
            check_slot_shape(n, max_bonds)
            count = wp.array(counts, dtype=wp.int32, device=device)
        else:
            partner, count, max_bonds, (slot_stride, point_stride) = build_bond_list(
                points, delta * (1.0 + BOND_TOLERANCE), device)
    except OverflowError as err:
        raise WarpPdError(str(err)) from None
    n_bonds = int(count.numpy().sum())
    if timings is not None:
        timings["neighbor_build_s"] = time.perf_counter() - t0

    index, set_velocity, set_mask = boundary_sets(points, body, config.boundary)
    # Held for the stability estimate only where every component is prescribed: freeing a
    # constrained degree of freedom can only raise omega_max, so this errs on the safe side.
    full = set_mask.min(axis=1) > 0 if len(set_mask) else np.zeros(0, dtype=bool)
    held = np.zeros(len(points), dtype=bool) if not len(full) else (index >= 0) & full[np.maximum(index, 0)]
    if held.all():
        raise WarpPdError(f"every point of {body.name} is held by the boundary conditions ({len(points):,} of "
                          f"{len(points):,}): nothing could move; hold fewer layers or faces")
    if (index >= 0).any():
        bc_index = wp.array(index, dtype=wp.int32, device=device)
        bc_velocity = wp.array(set_velocity, dtype=vec3_of(scalar), device=device)
        bc_mask = wp.array(set_mask, dtype=vec3_of(scalar), device=device)
    else:
        bc_index = bc_velocity = bc_mask = None

    s0, sc = config.critical_stretch()
    breaks_in_compression = mat.damage and mat.compressive_failure == "total_stretch"
    cylinders = _cylinders(config, points, device)
    probe_names = list(config.probes)
    probe_idx = [int(np.argmin(((points - np.asarray(p.point_m)) ** 2).sum(axis=1))) for p in config.probes.values()]
    probe_dir = np.asarray([unit(p.direction) for p in config.probes.values()]).reshape(-1, 3)
    x0_np = points.astype(np.float32 if scalar is wp.float32 else np.float64)
    model = Model(
        device=str(wp.get_device(device)), body_name=body.name, scalar=scalar, n_points=n, dx_m=dx,
        horizon_m=delta, volume_m3=volume, density_kg_m3=mat.density_kg_m3,
        point_mass_kg=mat.density_kg_m3 * volume,
        push_quantum_kg_m=push_quantum_kg_m(n, mat.density_kg_m3 * volume, max(cylinders.radius_m, default=0.0)),
        x0=wp.array(x0_np, dtype=vec3_of(scalar), device=device), x0_host=points,
        explicit_partner=partner, stencil=stencil, slot_stride=slot_stride, point_stride=point_stride,
        bond_count=count, max_bonds=max_bonds, n_bonds=n_bonds,
        c0=c0, inv_delta2=inv_delta2, parabolic=parabolic, plastic=mat.plastic, damage=mat.damage,
        breaks_in_compression=breaks_in_compression, s0=s0, sc=sc, s_yield=mat.yield_stretch,
        broken_bonds_push=mat.damage and mat.broken_bond_compression == "capped",
        s_cap=min(mat.yield_stretch, -sc if breaks_in_compression else math.inf, 1e30),
        short_range=short_range_of(config),
        bc_index=bc_index, bc_velocity=bc_velocity, bc_mask=bc_mask, held_host=held,
        unbreakable=_no_failure_zones(config, points, cylinders, device), bond_factor=None,
        cylinders=cylinders, probe_names=probe_names,
        probe_index=wp.array(np.asarray(probe_idx, dtype=np.int32), dtype=wp.int32, device=device),
        probe_direction=wp.array(probe_dir, dtype=wp.vec3d, device=device),
    )
    # The factors are computed on the device from the bonds just built (the stencil's from its tables).
    return replace(model, bond_factor=bond_factors(body.surface_correction, model, BOND_TOLERANCE))
