"""One bond between two points, driven through the ideal elastic-plastic path of the paper's
Fig. 2: elastic, yield in compression at s - s_p = -s_Y, elastic unloading, no yield in
tension, irreversible failure at s_0 in tension and at s_c in compression."""


import numpy as np
import pytest

from warp_pd.kernels.bonds import eval_bond_forces
from .conftest import Sim, make_scenario


def two_points(device, rule="total_stretch", kernel="auto"):
    cfg = make_scenario(body={"points": [2, 1, 1], "spacing_m": 0.1, "horizon_ratio": 1.5},
                        material={"compressive_failure": rule},
                        numerics={"precision": "float64", "bond_evaluation": kernel})
    sim = Sim(cfg, device)
    assert sim.model.n_bonds == 2
    return sim


def bond_force(sim, s):
    """Stretch the bond to s by moving point 1 along it; return the force density on point 0
    along the bond divided by c(|xi|) V, i.e. the elastic stretch s - s_p the law applies."""
    cfg, model, state = sim.config, sim.model, sim.state
    u = np.zeros((2, 3))
    u[1, 0] = s * model.dx_m
    state.u.assign(u)
    eval_bond_forces(model, state, sim.solver.plan)
    c = model.c0 * (1 - model.dx_m**2 * model.inv_delta2)  # parabolic profile at |xi| = dx
    return state.acceleration()[0, 0] * cfg.material.density_kg_m3 / (c * model.volume_m3)


def test_elastic_plastic_path(device):
    sim = two_points(device)
    model, state = sim.model, sim.state
    sy = model.s_yield
    s0 = model.s0
    assert sy == pytest.approx(2.12e6 / (3 * (2 * 0.89e9 / 3)))  # Eq 11
    assert s0 == pytest.approx(3.07e6 / 0.89e9 / 4)  # Eq 10 with sigma_c, s_0 = |s_c|/4
    # (total stretch, expected s - s_p): elastic, yield and flow, unload, reload in tension
    path = [(-0.5 * sy, -0.5 * sy), (-sy, -sy), (-2.0 * sy, -sy), (-2.5 * sy, -sy),
            (-2.0 * sy, -0.5 * sy), (-1.5 * sy, 0.0), (0.0, 1.5 * sy), (0.9 * s0, 0.9 * s0 + 1.5 * sy)]
    for s, elastic in path:
        assert bond_force(sim, s) == pytest.approx(elastic, rel=1e-6, abs=1e-12), s
    assert state.plastic_stretch.numpy()[0, 0] == pytest.approx(-1.5 * sy, rel=1e-9)


def test_tensile_failure_exactly_at_s0(device):
    sim = two_points(device)
    model, state = sim.model, sim.state
    s0 = model.s0
    assert bond_force(sim, s0 * (1 - 1e-6)) > 0
    assert state.broken_total.numpy().sum() == 0
    assert bond_force(sim, s0 * (1 + 1e-6)) == 0.0
    assert state.broken_total.numpy().sum() == 2  # both directions
    assert bond_force(sim, 0.5 * s0) == 0.0  # irreversible
    assert bond_force(sim, -0.5 * model.s_yield) == 0.0


def test_compressive_failure_exactly_at_sc(device):
    sim = two_points(device)
    model, state = sim.model, sim.state
    sc = model.sc
    assert sc == pytest.approx(-3.07e6 / 0.89e9)  # s_c = -sigma_c / E
    assert bond_force(sim, sc * (1 - 1e-6)) == pytest.approx(-model.s_yield, rel=1e-6)
    assert bond_force(sim, sc * (1 + 1e-6)) == 0.0
    assert state.broken_count.numpy().tolist() == [1, 1]


@pytest.mark.parametrize("threshold", ["s0", "sc"])
def test_bond_at_rest_breaks_where_the_law_says_so(device, threshold):
    """The kernel skips a bond at s = 0 = s_p only where the law leaves it alone there. With a
    threshold moved to 0, s = 0 meets it (Eq 8: s >= s_0; s <= s_c), so the bond at rest breaks."""
    sim = two_points(device, kernel="directed")
    setattr(sim.model, threshold, 0.0)
    assert bond_force(sim, 0.0) == 0.0
    assert sim.state.broken_total.numpy().sum() == 2  # both directions


def test_bond_at_rest_keeps_its_plastic_stretch_force(device):
    """At rest (s = 0) a bond that has yielded still pushes back: f = c (s - s_p) V with s_p < 0."""
    sim = two_points(device, kernel="directed")
    sy = sim.model.s_yield
    assert bond_force(sim, -2.0 * sy) == pytest.approx(-sy, rel=1e-6)  # yields to s_p = -s_Y
    assert bond_force(sim, 0.0) == pytest.approx(sy, rel=1e-6)  # s - s_p = +s_Y at rest


def test_never_rule_keeps_compressed_bonds(device):
    sim = two_points(device, rule="never")
    model, state = sim.model, sim.state
    assert not model.breaks_in_compression and model.sc == pytest.approx(-3.07e6 / 0.89e9)
    assert bond_force(sim, 3.0 * -3.07e6 / 0.89e9) == pytest.approx(-model.s_yield, rel=1e-6)
    assert state.broken_total.numpy().sum() == 0
    # tension still breaks at s_0
    assert bond_force(sim, 2 * model.s0) == 0.0


def test_protected_point_keeps_its_bonds(device):
    import dataclasses

    import warp as wp

    sim = two_points(device)
    model, state = sim.model, sim.state
    sim.model = dataclasses.replace(model, unbreakable=wp.array(np.array([1, 0], dtype=np.uint8), dtype=wp.uint8,
                                                                device=device))
    assert bond_force(sim, 2 * model.s0) == pytest.approx(2 * model.s0, rel=1e-6)
    assert state.broken_total.numpy().sum() == 0


@pytest.mark.parametrize("kernel", ["pairs", "directed"])
def test_point_held_elastic_neither_yields_nor_breaks(device, kernel):
    import dataclasses

    import warp as wp

    from warp_pd.kernels.types import HELD_ELASTIC, UNBROKEN

    if kernel == "pairs" and device != "cpu":
        pytest.skip("the pair kernel is CPU-only")
    for mark, yields in ((UNBROKEN, True), (HELD_ELASTIC, False)):
        sim = two_points(device, kernel=kernel)
        model, state = sim.model, sim.state
        sim.model = dataclasses.replace(model, unbreakable=wp.array(np.array([0, mark], dtype=np.uint8),
                                                                    dtype=wp.uint8, device=device))
        sy, sc = model.s_yield, model.sc
        # f ~ s - s_p: held elastic, s_p stays 0 past the yield and past s_c; unbroken, it yields to -s_Y
        assert bond_force(sim, -3 * sy) == pytest.approx(-sy if yields else -3 * sy, rel=1e-6)
        assert bond_force(sim, 1.5 * sc) == pytest.approx(-sy if yields else 1.5 * sc, rel=1e-6)
        assert (state.plastic_stretch.numpy() == 0).all() != yields
        # then in tension past s_0: unbroken either way, with s_p = 1.5 s_c + s_Y left by the yield
        assert bond_force(sim, 2 * model.s0) == pytest.approx(2 * model.s0 - ((1.5 * sc + sy) if yields else 0),
                                                              rel=1e-6)
        assert state.broken_total.numpy().sum() == 0


def test_no_failure_zone_marks_points_by_kind(device):
    """Points within no_failure_depth_m of a cylinder's surface get its zone's mark; where an
    'unbroken' and an 'elastic' zone overlap, the stricter (elastic) one."""
    from warp_pd.kernels.types import HELD_ELASTIC, UNBROKEN
    from warp_pd.model import build_model

    pin = {"diameter_m": 0.1, "center_m": [0.25, 0.2, 0.45], "axis": [0.0, 1.0, 0.0], "no_failure_depth_m": 0.13}
    cfg = make_scenario(cylinders={"pin": {**pin, "no_failure_zone": "elastic"},
                                   "near": {**pin, "center_m": [0.35, 0.2, 0.45]}})
    model = build_model(cfg, device)
    mark = model.unbreakable.numpy()
    x = model.x0.numpy()
    # distance to each surface [m]; no lattice point lies within 0.01 m of a zone's edge
    d_pin = np.hypot(x[:, 0] - 0.25, x[:, 2] - 0.45) - 0.05
    d_near = np.hypot(x[:, 0] - 0.35, x[:, 2] - 0.45) - 0.05
    assert (mark[d_pin <= 0.13] == HELD_ELASTIC).all()
    assert (mark[(d_near <= 0.13) & (d_pin > 0.13)] == UNBROKEN).all()
    assert (mark[(d_near > 0.13) & (d_pin > 0.13)] == 0).all()
    assert 0 < (mark == UNBROKEN).sum() and 0 < (mark == 0).sum()
