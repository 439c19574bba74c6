"""Relocation contact (Eq 12-16): points that the cylinder overtakes end on its surface, and
the force on the cylinder equals minus the momentum change of the relocated points over dt."""

import numpy as np
import pytest

from .conftest import Sim, make_scenario


@pytest.mark.parametrize("axis", [(0.0, 0.0, 1.0), (0.0, 1.0, 0.0)])
def test_relocation_and_momentum_force(device, axis):
    dx, dt, speed = 0.1, 1e-4, 20.0  # the cylinder advances 2 mm per step
    axis_v = np.asarray(axis)
    cfg = make_scenario(
        body={"points": [3, 3, 3], "spacing_m": dx, "horizon_ratio": 1.0},
        time={"dt_s": dt, "duration_s": 10 * dt},
        numerics={"precision": "float64"},
        cylinders={"pin": {"diameter_m": 1.0, "axis": list(axis), "center_m": [0.25 + 0.5 + 0.001, 0.15, 0.15],
                           "speed_m_s": speed, "direction": [-1.0, 0.0, 0.0]}},
    )
    sim = Sim(cfg, device, 4)
    model, state = sim.model, sim.state
    radius = 0.5
    for n in range(3):
        v_before = state.v.numpy().copy()
        sim.step()
        v_after = state.v.numpy()
        y = model.x0_host + state.u.numpy()
        center = state.cylinder_center.numpy()[0]
        rel = y - center
        radial = rel - np.outer(rel @ axis_v, axis_v)
        dist = np.linalg.norm(radial, axis=1)
        assert dist.min() >= radius * (1 - 1e-12)  # nobody is left inside
        moved = state.contacts.numpy()[0]
        # Eq 15-16, with v_before + a dt the predicted velocity (a = bond forces / rho)
        predicted = v_before + state.acceleration() * dt
        expected = -(cfg.material.density_kg_m3 * model.volume_m3 * (v_after - predicted)).sum(0) / dt
        force = state.cylinder_forces_N(model, dt)[0]
        # fixed point (kernels/fixed_point.py): each relocated point's term is within q / (2 dt^2)
        assert force == pytest.approx(expected, rel=1e-9, abs=1e-9 + moved * model.push_quantum_kg_m / (2 * dt**2))
        if n == 0:
            # the first contact: the three points on the cylinder's line of approach, 1 mm in
            assert moved == 3
            assert force[0] == pytest.approx(3 * 920.0 * dx**3 * 1e-3 / dt**2, rel=1e-9)
        if moved:
            assert np.isclose(dist, radius, rtol=1e-9).sum() >= moved  # the moved ones lie on it
        assert force[0] >= 0.0  # the body pushes the cylinder back along +x


def _pushed_plate(short_range: bool = False):
    """A small plate held at x- and pushed by a cylinder on an oscillator, fast enough to break
    bonds within 300 steps; the directed kernel, one launch on the CPU too."""
    return make_scenario(
        body={"points": [10, 6, 3]}, time={"dt_s": 1e-5, "duration_s": 3e-3},
        cylinders={"pin": {"diameter_m": 0.4, "axis": [0.0, 0.0, 1.0], "center_m": [1.16, 0.25, 0.0],
                           "speed_m_s": 20.0, "direction": [-1.0, 0.0, 0.0],
                           "sdof": {"mass_kg": 50.0, "stiffness_N_m": 1e6, "damping_ratio": 0.05}}},
        boundary={"fixed_faces": ["x-"]}, numerics={"bond_evaluation": "directed"},
        contact={"short_range": short_range})


def test_the_update_beside_the_bonds_keeps_a_longer_interval_rows(device):
    """A row every 3 steps: beside the bonds, the point update writes the counts of the step the
    update advanced from into that step's row only, so the rows equal those of the update apart,
    bit for bit, and the ring's unwritten rows stay zero in both; the final row (a step that
    commits nothing) too."""
    from warp_pd.kernels.structure import RowLayout
    from warp_pd.solver import Solver, Stepper

    cfg = _pushed_plate()
    sim = Sim(cfg, device)
    rows = []
    for update in ("beside", "apart"):
        with Solver(sim.model, cfg.numerics, 3, update=update) as solver:
            state = solver.new_state(history_rows=120)
            Stepper(solver, state, cfg.time.dt_s, block=100).run(300)
            solver.record_final_row(state, cfg.time.dt_s)
            rows.append(state.history.numpy().copy())
    beside, apart = rows
    assert np.array_equal(beside, apart)
    assert np.array_equal(beside[:101, RowLayout.TIME], np.arange(101) * 3 * cfg.time.dt_s)  # rows 0..100
    assert np.abs(beside[:101, RowLayout.BROKEN]).max() > 0 and not beside[101:].any()


@pytest.mark.parametrize("short_range", [False, True])
@pytest.mark.parametrize("update", ["beside", "last"])
def test_fused_step_gives_the_separate_kernels_series(device, short_range, update):
    """Fused, with the structures' update in the bond-force launch, in a warp of its own beside
    the bonds (the CUDA default; the row's counts then written by the point update) or by its
    last thread to finish (kernels/finish.py; off by default), and each point integrated and
    relocated in one kernel: two kernels a step on CUDA, counted in the captured graph (three
    more with the short-range contact), against four launched apart. All do each value's
    arithmetic in the same order: the same series, bit for bit on the CPU, and on CUDA beside
    the bonds (its bond and point kernels are those of the separate update, each with a branch
    more); at the end of the launch, on CUDA to round-off of float32 (1e-6 of the largest value),
    should the compiler fuse across a former boundary. The CPU takes the directed kernel, its
    bond forces one launch for so small a body."""
    from warp_pd.kernels.structure import RowLayout
    from warp_pd.solver import Solver, Stepper

    cfg = _pushed_plate(short_range)
    sim = Sim(cfg, device)
    runs = []
    for fused, where in ((True, update), (True, "apart"), (False, "apart")):
        with Solver(sim.model, cfg.numerics, 1, fused=fused, update=where) as solver:
            state = solver.new_state(history_rows=300)
            stepper = Stepper(solver, state, cfg.time.dt_s, block=100)
            stepper.run(300)
            if not short_range:  # (short-range contact on CUDA: tests/test_short_range.py, the graph)
                assert stepper.use_graph == (device != "cpu")
            if stepper.use_graph:
                # bond forces [+ update], [update], point update [+ relocation apart]; the
                # short-range contact adds its forces, its skin check and Warp's one-thread kernel
                # that sets the condition of the list's rebuild (a conditional node, not counted)
                per_step = (2 if where != "apart" else 3 if fused else 4) + (3 if short_range else 0)
                assert stepper.kernels_per_step() in (None, per_step)  # None: no driver to count them
            runs.append((state.history.numpy().copy(), state.u.numpy().copy(), state.broken_total.numpy().sum(),
                         int(state.step.numpy()[0])))
    (h1, u1, b1, n1), (h2, u2, b2, n2), (h4, u4, b4, n4) = runs
    force, oscillator = h1[:, RowLayout(1, 0).force(0)], h1[:, RowLayout.U]
    assert np.abs(force).max() > 0 and np.abs(oscillator).max() > 0 and b1 > 0  # pushed, moved, broke bonds
    assert np.abs(h1[:, RowLayout.BROKEN]).max() > 0 and np.abs(h1[:, RowLayout.DAMAGE]).max() > 0  # the counts
    assert n1 == n2 == n4 == 300 and np.array_equal(h1[:, RowLayout.TIME], np.arange(300) * cfg.time.dt_s)
    if device == "cpu" or update == "beside":
        assert np.array_equal(h1, h2) and np.array_equal(u1, u2) and b1 == b2
    if device == "cpu":
        assert np.array_equal(h1, h4) and np.array_equal(u1, u4) and b1 == b4
    else:
        assert np.abs(h1 - h4).max() <= 1e-6 * np.abs(h1).max() and np.abs(u1 - u4).max() <= 1e-6 * np.abs(u1).max()


def test_the_update_cannot_end_bond_forces_of_several_launches():
    """The CPU's default bond forces are bands on several launches: no last thread to end them."""
    from warp_pd.solver import Solver

    sim = Sim(make_scenario(body={"points": [10, 6, 3]}), "cpu")
    with pytest.raises(ValueError, match="one launch"):
        Solver(sim.model, sim.config.numerics, update="last")
    with pytest.raises(ValueError, match="one launch"):
        Solver(sim.model, sim.config.numerics, update="beside")
    with pytest.raises(ValueError, match="update must be one of"):
        Solver(sim.model, sim.config.numerics, update="first")
    Solver(sim.model, sim.config.numerics).close()  # the default asks nothing of the plan


def test_auto_puts_the_update_beside_the_bonds_only_in_small_cuda_bodies(device):
    """'auto': beside the bonds on CUDA for bodies of fewer than 2^18 points (a one-thread
    launch is then a share of the step); apart from that size on, where the warp's code cost the
    bond kernel more than the launch (docs/performance.md), and on the CPU."""
    from warp_pd.model import build_model
    from warp_pd.solver import Solver

    small = build_model(make_scenario(body={"points": [10, 6, 3]}, numerics={"bond_evaluation": "directed"}), device)
    with Solver(small) as solver:
        assert solver.update == ("apart" if device == "cpu" else "beside")
    if device != "cpu":
        with Solver(build_model(make_scenario(body={"points": [64, 64, 64]}), device)) as solver:
            assert solver.update == "apart"  # 262,144 = 2^18 points
        with Solver(build_model(make_scenario(body={"points": [64, 64, 63]}), device)) as solver:
            assert solver.update == "beside"


@pytest.mark.parametrize("origin", [0.0, 1.0e4])
def test_every_point_inside_is_relocated_far_from_the_origin(device, origin):
    """The relocation first tells far points in float32 (kernels/contact.py), where a point
    1e4 m from the origin is known to ~1 mm: a point that float64 finds inside must still be
    relocated. Points scattered within +-2 mm of an inclined cylinder's surface: the count of
    relocated points equals the count of points with d0 < R, d0 the float64 distance of
    x0 + u (both as float32, as the kernel reads them) from the axis (Eq 12)."""
    from warp_pd.kernels.integrate import relocate_into_cylinders

    axis = np.array([0.0, 0.6, 0.8])
    radius, dx = 0.3, 0.1
    center = np.array([origin + 0.35, origin, 0.0])
    cfg = make_scenario(
        body={"points": [8, 8, 8], "spacing_m": dx, "origin_m": [origin, origin, 0.0], "horizon_ratio": 1.0},
        cylinders={"pin": {"diameter_m": 2 * radius, "axis": axis.tolist(),
                           "center_m": (center + [10.0, 0.0, 0.0]).tolist(), "speed_m_s": 0.0}},
    )
    sim = Sim(cfg, device)
    model, state = sim.model, sim.state
    state.cylinder_center.assign(center[None, :])  # through the body: it may not start there
    x0 = model.x0_host.astype(np.float32).astype(np.float64)

    def distance(y):
        rel = y - center
        return np.linalg.norm(rel - np.outer(rel @ axis, axis), axis=1)

    # each point moved radially to within +-2 mm of the surface (those that can be: off the axis)
    rel = x0 - center
    radial = rel - np.outer(rel @ axis, axis)
    d = np.linalg.norm(radial, axis=1)
    rng = np.random.default_rng(5)
    target = radius + rng.uniform(-2e-3, 2e-3, size=d.size)
    u = np.where(d[:, None] > 1e-9, radial / np.maximum(d, 1e-9)[:, None] * (target - d)[:, None], 0.0)
    state.u.assign(u.astype(np.float32))
    y = x0 + state.u.numpy().astype(np.float64)
    inside = int((distance(y) < radius).sum())
    assert 100 < inside < model.n_points - 100  # points on both sides of the surface
    state.contacts.zero_()
    relocate_into_cylinders(model, state, 1e-4)
    assert int(state.contacts.numpy()[0]) == inside


@pytest.mark.parametrize("count", [1, 2, 3])
def test_each_cylinder_relocates_the_points_inside_it(device, count):
    """One or two cylinders (held in registers) or three (read from their arrays, kernels/contact.py):
    every point with d0 < R of a cylinder is moved out to its surface, d = R (Eq 12-13), and counted
    for that cylinder. The cylinders are 0.3 m apart, more than 2 R: no point is inside two."""
    from warp_pd.kernels.integrate import relocate_into_cylinders

    radius, dx = 0.12, 0.05
    centers = np.array([[0.213 + 0.3 * k, 0.187, 0.0] for k in range(count)])
    cfg = make_scenario(
        body={"points": [20, 8, 2], "spacing_m": dx, "horizon_ratio": 1.0},
        cylinders={f"pin{k}": {"diameter_m": 2 * radius, "axis": [0.0, 0.0, 1.0],
                               "center_m": (c + [10.0, 0.0, 0.0]).tolist(), "speed_m_s": 0.0}
                   for k, c in enumerate(centers)},
    )
    sim = Sim(cfg, device)
    model, state = sim.model, sim.state
    state.cylinder_center.assign(centers)  # through the body: it may not start there
    x0 = model.x0_host.astype(np.float32).astype(np.float64)

    def distance(y, c):  # from the vertical axis through c
        return np.linalg.norm((y - c)[:, :2], axis=1)

    inside = [int((distance(x0, c) < radius).sum()) for c in centers]
    assert min(inside) > 0
    state.contacts.zero_()
    relocate_into_cylinders(model, state, 1e-4)
    assert state.contacts.numpy().tolist() == inside
    y = x0 + state.u.numpy().astype(np.float64)
    for c in centers:
        # the shift is computed in float64 and stored in float32: ~1e-7 m at coordinates < 1 m
        assert distance(y, c).min() >= radius - 1e-6
