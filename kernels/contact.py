"""Rigid-cylinder contact by relocation (Eq 12-16), for cylinders of any axis.

After the predictor, a point closer than R to a cylinder's axis is moved radially out to the
surface by d = R - d0 along the radial unit normal n (Eq 12-13); its velocity is reset from
the corrected displacement, v_c = (u_c - u(n)) / dt = v_p + d n / dt (Eq 14); and the force it
puts on the cylinder is F_k = -rho V (v_c - v_p) / dt = -rho V d n / dt^2 (Eq 15), summed with
integer atomics (Eq 16): each point's -rho V d n in fixed point (kernels/fixed_point.py), so
that the sum comes out the same whatever the order of the threads. A point of a boundary set
moves only in the components its set leaves free (a fixed point not at all), and only that
part of the shift counts towards the force.

The relocation is per point: kernels/integrate.py runs it in the integrator's kernel, or alone;
the cylinders' count is fixed when it is compiled, so that their values are loaded with the point's.
"""

import functools
from typing import Any

import warp as wp

from .fixed_point import push_quanta
from .types import vec3_of


# Cylinders whose centres, axes and radii a thread holds in registers, loaded with the point's own
# values (7 doubles each: 62 registers a thread with one, 78 with two, 242 with eight for the
# float32 point update on sm_90); a scene with more reads them where they are used.
HELD_CYLINDERS = 2


def cylinder_types(cylinders: int):
    """The types of the cylinders' centres and axes, and of their radii, as a thread holds them:
    registers (`cylinder_loads`) up to HELD_CYLINDERS, else the arrays themselves."""
    if cylinders <= HELD_CYLINDERS:
        return wp.types.matrix((cylinders, 3), wp.float64), wp.types.vector(cylinders, wp.float64)
    return wp.array(dtype=wp.vec3d), wp.array(dtype=wp.float64)


@functools.cache
def relocation_func(scalar, cylinders: int):
    """relocated(x_i, u_i, free, centers, axes, radii, ...) -> the shift [m] that moves point i
    (reference x_i, displacement u_i) out of every cylinder, its push added to the sums; zero
    where it touches none. `free` (1 per component it may move in) is the point's boundary set's
    complement; the `cylinders` cylinders' centres, axes and radii are held as `cylinder_types`
    says, so that their loads go out with the point's own."""
    vec3 = vec3_of(scalar)
    rows, values = cylinder_types(cylinders)

    @wp.func
    def relocated(
        x_i: vec3,
        u_i: vec3,
        free: wp.vec3d,
        centers: rows,
        axes: rows,
        radii: values,
        point_mass_kg: wp.float64,
        inv_quantum: wp.float64,
        push: wp.array(dtype=wp.int64),
        contacts: wp.array(dtype=wp.int32),
    ):
        moved = wp.vec3d()
        # Most points are far from every cylinder: tell those in float32 first and only the rest
        # in float64. The margin, 1 mm + 1e-5 of the coordinates' size, is ~100 times the float32
        # round-off of the radial distance (a few ulp of the coordinates, 6e-8 of their size each),
        # so a point it leaves out is outside in float64 too, and the contacts are the same.
        y32 = wp.vec3f(x_i) + wp.vec3f(u_i)
        size = wp.abs(y32[0]) + wp.abs(y32[1]) + wp.abs(y32[2])
        near = int(0)
        for b in range(len(radii)):  # unrolled where held in registers
            c32 = wp.vec3f(centers[b])
            rel32 = y32 - c32
            a32 = wp.vec3f(axes[b])
            radial32 = rel32 - wp.dot(rel32, a32) * a32
            reach = wp.float32(radii[b]) + wp.float32(1.0e-3) + wp.float32(1.0e-5) * (
                size + wp.abs(c32[0]) + wp.abs(c32[1]) + wp.abs(c32[2]))
            if wp.length_sq(radial32) < reach * reach:
                near = 1
        if near == 0 or wp.length_sq(free) == wp.float64(0.0):
            return moved
        # In float64: in float32, x0 + u would round positions to ~1e-6 m at x0 ~ 10 m, a
        # sizeable share of one step's penetration (v0 dt = 5e-5 m in the ice case).
        y = wp.vec3d(x_i) + wp.vec3d(u_i)
        for b in range(len(radii)):  # unrolled where held in registers
            rel = y + moved - centers[b]
            a = axes[b]
            radial = rel - wp.dot(rel, a) * a
            d0 = wp.length(radial)
            R = radii[b]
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
        return moved

    return relocated


@functools.cache
def cylinder_loads(cylinders: int):
    """load_held(array, held): the cylinders' centres, axes or radii from `array` into `held`,
    `cylinder_types`' values of a thread (up to HELD_CYLINDERS): `load_held(axis, rows())`."""

    @wp.func
    def load_held(a: Any, held: Any):
        for b in range(wp.static(cylinders)):
            held[b] = a[b]
        return held

    return load_held
