"""The bond factors of body.surface_correction (kernels/surface.py), and the bulk point of the
same lattice they refer to."""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from .kernels.surface import axis_energy_sums, energy_bond_factors, volume_bond_factors


def bulk_offsets(horizon_ratio: float, tolerance: float) -> np.ndarray:
    """The lattice offsets (in spacings) of a bulk point's family: |k| <= m (1 + tolerance), k != 0."""
    r = int(math.floor(horizon_ratio * (1.0 + tolerance)))
    k = np.arange(-r, r + 1)
    grid = np.stack(np.meshgrid(k, k, k, indexing="ij"), axis=-1).reshape(-1, 3).astype(np.float64)
    norm = np.linalg.norm(grid, axis=1)
    return grid[(norm > 0) & (norm <= horizon_ratio * (1.0 + tolerance))]


def bulk_axis_sums(dx_m: float, horizon_m: float, c0: float, parabolic: bool, tolerance: float) -> np.ndarray:
    """(S_x, S_y, S_z) of a bulk point, S_a = sum_j c(|xi|) xi_a^4 / |xi|^3 (kernels/surface.py)."""
    xi = bulk_offsets(horizon_m / dx_m, tolerance) * dx_m
    r0 = np.linalg.norm(xi, axis=1)
    c = c0 * (1.0 - r0**2 / horizon_m**2) if parabolic else np.full_like(r0, c0)
    return ((c / r0**3)[:, None] * xi**4).sum(axis=0)


def bond_factors(mode: str, model, tolerance: float) -> wp.array | None:
    """Per bond slot, the factor on the micromodulus (in the model's precision); None for 'none'."""
    if mode == "none":
        return None
    m = model
    factor = m.slot_array(m.scalar, 1)
    if mode == "volume":
        volume_bond_factors(m, len(bulk_offsets(m.horizon_m / m.dx_m, tolerance)), factor)
        return factor
    sums = wp.zeros(m.n_points, dtype=wp.vec3d, device=m.device)
    axis_energy_sums(m, sums)
    bulk = bulk_axis_sums(m.dx_m, m.horizon_m, m.c0, m.parabolic, tolerance)
    point = sums.numpy()
    # A point without bonds along an axis keeps the factor 1 there (it has nothing to scale).
    g = np.where(point > 0, bulk / np.where(point > 0, point, 1.0), 1.0)
    energy_bond_factors(m, wp.array(g, dtype=wp.vec3d, device=m.device), factor)
    return factor
