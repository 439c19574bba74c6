"""Per-point fields of a snapshot beyond u, v and damage: what an engineer looks for in
ParaView, only where the scene has it."""

from __future__ import annotations

import numpy as np
import warp as wp

from .kernels.energy import strain_energy_density
from .model import Model
from .state import State


def mean_plastic_stretch(model: Model, state: State) -> np.ndarray:
    """Per point, the mean plastic stretch s_p of its intact bonds [-] (0 where none is left)."""
    grid = state.plastic_stretch.numpy()  # (max_bonds, n)
    intact = np.arange(grid.shape[0])[:, None] < model.bond_count.numpy()[None, :]  # the point's own slots
    alive = state.intact()  # None for a material that cannot break
    if alive is not None:
        intact &= alive
    total = np.where(intact, grid, 0.0).sum(axis=0, dtype=np.float64)
    return total / np.maximum(intact.sum(axis=0), 1)


class PointFields:
    """The extra snapshot fields of one model: reference position and point id always; the
    strain energy density W_i (Eq: W_i = 1/2 sum_j w V_j) always; the held mark where a
    boundary condition holds points; the mean plastic stretch where the material yields."""

    def __init__(self, model: Model):
        self.model = model
        self.density = wp.zeros(model.n_points, dtype=wp.float64, device=model.device)
        self.static = {"reference_position_m": model.x0_host,
                       "point_id": np.arange(model.n_points, dtype=np.int64)}
        if model.held_host.any():
            self.static["held"] = model.held_host.astype(np.uint8)

    def of(self, state: State) -> dict[str, np.ndarray]:
        fields = dict(self.static)
        strain_energy_density(self.model, state, self.density)
        fields["strain_energy_density_J_m3"] = self.density.numpy().copy()
        if state.plastic_stretch is not None:
            fields["plastic_stretch_mean"] = mean_plastic_stretch(self.model, state)
        return fields
