"""The linearised bond stiffness, for the stable time step.

Eq 20's bound adds the bond stiffnesses C_ij = c(xi)/|xi| of a point as if every bond pulled
along one line: dt_i = sqrt(2 rho / sum_j C_ij V_j). The sharp limit of central difference is
dt = 2 / omega_max, where omega_max^2 is the largest eigenvalue of
(A w)_i = (1/rho) sum_j C_ij V_j (e_ij . (w_i - w_j)) e_ij,  e_ij = xi / |xi|,
the linearised bond force over the mass (points of a boundary set held at w = 0). With
short-range contact on, each lattice pair within the contact's reach also carries the contact
spring (`contact_springs`): crushed ice packed against itself must stay stable too. Pairs
beyond the horizon are not in the bond list, so a horizon below the reach (delta < d_max/0.9)
leaves those out.
"""

import functools

import warp as wp

from .short_range import BROKEN_BOND_CONTACT_FRACTION
from .stencil import PartnerTables, partner_funcs, partner_tables
from .types import ModelArrays, vec3_of


@wp.func
def micromodulus(c0: wp.float64, r0: wp.float64, inv_delta2: wp.float64, parabolic: wp.int32):
    if parabolic != 0:
        return c0 * (wp.float64(1.0) - r0 * r0 * inv_delta2)
    return c0


@functools.cache
def stiffness_kernels(scalar, stencil: bool = False):
    """The two kernels; with `stencil` the partners come from the stencil's tables (no stored
    partners: the estimate then needs no 4 B per bond beyond what the run keeps)."""
    vec3 = vec3_of(scalar)

    class_row, partner_of = partner_funcs(stencil)

    @wp.kernel(module="unique", enable_backward=False)
    def eq20_time_step(
        x0: wp.array(dtype=vec3),
        tables: PartnerTables,
        bond_count: wp.array(dtype=wp.int32),
        corrected: wp.int32,
        bond_factor: wp.array2d(dtype=scalar),
        c0: wp.float64,
        inv_delta2: wp.float64,
        parabolic: wp.int32,
        volume: wp.float64,
        density: wp.float64,
        dt_out: wp.array(dtype=wp.float64),
    ):
        i = wp.tid()
        total = wp.float64(0.0)
        row = class_row(i, tables)
        for k in range(bond_count[i]):
            j = partner_of(i, k, row, tables)
            r0 = wp.length(wp.vec3d(x0[j] - x0[i]))
            c = micromodulus(c0, r0, inv_delta2, parabolic)
            if corrected != 0:
                c = c * wp.float64(bond_factor[k, i])
            total += c / r0 * volume
        dt_out[i] = wp.sqrt(wp.float64(2.0) * density / total) if total > wp.float64(0.0) else wp.float64(1.0e30)

    @wp.kernel(module="unique", enable_backward=False)
    def stiffness_matvec(
        x0: wp.array(dtype=vec3),
        tables: PartnerTables,
        bond_count: wp.array(dtype=wp.int32),
        held: wp.array(dtype=wp.int32),
        corrected: wp.int32,
        bond_factor: wp.array2d(dtype=scalar),
        c0: wp.float64,
        inv_delta2: wp.float64,
        parabolic: wp.int32,
        volume: wp.float64,
        inv_density: wp.float64,
        contact_C: wp.float64,
        contact_reach: wp.float64,
        w: wp.array(dtype=wp.vec3d),
        out: wp.array(dtype=wp.vec3d),
    ):
        i = wp.tid()
        acc = wp.vec3d()
        if held[i] == 0:
            wi = w[i]
            row = class_row(i, tables)
            for k in range(bond_count[i]):
                j = partner_of(i, k, row, tables)
                xi = wp.vec3d(x0[j] - x0[i])
                r0 = wp.length(xi)
                e = xi / r0
                wj = w[j]
                if held[j] != 0:
                    wj = wp.vec3d(0.0)
                C = micromodulus(c0, r0, inv_delta2, parabolic) / r0
                if corrected != 0:
                    C = C * wp.float64(bond_factor[k, i])
                if r0 <= contact_reach:
                    C = wp.max(C, contact_C)
                acc += (C * volume * wp.dot(e, wi - wj)) * e
        out[i] = acc * inv_density

    return eq20_time_step, stiffness_matvec


@wp.kernel(enable_backward=False)
def dot_products(a: wp.array(dtype=wp.vec3d), b: wp.array(dtype=wp.vec3d), out: wp.array(dtype=wp.float64)):
    """out[0] += a.b, out[1] += b.b (summed over points)."""
    i = wp.tid()
    wp.atomic_add(out, 0, wp.dot(a[i], b[i]))
    wp.atomic_add(out, 1, wp.dot(b[i], b[i]))


@wp.kernel(enable_backward=False)
def lanczos_update(z: wp.array(dtype=wp.vec3d), q: wp.array(dtype=wp.vec3d), q_prev: wp.array(dtype=wp.vec3d),
                   alpha: wp.float64, beta: wp.float64, out: wp.array(dtype=wp.float64)):
    """z <- z - alpha q - beta q_prev; out[0] += z.z."""
    i = wp.tid()
    r = z[i] - alpha * q[i] - beta * q_prev[i]
    z[i] = r
    wp.atomic_add(out, 0, wp.dot(r, r))


@wp.kernel(enable_backward=False)
def shift_basis(z: wp.array(dtype=wp.vec3d), inv_beta: wp.float64, q: wp.array(dtype=wp.vec3d),
                q_prev: wp.array(dtype=wp.vec3d)):
    """q_prev <- q; q <- z / beta."""
    i = wp.tid()
    q_prev[i] = q[i]
    q[i] = z[i] * inv_beta


def _common(model: ModelArrays) -> list:
    return [int(model.bond_factor is not None), model.bond_factor, float(model.c0), float(model.inv_delta2), int(model.parabolic), float(model.volume_m3)]


def eq20_time_steps(model: ModelArrays, out: wp.array) -> None:
    """out[i] <- Eq 20's bound at point i [s]."""
    k, _ = stiffness_kernels(model.scalar, model.stencil is not None)
    wp.launch(k, dim=model.n_points,
              inputs=[model.x0, partner_tables(model), model.bond_count, *_common(model), float(model.density_kg_m3)],
              outputs=[out], device=model.device)


def contact_springs(model: ModelArrays) -> tuple[float, float]:
    """(C [N/m^7], reach [m]): the short-range contact as a spring on every lattice pair within
    reach = d_max / 0.9, the pairs that touch once crushed ice is packed 10% closer than the
    lattice; the stiffer of the bond and the contact counts. (A broken bond that still pushes is
    stiff only within |s| < s_Y, 0.1% of its length, and a contact only once 10% shorter, so the
    two are never stiff at once.) (0, 0) without contact."""
    sr = model.short_range
    if sr is None:
        return 0.0, 0.0
    return sr.stiffness_N_m6, sr.distance_m / BROKEN_BOND_CONTACT_FRACTION


def apply_stiffness(model: ModelArrays, held: wp.array, w: wp.array, out: wp.array) -> None:
    """out <- A w, the linearised bond stiffness over the mass [1/s^2], contact springs included."""
    _, k = stiffness_kernels(model.scalar, model.stencil is not None)
    wp.launch(k, dim=model.n_points,
              inputs=[model.x0, partner_tables(model), model.bond_count, held, *_common(model),
                      1.0 / model.density_kg_m3, *contact_springs(model), w],
              outputs=[out], device=model.device)


def rayleigh_terms(model: ModelArrays, w: wp.array, aw: wp.array, out: wp.array) -> None:
    """out <- (w . Aw, Aw . Aw), zeroed first."""
    out.zero_()
    wp.launch(dot_products, dim=model.n_points, inputs=[w, aw], outputs=[out], device=model.device)


def lanczos_step(model: ModelArrays, z: wp.array, q: wp.array, q_prev: wp.array, alpha: float, beta: float,
                 out: wp.array) -> None:
    """Orthogonalise z = A q against q and q_prev; out[0] <- |z|^2."""
    out.zero_()
    wp.launch(lanczos_update, dim=model.n_points, inputs=[z, q, q_prev, float(alpha), float(beta)],
              outputs=[out], device=model.device)


def next_basis_vector(model: ModelArrays, z: wp.array, beta: float, q: wp.array, q_prev: wp.array) -> None:
    """q_prev <- q, q <- z / beta."""
    wp.launch(shift_basis, dim=model.n_points, inputs=[z, 1.0 / float(beta)], outputs=[q, q_prev],
              device=model.device)
