"""Surface correction (body.surface_correction) and the fracture-energy critical stretch."""

import math

import numpy as np
import pytest
import warp as wp

from warp_pd.kernels.energy import strain_energy_density
from warp_pd.model import BOND_TOLERANCE, build_model
from warp_pd.surface import bulk_offsets

from .conftest import DEVICES, make_scenario

ELASTIC = {"yield_strength_Pa": None, "compressive_strength_Pa": None}


def block(points, correction, device="cpu", **body):
    cfg = make_scenario(material=ELASTIC, body={"points": points, "surface_correction": correction, **body},
                        numerics={"precision": "float64"})
    return build_model(cfg, device)


def slots(model):
    """(point, partner, factor) of every bond slot in use (point-major on the CPU)."""
    count = model.bond_count.numpy()
    valid = np.arange(model.max_bonds)[None, :] < count[:, None]
    rows = np.repeat(np.arange(model.n_points), count)
    partner = model.bond_partner.numpy().T[valid]
    factor = model.bond_factor.numpy().T[valid]
    return rows, partner, factor


def test_volume_factors_are_the_family_volume_ratio():
    # f_ij = 2 N_bulk / (N_i + N_j): 1 between bulk points, 2 N_bulk / (N_corner + N_j) at a corner.
    model = block([9, 9, 9], "volume")
    count = model.bond_count.numpy()
    bulk = len(bulk_offsets(3.0, BOND_TOLERANCE))
    assert count.max() == bulk
    i, j, f = slots(model)
    assert np.array_equal(f, 2.0 * bulk / (count[i] + count[j]))
    inner = (count[i] == bulk) & (count[j] == bulk)
    assert inner.any() and (f[inner] == 1.0).all()
    corner = int(np.argmin(count))
    # A corner keeps its octant of a bulk family (with the octant's faces: under 1/4 of it), so
    # f > 2 / (1/4 + 1) = 1.6 on each of its bonds.
    assert count[corner] < bulk / 4 and (f[i == corner] > 1.6).all()


def test_energy_correction_leaves_the_bulk_alone():
    # A point whose partners all have full families keeps f = 1 on every bond (to rounding: the
    # bulk reference is the same lattice sum in another order), so its forces are unchanged.
    model = block([13, 13, 13], "energy")
    plain = block([13, 13, 13], "none")
    count = model.bond_count.numpy()
    i, j, f = slots(model)
    full = count == count.max()
    deep = np.array([full[j[i == p]].all() for p in range(model.n_points)]) & full
    assert deep.any()
    assert np.abs(f[deep[i]] - 1.0).max() < 1e-12
    assert plain.bond_factor is None


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_energy_correction_gives_a_small_block_the_bulk_energy(axis):
    # Under a uniform stretch e along an axis, every point of an unbounded lattice stores the bulk
    # point's W. A 9^3 block is mostly surface: uncorrected it stores 28% less on average. The
    # energy method sets each point's own axis energies to the bulk's and averages the two ends'
    # factors per bond, which moves part of a surface point's deficit onto its deeper partners;
    # over the block the average is within 3% (measured 1.4%), ten times closer than without.
    def mean_ratio(correction):
        model = block([9, 9, 9], correction)
        x = model.x0_host
        center = int(np.argmin(np.linalg.norm(x - x.mean(0), axis=1)))
        u = np.zeros_like(x)
        u[:, axis] = 1e-5 * (x[:, axis] - x[center, axis])
        from warp_pd.solver import Solver

        state = Solver(model).new_state()
        state.u.assign(u)
        w = wp.zeros(model.n_points, dtype=wp.float64, device="cpu")
        strain_energy_density(model, state, w)
        density = w.numpy().copy()
        return density.mean() / density[center]

    plain, energy = mean_ratio("none"), mean_ratio("energy")
    assert plain < 0.75
    assert abs(energy - 1.0) < 0.03 and abs(energy - 1.0) < 0.1 * abs(plain - 1.0)


def test_corrections_stiffen_the_stable_step():
    # The factors (> 1 near surfaces) enter the sharp stable step: a corrected body's limit is
    # below the uncorrected one's.
    from warp_pd.stability import stable_steps

    limits = {c: stable_steps(block([7, 6, 5], c)).sharp_s for c in ("none", "volume", "energy")}
    assert limits["volume"] < limits["none"] and limits["energy"] < limits["none"]


@pytest.mark.skipif(len(DEVICES) < 2, reason="needs a CUDA device")
@pytest.mark.parametrize("correction", ["volume", "energy"])
def test_factors_are_the_same_on_cpu_and_cuda(correction):
    # Computed on each device from the same lattice in float64 (the memory orders differ: compare
    # per bond).
    cpu = block([8, 7, 6], correction, "cpu")
    cuda = block([8, 7, 6], correction, DEVICES[1])
    width = cuda.max_bonds
    bond_major = cuda.bond_factor.numpy().T  # (n, max_bonds), as the CPU's
    _, _, f_cpu = slots(cpu)
    count = cuda.bond_count.numpy()
    f_cuda = bond_major[np.arange(width)[None, :] < count[:, None]]
    assert np.allclose(f_cuda, f_cpu, rtol=1e-12, atol=0.0)


@pytest.mark.parametrize("profile,kappa", [("constant", 9.0 / 5.0), ("parabolic", 54.0 / 35.0)])
def test_fracture_energy_critical_stretch(profile, kappa):
    # s_0 = sqrt(G_0 / (kappa K delta)) (Silling & Askari 2005; kappa = 9/5 for the constant
    # micromodulus, 54/35 for the parabolic one), s_c = -strength_ratio s_0.
    cfg = make_scenario(material={"failure_criterion": "fracture_energy", "fracture_energy_J_m2": 12.0},
                        body={"micromodulus": profile})
    K, delta = cfg.material.bulk_modulus_Pa, cfg.body.horizon_ratio * cfg.body.dx
    s0, sc = cfg.critical_stretch()
    assert s0 == pytest.approx(math.sqrt(12.0 / (kappa * K * delta)), rel=1e-14)
    assert sc == pytest.approx(-4.0 * s0, rel=1e-14)
    # ... and the same s_0 whatever the spacing at a fixed horizon
    finer = make_scenario(material={"failure_criterion": "fracture_energy", "fracture_energy_J_m2": 12.0},
                          body={"micromodulus": profile, "points": [12, 10, 8], "spacing_m": 0.05,
                                "horizon_ratio": 6.0})
    assert finer.critical_stretch()[0] == pytest.approx(s0, rel=1e-14)


@pytest.mark.parametrize("m,tolerance", [(3.0, 0.10), (4.0, 0.02), (6.0, 0.02)])
def test_lattice_breaks_at_the_fracture_energy(m, tolerance):
    # The work to break every bond across a plane, per unit area, on the lattice:
    # G = sum over offsets k with k_z > 0 of k_z (1/2) c(|xi|) s_0^2 |xi| dx^4 (k_z columns of
    # bonds cross the plane per dx^2 of it). It equals G_0 up to the lattice's quadrature of the
    # integral behind s_0, which shrinks with m (parabolic profile: 9% at m = 3, 1% at m = 4, 6).
    cfg = make_scenario(material={"failure_criterion": "fracture_energy", "fracture_energy_J_m2": 12.0},
                        body={"horizon_ratio": m, "points": [2, 2, 2]})
    model = build_model(cfg, "cpu")
    dx = model.dx_m
    k = bulk_offsets(m, BOND_TOLERANCE)
    r = np.linalg.norm(k, axis=1) * dx
    c = model.c0 * (1.0 - r**2 / model.horizon_m**2)
    up = k[:, 2] > 0
    G = np.sum(k[up, 2] * 0.5 * c[up] * model.s0**2 * r[up] * dx**4)
    assert G == pytest.approx(12.0, rel=tolerance)


def test_fracture_energy_is_asked_for_by_name():
    from warp_pd.errors import ConfigError

    # Given but not asked for (a study's 'strength' rung): the strengths set s_0.
    assert make_scenario(material={"fracture_energy_J_m2": 12.0}).critical_stretch() == make_scenario().critical_stretch()
    with pytest.raises(ConfigError, match="fracture_energy_J_m2"):
        make_scenario(material={"failure_criterion": "fracture_energy"})
    # The strengths stay for the yield; s_0 no longer depends on them.
    a = make_scenario(material={"failure_criterion": "fracture_energy", "fracture_energy_J_m2": 12.0})
    b = make_scenario(material={"failure_criterion": "fracture_energy", "fracture_energy_J_m2": 12.0,
                                "compressive_strength_Pa": 9.0e6})
    assert a.critical_stretch() == b.critical_stretch()
