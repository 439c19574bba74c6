"""Explicit central difference in leapfrog form (Eq 19):
v(n+1/2) = v(n-1/2) + a(n) dt,  u(n+1) = u(n) + v(n+1/2) dt.
a(n) arrives as `lanes` partial sums per point (kernels/bonds.py), added here in lane order.
Points of a boundary set take the set's prescribed velocity in the components it prescribes
(all three when fixed, one for a symmetry plane); the other components integrate freely.
"""

import functools

import warp as wp

from .launch import launch
from .types import ModelArrays, StateArrays, vec3_of


@functools.cache
def integrate_kernel(scalar, has_bc: bool):
    vec3 = vec3_of(scalar)

    @wp.kernel(module="unique", enable_backward=False)
    def integrate(
        u: wp.array(dtype=vec3),
        v: wp.array(dtype=vec3),
        acc: wp.array(dtype=vec3),
        bc_index: wp.array(dtype=wp.int32),
        bc_velocity: wp.array(dtype=vec3),
        bc_mask: wp.array(dtype=vec3),
        lanes: wp.int32,
        dt: scalar,
        nonfinite: wp.array(dtype=wp.int32),
    ):
        i = wp.tid()
        n = v.shape[0]
        a = acc[i]
        for lane in range(1, lanes):
            a += acc[lane * n + i]
        vi = v[i] + a * dt
        if wp.static(has_bc):
            b = bc_index[i]
            if b >= 0:
                m = bc_mask[b]
                vi = wp.cw_mul(m, bc_velocity[b]) + wp.cw_mul(vec3(scalar(1.0)) - m, vi)
        ui = u[i] + vi * dt
        v[i] = vi
        u[i] = ui
        # A NaN or inf anywhere reaches u within a step or two: flag it for the host.
        if not (wp.isfinite(ui[0]) and wp.isfinite(ui[1]) and wp.isfinite(ui[2])):
            nonfinite[0] = 1

    return integrate


def integrate(model: ModelArrays, state: StateArrays, lanes: int, dt_s: float) -> None:
    """v(n+1/2), u(n+1) from a(n), held in `lanes` partial sums per point."""
    launch(integrate_kernel(model.scalar, model.bc_index is not None), model.n_points,
           [state.u, state.v, state.acc, model.bc_index, model.bc_velocity, model.bc_mask, int(lanes), float(dt_s)],
           [state.nonfinite], model.device, state)
