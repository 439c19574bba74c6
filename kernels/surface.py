"""Surface correction: bonds near a free surface stiffened so that a surface point responds as
a bulk point does (body.surface_correction).

A point within a horizon of a surface has fewer bonds than a bulk point, so under the same
deformation it stores less energy: the body is softer there than the classical solid it
stands for. Each bond (i, j) gets a factor f_ij multiplying its micromodulus, stored per bond
slot, the same from either end (so forces still balance):

- "volume": f_ij = 2 V_bulk / (V_i + V_j), V the family volume of a point, V_bulk a bulk
  point's (on an equal-volume lattice, the bond counts).
- "energy" (Le & Bobaru): for each axis a, the strain energy density of point i under a small
  uniform stretch u = e x_a along that axis is proportional to
  S_a,i = sum_j c(|xi|) xi_a^4 / |xi|^3 V_j, and g_a,i = S_a,bulk / S_a,i brings it to a bulk
  point's value. A bond of direction n takes G_i(n) = (sum_a n_a^2 / g_a,i^2)^(-1/2) (the
  ellipsoid through the three axis factors) from each end: f_ij = (G_i(n) + G_j(n)) / 2.

Bulk points get f = 1 (to rounding), so a body's interior is left as it is; the reference is
the bulk of the same lattice, not the continuum, so the lattice's quadrature error in the
bulk stays (docs/results.md).
"""

import functools

import warp as wp

from .stencil import PartnerTables, partner_funcs, partner_tables
from .stiffness import micromodulus
from .types import ModelArrays, vec3_of


@functools.cache
def surface_kernels(scalar, stencil: bool = False):
    """The three kernels; with `stencil` the partners come from the stencil's tables."""
    vec3 = vec3_of(scalar)
    class_row, partner_of = partner_funcs(stencil)

    @wp.kernel(module="unique", enable_backward=False)
    def axis_sums(
        x0: wp.array(dtype=vec3),
        tables: PartnerTables,
        bond_count: wp.array(dtype=wp.int32),
        c0: wp.float64,
        inv_delta2: wp.float64,
        parabolic: wp.int32,
        out: wp.array(dtype=wp.vec3d),
    ):
        i = wp.tid()
        total = wp.vec3d()
        row = class_row(i, tables)
        for k in range(bond_count[i]):
            j = partner_of(i, k, row, tables)
            xi = wp.vec3d(x0[j] - x0[i])
            r0 = wp.length(xi)
            sq = wp.cw_mul(xi, xi)
            total += (micromodulus(c0, r0, inv_delta2, parabolic) / (r0 * r0 * r0)) * wp.cw_mul(sq, sq)
        out[i] = total

    @wp.kernel(module="unique", enable_backward=False)
    def energy_factors(
        x0: wp.array(dtype=vec3),
        tables: PartnerTables,
        bond_count: wp.array(dtype=wp.int32),
        axis_factor: wp.array(dtype=wp.vec3d),
        factor: wp.array2d(dtype=scalar),
    ):
        i = wp.tid()
        gi = axis_factor[i]
        row = class_row(i, tables)
        for k in range(bond_count[i]):
            j = partner_of(i, k, row, tables)
            xi = wp.vec3d(x0[j] - x0[i])
            n = xi / wp.length(xi)
            gj = axis_factor[j]
            ni = wp.cw_div(n, gi)
            nj = wp.cw_div(n, gj)
            # The same bits from either end: n changes sign only, and a + b = b + a.
            g_i = wp.float64(1.0) / wp.sqrt(wp.dot(ni, ni))
            g_j = wp.float64(1.0) / wp.sqrt(wp.dot(nj, nj))
            factor[k, i] = scalar(wp.float64(0.5) * (g_i + g_j))

    @wp.kernel(module="unique", enable_backward=False)
    def volume_factors(
        tables: PartnerTables,
        bond_count: wp.array(dtype=wp.int32),
        bulk_count: wp.float64,
        factor: wp.array2d(dtype=scalar),
    ):
        i = wp.tid()
        row = class_row(i, tables)
        for k in range(bond_count[i]):
            j = partner_of(i, k, row, tables)
            factor[k, i] = scalar(wp.float64(2.0) * bulk_count / wp.float64(bond_count[i] + bond_count[j]))

    return axis_sums, energy_factors, volume_factors


def axis_energy_sums(model: ModelArrays, out: wp.array) -> None:
    """out[i] <- (S_x, S_y, S_z) of point i [N/m^5] (without V, common to all)."""
    m = model
    axis_sums, _, _ = surface_kernels(m.scalar, m.stencil is not None)
    wp.launch(axis_sums, dim=m.n_points,
              inputs=[m.x0, partner_tables(m), m.bond_count, float(m.c0), float(m.inv_delta2),
                      int(m.parabolic)], outputs=[out], device=m.device)


def energy_bond_factors(model: ModelArrays, axis_factor: wp.array, factor: wp.array) -> None:
    """factor[slot] <- (G_i(n) + G_j(n)) / 2 from the points' axis factors g (vec3d per point)."""
    m = model
    _, kernel, _ = surface_kernels(m.scalar, m.stencil is not None)
    wp.launch(kernel, dim=m.n_points, inputs=[m.x0, partner_tables(m), m.bond_count, axis_factor],
              outputs=[factor], device=m.device)


def volume_bond_factors(model: ModelArrays, bulk_count: int, factor: wp.array) -> None:
    """factor[slot] <- 2 N_bulk / (N_i + N_j), N a point's bond count (equal volumes)."""
    m = model
    _, _, kernel = surface_kernels(m.scalar, m.stencil is not None)
    wp.launch(kernel, dim=m.n_points, inputs=[partner_tables(m), m.bond_count, float(bulk_count)],
              outputs=[factor], device=m.device)
