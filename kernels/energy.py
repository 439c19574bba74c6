"""Diagnostics: strain and kinetic energy (not launched in the step loop).

Bond energy density for the elastic part of the stretch: w = c (s - s_p)^2 |xi| / 2 [J/m^6];
point strain energy density W_i = (1/2) sum_j w V_j [J/m^3] (the half shares each bond
between its two ends).
"""

import functools

import warp as wp

from .types import BROKEN_BELOW, ModelArrays, StateArrays, vec3_of


@functools.cache
def energy_kernel(scalar, parabolic: bool, plastic: bool, damage: bool):
    vec3 = vec3_of(scalar)

    @wp.kernel(module="unique", enable_backward=False)
    def point_energy(
        x0: wp.array(dtype=vec3),
        u: wp.array(dtype=vec3),
        partner: wp.array(dtype=wp.int32),
        slot_stride: wp.int32,
        point_stride: wp.int32,
        bond_count: wp.array(dtype=wp.int32),
        alive: wp.array(dtype=wp.uint8),
        plastic_stretch: wp.array(dtype=scalar),
        c0: wp.float64,
        inv_delta2: wp.float64,
        volume: wp.float64,
        strain_energy_density: wp.array(dtype=wp.float64),
    ):
        i = wp.tid()
        total = wp.float64(0.0)
        for k in range(bond_count[i]):
            b = k * slot_stride + i * point_stride
            if wp.static(plastic and damage):
                if plastic_stretch[b] >= scalar(BROKEN_BELOW):
                    continue
            elif wp.static(damage):
                if alive[b] == wp.uint8(0):
                    continue
            j = partner[b]
            xi = wp.vec3d(x0[j] - x0[i])
            y = xi + wp.vec3d(u[j] - u[i])
            r0 = wp.length(xi)
            s = (wp.length(y) - r0) / r0
            if wp.static(plastic):
                s = s - wp.float64(plastic_stretch[b])
            c = c0
            if wp.static(parabolic):
                c = c0 * (wp.float64(1.0) - r0 * r0 * inv_delta2)
            total += wp.float64(0.5) * c * s * s * r0 * volume
        strain_energy_density[i] = wp.float64(0.5) * total

    return point_energy


def strain_energy_density(model: ModelArrays, state: StateArrays, out: wp.array) -> None:
    """out[i] <- W_i [J/m^3]."""
    m = model
    wp.launch(energy_kernel(m.scalar, m.parabolic, m.plastic, m.damage), dim=m.n_points,
              inputs=[m.x0, state.u, m.bond_partner, *m.strides, m.bond_count, state.bond_alive, state.plastic_stretch,
                      float(m.c0), float(m.inv_delta2), float(m.volume_m3)],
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


def kinetic_energy(model: ModelArrays, state: StateArrays) -> float:
    """sum_i 1/2 rho V |v_i|^2 [J] (velocities at the last half step)."""
    out = wp.zeros(1, dtype=wp.float64, device=model.device)
    wp.launch(kinetic_energy_kernel(model.scalar), dim=model.n_points,
              inputs=[state.v, 0.5 * float(model.point_mass_kg)], outputs=[out], device=model.device)
    return float(out.numpy()[0])
