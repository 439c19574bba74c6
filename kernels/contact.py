"""Rigid-cylinder contact by relocation (Eq 12-16), for cylinders of any axis.

After the predictor, a point closer than R to a cylinder's axis is moved radially out to the
surface by d = R - d0 along the radial unit normal n (Eq 12-13); its velocity is reset from
the corrected displacement, v_c = (u_c - u(n)) / dt = v_p + d n / dt (Eq 14); and the force it
puts on the cylinder is F_k = -rho V (v_c - v_p) / dt = -rho V d n / dt^2 (Eq 15), summed with
integer atomics (Eq 16): each point's -rho V d n in fixed point (kernels/fixed_point.py), so
that the sum comes out the same whatever the order of the threads. A point of a boundary set
moves only in the components its set leaves free (a fixed point not at all), and only that
part of the shift counts towards the force.

The relocation is per point: kernels/integrate.py runs it in the integrator's kernel, or alone.
"""

import functools

import warp as wp

from .fixed_point import push_quanta
from .types import vec3_of


@functools.cache
def relocation_func(scalar, has_bc: bool):
    """relocate_point(i, ...): point i out of every cylinder, its push added to the sums."""
    vec3 = vec3_of(scalar)

    @wp.func
    def relocate_point(
        i: int,
        x0: wp.array(dtype=vec3),
        u: wp.array(dtype=vec3),
        v: wp.array(dtype=vec3),
        bc_index: wp.array(dtype=wp.int32),
        bc_mask: wp.array(dtype=vec3),
        center: wp.array(dtype=wp.vec3d),
        axis: wp.array(dtype=wp.vec3d),
        radius: wp.array(dtype=wp.float64),
        point_mass_kg: wp.float64,
        dt: wp.float64,
        inv_quantum: wp.float64,
        push: wp.array(dtype=wp.int64),
        contacts: wp.array(dtype=wp.int32),
    ):
        # Most points are far from every cylinder: tell those in float32 first and only the rest
        # in float64. The margin, 1 mm + 1e-5 of the coordinates' size, is ~100 times the float32
        # round-off of the radial distance (a few ulp of the coordinates, 6e-8 of their size each),
        # so a point it leaves out is outside in float64 too, and the contacts are the same.
        y32 = wp.vec3f(x0[i]) + wp.vec3f(u[i])
        size = wp.abs(y32[0]) + wp.abs(y32[1]) + wp.abs(y32[2])
        near = int(0)
        for b in range(center.shape[0]):
            c32 = wp.vec3f(center[b])
            rel32 = y32 - c32
            a32 = wp.vec3f(axis[b])
            radial32 = rel32 - wp.dot(rel32, a32) * a32
            reach = wp.float32(radius[b]) + wp.float32(1.0e-3) + wp.float32(1.0e-5) * (
                size + wp.abs(c32[0]) + wp.abs(c32[1]) + wp.abs(c32[2]))
            if wp.length_sq(radial32) < reach * reach:
                near = 1
        if near == 0:
            return
        free = wp.vec3d(1.0, 1.0, 1.0)
        if wp.static(has_bc):
            b_set = bc_index[i]
            if b_set >= 0:
                free = free - wp.vec3d(bc_mask[b_set])
                if wp.length_sq(free) == wp.float64(0.0):
                    return
        # In float64: in float32, x0 + u would round positions to ~1e-6 m at x0 ~ 10 m, a
        # sizeable share of one step's penetration (v0 dt = 5e-5 m in the ice case).
        y = wp.vec3d(x0[i]) + wp.vec3d(u[i])
        moved = wp.vec3d()
        for b in range(center.shape[0]):
            rel = y + moved - center[b]
            a = axis[b]
            radial = rel - wp.dot(rel, a) * a
            d0 = wp.length(radial)
            R = radius[b]
            if d0 < R:
                n = wp.vec3d(0.0)
                if d0 > wp.float64(0.0):
                    n = radial / d0
                else:
                    # On the axis: any normal will do; take one perpendicular to it.
                    n = wp.normalize(wp.cross(a, wp.vec3d(a[1], a[2], a[0]) + wp.vec3d(0.1, 0.2, 0.3)))
                shift = wp.cw_mul(free, (R - d0) * n)
                moved = moved + shift
                load = -point_mass_kg * shift  # F dt^2 [kg m]
                for k in range(3):
                    wp.atomic_add(push, 3 * b + k, push_quanta(load[k], inv_quantum))
                wp.atomic_add(contacts, b, 1)
        if wp.length_sq(moved) > wp.float64(0.0):
            u[i] = u[i] + vec3(moved)
            v[i] = v[i] + vec3(moved / dt)

    return relocate_point
