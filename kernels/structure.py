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


@wp.struct
class Structures:
    """What the structures' update reads and writes, as one kernel argument: the cylinders and
    the oscillator (model constants, SI units as in warp_pd.model.Cylinders) and the state's
    step counter, oscillator, contact sums, broken-bond counters and series ring; and a counter
    for running the update at the end of another kernel."""

    sdof_cylinder: wp.int32
    mass_kg: wp.float64
    stiffness_N_m: wp.float64
    damping_N_s_m: wp.float64
    center0: wp.array(dtype=wp.vec3d)
    velocity: wp.array(dtype=wp.vec3d)
    load_direction: wp.array(dtype=wp.vec3d)
    n_points: wp.int32
    push_quantum: wp.float64
    probe_index: wp.array(dtype=wp.int32)
    probe_direction: wp.array(dtype=wp.vec3d)
    step: wp.array(dtype=wp.int32)
    sdof_state: wp.array(dtype=wp.float64)
    cylinder_push: wp.array(dtype=wp.int64)
    contacts: wp.array(dtype=wp.int32)
    cylinder_center: wp.array(dtype=wp.vec3d)
    broken_total: wp.array(dtype=wp.int64)
    damage_sum: wp.array(dtype=wp.int64)
    history: wp.array2d(dtype=wp.float64)
    finished: wp.array(dtype=wp.int32)  # [1], threads of a launch with the update as its tail done (kernels/finish.py)


NO_STRUCTURES = Structures()  # the argument of a launch that neither updates nor records (never read)

# Threads that lead a launch of per-point threads where one thread does a job of its own (the
# structures' update, a row's counts): a warp, so that no point's thread waits on that job.
LEAD_THREADS = 32


@functools.cache
def record_counts_func(same_launch: bool):
    """Row `row`'s broken bonds and mean damage, from the bond-force counters: read as atomics
    in the launch that made them (`same_launch`), plainly in a later one."""

    @wp.func
    def record_counts(s: Structures, row: int):
        broken = wp.int64(0)
        damage = wp.int64(0)
        for p in range(s.broken_total.shape[0]):  # one slot per bond-force partition
            if wp.static(same_launch):
                # at the end of the bond-force launch, its other threads' atomic adds are
                # complete in device memory, never in a cache of this thread's own
                broken += wp.atomic_add(s.broken_total, p, wp.int64(0))
                damage += wp.atomic_add(s.damage_sum, p, wp.int64(0))
            else:
                broken += s.broken_total[p]
                damage += s.damage_sum[p]
        s.history[row, wp.static(R.BROKEN)] = wp.float64(broken) * wp.float64(0.5)
        s.history[row, wp.static(R.DAMAGE)] = wp.float64(damage) / (wp.float64(DAMAGE_ONE) * wp.float64(s.n_points))

    return record_counts


_record_counts_later = record_counts_func(False)


@wp.func
def record_counts_of_last_step(s: Structures, every: wp.int32):
    """After an update that left the counts out (`advance_func(counts=False)`), in a launch after
    the bond-force launch it ran beside: the counts of the step it advanced from, n = step - 1,
    if n has a row."""
    n = s.step[0] - 1
    if n % every == 0:
        _record_counts_later(s, (n / every) % s.history.shape[0])


@functools.cache
def advance_func(scalar, counts: bool = True):
    """The update as a function, for its own one-thread kernel or the tail of another kernel.
    Without `counts`, row n's broken bonds and damage are left to `record_counts_of_last_step`:
    for an update that runs beside the bond-force launch, before its counts are complete."""
    vec3 = vec3_of(scalar)
    record_counts = record_counts_func(True)

    @wp.func
    def advance_structures(s: Structures, u: wp.array(dtype=vec3), dt: wp.float64, every: wp.int32,
                           commit: wp.int32):
        n = s.step[0]
        t = wp.float64(n) * dt
        u_now = wp.float64(0.0)
        u_next = wp.float64(0.0)
        v_now = wp.float64(0.0)
        a_now = wp.float64(0.0)
        force_scale = s.push_quantum / (dt * dt)  # fixed-point F dt^2 to F [N] (kernels/fixed_point.py)
        history = s.history
        if s.sdof_cylinder >= 0:
            f = wp.dot(fixed_force(s.cylinder_push, s.sdof_cylinder, force_scale), s.load_direction[s.sdof_cylinder])
            u_prev = s.sdof_state[0]
            u_now = s.sdof_state[1]
            half_c = s.damping_N_s_m * dt * wp.float64(0.5)
            u_next = (dt * dt * f - (s.stiffness_N_m * dt * dt - wp.float64(2.0) * s.mass_kg) * u_now
                      - (s.mass_kg - half_c) * u_prev) / (s.mass_kg + half_c)
            v_now = (u_next - u_prev) / (wp.float64(2.0) * dt)
            a_now = (u_next - wp.float64(2.0) * u_now + u_prev) / (dt * dt)
            if commit != 0:
                s.sdof_state[0] = u_now
                s.sdof_state[1] = u_next
        n_cylinders = s.center0.shape[0]
        if n % every == 0:
            row = (n / every) % history.shape[0]
            history[row, wp.static(R.TIME)] = t
            history[row, wp.static(R.U)] = u_now
            history[row, wp.static(R.V)] = v_now
            history[row, wp.static(R.A)] = a_now
            if wp.static(counts):
                record_counts(s, row)
            for b in range(n_cylinders):  # RowLayout.force, .contacts, .probe
                history[row, wp.static(R.FIXED) + b] = wp.dot(fixed_force(s.cylinder_push, b, force_scale),
                                                              s.load_direction[b])
                history[row, wp.static(R.FIXED) + n_cylinders + b] = wp.float64(s.contacts[b])
            for p in range(s.probe_index.shape[0]):
                history[row, wp.static(R.FIXED) + 2 * n_cylinders + p] = wp.dot(wp.vec3d(u[s.probe_index[p]]),
                                                                            s.probe_direction[p])
        if commit != 0:  # else the row only: the state stays at step n
            t_next = t + dt
            for b in range(n_cylinders):
                c = s.center0[b] + s.velocity[b] * t_next
                if b == s.sdof_cylinder:
                    c = c + u_next * s.load_direction[b]
                s.cylinder_center[b] = c
                for k in range(3):
                    s.cylinder_push[3 * b + k] = wp.int64(0)
                s.contacts[b] = 0
            s.step[0] = n + 1

    return advance_structures


@functools.cache
def advance_kernel(scalar):
    vec3 = vec3_of(scalar)
    advance_structures = advance_func(scalar)

    @wp.kernel(module="unique", enable_backward=False)
    def advance_alone(s: Structures, u: wp.array(dtype=vec3), dt: wp.float64, every: wp.int32, commit: wp.int32):
        advance_structures(s, u, dt, every, commit)

    return advance_alone


def structures_of(model: ModelArrays, state: StateArrays) -> Structures:
    """The update's argument for `state` (made once and kept with it: the CPU's recorded
    launches know an argument by its identity, kernels/launch.py)."""
    if state.structures is None:
        c, s = model.cylinders, Structures()
        s.sdof_cylinder, s.mass_kg, s.stiffness_N_m, s.damping_N_s_m = (c.sdof_cylinder, c.mass_kg, c.stiffness_N_m,
                                                                        c.damping_N_s_m)
        s.center0, s.velocity, s.load_direction = c.center0, c.velocity, c.load_direction
        s.n_points, s.push_quantum = model.n_points, model.push_quantum_kg_m
        s.probe_index, s.probe_direction = model.probe_index, model.probe_direction
        for name in ("step", "sdof_state", "cylinder_push", "contacts", "cylinder_center", "broken_total",
                     "damage_sum", "history"):
            setattr(s, name, getattr(state, name))
        s.finished = wp.zeros(1, dtype=wp.int32, device=model.device)
        state.structures = s
    return state.structures


def advance(model: ModelArrays, state: StateArrays, dt_s: float, every: int, commit: bool = True) -> None:
    """The oscillator to u_s(n+1) under F(n), row n of the series if n is a multiple of
    `every`, the cylinders to t(n+1); with `commit` False only the row (the state stays)."""
    launch(advance_kernel(model.scalar), 1, [structures_of(model, state), state.u, float(dt_s), int(every),
                                             int(commit)], [], model.device, state)
