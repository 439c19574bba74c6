"""Stable time steps of a built model: Eq 20's conservative bound, the sharp central-difference
limit 2/omega_max from a matrix-free Lanczos iteration, and the SDOF oscillator's own limit."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import warp as wp

from .errors import StabilityError
from .kernels.stiffness import (apply_stiffness, eq20_time_steps, lanczos_step, next_basis_vector,
                                rayleigh_terms)
from .model import Model


@dataclass(frozen=True)
class StableSteps:
    eq20_s: float  # min over points of sqrt(2 rho / sum_j C_ij V_j) [s]
    sharp_s: float  # 2 / omega_max of the lattice [s]
    omega_max_rad_s: float
    iterations: int
    last_change: float  # relative change of omega_max^2 in the last iteration [-]
    sdof_s: float  # 2 / sqrt(K/M) of the oscillator, inf without one [s]


def eq20_bound(model: Model) -> float:
    out = wp.zeros(model.n_points, dtype=wp.float64, device=model.device)
    eq20_time_steps(model, out)
    return float(out.numpy().min()) if model.n_points else math.inf


def largest_eigenvalue(model: Model, iterations: int, seed: int = 0) -> tuple[float, float, int]:
    """(omega_max^2 [1/s^2], last relative change, iterations) by matrix-free Lanczos iteration.

    Lanczos builds the Krylov space of power iteration, {w, Aw, A^2 w, ...}, and takes the
    largest eigenvalue of its tridiagonal projection: it reaches the top of a dense spectrum
    in tens of iterations where plain power iteration needs thousands. The start vector is the
    lattice's checkerboard mode (neighbours in antiphase, the shape of the highest mode) plus
    noise. The estimate approaches omega_max^2 from below.
    """
    d = model.device
    held = model.held_host
    idx = np.rint((model.x0_host - model.x0_host.min(axis=0)) / model.dx_m).astype(np.int64)
    sign = np.where(idx.sum(axis=1) % 2 == 0, 1.0, -1.0)
    rng = np.random.default_rng(seed)
    w0 = sign[:, None] * np.array([1.0, 0.8, 0.6]) + 0.05 * rng.standard_normal((model.n_points, 3))
    w0[held] = 0.0
    w0 /= np.linalg.norm(w0)
    q = wp.array(w0, dtype=wp.vec3d, device=d)
    q_prev = wp.zeros_like(q)
    z = wp.zeros_like(q)
    held_dev = wp.array(held.astype(np.int32), dtype=wp.int32, device=d)
    terms = wp.zeros(2, dtype=wp.float64, device=d)
    alphas, betas = [], []
    lam, change, beta, it = 0.0, math.inf, 0.0, 0
    for it in range(1, iterations + 1):
        apply_stiffness(model, held_dev, q, z)
        rayleigh_terms(model, q, z, terms)
        alpha = float(terms.numpy()[0])
        lanczos_step(model, z, q, q_prev, alpha, beta, terms)
        alphas.append(alpha)
        tri = np.diag(alphas) + np.diag(betas, 1) + np.diag(betas, -1)
        new = float(np.linalg.eigvalsh(tri)[-1])
        change = abs(new - lam) / max(abs(new), 1e-300)
        lam = new
        beta = math.sqrt(max(float(terms.numpy()[0]), 0.0))
        if change < 1e-9 or beta <= 1e-14 * abs(lam):
            break
        betas.append(beta)
        next_basis_vector(model, z, beta, q, q_prev)
    return lam, change, it


def stable_steps(model: Model, iterations: int = 80) -> StableSteps:
    """The limits of `model`, the sharp one from at most `iterations` Lanczos iterations
    (numerics.stiffness_iterations)."""
    lam, change, it = largest_eigenvalue(model, iterations)  # the stencil layout: partners from its tables
    eq20 = eq20_bound(model)
    omega = math.sqrt(lam) if lam > 0 else 0.0
    b = model.cylinders
    sdof = 2.0 / math.sqrt(b.stiffness_N_m / b.mass_kg) if b.sdof_cylinder >= 0 else math.inf
    return StableSteps(eq20_s=eq20, sharp_s=2.0 / omega if omega > 0 else math.inf,
                       omega_max_rad_s=omega, iterations=it, last_change=change, sdof_s=sdof)


def check_time_step(dt: float, steps: StableSteps, allow_unstable: bool) -> list[str]:
    """Raise StabilityError above a sharp limit (unless allowed); return warnings."""
    warnings = []
    if dt > steps.sdof_s:
        raise StabilityError(
            f"time.dt_s = {dt:.4g} s is above the structure oscillator's central-difference limit "
            f"2/omega = {steps.sdof_s:.4g} s (omega = sqrt(K/M)); reduce dt_s or stiffen the mass ratio")
    if dt > steps.sharp_s:
        msg = (f"time.dt_s = {dt:.4g} s is above the sharp stable limit 2/omega_max = {steps.sharp_s:.4g} s "
               f"of this lattice (Eq 20's conservative bound is {steps.eq20_s:.4g} s)")
        if not allow_unstable:
            raise StabilityError(msg + "; reduce dt_s, or set time.allow_unstable_dt = true to run anyway")
        warnings.append(msg + "; running anyway because time.allow_unstable_dt is set")
    elif dt > steps.eq20_s:
        warnings.append(f"time.dt_s = {dt:.4g} s is above Eq 20's conservative bound {steps.eq20_s:.4g} s but "
                        f"below the sharp limit {steps.sharp_s:.4g} s ({dt / steps.sharp_s:.0%} of it)")
    return warnings


def check_cylinder_advance(config) -> None:
    """Refuse a cylinder that moves more than one lattice spacing per step: relocation would
    push contacting points past their neighbours within a single step, which the explicit
    bond forces cannot follow (the crushed layer is then an artefact of dt, not of the ice)."""
    dx, dt = config.body.dx, config.time.dt_s
    for name, cyl in config.cylinders.items():
        advance = cyl.speed_m_s * dt
        if advance > dx:
            raise StabilityError(
                f"cylinders.{name} advances {advance:.4g} m per step (speed {cyl.speed_m_s:g} m/s x dt {dt:g} s), "
                f"more than the lattice spacing dx = {dx:.4g} m; reduce time.dt_s below {dx / cyl.speed_m_s:.4g} s "
                "or the speed")
