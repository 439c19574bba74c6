"""The structures' update, one thread a step: the SDOF oscillator (Eq 17) by central
difference, the time-series record, and each cylinder's position for the next time level.

Central difference for M u'' + C u' + K u = F:
u(n+1) = [dt^2 F(n) - (K dt^2 - 2M) u(n) - (M - C dt/2) u(n-1)] / (M + C dt/2),
v(n) = (u(n+1) - u(n-1)) / (2 dt),  a(n) = (u(n+1) - 2 u(n) + u(n-1)) / dt^2.
Stable for omega dt < 2, omega = sqrt(K/M).

History columns (one row every `every` steps, into a ring of `history.shape[0]` rows):
0 t [s], 1 u [m], 2 v [m/s], 3 a [m/s^2], 4 broken bonds [-], 5 mean damage [-],
then for each cylinder b: 6+b its load along its load direction [N], 6+B+b its contact count [-],
then for each probe p: 6+2B+p the displacement of its point along its direction [m].
"""

import functools

import warp as wp

from .types import vec3_of

HISTORY_FIXED_COLUMNS = 6


@functools.cache
def advance_kernel(scalar):
    vec3 = vec3_of(scalar)

    @wp.kernel(module="unique", enable_backward=False)
    def advance_structures(
        dt: wp.float64,
        sdof_body: wp.int32,
        mass: wp.float64,
        stiffness: wp.float64,
        damping: wp.float64,
        center0: wp.array(dtype=wp.vec3d),
        velocity: wp.array(dtype=wp.vec3d),
        load_direction: wp.array(dtype=wp.vec3d),
        n_points: wp.int32,
        every: wp.int32,
        step: wp.array(dtype=wp.int32),
        sdof_state: wp.array(dtype=wp.float64),
        body_force: wp.array(dtype=wp.vec3d),
        contacts: wp.array(dtype=wp.int32),
        body_center: wp.array(dtype=wp.vec3d),
        broken_total: wp.array(dtype=wp.int32),
        damage_sum: wp.array(dtype=wp.float64),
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
        if sdof_body >= 0:
            f = wp.dot(body_force[sdof_body], load_direction[sdof_body])
            u_prev = sdof_state[0]
            u_now = sdof_state[1]
            half_c = damping * dt * wp.float64(0.5)
            u_next = (dt * dt * f - (stiffness * dt * dt - wp.float64(2.0) * mass) * u_now
                      - (mass - half_c) * u_prev) / (mass + half_c)
            v_now = (u_next - u_prev) / (wp.float64(2.0) * dt)
            a_now = (u_next - wp.float64(2.0) * u_now + u_prev) / (dt * dt)
            sdof_state[0] = u_now
            sdof_state[1] = u_next
        n_bodies = center0.shape[0]
        if n % every == 0:
            row = (n / every) % history.shape[0]
            history[row, 0] = t
            history[row, 1] = u_now
            history[row, 2] = v_now
            history[row, 3] = a_now
            broken = int(0)
            damage = wp.float64(0.0)
            for p in range(broken_total.shape[0]):  # one slot per bond-force partition
                broken += broken_total[p]
                damage += damage_sum[p]
            history[row, 4] = wp.float64(broken) * wp.float64(0.5)
            history[row, 5] = damage / wp.float64(n_points)
            for b in range(n_bodies):
                history[row, 6 + b] = wp.dot(body_force[b], load_direction[b])
                history[row, 6 + n_bodies + b] = wp.float64(contacts[b])
            for p in range(probe_index.shape[0]):
                history[row, 6 + 2 * n_bodies + p] = wp.dot(wp.vec3d(u[probe_index[p]]), probe_direction[p])
        t_next = t + dt
        for b in range(n_bodies):
            c = center0[b] + velocity[b] * t_next
            if b == sdof_body:
                c = c + u_next * load_direction[b]
            body_center[b] = c
            body_force[b] = wp.vec3d(0.0)
            contacts[b] = 0
        step[0] = n + 1

    return advance_structures


def advance(model, state):
    b = model.bodies
    wp.launch(
        advance_kernel(model.scalar),
        dim=1,
        inputs=[float(model.dt_s), b.sdof_body, b.mass_kg, b.stiffness_N_m, b.damping_N_s_m,
                b.center0, b.velocity, b.load_direction, model.n_points, model.series_every_steps],
        outputs=[state.step, state.sdof_state, state.body_force, state.contacts, state.body_center,
                 state.broken_total, state.damage_sum, state.u, model.probe_index, model.probe_direction,
                 state.history],
        device=model.device,
    )
