"""The damage index (Eq 9): phi_i = 1 - (intact bonds' volume) / (all bonds' volume), which on
a lattice of equal volumes is (broken bonds of i) / (bonds of i)."""

import numpy as np
import pytest

from warp_pd.kernels.bonds import eval_bond_forces
from warp_pd.model import build_model
from warp_pd.state import new_state

from .conftest import make_scenario
from .test_neighbors import brute_force_bonds


def test_damage_index_is_eq9(device):
    cfg = make_scenario(body={"points": [8, 5, 4]})
    model = build_model(cfg, device)
    state = new_state(model, 1)
    x = model.x0_host
    cut = 0.5 * (x[:, 0].min() + x[:, 0].max()) + 0.013  # a plane between lattice layers
    u = np.zeros_like(x)
    u[x[:, 0] > cut, 0] = 0.05  # opens every bond that crosses the plane far beyond s_0
    state.u.assign(u)
    eval_bond_forces(model, state)
    bonds = brute_force_bonds(x, model.horizon_m)
    crossing = np.array([sum((x[j, 0] > cut) != (x[i, 0] > cut) for j in b) for i, b in enumerate(bonds)])
    total = np.array([len(b) for b in bonds])
    assert state.broken_count.numpy().tolist() == crossing.tolist()
    phi = crossing / total
    assert state.broken_total.numpy()[0] == crossing.sum()
    assert state.damage_sum.numpy()[0] / model.n_points == pytest.approx(phi.mean(), rel=1e-12)
    assert phi.max() > 0.3 and phi.min() == 0.0
