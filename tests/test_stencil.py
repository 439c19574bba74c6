"""The stencil bond layout: partners and reference positions from the lattice index give the
explicit layout's bonds, slots, forces, breaks and yields. On the CPU the arithmetic of a bond
is the same in both (xi = x0_j - x0_i from the same rounded positions), so the two agree to the
last bit; on CUDA the stencil takes xi and |xi| from its table per offset, so there they agree
to round-off."""

import numpy as np
import pytest
import warp as wp

from warp_pd.kernels import bonds
from warp_pd.kernels.bonds import eval_bond_forces
from warp_pd.kernels.types import BROKEN_BELOW
from warp_pd.model import BOND_TOLERANCE, bond_stiffness, build_model
from warp_pd.stencil import build_stencil
from .conftest import Sim, make_scenario
from .roundoff import force_bound, stretch_bound
from .test_neighbors import brute_force_bonds


@pytest.mark.parametrize("shape, ratio", [((6, 5, 4), 3.0), ((9, 7, 3), 3.0), ((5, 5, 5), 2.0), ((12, 2, 1), 3.0),
                                          ((7, 8, 9), 4.0), ((4, 3, 2), 1.5)])
def test_stencil_partners_are_the_brute_force_bonds(shape, ratio):
    # Every point's partners, in ascending index, against the O(n^2) search.
    cfg = make_scenario(body={"points": list(shape), "horizon_ratio": ratio}, numerics={"bond_layout": "stencil"})
    model = build_model(cfg, "cpu")
    assert model.bond_layout == "stencil"
    grid = model.bond_partner.numpy().T  # made on the device; point-major
    ref = brute_force_bonds(model.x0_host, model.horizon_m)
    for i, bonds in enumerate(ref):
        assert grid[i][grid[i] >= 0].tolist() == sorted(bonds)
    assert model.n_bonds == sum(len(b) for b in ref)
    assert model.max_bonds == max(len(b) for b in ref)


def test_stencil_reverse_tables_point_back():
    # slot_of[class(j)][opposite[s]] is the slot of (j, i) for every bond (i, j) at offset s.
    cfg = make_scenario(body={"points": [9, 7, 3]}, numerics={"bond_layout": "stencil"})
    model = build_model(cfg, "cpu")
    st = model.stencil
    grid = model.bond_partner.numpy().T
    S = st.size
    slot_of = st.slot_of.numpy().reshape(-1, S)
    opposite = st.opposite.numpy()
    for i in range(model.n_points):
        for k in range(model.bond_count.numpy()[i]):
            j = grid[i, k]
            number = st.class_rows_host[st.point_class_host[i], k]
            back = slot_of[st.point_class_host[j], opposite[number]]
            assert grid[j, back] == i


def _loaded(cfg, device, u_field):
    sim = Sim(cfg, device)
    sim.state.u.assign(u_field(sim.model.x0_host))
    eval_bond_forces(sim.model, sim.state, sim.solver.plan)
    s = sim.state
    return sim, (s.acceleration().copy(), s.broken_count.numpy().copy(), s.broken_total.numpy().sum(),
                 s.damage_total(), s.plastic_stretch.numpy().copy())


def _crack_and_squeeze(x):
    u = np.zeros_like(x)
    u[x[:, 0] > x[:, 0].mean() + 0.013, 0] = 0.05  # opens the bonds across a plane: breaks
    return u + 2e-3 * np.sin(7.0 * x)  # beyond yield in compression in places: yields


FIELDS = [{}, {"material": {"broken_bond_compression": "capped"}},
          {"body": {"points": [10, 6, 3], "surface_correction": "energy"}}]


def _both_layouts(device, evaluation, extra):
    """(model, explicit's results, the stencil's) under _crack_and_squeeze."""
    out = {}
    for layout in ("explicit", "stencil"):
        changes = {"body": {"points": [11, 7, 5]}, "numerics": {"bond_layout": layout, "bond_evaluation": evaluation}}
        for section, values in extra.items():
            changes[section] = {**changes.get(section, {}), **values}
        sim, out[layout] = _loaded(make_scenario(**changes), device, _crack_and_squeeze)
        assert sim.model.bond_layout == layout
    a, b = out["explicit"], out["stencil"]
    assert a[1].sum() > 0 and (a[4] != 0).any()  # the field breaks and yields bonds
    assert np.array_equal(a[1], b[1]) and a[2] == b[2] and a[3] == b[3]  # broken per point, in all, damage
    return sim.model, a, b


def _agree_to_roundoff(m, a, b):
    """xi and |xi| from the stencil's table (d dx) against x0_j - x0_i (tests/roundoff.py)."""
    (acc_a, *_, sp_a), (acc_b, *_, sp_b) = a, b
    assert np.array_equal(sp_a >= BROKEN_BELOW, sp_b >= BROKEN_BELOW)  # the same slots, the same breaks
    yielded = (sp_a != 0) & (sp_a < BROKEN_BELOW)
    s = np.abs(sp_a[yielded]) + m.s_yield  # |s| of a yielded bond: s_p = s + s_Y
    assert (np.abs(sp_a[yielded] - sp_b[yielded]) <= stretch_bound(m, s)).all()
    assert (np.linalg.norm(acc_a - acc_b, axis=1) <= force_bound(m)).all()


@pytest.mark.parametrize("evaluation", ["directed", "pairs"])
@pytest.mark.parametrize("extra", FIELDS)
def test_layouts_give_the_same_forces_breaks_and_yields(device, evaluation, extra):
    if evaluation == "pairs" and device != "cpu":
        pytest.skip("pairs run on the CPU only")
    m, a, b = _both_layouts(device, evaluation, extra)
    if device == "cpu":
        assert np.array_equal(a[4], b[4])  # the same slots: per-bond state laid out identically
        assert np.array_equal(a[0], b[0])
    else:
        _agree_to_roundoff(m, a, b)


@pytest.mark.parametrize("extra", FIELDS)
def test_the_reference_table_agrees_with_the_positions_on_the_cpu(monkeypatch, extra):
    # CUDA's stencil arithmetic (xi and |xi| from the table per offset) compiled for the CPU,
    # so that the CPU's CI checks it as well.
    monkeypatch.setattr(bonds, "takes_reference_table", lambda model: model.stencil is not None)
    _agree_to_roundoff(*_both_layouts("cpu", "directed", extra))


def test_stencil_positions_are_x0_exactly():
    # The per-axis tables summed give the stored x0 of every point, in both precisions.
    for precision in ("float32", "float64"):
        cfg = make_scenario(body={"points": [7, 4, 5], "origin_m": [-0.37, 0.11, 2.3]},
                            numerics={"precision": precision, "bond_layout": "stencil"})
        model = build_model(cfg, "cpu")
        st = model.stencil
        coords = st.coords.numpy()
        n0, n1, n2 = st.dims
        i = np.arange(model.n_points)
        a, b, c = i % n0, (i // n0) % n1, i // (n0 * n1)
        assert np.array_equal(coords[a] + coords[n0 + b] + coords[n0 + n1 + c], model.x0.numpy())


def test_explicit_partners_made_from_the_stencil_match_the_search(device):
    explicit = build_model(make_scenario(body={"points": [8, 6, 5]}, numerics={"bond_layout": "explicit"}), device)
    stencil = build_model(make_scenario(body={"points": [8, 6, 5]}, numerics={"bond_layout": "stencil"}), device)
    assert stencil.explicit_partner is None  # nothing stored until asked
    assert np.array_equal(stencil.bond_partner.numpy(), explicit.bond_partner.numpy())  # kept once asked for
    assert (stencil.slot_stride, stencil.point_stride) == (explicit.slot_stride, explicit.point_stride)


def test_stencil_tables_are_small():
    # A 90 x 90 x 3 sheet with a 3 dx horizon: the tables are shared by all points, a few hundred
    # kilobytes (147 classes x 120 slots x 12 B of class rows, the most), against the 11.7 MB of
    # one float32 per slot the sheet's 24,300 points hold (its plastic stretches alone).
    st = build_stencil((90, 90, 3), (0.0, 0.0, 0.0), 0.1, 3.0, BOND_TOLERANCE, wp.float32, "cpu",
                       stiffness=bond_stiffness(1.0, 1.0, 1.0, parabolic=False))
    table_bytes = sum(a.capacity for a in st.device_arrays)
    assert st.size == 120  # |d| <= 3 without d = (0, 0, +-3), which no 3-layer sheet holds
    assert table_bytes < 0.02 * 90 * 90 * 3 * 120 * 4


def test_class_slots_hold_the_class_rows_numbers_and_their_index_offsets():
    # (number, lin) of slot k of class c: number = class_rows[c, k], lin = offsets[number][3]
    # (i + lin is the partner), and (-1, 0) past the class's count.
    st = build_stencil((9, 7, 5), (0.0, 0.0, 0.0), 0.1, 3.0, BOND_TOLERANCE, wp.float32, "cpu",
                       stiffness=bond_stiffness(1.0, 1.0, 1.0, parabolic=False))
    slots = st.class_slots.numpy().reshape(st.class_rows_host.shape + (2,))
    rows = st.class_rows_host
    assert np.array_equal(slots[..., 0], rows)
    assert np.array_equal(slots[..., 1], np.where(rows >= 0, st.offsets_host[np.maximum(rows, 0), 3], 0))
    assert np.array_equal((rows >= 0).sum(axis=1), st.class_count_host)


def test_auto_takes_the_stencil_where_only_it_fits(monkeypatch):
    """The estimate (warp_pd/memory.py): per bond slot 8 B of partner index and search scratch
    in the explicit layout and none in the stencil (with or without a surface correction),
    4 B of plastic stretch in both, 300 B per point. With free memory between the
    two, 'auto' builds the stencil; below both, refused."""
    import warp_pd.memory as memory
    from warp_pd.errors import WarpPdError

    corrected = make_scenario(body={"points": [10, 8, 6], "surface_correction": "energy"})
    assert memory.estimate_bytes(corrected, "explicit") - memory.estimate_bytes(corrected, "stencil") == 480 * 122 * 8
    cfg = make_scenario(body={"points": [10, 8, 6]})
    explicit, stencil = memory.estimate_bytes(cfg, "explicit"), memory.estimate_bytes(cfg, "stencil")
    assert explicit - stencil == 480 * 122 * 8  # 122 bonds an interior point at m = 3
    monkeypatch.setattr(memory, "free_bytes", lambda device: 0.5 * (explicit + stencil) / 0.9)
    assert build_model(cfg, "cpu").bond_layout == "stencil"
    monkeypatch.setattr(memory, "free_bytes", lambda device: explicit / 0.9)
    assert build_model(cfg, "cpu").bond_layout == "explicit"
    monkeypatch.setattr(memory, "free_bytes", lambda device: stencil)
    with pytest.raises(WarpPdError, match="need about"):
        build_model(cfg, "cpu")


def test_the_stability_estimate_is_the_same_and_keeps_no_partners():
    # The Lanczos estimate walks the partners: the same bonds give the same sharp limit, and the
    # stencil model gives back the partner array it borrowed for it.
    from warp_pd.stability import stable_steps

    steps = {}
    for layout in ("explicit", "stencil"):
        model = build_model(make_scenario(body={"points": [9, 6, 4]}, numerics={"bond_layout": layout}), "cpu")
        steps[layout] = stable_steps(model, 40)
        assert (model.explicit_partner is None) == (layout == "stencil")
    assert steps["explicit"].sharp_s == steps["stencil"].sharp_s and steps["explicit"].eq20_s == steps["stencil"].eq20_s


@pytest.mark.parametrize("correction", ["none", "energy", "volume"])
def test_the_stencil_builds_and_estimates_without_stored_partners(monkeypatch, correction):
    """The surface factors, the Lanczos estimate and Eq 20 read the stencil's tables: the same
    partners in the same order as the stored ones, so the same factors and float64 sums to the
    bit, and no 4 B per bond made."""
    from warp_pd.model import Model
    from warp_pd.stability import stable_steps

    body = {"points": [9, 8, 5], "surface_correction": correction}
    explicit_model = build_model(make_scenario(body=body), "cpu")
    explicit = stable_steps(explicit_model)

    def refuse(self):
        raise AssertionError("the stencil's partners were made")

    monkeypatch.setattr(Model, "bond_partner", property(refuse))
    model = build_model(make_scenario(body=body, numerics={"bond_layout": "stencil"}), "cpu")
    steps = stable_steps(model)
    assert model.explicit_partner is None
    assert (steps.sharp_s, steps.eq20_s) == (explicit.sharp_s, explicit.eq20_s)
    if correction != "none":
        assert np.array_equal(model.bond_factor.numpy(), explicit_model.bond_factor.numpy())


@pytest.mark.parametrize("evaluation, layout, table", [("directed", "explicit", False), ("directed", "stencil", False),
                                                       ("directed", "stencil", True), ("pairs", "explicit", False),
                                                       ("packets", "explicit", False)])
def test_an_undeformed_body_feels_no_force(device, evaluation, layout, table, monkeypatch):
    # u = 0: every bond's stretch is exactly 0 however its reference vector and length were
    # rounded (the stencil's and the packets' tables give them apart from the positions), so
    # the accelerations are exactly 0, at the faces too, far from the origin, in float32.
    if evaluation != "directed" and device != "cpu":
        pytest.skip("pairs and packets run on the CPU only")
    if table:  # the stencil's table (CUDA's arithmetic) on any device
        monkeypatch.setattr(bonds, "takes_reference_table", lambda model: model.stencil is not None)
    cfg = make_scenario(body={"points": [9, 7, 5], "origin_m": [103.7, -57.3, 11.1], "spacing_m": 0.0937},
                        numerics={"precision": "float32", "bond_layout": layout, "bond_evaluation": evaluation})
    sim = Sim(cfg, device)
    eval_bond_forces(sim.model, sim.state, sim.solver.plan)
    assert sim.solver.plan.evaluation == evaluation
    assert not np.any(sim.state.acceleration()) and sim.state.broken_count.numpy().sum() == 0


def test_auto_takes_the_stencil_first_on_cuda_for_bodies_of_one_thread_a_point(device):
    """'auto' on CUDA: the stencil alone for a body of at least 2^18 points, whose steps it made
    faster on the H100 (docs/performance.md); the explicit layout first below that and on the CPU."""
    import warp_pd.memory as memory
    from warp_pd.launch_plan import CUDA_THREADS_WANTED, choose_bond_lanes

    n = CUDA_THREADS_WANTED
    assert memory.auto_layouts(n, True) == ["stencil"]
    assert memory.auto_layouts(n - 1, True) == ["explicit", "stencil"]
    assert memory.auto_layouts(10**8, False) == ["explicit", "stencil"]
    if device != "cpu":
        # the rule's size is the lanes' own: from it on, one thread a point
        assert choose_bond_lanes(0, n, 122, device) == 1 and choose_bond_lanes(0, n // 2, 122, device) == 2
        cfg = make_scenario(body={"points": [64, 64, 64]})
        assert build_model(cfg, device).bond_layout == "stencil"
        assert build_model(make_scenario(body={"points": [64, 64, 63]}), device).bond_layout == "explicit"


@pytest.mark.parametrize("profile", ["parabolic", "constant"])
def test_the_tables_bond_stiffness_is_the_micromodulus_times_the_volume(profile):
    # Entry 2k + 1 of the stencil's table holds c(|xi_k|) V, the bond kernels' stiffness at that
    # offset: Eq 4's c0 (1 - |xi|^2 / delta^2), c0 = 54 K / (pi delta^4), or Eq 3's constant
    # c = 18 K / (pi delta^4), times V = dx^3, from the exact |xi| = |d| dx, rounded once to
    # float32: within an ulp (half for that rounding, the rest float64's own in another order; the
    # parabola's zero at |xi| = delta, the horizon's own offsets, within an ulp of c0 V).
    cfg = make_scenario(body={"points": [9, 8, 7], "micromodulus": profile}, numerics={"bond_layout": "stencil"})
    model = build_model(cfg, "cpu")
    table = model.stencil.references.numpy()
    dx, delta, K = cfg.body.dx, cfg.body.horizon_ratio * cfg.body.dx, cfg.material.bulk_modulus_Pa
    r0 = np.linalg.norm(model.stencil.offsets_host[:, :3].astype(np.float64), axis=1) * dx
    if profile == "parabolic":
        peak = 54.0 * K / (np.pi * delta**4) * dx**3
        expected = peak * (1.0 - (r0 / delta) ** 2)
    else:
        peak = 18.0 * K / (np.pi * delta**4) * dx**3
        expected = np.full_like(r0, peak)
    assert np.allclose(table[1::2, 0], expected, rtol=2.0**-23, atol=2.0**-24 * peak)
    assert (expected > 0.5 * peak).sum() > len(expected) // 4  # not all at the horizon's edge
    assert np.allclose(table[0::2, 3], r0, rtol=2.0**-24, atol=0)  # next to its |xi|
    # then |xi|^2, rounded once: within half an ulp of (|d| dx)^2
    assert np.allclose(table[1::2, 1], r0**2, rtol=2.0**-24, atol=0)
    assert not table[1::2, 2:].any()
