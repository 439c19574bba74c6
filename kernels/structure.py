"""The structures' update, one thread a step: the SDOF oscillator (Eq 17) by central
difference, the time-series record, and each cylinder's position for the next time level.

Central difference for M u'' + C u' + K u = F:
u(n+1) = [dt^2 F(n) - (K dt^2 - 2M) u(n) - (M - C dt/2) u(n-1)] / (M + C dt/2),
v(n) = (u(n+1) - u(n-1)) / (2 dt),  a(n) = (u(n+1) - 2 u(n) + u(n-1)) / dt^2.
Stable for omega dt < 2, omega = sqrt(K/M).

The time-series rows (one every `every` steps, into a ring of `history.shape[0]` rows) are
laid out by `RowLayout`, which the host reads them with too.
"""

import functools
from dataclasses import dataclass

import warp as wp

from .fixed_point import DAMAGE_ONE
from .launch import launch
from .types import ModelArrays, StateArrays, vec3_of


@dataclass(frozen=True)
class RowLayout:
    """Columns of a time-series row: t [s], the oscillator's u [m], v [m/s], a [m/s^2], broken
    bonds [-], mean damage [-]; then each cylinder's load along its load direction [N], then
    each cylinder's contact count [-], then each probe's displacement along its direction [m];
    then `extra` columns that other device outputs fill (kernels/energy.py)."""

    cylinders: int
    probes: int
    extra: int = 0

    TIME = 0
    U = 1
    V = 2
    A = 3
    BROKEN = 4
    DAMAGE = 5
    FIXED = 6  # the columns above

    def force(self, b: int) -> int:
        return self.FIXED + b

    def contacts(self, b: int) -> int:
        return self.FIXED + self.cylinders + b

    def probe(self, p: int) -> int:
        return self.FIXED + 2 * self.cylinders + p

    @property
    def first_extra(self) -> int:
        return self.FIXED + 2 * self.cylinders + self.probes

    @property
    def width(self) -> int:
        return self.first_extra + self.extra


R = RowLayout


@wp.func
def fixed_force(push: wp.array(dtype=wp.int64), b: int, scale: wp.float64) -> wp.vec3d:
    """Cylinder b's contact force [N] from its fixed-point sum of F dt^2."""
    return wp.vec3d(wp.float64(push[3 * b]), wp.float64(push[3 * b + 1]), wp.float64(push[3 * b + 2])) * scale


@functools.cache
def advance_kernel(scalar):
    vec3 = vec3_of(scalar)

    @wp.kernel(module="unique", enable_backward=False)
    def advance_structures(
        dt: wp.float64,
        sdof_cylinder: wp.int32,
        mass: wp.float64,
        stiffness: wp.float64,
        damping: wp.float64,
        center0: wp.array(dtype=wp.vec3d),
        velocity: wp.array(dtype=wp.vec3d),
        load_direction: wp.array(dtype=wp.vec3d),
        n_points: wp.int32,
        every: wp.int32,
        push_quantum: wp.float64,
        commit: wp.int32,
        step: wp.array(dtype=wp.int32),
        sdof_state: wp.array(dtype=wp.float64),
        cylinder_push: wp.array(dtype=wp.int64),
        contacts: wp.array(dtype=wp.int32),
        cylinder_center: wp.array(dtype=wp.vec3d),
        broken_total: wp.array(dtype=wp.int64),
        damage_sum: wp.array(dtype=wp.int64),
        u: wp.array(dtype=vec3),
        probe_index: wp.array(dtype=wp.int32),
        probe_direction: wp.array(dtype=wp.vec3d),
        history: wp.array2d(dtype=wp.float64),
    ):
        n = step[0]
        t = wp.float64(n) * dt
        u_now = wp.float64(0.0)
        u_next = wp.float64(0.0)
        v_now = wp.float64(0.0)
        a_now = wp.float64(0.0)
        force_scale = push_quantum / (dt * dt)  # fixed-point F dt^2 to F [N] (kernels/fixed_point.py)
        if sdof_cylinder >= 0:
            f = wp.dot(fixed_force(cylinder_push, sdof_cylinder, force_scale), load_direction[sdof_cylinder])
            u_prev = sdof_state[0]
            u_now = sdof_state[1]
            half_c = damping * dt * wp.float64(0.5)
            u_next = (dt * dt * f - (stiffness * dt * dt - wp.float64(2.0) * mass) * u_now
                      - (mass - half_c) * u_prev) / (mass + half_c)
            v_now = (u_next - u_prev) / (wp.float64(2.0) * dt)
            a_now = (u_next - wp.float64(2.0) * u_now + u_prev) / (dt * dt)
            if commit != 0:
                sdof_state[0] = u_now
                sdof_state[1] = u_next
        n_cylinders = center0.shape[0]
        if n % every == 0:
            row = (n / every) % history.shape[0]
            history[row, wp.static(R.TIME)] = t
            history[row, wp.static(R.U)] = u_now
            history[row, wp.static(R.V)] = v_now
            history[row, wp.static(R.A)] = a_now
            broken = wp.int64(0)
            damage = wp.int64(0)
            for p in range(broken_total.shape[0]):  # one slot per bond-force partition
                broken += broken_total[p]
                damage += damage_sum[p]
            history[row, wp.static(R.BROKEN)] = wp.float64(broken) * wp.float64(0.5)
            history[row, wp.static(R.DAMAGE)] = wp.float64(damage) / (wp.float64(DAMAGE_ONE) * wp.float64(n_points))
            for b in range(n_cylinders):  # RowLayout.force, .contacts, .probe
                history[row, wp.static(R.FIXED) + b] = wp.dot(fixed_force(cylinder_push, b, force_scale),
                                                              load_direction[b])
                history[row, wp.static(R.FIXED) + n_cylinders + b] = wp.float64(contacts[b])
            for p in range(probe_index.shape[0]):
                history[row, wp.static(R.FIXED) + 2 * n_cylinders + p] = wp.dot(wp.vec3d(u[probe_index[p]]),
                                                                            probe_direction[p])
        if commit == 0:  # the row only: the state stays at step n
            return
        t_next = t + dt
        for b in range(n_cylinders):
            c = center0[b] + velocity[b] * t_next
            if b == sdof_cylinder:
                c = c + u_next * load_direction[b]
            cylinder_center[b] = c
            for k in range(3):
                cylinder_push[3 * b + k] = wp.int64(0)
            contacts[b] = 0
        step[0] = n + 1

    return advance_structures


def advance(model: ModelArrays, state: StateArrays, dt_s: float, every: int, commit: bool = True) -> None:
    """The oscillator to u_s(n+1) under F(n), row n of the series if n is a multiple of
    `every`, the cylinders to t(n+1); with `commit` False only the row (the state stays)."""
    c = model.cylinders
    launch(advance_kernel(model.scalar), 1,
           [float(dt_s), c.sdof_cylinder, c.mass_kg, c.stiffness_N_m, c.damping_N_s_m, c.center0, c.velocity,
            c.load_direction, model.n_points, int(every), model.push_quantum_kg_m, int(commit)],
           [state.step, state.sdof_state, state.cylinder_push, state.contacts, state.cylinder_center,
            state.broken_total, state.damage_sum, state.u, model.probe_index, model.probe_direction, state.history],
           model.device, state)
