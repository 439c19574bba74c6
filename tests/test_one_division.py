"""The directed kernel's stretch and 1/r from one reciprocal (CUDA's default, kernels/bonds.py:
divides_once; with the stencil's table, the stretch and r from the hardware's estimates of a
reciprocal and a reciprocal square root), built here on every device: within a few ulp of the two
exactly rounded divisions, and the same law at the extremes."""

import numpy as np
import pytest

import warp_pd.kernels.bonds as bonds
from warp_pd.kernels.bonds import eval_bond_forces

from .strained_block import strained_block_accelerations
from .conftest import Sim, make_scenario
from .test_bond_law import two_points


def accelerations(device, precision, one_division, layout, references, monkeypatch):
    # `references`: the stencil's xi and |xi| from its table (CUDA's default), else from the
    # positions (the CPU's).
    monkeypatch.setattr(bonds, "divides_once", lambda model: one_division)
    monkeypatch.setattr(bonds, "takes_reference_table", lambda model: references and model.stencil is not None)
    return strained_block_accelerations(device, {"precision": precision, "bond_evaluation": "directed",
                                                 "bond_layout": layout})


@pytest.mark.parametrize("layout, references", [("explicit", False), ("stencil", False), ("stencil", True)])
def test_one_division_moves_the_forces_by_round_off_only(device, layout, references, monkeypatch):
    def block(precision, one_division):
        return accelerations(device, precision, one_division, layout, references, monkeypatch)

    exact, two, one = block("float64", False), block("float32", False), block("float32", True)
    rms = lambda a, b: float(np.sqrt(np.mean((a - b) ** 2)))  # noqa: E731
    assert not np.array_equal(one, two)  # the other arithmetic did run
    # s = numerator (r w) with w = 1/(denominator r) adds about 3 eps (two more roundings,
    # eps = 2^-24) to s, and 1/r = denominator w about 2 eps to the force's direction; with the
    # table (CUDA), s = numerator rcp(denominator) adds about 2 eps (rcp's 1 ulp), and r and 1/r
    # from rsqrt's estimate of r^2 = r0^2 + numerator about 2^-22.9 each.
    if not references:
        # Here float32's error in s = (r - r0)/r0 is the cancellation in r - r0, about
        # 2 eps r0/|r - r0| = 2e4 eps relative at |s| = 1e-4: the two forms differ by ~1e-4 of
        # what either differs from float64.
        assert rms(one, two) <= 0.05 * rms(two, exact)
        assert rms(one, exact) <= 1.05 * rms(two, exact)
    else:
        # Without cancellation (s = eta . (xi + y) / (r0 (r + r0))), each bond's force is good to
        # a few eps and a point's float32 sum of ~100 of them to ~10 eps of a term: a few eps
        # more per bond, independent of those, raise the error's RMS by well under a quarter.
        assert rms(one, exact) <= 1.25 * rms(two, exact)


@pytest.mark.parametrize("one_division", [False, True])
def test_a_bond_pressed_to_zero_length_breaks_in_compression(device, one_division, monkeypatch):
    # r = 0 exactly: s = (0 - r0)/r0 = -1, below s_c (Eq 8), and a bond of no length has no
    # direction to push along, so it adds nothing.
    monkeypatch.setattr(bonds, "divides_once", lambda model: one_division)
    sim = two_points(device, kernel="directed")
    model, state = sim.model, sim.state
    u = np.zeros((2, 3))
    u[1, 0] = -model.dx_m
    state.u.assign(u)
    eval_bond_forces(model, state, sim.solver.plan)
    assert state.broken_total.numpy().sum() == 2
    assert np.all(state.acceleration() == 0.0)


def test_a_stencil_bond_pressed_to_zero_length_breaks_in_compression(device, monkeypatch):
    # float32 with the table (CUDA's own arithmetic, built here on every device): at r = 0 the
    # stretch eta . (xi + y) / (r0 (r + r0)) = -r0^2 / r0^2 = -1 to round-off, below s_c, and the
    # bond adds nothing: broken, its force is not added (r from r0^2 + numerator, a few ulp of r0^2,
    # may be 0 or about 2.4e-4 r0).
    monkeypatch.setattr(bonds, "divides_once", lambda model: True)
    monkeypatch.setattr(bonds, "takes_reference_table", lambda model: model.stencil is not None)
    cfg = make_scenario(body={"points": [2, 1, 1], "spacing_m": 0.1, "horizon_ratio": 1.5},
                        numerics={"precision": "float32", "bond_evaluation": "directed", "bond_layout": "stencil"})
    sim = Sim(cfg, device)
    model, state = sim.model, sim.state
    assert model.bond_layout == "stencil" and model.n_bonds == 2
    u = np.zeros((2, 3), dtype=np.float32)
    u[1, 0] = -model.dx_m
    state.u.assign(u)
    eval_bond_forces(model, state, sim.solver.plan)
    assert state.broken_total.numpy().sum() == 2
    assert np.all(state.acceleration() == 0.0)
