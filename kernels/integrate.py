"""Explicit central difference in leapfrog form (Eq 19):
v(n+1/2) = v(n-1/2) + a(n) dt,  u(n+1) = u(n) + v(n+1/2) dt.
a(n) arrives as `lanes` partial sums per point (kernels/bonds.py), added here in lane order.
Points of a boundary set take the set's prescribed velocity in the components it prescribes
(all three when fixed, one for a symmetry plane); the other components integrate freely.

With cylinders, the relocation contact (kernels/contact.py) needs nothing but the point's own
u(n+1) and the cylinders' positions at t(n+1), which the structure's update has set before:
one kernel integrates each point and relocates it, a launch (and a pass over u and v) less
per step than two kernels, with the same arithmetic in the same order.
"""

import functools

import numpy as np
import warp as wp

from .contact import HELD_CYLINDERS, cylinder_loads, cylinder_types, relocation_func
from .grid_dependency import wait_for_prior_grids, waits_first
from .launch import launch
from .structure import LEAD_THREADS, NO_STRUCTURES, Structures, record_counts_of_last_step, structures_of
from .types import ModelArrays, StateArrays, vec3_of


@functools.cache
def integration_func(scalar, has_bc: bool):
    vec3 = vec3_of(scalar)
    largest = scalar(np.finfo(wp.dtype_to_numpy(scalar)).max)  # the largest finite value

    @wp.func
    def integrate_point(a: vec3, v_i: vec3, u_i: vec3, prescribed: bool, mask: vec3, velocity: vec3, dt: scalar,
                        nonfinite: wp.array(dtype=wp.int32)):
        """(v(n+1/2), u(n+1)) of a point from a(n), v(n-1/2), u(n) and its boundary set's
        prescribed components (`mask`, 1 where prescribed) and velocity."""
        vi = v_i + a * dt
        if wp.static(has_bc):
            if prescribed:
                vi = wp.cw_mul(mask, velocity) + wp.cw_mul(vec3(scalar(1.0)) - mask, vi)
        ui = u_i + vi * dt
        # A NaN or inf anywhere reaches u within a step or two: flag it for the host. |x| <= the
        # largest finite value is isfinite(x) (a NaN compares false), without its library call.
        if not (wp.abs(ui[0]) <= largest and wp.abs(ui[1]) <= largest and wp.abs(ui[2]) <= largest):
            nonfinite[0] = 1
        return vi, ui

    return integrate_point


@functools.cache
def point_update_kernel(scalar, has_bc: bool, integrates: bool, relocates: bool, counts: bool = False, lanes: int = 1,
                        cylinders: int = 0):
    """Per point: the leapfrog update (`integrates`) of a(n) in `lanes` partial sums, then the
    relocation out of the `cylinders` cylinders (`relocates`); with `counts`, a warp of its own
    leads the launch and writes the last row's broken bonds and damage, where the structures'
    update ran beside the bond forces (kernels/structure.py), and the points' threads follow it.
    The model's loads (x0, the boundary set, the cylinders' axes and radii) are issued before the
    wait for the kernel before (kernels/grid_dependency.py), the step's (the lanes, v, u, the
    cylinders' centres) together after it, and u and v are stored once: a chain of dependent
    loads over a fraction of a wave is this kernel's time."""
    vec3 = vec3_of(scalar)
    integrate_point = integration_func(scalar, has_bc)
    if relocates:
        relocated = relocation_func(scalar, cylinders)
        if cylinders <= HELD_CYLINDERS:
            load_held = cylinder_loads(cylinders)
            rows, values = cylinder_types(cylinders)

    @wp.kernel(module="unique", enable_backward=False)
    def integrate(
        u: wp.array(dtype=vec3),
        v: wp.array(dtype=vec3),
        acc: wp.array(dtype=vec3),
        bc_index: wp.array(dtype=wp.int32),
        bc_velocity: wp.array(dtype=vec3),
        bc_mask: wp.array(dtype=vec3),
        dt: scalar,
        x0: wp.array(dtype=vec3),
        center: wp.array(dtype=wp.vec3d),
        axis: wp.array(dtype=wp.vec3d),
        radius: wp.array(dtype=wp.float64),
        point_mass_kg: wp.float64,
        dt64: wp.float64,
        inv_quantum: wp.float64,
        nonfinite: wp.array(dtype=wp.int32),
        push: wp.array(dtype=wp.int64),
        contacts: wp.array(dtype=wp.int32),
        structures: Structures,
        every: wp.int32,
    ):
        i = wp.tid()
        if wp.static(counts):
            if i < LEAD_THREADS:  # a warp of its own: no point's update waits on the counts
                wait_for_prior_grids()
                if i == 0:
                    record_counts_of_last_step(structures, every)
                return
            i -= LEAD_THREADS
        n = u.shape[0]
        # Up to the wait, only the model's arrays, which no kernel writes (kernels/grid_dependency.py)
        b_set = int(-1)
        if wp.static(has_bc):
            b_set = bc_index[i]
        if wp.static(relocates):
            x_i = x0[i]
            if wp.static(cylinders <= HELD_CYLINDERS):
                axes, radii = load_held(axis, rows()), load_held(radius, values())
            else:
                axes, radii = axis, radius
        mask = vec3()
        velocity = vec3()
        if b_set >= 0:
            mask = bc_mask[b_set]
            if wp.static(integrates):
                velocity = bc_velocity[b_set]
        wait_for_prior_grids()
        a = vec3()
        v_i = vec3()
        if wp.static(integrates):
            a = acc[i]
            # lanes fixed when compiled: the loop unrolls and its loads are issued together (H100, the
            # base case: 2.007-2.020 -> 1.953-1.957 s, docs/performance.md)
            for lane in range(1, wp.static(lanes)):
                a += acc[lane * n + i]
            v_i = v[i]
        u_i = u[i]
        if wp.static(relocates):
            if wp.static(cylinders <= HELD_CYLINDERS):
                centers = load_held(center, rows())  # the structures' update moves them each step
            else:
                centers = center
        vi = v_i
        ui = u_i
        if wp.static(integrates):
            vi, ui = integrate_point(a, v_i, u_i, b_set >= 0, mask, velocity, dt, nonfinite)
        moved = wp.vec3d()
        if wp.static(relocates):
            free = wp.vec3d(1.0, 1.0, 1.0) - wp.vec3d(mask)
            moved = relocated(x_i, ui, free, centers, axes, radii, point_mass_kg, inv_quantum, push, contacts)
        shifted = wp.length_sq(moved) > wp.float64(0.0)
        if shifted:
            ui = ui + vec3(moved)
            if not wp.static(integrates):
                vi = v[i]
            vi = vi + vec3(moved / dt64)
        if wp.static(integrates) or shifted:
            v[i] = vi
            u[i] = ui

    return waits_first(integrate)


def _update_points(model: ModelArrays, state: StateArrays, lanes: int, dt_s: float, integrates: bool,
                   relocates: bool, counts_every: int | None = None) -> None:
    c = model.cylinders
    counts = counts_every is not None
    kernel = point_update_kernel(model.scalar, model.bc_index is not None, integrates, relocates, counts, int(lanes),
                                 c.count if relocates else 0)
    launch(kernel, model.n_points + (LEAD_THREADS if counts else 0),
           [state.u, state.v, state.acc, model.bc_index, model.bc_velocity, model.bc_mask, float(dt_s),
            model.x0, state.cylinder_center, c.axis, c.radius, model.point_mass_kg, float(dt_s),
            1.0 / model.push_quantum_kg_m],
           [state.nonfinite, state.cylinder_push, state.contacts,
            structures_of(model, state) if counts else NO_STRUCTURES, int(counts_every or 1)], model.device, state)


def integrate(model: ModelArrays, state: StateArrays, lanes: int, dt_s: float, relocate: bool = False,
              counts_every: int | None = None) -> None:
    """v(n+1/2), u(n+1) from a(n), held in `lanes` partial sums per point; with `relocate` (and
    cylinders) each point then relocated out of them in the same kernel; with `counts_every`
    (the series' interval [steps]), the row's counts the structures' update left out."""
    _update_points(model, state, lanes, dt_s, True, relocate and model.cylinders.count > 0, counts_every)


def relocate_into_cylinders(model: ModelArrays, state: StateArrays, dt_s: float) -> None:
    """Move points out of every cylinder at its position for the new time level (a launch of its own)."""
    if model.cylinders.count:
        _update_points(model, state, 1, dt_s, False, True)
