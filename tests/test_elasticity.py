"""A bulk point of an elastic lattice against classical elasticity (nu = 1/4, K = 2E/3).

Continuum references: under an isotropic stretch s every bond stretches by s exactly and
W = (9/2) K s^2; under u_x = alpha x^2 the Navier equation gives
rho a_x = (lambda + 2 mu) d2u_x/dx2 = 2.4 E alpha (lambda = mu = 0.4 E).
The lattice replaces the horizon integral by a sum over points, so at horizon ratio m the
engine must give the continuum value times that sum's quadrature ratio Q(m), computed here
independently, and Q(m) must approach 1 as m grows.
"""

import math

import numpy as np
import pytest
import warp as wp

from warp_pd.kernels.bonds import eval_bond_forces
from warp_pd.kernels.energy import strain_energy_density
from .conftest import Sim, make_scenario

E = 0.89e9


def lattice_offsets(m):
    r = np.arange(-math.floor(m), math.floor(m) + 1)
    n = np.stack(np.meshgrid(r, r, r, indexing="ij"), -1).reshape(-1, 3).astype(float)
    q = np.linalg.norm(n, axis=1)
    keep = (q > 0) & (q <= m * (1 + 1e-9))
    return n[keep], q[keep]


def profile(q, m, name):
    return np.ones_like(q) if name == "constant" else 1.0 - (q / m) ** 2


def energy_quadrature_ratio(m, name):
    """sum_j w(|n|) |n| over lattice offsets / integral of w(r) r 4 pi r^2 dr (dx = 1)."""
    _, q = lattice_offsets(m)
    integral = math.pi * m**4 if name == "constant" else math.pi * m**4 / 3.0
    return (profile(q, m, name) * q).sum() / integral


def force_quadrature_ratio(m, name):
    """sum_j w(|n|) n_x^4/|n|^3 / integral of w(r) r cos^4 dV (dx = 1)."""
    n, q = lattice_offsets(m)
    radial = m**4 / 4.0 if name == "constant" else m**4 / 4.0 - m**4 / 6.0
    return (profile(q, m, name) * n[:, 0] ** 4 / q**3).sum() / (radial * 4.0 * math.pi / 5.0)


def elastic_block(m, name, device):
    side = 2 * math.floor(m) + 1
    cfg = make_scenario(material={"yield_strength_Pa": None, "compressive_strength_Pa": None},
                        body={"points": [side] * 3, "horizon_ratio": float(m), "micromodulus": name},
                        numerics={"precision": "float64"})
    sim = Sim(cfg, device)
    model = sim.model
    center = int(np.argmin(np.linalg.norm(model.x0_host - model.x0_host.mean(0), axis=1)))
    return sim, center


@pytest.mark.parametrize("name", ["constant", "parabolic"])
def test_micromodulus_normalisation(device, name):
    sim, _ = elastic_block(3, name, device)
    cfg, model = sim.config, sim.model
    delta = 3 * cfg.body.dx
    expected = 18 * (2 * E / 3) / (math.pi * delta**4) if name == "constant" else 36 * E / (math.pi * delta**4)
    assert model.c0 == pytest.approx(expected, rel=1e-12)  # Eq 3 / Eq 4


@pytest.mark.parametrize("name", ["constant", "parabolic"])
@pytest.mark.parametrize("m", [3, 6])
def test_bulk_energy_density(device, name, m):
    sim, center = elastic_block(m, name, device)
    model, state = sim.model, sim.state
    s = 1e-4
    state.u.assign(s * (model.x0_host - model.x0_host[center]))
    w = wp.zeros(model.n_points, dtype=wp.float64, device=device)
    strain_energy_density(model, state, w)
    classical = 4.5 * (2 * E / 3) * s**2
    ratio = w.numpy()[center] / classical
    assert ratio == pytest.approx(energy_quadrature_ratio(m, name), rel=1e-8)
    # The quadrature error of the lattice sum: 12% (constant) / 4% (parabolic) at m = 3,
    # 3% / 0.1% at m = 6 (table in docs/results.md).
    assert abs(ratio - 1) < {3: 0.13, 6: 0.035}[m]


@pytest.mark.parametrize("name", ["constant", "parabolic"])
@pytest.mark.parametrize("m", [3, 6])
def test_bulk_force_quadratic_field(device, name, m):
    sim, center = elastic_block(m, name, device)
    cfg, model, state = sim.config, sim.model, sim.state
    alpha = 1e-6  # [1/m]: strains ~1e-6, so the geometric nonlinearity is ~1e-6 relative
    rel = model.x0_host - model.x0_host[center]
    u = np.zeros_like(rel)
    u[:, 0] = alpha * rel[:, 0] ** 2
    state.u.assign(u)
    eval_bond_forces(model, state, sim.solver.plan)
    force_density = cfg.material.density_kg_m3 * state.acceleration()[center]
    navier = 2.4 * E * alpha
    assert force_density[0] / navier == pytest.approx(force_quadrature_ratio(m, name), rel=1e-4)
    assert abs(force_density[1]) < 1e-6 * navier and abs(force_density[2]) < 1e-6 * navier
    assert abs(force_density[0] / navier - 1) < {3: 0.2, 6: 0.06}[m]
