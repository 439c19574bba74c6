"""The CPU's SIMD packet evaluation (kernels/packets.py) against the pair kernel it mirrors."""

import dataclasses

import numpy as np
import pytest
import warp as wp

from warp_pd.errors import ConfigError
from warp_pd.kernels.bonds import eval_bond_forces
from warp_pd.kernels.types import BROKEN_BELOW, HELD_ELASTIC, UNBROKEN
from warp_pd.model import build_model
from warp_pd.packet_plan import lattice_cells
from warp_pd.solver import Solver

from .conftest import make_scenario
from .roundoff import force_bound, stretch_bound

# The packets run along z, the longest side (19 points: rows of three packets, the last with five
# ghost lanes), which is not the axis that runs fastest in the point index (x, the fewest points);
# offsets along z spill into the next and previous packets.
BODY = {"points": [5, 6, 19]}


def _solver(evaluation: str, threads: int = 1, body=BODY, device="cpu"):
    cfg = make_scenario(body=body, numerics={"bond_evaluation": evaluation, "cpu_threads": threads})
    return Solver(build_model(cfg, device), cfg.numerics)


def _rough_state(solver, seed=3):
    """Displacements of a few critical stretches across a bond: some bonds break in tension,
    some yield in compression."""
    m = solver.model
    state = solver.new_state()
    rng = np.random.default_rng(seed)
    scale = 2.0 * max(m.s0, m.s_yield) * m.dx_m
    state.u.assign((rng.normal(size=(m.n_points, 3)) * scale).astype(np.float32))
    return state


def _evaluate(solver, state, marks=None):
    if marks is not None:
        solver.model = dataclasses.replace(solver.model, unbreakable=wp.array(marks, dtype=wp.uint8, device="cpu"))
    eval_bond_forces(solver.model, state, solver.plan)
    return (state.acc.numpy().copy(), state.plastic_stretch.numpy().copy(), state.broken_count.numpy().copy(),
            int(state.broken_total.numpy().sum()), int(state.damage_sum.numpy().sum()))


# A sheet three points thick (through x, the fastest in the index): two lattice steps share one
# index step j - i there, (2, 0, 0) and (-1, 1, 0), so the offsets must be told apart by step.
SHEET = {"points": [3, 4, 21]}


@pytest.mark.parametrize("zones, body", [(False, BODY), (True, BODY), (False, SHEET)])
def test_packets_give_the_pair_kernels_forces_breaks_and_yields(zones, body):
    marks = None
    if zones:  # a slab never breaks, another is held elastic (it neither breaks nor yields)
        with _solver("pairs", body=body) as solver:
            z = np.rint(solver.model.x0_host[:, 2] / solver.model.dx_m - 0.5)  # lattice layer along z
        marks = np.zeros(len(z), np.uint8)
        marks[z < 4] = UNBROKEN
        marks[z >= 15] = HELD_ELASTIC
    results = {}
    for evaluation in ("pairs", "packets"):
        with _solver(evaluation, body=body) as solver:
            results[evaluation] = _evaluate(solver, _rough_state(solver), marks)
    (a1, s1, b1, t1, d1), (a2, s2, b2, t2, d2) = results["pairs"], results["packets"]
    real = s1 != 0
    assert (s1 >= BROKEN_BELOW).sum() > 0 and ((s1 < BROKEN_BELOW) & real).sum() > 0  # both happened
    # The same bonds break and yield, to the plastic stretch's round-off: the packets take the
    # reference vector d dx per offset, the pair kernel x0_j - x0_i (tests/roundoff.py). The
    # forces also sum the terms in another order: float32 round-off, a few 1e-7 of the largest
    # (about 100 terms a point).
    assert np.array_equal(s1 >= BROKEN_BELOW, s2 >= BROKEN_BELOW)
    assert np.array_equal(b1, b2) and t1 == t2 and d1 == d2
    with _solver("pairs", body=body) as solver:
        model = solver.model
    intact = s1 < BROKEN_BELOW
    s = np.where(s1[intact] != 0, np.abs(s1[intact]) + model.s_yield, model.s_yield)  # |s| where it yields
    assert (np.abs(s2[intact] - s1[intact]) <= stretch_bound(model, s)).all()
    assert (np.abs(a2 - a1).max(axis=1) <= force_bound(model) + 2e-6 * np.abs(a1).max()).all()


def test_packets_give_the_same_bits_on_one_and_two_threads():
    runs = []
    for threads in (1, 2):
        with _solver("packets", threads) as solver:
            state = _rough_state(solver)
            for _ in range(5):
                solver.step(state, 1e-5)
            runs.append((state.u.numpy(), state.plastic_stretch.numpy(), state.broken_count.numpy()))
    for a, b in zip(*runs):
        assert np.array_equal(a, b)


def test_packets_follow_a_state_assigned_after_a_step():
    """The kernel's copy of the stretch (kernels/packets.py: PacketStretch) is gathered again
    after State.assign: a state that had stepped intact, then took a broken one's values,
    evaluates like the broken one."""
    with _solver("packets") as solver:
        broken = _rough_state(solver)
        for _ in range(3):
            solver.step(broken, 1e-5)
        assert broken.broken_count.numpy().sum() > 0
        other = solver.new_state()
        solver.step(other, 1e-5)  # its copy made, every bond intact
        other.assign(broken)
        results = [_evaluate(solver, s) for s in (broken, other)]
    for a, b in zip(*results):
        assert np.array_equal(a, b)


def test_packets_step_like_pairs():
    """Twenty steps of the whole solver: the same breaks, displacements to round-off."""
    runs = {}
    steps, dt = 20, 1e-5
    for evaluation in ("pairs", "packets"):
        with _solver(evaluation) as solver:
            state = _rough_state(solver)
            for _ in range(steps):
                solver.step(state, dt)
            runs[evaluation] = (state.u.numpy(), state.broken_count.numpy())
            da = force_bound(solver.model).max()
    (u1, b1), (u2, b2) = runs["pairs"], runs["packets"]
    assert np.array_equal(b1, b2)
    # The accelerations differ by |da| <= force_bound (the reference vectors, tests/roundoff.py),
    # which the steps sum: |du| <= n (n + 1) / 2 dt^2 max|da|; plus the sums' order, 1e-5 of |u|.
    assert np.abs(u2 - u1).max() <= steps * (steps + 1) / 2 * dt**2 * da + 1e-5 * np.abs(u1).max()


def test_lattice_cells_only_for_a_box_in_index_order():
    grid = np.stack(np.meshgrid(np.arange(4), np.arange(3), np.arange(2), indexing="ij"), -1)
    x0 = grid.transpose(2, 1, 0, 3).reshape(-1, 3) * 0.1  # x fastest: i = a + 4 (b + 3 c)
    assert lattice_cells(x0, 0.1) is not None
    assert lattice_cells(x0[:, ::-1], 0.1) is not None  # z fastest
    assert lattice_cells(x0[np.random.default_rng(0).permutation(len(x0))], 0.1) is None  # no lattice order
    assert lattice_cells(x0[1:], 0.1) is None  # not a full box


def test_packets_refuse_what_they_do_not_carry(device):
    if wp.get_device(device).is_cuda:
        with pytest.raises(ConfigError, match="CPU only"):
            _solver("packets", device=device)
        return
    cfg = make_scenario(body=BODY, numerics={"bond_evaluation": "packets"},
                        material={"yield_strength_Pa": None})
    with pytest.raises(ConfigError, match="yields and breaks"):
        Solver(build_model(cfg, device), cfg.numerics)


def test_auto_takes_packets_where_they_apply(device):
    """'auto' on the CPU: packets for the MP + damage law on a box, pairs for a law they do not carry."""
    if wp.get_device(device).is_cuda:
        pytest.skip("the CUDA bond forces are directed; packets are the CPU's")
    for material, packets in (({}, True), ({"yield_strength_Pa": None}, False)):
        cfg = make_scenario(body=BODY, material=material)
        with Solver(build_model(cfg, device), cfg.numerics) as solver:
            assert (solver.plan.packet_plan is not None) == packets
            assert (solver.plan.pair_plan is not None) == (not packets)
