"""The damage index (Eq 9): phi_i = 1 - (intact bonds' volume) / (all bonds' volume), which on
a lattice of equal volumes is (broken bonds of i) / (bonds of i)."""

import numpy as np
import pytest

from warp_pd.kernels.bonds import eval_bond_forces
from .conftest import Sim, make_scenario
from .test_neighbors import brute_force_bonds


def test_damage_index_is_eq9(device):
    cfg = make_scenario(body={"points": [8, 5, 4]})
    sim = Sim(cfg, device, 1)
    model, state = sim.model, sim.state
    x = model.x0_host
    cut = 0.5 * (x[:, 0].min() + x[:, 0].max()) + 0.013  # a plane between lattice layers
    u = np.zeros_like(x)
    u[x[:, 0] > cut, 0] = 0.05  # opens every bond that crosses the plane far beyond s_0
    state.u.assign(u)
    eval_bond_forces(model, state, sim.solver.plan)
    bonds = brute_force_bonds(x, model.horizon_m)
    crossing = np.array([sum((x[j, 0] > cut) != (x[i, 0] > cut) for j in b) for i, b in enumerate(bonds)])
    total = np.array([len(b) for b in bonds])
    assert state.broken_count.numpy().tolist() == crossing.tolist()
    phi = crossing / total
    assert state.broken_total.numpy().sum() == crossing.sum()
    # fixed point: each broken bond adds round(2^32 / count) quanta, within 1/2 of 2^32 / count,
    # so a point's damage index is within (broken bonds) / 2^33 of Eq 9's
    assert state.damage_total() / model.n_points == pytest.approx(phi.mean(), rel=1e-12, abs=crossing.mean() / 2**33)
    assert phi.max() > 0.3 and phi.min() == 0.0


@pytest.mark.parametrize("evaluation", ["pairs", "directed"])
def test_cpu_partitions_give_identical_results(evaluation):
    # The bond forces split over CPU threads give the same bits as one launch.
    results = []
    for threads in (1, 3):
        cfg = make_scenario(body={"points": [20, 12, 10]}, numerics={"cpu_threads": threads,
                                                                      "bond_evaluation": evaluation})
        sim = Sim(cfg, "cpu")
        model, state, plan = sim.model, sim.state, sim.solver.plan
        assert plan.cpu_threads == threads and (plan.pair_plan is not None) == (evaluation == "pairs")
        x = model.x0_host
        u = np.zeros_like(x)
        u[x[:, 0] > x[:, 0].mean(), 0] = 0.05
        u += 1e-4 * np.sin(7.0 * x)  # and a smooth field, so every bond carries a force
        state.u.assign(u)
        eval_bond_forces(model, state, sim.solver.plan)
        results.append((state.acceleration().copy(), state.broken_count.numpy().copy(),
                        state.broken_total.numpy().sum(), state.damage_total()))
    a, b = results
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2] == b[2]
    assert a[3] == pytest.approx(b[3], rel=1e-14)  # the same terms, summed per partition


def test_bond_lanes_give_the_same_forces(device):
    # Lanes share each point's bonds; every bond is still evaluated once with the same
    # arithmetic, so the break and yield decisions are identical and only the order of the force
    # sum changes: |a_lanes - a_one| <= n_bonds * eps32 * max|a| (a bound on reordering a sum
    # of <= 125 terms in float32, eps32 = 6e-8), here taken as 1e-5 max|a|.
    results = []
    for lanes in (1, 4, 32):
        # the directed kernel at every lane count (one lane on the CPU would take the packets)
        cfg = make_scenario(body={"points": [14, 10, 8]}, numerics={"bond_lanes": lanes, "bond_evaluation": "directed"})
        sim = Sim(cfg, device)
        model, state = sim.model, sim.state
        assert sim.solver.plan.lanes == lanes
        x = model.x0_host
        u = np.zeros_like(x)
        u[x[:, 0] > x[:, 0].mean(), 0] = 0.05  # a crack plane
        u += 2e-3 * np.sin(7.0 * x)  # beyond yield in compression in places
        state.u.assign(u)
        eval_bond_forces(model, state, sim.solver.plan)
        alive = state.intact()
        results.append((state.acceleration(), state.broken_count.numpy().copy(), alive.sum(),
                        state.plastic_stretch.numpy().copy() if state.plastic_stretch is not None else None))
    ref = results[0]
    assert ref[1].sum() > 0 and ref[0].any()
    for acc, broken, alive, sp in results[1:]:
        assert np.abs(acc - ref[0]).max() <= 1e-5 * np.abs(ref[0]).max()
        assert np.array_equal(broken, ref[1]) and alive == ref[2]
        if sp is not None:
            assert np.array_equal(sp, ref[3])


def test_broken_marks_match_the_counts(device):
    # A yielding, breaking material marks its broken bonds in the plastic stretch, an elastic
    # brittle one in a flag array; either way the marked slots are the counted ones, bond by
    # bond the same set (a slot's mark depends on its stretch only, not on the law's storage).
    marks = []
    for material in ({}, {"yield_strength_Pa": None}):
        cfg = make_scenario(material=material, body={"points": [10, 8, 6]})
        sim = Sim(cfg, device, 1)
        model, state = sim.model, sim.state
        assert (state.bond_alive is None) == model.broken_in_stretch == ("yield_strength_Pa" not in material)
        x = model.x0_host
        u = np.zeros_like(x)
        u[x[:, 0] > x[:, 0].mean(), 0] = 0.05
        state.u.assign(u)
        eval_bond_forces(model, state, sim.solver.plan)
        intact = state.intact()
        assert (~intact).sum() == state.broken_total.numpy().sum() == state.broken_count.numpy().sum() > 0
        marks.append(intact)
    assert np.array_equal(marks[0], marks[1])


def test_pairs_give_the_directed_forces():
    # Evaluating each bond once for both ends changes only the order of each point's force sum
    # (bound as in the lanes test, 1e-5 max|a|); the same bonds break and yield, slot by slot.
    results = []
    for evaluation in ("directed", "pairs"):
        cfg = make_scenario(body={"points": [16, 12, 10]}, numerics={"bond_evaluation": evaluation, "cpu_threads": 2})
        sim = Sim(cfg, "cpu", 1)
        model, state = sim.model, sim.state
        x = model.x0_host
        u = np.zeros_like(x)
        u[x[:, 0] > x[:, 0].mean(), 0] = 0.05
        u += 2e-3 * np.sin(7.0 * x)
        state.u.assign(u)
        eval_bond_forces(model, state, sim.solver.plan)
        results.append((state.acceleration(), state.broken_count.numpy().copy(), state.plastic_stretch.numpy().copy(),
                        state.broken_total.numpy().sum(), state.damage_total()))
    (a, broken, sp, total, dsum), (a2, broken2, sp2, total2, dsum2) = results
    assert broken.sum() > 0 and (sp[sp < 1e29] != 0).any()
    assert np.abs(a2 - a).max() <= 1e-5 * np.abs(a).max()
    assert np.array_equal(broken, broken2) and np.array_equal(sp, sp2) and total == total2
    assert dsum2 == pytest.approx(dsum, rel=1e-12)
