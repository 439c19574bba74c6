"""A broken bond under material.broken_bond_compression = 'capped': it pushes when compressed,
with the force the intact bond would have, capped at the intact bond's largest compressive
force, and does nothing in tension."""

import math

import numpy as np
import pytest

from warp_pd.errors import ConfigError
from warp_pd.kernels.bonds import eval_bond_forces
from warp_pd.kernels.types import BROKEN_STRETCH
from warp_pd.model import build_model

from .conftest import Sim, make_scenario

EVALUATIONS = ["directed", "pairs"]  # pairs: the CPU's kernel


def two_points(device, evaluation, rule="capped", precision="float64"):
    cfg = make_scenario(body={"points": [2, 1, 1], "spacing_m": 0.1, "horizon_ratio": 1.5},
                        material={"broken_bond_compression": rule},
                        numerics={"precision": precision, "bond_evaluation": evaluation})
    assert build_model(cfg, device).n_bonds == 2  # one bond, seen from each end
    return cfg, device


def accel_of_broken_bond(cfg, device, stretch):
    """Acceleration of point 0 with its one bond broken and stretched by `stretch` along x."""
    sim = Sim(cfg, device)
    model, state = sim.model, sim.state
    state.plastic_stretch.fill_(BROKEN_STRETCH)
    u = np.zeros((2, 3))
    u[1, 0] = stretch * model.dx_m
    state.u.assign(u)
    eval_bond_forces(model, state, sim.solver.plan)
    assert state.broken_count.numpy().sum() == 0  # nothing new breaks
    return state.acceleration()


@pytest.mark.parametrize("evaluation", EVALUATIONS)
def test_capped_push_in_compression_none_in_tension(device, evaluation):
    if evaluation == "pairs" and device != "cpu":
        pytest.skip("pair evaluation runs on the CPU only")
    cfg, device = two_points(device, evaluation)
    model = build_model(cfg, device)
    s_y = cfg.material.yield_stretch
    assert model.s_cap == pytest.approx(s_y)  # s_Y < |s_c| for Table 1's ice
    # Reference: f_0 = c(|xi|) e V / rho along -x, e = max(min(s, 0), -s_cap), c parabolic (Eq 4).
    c = model.c0 * (1.0 - model.dx_m**2 * model.inv_delta2)
    unit = c * model.volume_m3 / model.density_kg_m3
    for s in (-0.5 * s_y, -3.0 * s_y, -0.3):
        a = accel_of_broken_bond(cfg, device, s)
        e = max(min(s, 0.0), -s_y)
        assert a[0, 0] == pytest.approx(unit * e, rel=1e-9)  # point 0 pushed towards -x
        assert a[1, 0] == pytest.approx(-unit * e, rel=1e-9)  # and point 1 the other way
        assert np.abs(a[:, 1:]).max() == 0.0
    for s in (0.5 * s_y, 10 * s_y, 0.5):
        assert np.abs(accel_of_broken_bond(cfg, device, s)).max() == 0.0


def test_rule_none_leaves_broken_bonds_silent(device):
    cfg, device = two_points(device, "directed", rule="none")
    assert np.abs(accel_of_broken_bond(cfg, device, -0.5 * cfg.material.yield_stretch)).max() == 0.0


def test_capped_cap_without_yield_is_the_compressive_critical_stretch(device):
    cfg = make_scenario(material={"yield_strength_Pa": None, "broken_bond_compression": "capped"})
    model = build_model(cfg, device)
    assert math.isinf(model.s_yield) and model.s_cap == pytest.approx(-model.sc)


def test_capped_needs_a_cap():
    with pytest.raises(ConfigError, match="broken_bond_compression"):
        make_scenario(material={"yield_strength_Pa": None, "compressive_failure": "never",
                                "broken_bond_compression": "capped"})


def test_capped_is_bit_identical_across_cpu_threads():
    # The pair kernel in bands on 1 and 3 threads: each entry is written in a fixed order.
    results = []
    for threads in (1, 3):
        cfg = make_scenario(body={"points": [20, 12, 10]}, material={"broken_bond_compression": "capped"},
                            numerics={"cpu_threads": threads})
        sim = Sim(cfg, "cpu")
        model, state = sim.model, sim.state
        x = model.x0_host
        u = np.zeros_like(x)
        u[x[:, 0] > x[:, 0].mean(), 0] = -0.05  # a crushed plane: bonds across it break in compression
        u += 2e-3 * np.sin(7.0 * x)
        state.u.assign(u)
        for _ in range(2):  # the second evaluation sees the broken bonds push
            eval_bond_forces(model, state, sim.solver.plan)
        results.append((state.acceleration().copy(), state.broken_count.numpy().copy()))
    assert results[0][1].sum() > 0
    assert np.array_equal(results[0][0], results[1][0]) and np.array_equal(results[0][1], results[1][1])
