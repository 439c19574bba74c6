"""Diagnostics: strain and kinetic energy (launched in the step only for output.energy_series).

Bond energy density for the elastic part of the stretch: w = c (s - s_p)^2 |xi| / 2 [J/m^6];
point strain energy density W_i = (1/2) sum_j w V_j [J/m^3] (the half shares each bond
between its two ends).
"""

import functools

import warp as wp

from .launch import LaunchPlan, launch_together
from .types import BROKEN_BELOW, ModelArrays, StateArrays, atomics_mode, vec3_of


@functools.cache
def energy_kernels(scalar, parabolic: bool, plastic: bool, damage: bool, corrected: bool = False,
                   deterministic: bool = False):
    """(point_energy, accumulate): W_i into an array; and, at a step n that is a multiple of
    `every`, for the points first_point, first_point + 1, ... of one range, sum_i W_i V (from
    u(n)) and sum_i 1/2 m |v_i|^2 (v(n - 1/2)) added into sums[2 slot], sums[2 slot + 1] (other
    steps return at once). On the CPU each range is one serial launch, so the sums are the same
    bits every run; on CUDA they are float64 atomics, whose last bits may vary run to run
    (nothing in the step reads them) unless `deterministic` (numerics.deterministic) puts
    them in Warp's deterministic mode."""
    vec3 = vec3_of(scalar)

    @wp.func
    def density(
        i: int,
        x0: wp.array(dtype=vec3),
        u: wp.array(dtype=vec3),
        partner: wp.array2d(dtype=wp.int32),
        bond_count: wp.array(dtype=wp.int32),
        alive: wp.array2d(dtype=wp.uint8),
        plastic_stretch: wp.array2d(dtype=scalar),
        bond_factor: wp.array2d(dtype=scalar),
        c0: wp.float64,
        inv_delta2: wp.float64,
        volume: wp.float64,
    ):
        total = wp.float64(0.0)
        for k in range(bond_count[i]):
            if wp.static(plastic and damage):
                if plastic_stretch[k, i] >= scalar(BROKEN_BELOW):
                    continue
            elif wp.static(damage):
                if alive[k, i] == wp.uint8(0):
                    continue
            j = partner[k, i]
            xi = wp.vec3d(x0[j] - x0[i])
            y = xi + wp.vec3d(u[j] - u[i])
            r0 = wp.length(xi)
            s = (wp.length(y) - r0) / r0
            if wp.static(plastic):
                s = s - wp.float64(plastic_stretch[k, i])
            c = c0
            if wp.static(parabolic):
                c = c0 * (wp.float64(1.0) - r0 * r0 * inv_delta2)
            if wp.static(corrected):
                c = c * wp.float64(bond_factor[k, i])
            total += wp.float64(0.5) * c * s * s * r0 * volume
        return wp.float64(0.5) * total

    @wp.kernel(module="unique", enable_backward=False)
    def point_energy(
        x0: wp.array(dtype=vec3),
        u: wp.array(dtype=vec3),
        partner: wp.array2d(dtype=wp.int32),
        bond_count: wp.array(dtype=wp.int32),
        alive: wp.array2d(dtype=wp.uint8),
        plastic_stretch: wp.array2d(dtype=scalar),
        bond_factor: wp.array2d(dtype=scalar),
        c0: wp.float64,
        inv_delta2: wp.float64,
        volume: wp.float64,
        strain_energy_density: wp.array(dtype=wp.float64),
    ):
        i = wp.tid()
        strain_energy_density[i] = density(i, x0, u, partner, bond_count, alive,
                                           plastic_stretch, bond_factor, c0, inv_delta2, volume)

    @wp.kernel(module="unique", enable_backward=False, module_options=atomics_mode(deterministic))
    def accumulate(
        step: wp.array(dtype=wp.int32),
        every: wp.int32,
        x0: wp.array(dtype=vec3),
        u: wp.array(dtype=vec3),
        v: wp.array(dtype=vec3),
        partner: wp.array2d(dtype=wp.int32),
        bond_count: wp.array(dtype=wp.int32),
        alive: wp.array2d(dtype=wp.uint8),
        plastic_stretch: wp.array2d(dtype=scalar),
        bond_factor: wp.array2d(dtype=scalar),
        c0: wp.float64,
        inv_delta2: wp.float64,
        volume: wp.float64,
        half_mass: wp.float64,
        first_point: wp.int32,
        slot: wp.int32,
        sums: wp.array(dtype=wp.float64),
    ):
        i = wp.tid() + first_point
        if step[0] % every != 0:
            return
        w = density(i, x0, u, partner, bond_count, alive, plastic_stretch, bond_factor,
                    c0, inv_delta2, volume)
        vi = wp.vec3d(v[i])
        wp.atomic_add(sums, 2 * slot, w * volume)
        wp.atomic_add(sums, 2 * slot + 1, half_mass * wp.dot(vi, vi))

    return point_energy, accumulate


@wp.kernel(enable_backward=False)
def store_energy_row(step: wp.array(dtype=wp.int32), every: wp.int32, first_column: wp.int32,
                     sums: wp.array(dtype=wp.float64), history: wp.array2d(dtype=wp.float64)):
    """At a recorded step: the ranges' sums, added in range order, into the row's columns; then
    cleared for the next row."""
    n = step[0]
    if n % every != 0:
        return
    row = (n / every) % history.shape[0]
    strain = wp.float64(0.0)
    kinetic = wp.float64(0.0)
    for k in range(sums.shape[0] / 2):
        strain += sums[2 * k]
        kinetic += sums[2 * k + 1]
        sums[2 * k] = wp.float64(0.0)
        sums[2 * k + 1] = wp.float64(0.0)
    history[row, first_column] = strain
    history[row, first_column + 1] = kinetic


def strain_energy_density(model: ModelArrays, state: StateArrays, out: wp.array) -> None:
    """out[i] <- W_i [J/m^3]."""
    m = model
    wp.launch(energy_kernels(m.scalar, m.parabolic, m.plastic, m.damage, m.bond_factor is not None)[0], dim=m.n_points,
              inputs=[m.x0, state.u, m.bond_partner, m.bond_count, state.bond_alive, state.plastic_stretch,
                      m.bond_factor, float(m.c0), float(m.inv_delta2), float(m.volume_m3)],
              outputs=[out], device=m.device)


@functools.cache
def kinetic_energy_kernel(scalar):
    vec3 = vec3_of(scalar)

    @wp.kernel(module="unique", enable_backward=False)
    def kinetic(v: wp.array(dtype=vec3), half_mass: wp.float64, out: wp.array(dtype=wp.float64)):
        i = wp.tid()
        vi = wp.vec3d(v[i])
        wp.atomic_add(out, 0, half_mass * wp.dot(vi, vi))

    return kinetic


def launch_kinetic_energy(model: ModelArrays, state: StateArrays, out: wp.array) -> None:
    """out[0] <- sum_i 1/2 rho V |v_i|^2 [J] (velocities at the last half step), enqueued."""
    out.zero_()
    wp.launch(kinetic_energy_kernel(model.scalar), dim=model.n_points,
              inputs=[state.v, 0.5 * float(model.point_mass_kg)], outputs=[out], device=model.device)


def kinetic_energy(model: ModelArrays, state: StateArrays) -> float:
    """sum_i 1/2 rho V |v_i|^2 [J] (velocities at the last half step)."""
    out = wp.zeros(1, dtype=wp.float64, device=model.device)
    launch_kinetic_energy(model, state, out)
    return float(out.numpy()[0])


def energy_ranges(plan: LaunchPlan, n_points: int) -> list[int]:
    """Bounds of the ranges of points the energy sums are split into: one per CPU thread of
    the plan (one on CUDA)."""
    parts = plan.cpu_threads if plan.pool is not None else 1
    return [round(k * n_points / parts) for k in range(parts + 1)]


def record_energies(model: ModelArrays, state: StateArrays, plan: LaunchPlan, every: int, first_column: int,
                    sums: wp.array) -> None:
    """Strain and kinetic energy [J] into columns first_column, first_column + 1 of row n of the
    series ring, at a step n that is a multiple of `every` (graph-safe: the step is read on the
    device). `sums`: float64 scratch, two per range of `energy_ranges`, zero on entry."""
    m = model
    _, accumulate = energy_kernels(m.scalar, m.parabolic, m.plastic, m.damage, m.bond_factor is not None,
                                   plan.deterministic)
    bounds = energy_ranges(plan, m.n_points)
    inputs = [state.step, int(every), m.x0, state.u, state.v, m.bond_partner, m.bond_count,
              state.bond_alive, state.plastic_stretch, m.bond_factor, float(m.c0), float(m.inv_delta2), float(m.volume_m3),
              0.5 * float(m.point_mass_kg)]

    def launch(part):
        wp.launch(accumulate, dim=bounds[part + 1] - bounds[part], inputs=inputs + [bounds[part], part],
                  outputs=[sums], device=m.device)

    launch_together(plan.pool, launch, range(len(bounds) - 1))
    wp.launch(store_energy_row, dim=1, inputs=[state.step, int(every), int(first_column), sums],
              outputs=[state.history], device=m.device)
