"""Stable time steps: the Lanczos omega_max against a dense eigen-solve of the same
linearised stiffness, and Eq 20's bound below the sharp limit (it sums bonds as collinear)."""

import numpy as np
import pytest

from warp_pd.model import build_model
from warp_pd.stability import largest_eigenvalue, stable_steps

from .conftest import make_scenario


def dense_stiffness(model):
    """(A)_ij blocks: (1/rho) C_ij V e e^T, assembled from the model's bond list in float64."""
    n = model.n_points
    x = model.x0_host
    partner, count = model.bond_partner.numpy(), model.bond_count.numpy()
    A = np.zeros((3 * n, 3 * n))
    for i in range(n):
        for k in range(count[i]):
            j = partner[k, i]
            xi = x[j] - x[i]
            r0 = np.linalg.norm(xi)
            c = model.c0 * (1 - r0**2 * model.inv_delta2)
            kb = c / r0 * model.volume_m3 / model.density_kg_m3 * np.outer(xi, xi) / r0**2
            A[3 * i:3 * i + 3, 3 * i:3 * i + 3] += kb
            A[3 * i:3 * i + 3, 3 * j:3 * j + 3] -= kb
    free = np.repeat(~model.held_host, 3)
    return A[np.ix_(free, free)]


@pytest.mark.parametrize("fixed", [(), ("x-",)])
def test_lanczos_matches_dense_eigenvalue(device, fixed):
    cfg = make_scenario(body={"points": [6, 5, 4], "horizon_ratio": 2.0},
                        boundary={"fixed_faces": list(fixed), "fixed_layers": 1})
    model = build_model(cfg, device)
    exact = np.linalg.eigvalsh(dense_stiffness(model)).max()
    lam, change, its = largest_eigenvalue(model, 80)
    # Ritz values lie below the largest eigenvalue (up to rounding in finite-precision Lanczos)
    assert lam <= exact * (1 + 1e-6)
    assert lam == pytest.approx(exact, rel=1e-6)


def test_eq20_bound_is_conservative(device):
    model = build_model(make_scenario(body={"points": [8, 8, 3]}), device)
    steps = stable_steps(model)
    assert steps.eq20_s < steps.sharp_s
