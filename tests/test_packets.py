"""The CPU's SIMD packet evaluation (kernels/packets.py) against the pair kernel it mirrors."""

import dataclasses

import numpy as np
import pytest
import warp as wp

from warp_pd.errors import ConfigError
from warp_pd.kernels.bonds import eval_bond_forces
from warp_pd.kernels.packets import lanes_of
from warp_pd.kernels.types import BROKEN_BELOW, HELD_ELASTIC, UNBROKEN
from warp_pd.model import build_model
from warp_pd.packet_plan import lattice_cells, plan_packets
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


# Long along the slowest index axis (z): rows of one packet along x, twelve chunks of packets,
# so that chunks of both parities run at once and bonds break across the chunks' edges.
LONG = {"points": [8, 5, 40]}

# A sheet three points thick (through x, the fastest in the index): two lattice steps share one
# index step j - i there, (2, 0, 0) and (-1, 1, 0), so the offsets must be told apart by step.
SHEET = {"points": [3, 4, 21]}


def _exact_stretches(model, u):
    """Each slot's stretch in float64 from the float32 state, (max_bonds, n); 0 in unused slots."""
    partner = model.bond_partner.numpy()
    used = np.arange(partner.shape[0])[:, None] < model.bond_count.numpy()[None, :]
    x0, u = model.x0_host.astype(np.float64), u.astype(np.float64)
    j = np.where(used, partner, 0)
    xi = x0[j] - x0[None, :]
    r0 = np.linalg.norm(xi, axis=-1)
    r = np.linalg.norm(xi + u[j] - u[None, :], axis=-1)
    return np.where(used, r / np.where(used, r0, 1.0) - 1.0, 0.0)


@pytest.mark.parametrize("zones, body", [(False, BODY), (True, BODY), (False, SHEET), (False, LONG)])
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
            state = _rough_state(solver)
            u = state.u.numpy().copy()
            results[evaluation] = _evaluate(solver, state, marks)
    (a1, s1, b1, t1, d1), (a2, s2, b2, t2, d2) = results["pairs"], results["packets"]
    real = s1 != 0
    assert (s1 >= BROKEN_BELOW).sum() > 0 and ((s1 < BROKEN_BELOW) & real).sum() > 0  # both happened
    with _solver("pairs", body=body) as solver:
        model = solver.model
    # The same bonds break and yield, to the plastic stretch's round-off: the packets take the
    # reference vector d dx per offset, the pair kernel x0_j - x0_i (tests/roundoff.py). A bond
    # may break in one and not the other only where its stretch is within twice that round-off
    # of a critical stretch (s0, or sc where compression breaks); the forces are then compared
    # at the points such a bond does not touch, the counts of broken bonds by what it moves.
    exact = _exact_stretches(model, u)
    margin = 2 * stretch_bound(model, exact)
    near = np.abs(exact - model.s0) <= margin
    if model.breaks_in_compression:
        near |= np.abs(exact - model.sc) <= margin
    broke1, broke2 = s1 >= BROKEN_BELOW, s2 >= BROKEN_BELOW
    flipped = broke1 != broke2
    assert not (flipped & ~near).any()
    moved = (broke2.astype(int) - broke1).sum(axis=0)  # per point: slots broken in one, not the other
    assert np.array_equal(b2 - b1, moved) and t2 - t1 == moved.sum()
    if not flipped.any():
        assert d1 == d2
    touched = np.zeros(model.n_points, bool)
    touched[np.nonzero(flipped)[1]] = True
    touched[model.bond_partner.numpy()[flipped]] = True
    intact = ~broke1 & ~broke2
    s = np.where(s1[intact] != 0, np.abs(s1[intact]) + model.s_yield, model.s_yield)  # |s| where it yields
    assert (np.abs(s2[intact] - s1[intact]) <= stretch_bound(model, s)).all()
    # The forces also sum the terms in another order: float32 round-off, a few 1e-7 of the
    # largest (about 100 terms a point).
    bound = force_bound(model) + 2e-6 * np.abs(a1).max()
    assert (np.abs(a2 - a1).max(axis=1) <= bound)[~touched].all() and touched.mean() < 0.01


@pytest.mark.parametrize("body", [BODY, LONG])
def test_packets_give_the_same_bits_on_one_two_and_three_threads(body):
    runs = []
    for threads in (1, 2, 3):
        with _solver("packets", threads, body=body) as solver:
            state = _rough_state(solver)
            for _ in range(5):
                solver.step(state, 1e-5)
            runs.append((state.u.numpy(), state.plastic_stretch.numpy(), state.broken_count.numpy()))
    assert runs[0][2].sum() > 0  # bonds broke
    for other in runs[1:]:
        for a, b in zip(runs[0], other):
            assert np.array_equal(a, b)


@pytest.mark.parametrize("body", [BODY, LONG, SHEET, {"points": [22, 22, 22]}])
def test_chunks_of_one_parity_never_write_one_entry(body):
    """A packet p writes partner halves into p .. p + max(delta) + 1 (kernels/packets.py): chunk c
    into [c B, (c + 1) B + max(delta)], which misses chunk c + 2's [(c + 2) B, ...) iff the chunk
    size B > max(delta). The chunks cover every real packet once, launch t walks whole chunks
    t, t + launches, ... in order, and the layout is the same on any number of threads."""
    with _solver("packets", body=body) as solver:
        model = solver.model
    layouts = set()
    for threads in (1, 2, 3, 4):
        pk = plan_packets(model, threads)
        real = pk.u.shape[1] - 2 * pk.halo
        assert pk.chunk_size > int(pk.delta.numpy().max()) or pk.n_chunks == 1
        assert pk.n_chunks * pk.chunk_size >= real > (pk.n_chunks - 1) * pk.chunk_size
        assert len(pk.launches) == min(threads, pk.n_chunks)
        walked = np.concatenate([order.numpy() for order in pk.launches])
        assert np.array_equal(np.sort(walked), np.arange(real))
        for t, order in enumerate(pk.launches):
            chunks = np.arange(t, pk.n_chunks, len(pk.launches))
            whole = [np.arange(c * pk.chunk_size, min(real, (c + 1) * pk.chunk_size)) for c in chunks]
            assert np.array_equal(order.numpy(), np.concatenate(whole))
        layouts.add((pk.chunk_size, pk.n_chunks))
    assert len(layouts) == 1
    if body is LONG:
        assert pk.n_chunks >= 4


def test_shifted_views_are_the_partners_lanes():
    """Entry (g, row, q) of kernels/packets.py: shifted_of is lane l + dx of packet q, dx = g - reach,
    for l = 0..7: the lanes from flat lane 8 q + dx on, in the packet before (dx < 0) or after."""
    with _solver("packets", body=LONG) as solver:
        pk = plan_packets(solver.model, 1)
    reach = pk.reach_x
    scalars = lanes_of(pk.acc_partner)
    flat = np.arange(scalars.size, dtype=np.float32).reshape(scalars.shape)
    scalars.assign(flat)
    view = pk.partner_shifted.numpy()  # (2 reach + 1, 6, packets, 8), the same memory
    q = np.arange(1, pk.acc_partner.shape[1] - 1)  # a packet with neighbours on both sides
    for g in range(2 * reach + 1):
        lanes = 8 * q[:, None] + (g - reach) + np.arange(8)[None, :]
        assert np.array_equal(view[g][:, q], flat[:, lanes])
    scalars.zero_()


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
