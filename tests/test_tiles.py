"""Bond forces through tiles in shared memory (kernels/tiles.py, each bond once) against the
directed kernel with the stencil's reference table: the same stretches from either end, so the
same breaks and plastic stretches to the bit, and forces equal up to the order of the sums."""

import numpy as np
import pytest

from warp_pd.kernels import bonds
from warp_pd.kernels.bonds import eval_bond_forces
from warp_pd.kernels.tiles import eval_tile_forces, plan_tiles, tile_shape_for
from .conftest import Sim, make_scenario
from .roundoff import unit_roundoff
from .test_stencil import _crack_and_squeeze


def _evaluated(device, points, tiled):
    cfg = make_scenario(body={"points": points},
                        numerics={"bond_layout": "stencil", "bond_evaluation": "directed", "bond_lanes": 1})
    sim = Sim(cfg, device)
    sim.state.u.assign(_crack_and_squeeze(sim.model.x0_host))
    if tiled:
        plan = plan_tiles(sim.model.stencil, sim.model.scalar, device)
        eval_tile_forces(sim.model, sim.state, plan)
    else:
        eval_bond_forces(sim.model, sim.state, sim.solver.plan)
    s = sim.state
    return sim, (s.acceleration().copy(), s.broken_count.numpy().copy(), int(s.broken_total.numpy().sum()),
                 s.damage_total(), s.plastic_stretch.numpy().copy())


# a block cut into tiles along the slow axis only; along every axis; a plate three points thick
@pytest.mark.parametrize("points", [[11, 7, 5], [9, 10, 13], [30, 30, 3]])
def test_tiles_give_the_directed_breaks_yields_and_forces(device, points, monkeypatch):
    monkeypatch.setattr(bonds, "takes_reference_table", lambda model: model.stencil is not None)
    _, (acc_d, broken_d, total_d, damage_d, sp_d) = _evaluated(device, points, False)
    sim, (acc_t, broken_t, total_t, damage_t, sp_t) = _evaluated(device, points, True)
    assert broken_d.sum() > 0 and ((sp_d != 0) & (sp_d < 1e30)).any()  # the field breaks and yields bonds
    assert np.array_equal(broken_d, broken_t) and total_d == total_t and damage_d == damage_t
    assert np.array_equal(sp_d, sp_t)
    # Each bond's force is the same bits from either end; only the order of a point's sum of its
    # n bond forces differs, which moves it by at most 2 (n - 1) u sum |f_b| per component (two
    # recursive summations), |f_b| <= c0 V s_lim / rho (tests/roundoff.py: s_lim), plus one
    # rounding of the quotient by the density each: per point 2 n^2 u F sqrt(3) bounds the norm.
    m = sim.model
    n = m.bond_count.numpy().astype(np.float64)
    s_lim = max(abs(v) for v in (m.s0, m.sc, m.s_yield) if abs(v) < 1e29)
    bound = 2 * n * n * unit_roundoff(m) * m.c0 * m.volume_m3 * s_lim / m.density_kg_m3 * np.sqrt(3.0) \
        + 2 * unit_roundoff(m) * np.linalg.norm(acc_d, axis=1)
    assert (np.linalg.norm(acc_d - acc_t, axis=1) <= bound).all()


def test_tiles_refuse_a_reach_they_cannot_gather():
    # a tile thinner than the reach along an axis cut into several tiles would put a partner sum
    # two tiles away, where the gather does not look
    assert tile_shape_for((40, 40, 40), 3) is not None
    assert tile_shape_for((40, 40, 40), 9) is None
    assert tile_shape_for((2, 40, 40), 3).halo == (0, 1, 1)  # an axis spanned whole needs no halo
