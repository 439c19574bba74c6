"""Short-range contact between points without an intact bond (contact.short_range): the spring
law, its pair list and rebuild criterion, energy on rebound, no force through intact bonds, no
interpenetration of crushed ice, its share of the stable time step, and CPU against CUDA."""

import numpy as np
import pytest

from warp_pd.errors import StabilityError
from warp_pd.kernels.short_range import build_pair_list
from warp_pd.kernels.types import BROKEN_STRETCH
from warp_pd.model import build_model
from warp_pd.stability import check_time_step, stable_steps

from .conftest import DEVICES, Sim, make_scenario

CONTACT = {"short_range": True}


def broken_everywhere(state):
    """Every bond of the body broken (crushed ice): no cohesion left, only contact."""
    if state.plastic_stretch is not None:
        state.plastic_stretch.fill_(BROKEN_STRETCH)
    else:
        state.bond_alive.zero_()


def pair(device, gap_ratio, contact=CONTACT, bonded_material=None, dt=1e-6):
    """Two points 1 dx apart along x, their bond broken (or intact with `bonded_material`)."""
    cfg = make_scenario(body={"points": [2, 1, 1], "spacing_m": 0.1, "horizon_ratio": 1.5},
                        material=bonded_material or {}, contact=contact, time={"dt_s": dt, "duration_s": 1.0},
                        numerics={"precision": "float64"})
    sim = Sim(cfg, device, 8)
    model, state = sim.model, sim.state
    if bonded_material is None:
        broken_everywhere(state)
    u = np.zeros((2, 3))
    u[1, 0] = (gap_ratio - 1.0) * model.dx_m
    state.u.assign(u)
    return sim


def test_spring_law(device):
    # Reference: a_0 = -k (d - r) x_hat with d = min(0.9 |xi|, d_max) = 0.9 dx and
    # k = 15 x 18 K/(pi delta^4) x V / (delta rho) (EMU, LAMMPS peri/pmb).
    sim = pair(device, 0.8)
    cfg, model, state = sim.config, sim.model, sim.state
    delta = model.horizon_m
    k = 15.0 * 18.0 * cfg.material.bulk_modulus_Pa / (np.pi * delta**4) * model.volume_m3 / (delta * model.density_kg_m3)
    assert model.short_range.stiffness_s2 == pytest.approx(k, rel=1e-12)
    sim.step()
    a = state.acceleration()
    assert a[0, 0] == pytest.approx(-k * 0.1 * model.dx_m, rel=1e-9)
    assert a[1, 0] == pytest.approx(-a[0, 0], rel=1e-12)  # Newton's third law
    # At 0.95 dx, closer than the bond's length but not yet 10% shorter: no contact.
    sim = pair(device, 0.95)
    sim.step()
    state = sim.state
    assert np.abs(state.acceleration()).max() == 0.0


def test_intact_bond_feels_no_contact(device):
    # A bond shortened by 20% that holds (compression never breaks it here): the acceleration is
    # the bond's alone, the same bits with contact on and off.
    material = {"compressive_failure": "never"}
    results = []
    for contact in ({"short_range": False}, CONTACT):
        sim = pair(device, 0.8, contact=contact, bonded_material=material)
        state = sim.state
        sim.step()
        assert state.intact().all()
        results.append(state.acceleration())
    assert np.abs(results[0]).max() > 0
    assert np.array_equal(results[0], results[1])


def test_head_on_rebound_keeps_kinetic_energy(device):
    # Two points without a bond approach at +-v, touch at 0.9 dx, and separate. The contact
    # spring is conservative and leapfrog's energy error for it is O((omega dt)^2); with
    # omega dt = 0.03 the rebound keeps the kinetic energy to 0.5% (frictionless), and the
    # momentum exactly.
    v0 = 0.5
    omega = np.sqrt(2.0 * pair(device, 0.95).model.short_range.stiffness_s2)  # relative motion: reduced mass
    dt = 0.03 / omega
    sim = pair(device, 0.95, dt=dt)
    model, state = sim.model, sim.state
    state.v.assign(np.array([[v0, 0, 0], [-v0, 0, 0]]))
    touched = False
    for _ in range(int(4.0 * np.pi / omega / dt) + int(0.2 * model.dx_m / v0 / dt)):
        sim.step()
        touched |= bool(np.abs(state.acceleration()).max() > 0)
    v = state.v.numpy()
    gap = (model.x0_host[1] + state.u.numpy()[1] - model.x0_host[0] - state.u.numpy()[0])[0]
    assert touched and gap > 0.9 * model.dx_m and v[0, 0] < 0 < v[1, 0]  # rebounded and apart
    assert (v**2).sum() == pytest.approx(2 * v0**2, rel=5e-3)
    assert np.abs(v.sum(axis=0)).max() < 1e-12 * v0


def test_friction_is_coulomb_and_only_dissipates(device):
    # Two points pressed 1e-4 dx into contact, their normal motion held (a boundary set
    # prescribes v_x = 0), sliding past each other along y. Reference (Coulomb): each step the
    # relative slip falls by 2 mu a_n dt, a_n = k (d - r), until the stick limit (friction
    # halves the slip per step at most) brings it to rest; it never reverses and the kinetic
    # energy never rises. (Sliding 20 um apart tilts the normal by 2e-4 rad: the spring then
    # adds ~1e-12 m/s a step along y, the tolerance of "never".)
    mu, overlap = 0.5, 1e-4
    hold_x = {"regions": {"normal": {"box_min_m": [-1.0, -1.0, -1.0], "box_max_m": [1.0, 1.0, 1.0],
                                     "components": ["x"]}}}
    cfg = make_scenario(body={"points": [2, 1, 1], "spacing_m": 0.1, "horizon_ratio": 1.5},
                        contact={**CONTACT, "friction": mu}, boundary=hold_x, time={"dt_s": 1e-6, "duration_s": 1.0},
                        numerics={"precision": "float64"})
    sim = Sim(cfg, device, 8)
    model, state = sim.model, sim.state
    broken_everywhere(state)
    state.u.assign(np.array([[0.0, 0, 0], [-(0.1 + overlap) * model.dx_m, 0, 0]]))
    state.v.assign(np.array([[0.0, 0.2, 0.0], [0.0, -0.2, 0.0]]))
    a_n = model.short_range.stiffness_s2 * overlap * model.dx_m
    slips, energies = [0.4], [0.08]
    for _ in range(120):
        sim.step()
        v = state.v.numpy()
        slips.append(v[0, 1] - v[1, 1])
        energies.append((v**2).sum())
    assert slips[1] == pytest.approx(0.4 - 2 * mu * a_n * 1e-6, rel=1e-9)
    assert min(slips) >= 0.0 and np.all(np.diff(slips) <= 1e-9) and slips[-1] < 1e-5
    assert np.all(np.diff(energies) <= 1e-9)
    assert np.abs(state.v.numpy()[:, 0]).max() == 0.0


def test_crushed_block_pressed_by_a_cylinder_does_not_interpenetrate(device):
    # A fully broken block held at its x- face and driven into by a cylinder: without contact
    # its points pass through each other; with contact no pair comes closer than half its
    # contact distance (the springs carry the cylinder's push at a few percent overlap).
    def min_ratio(contact_on):
        cfg = make_scenario(
            body={"points": [8, 4, 2], "spacing_m": 0.1, "horizon_ratio": 1.5},
            boundary={"fixed_faces": ["x-"], "fixed_layers": 1},
            contact={"short_range": contact_on}, time={"dt_s": 2e-5, "duration_s": 1.0},
            cylinders={"pin": {"diameter_m": 0.4, "axis": [0.0, 0.0, 1.0], "center_m": [1.0, 0.15, 0.0],
                               "standoff_m": 0.0, "speed_m_s": 10.0, "direction": [-1.0, 0.0, 0.0]}})
        sim = Sim(cfg, device, 8)
        model, state = sim.model, sim.state
        broken_everywhere(state)
        x0 = model.x0_host
        d_ij = np.minimum(0.9 * np.linalg.norm(x0[:, None] - x0[None], axis=-1), 1.35 * model.dx_m)
        worst = np.inf
        for n in range(1500):  # the cylinder advances 0.3 m, three spacings into the block
            sim.step()
            if n % 50 == 49:
                y = x0 + state.u.numpy()
                r = np.linalg.norm(y[:, None] - y[None], axis=-1)
                np.fill_diagonal(r, np.inf)
                worst = min(worst, float((r / d_ij).min()))
        return worst

    assert min_ratio(False) < 0.3
    assert min_ratio(True) > 0.5


def test_pair_list_rebuilt_when_and_only_when_the_skin_says(device):
    # Broken block translating rigidly at v: no pair's distance changes, so no contact force,
    # and every point moves v dt per step. Skin 0.3 dx = 0.03 m: half of it is exceeded after
    # ceil(0.015 / (v dt)) = 4 steps at v dt = 0.004 m, so the list is built at steps 1, 5, 9,
    # 13 and 17 of 20. At rest it is built once.
    for v, expected in ((0.0, 1), (40.0, 5)):
        cfg = make_scenario(body={"points": [4, 3, 2], "spacing_m": 0.1, "horizon_ratio": 1.5}, contact=CONTACT,
                            time={"dt_s": 1e-4, "duration_s": 1.0}, numerics={"precision": "float64"})
        sim = Sim(cfg, device, 8)
        state = sim.state
        broken_everywhere(state)
        state.v.fill_(state.v.dtype(v, 0.0, 0.0))
        for _ in range(20):
            sim.step()
        assert int(state.pairs.builds.numpy()[0]) == expected
        assert np.abs(state.acceleration()).max() == 0.0


def test_pair_list_holds_every_pair_within_its_radius(device):
    cfg = make_scenario(body={"points": [7, 6, 5], "spacing_m": 0.1}, contact=CONTACT)
    sim = Sim(cfg, device, 1)
    model, state = sim.model, sim.state
    rng = np.random.default_rng(3)
    state.u.assign(0.03 * rng.standard_normal((model.n_points, 3)))  # a shuffled lattice
    build_pair_list(model, state)
    pl = state.pairs
    y = model.x0_host + state.u.numpy()
    r = np.linalg.norm(y[:, None] - y[None], axis=-1)
    count, partner = pl.count.numpy(), pl.partner.numpy().reshape(model.n_points, pl.capacity)
    slots = pl.bond_slot.numpy().reshape(model.n_points, pl.capacity)
    bonds = model.bond_partner.numpy()
    for i in range(model.n_points):
        expected = [j for j in np.flatnonzero(r[i] <= pl.radius_m * (1 - 1e-6)) if j != i]
        held = partner[i, :count[i]].tolist()
        assert set(expected) <= set(held) and held == sorted(held)
        for k, j in enumerate(held):
            b = slots[i, k]
            bonded = np.linalg.norm(model.x0_host[j] - model.x0_host[i]) <= model.horizon_m * (1 + 1e-9)
            assert (b >= 0) == bonded and (b < 0 or bonds[b, i] == j)  # b: the slot number at i


def test_stable_step_counts_the_contact_springs(device):
    # Reference: the largest eigenvalue of the dense linearised stiffness, each lattice pair
    # within the horizon a spring of C = c(xi)/|xi| (Eq 4), those within d_max/0.9 the stiffer
    # of that and the contact's 15 c_pmb / delta; omega_max^2 = lambda_max / rho.
    cfg = make_scenario(body={"points": [5, 4, 4]}, contact=CONTACT, numerics={"precision": "float64"})
    model = build_model(cfg, device)
    x = model.x0_host
    n, rho = len(x), model.density_kg_m3
    K = np.zeros((3 * n, 3 * n))
    sr = model.short_range
    for i in range(n):
        for j in range(n):
            xi = x[j] - x[i]
            r0 = np.linalg.norm(xi)
            if i == j or r0 > model.horizon_m * (1 + 1e-9):
                continue
            C = model.c0 * (1 - r0**2 * model.inv_delta2) / r0
            if r0 <= sr.distance_m / 0.9:
                C = max(C, sr.stiffness_N_m6)
            e = xi / r0
            block = C * model.volume_m3 / rho * np.outer(e, e)
            K[3 * i:3 * i + 3, 3 * i:3 * i + 3] += block
            K[3 * i:3 * i + 3, 3 * j:3 * j + 3] -= block
    omega = np.sqrt(np.linalg.eigvalsh(K)[-1])
    with_contact = stable_steps(model)
    assert with_contact.omega_max_rad_s == pytest.approx(omega, rel=1e-6)
    without = stable_steps(build_model(make_scenario(body={"points": [5, 4, 4]}, numerics={"precision": "float64"}),
                                       device))
    assert with_contact.sharp_s < 0.9 * without.sharp_s  # the contact springs are the stiffer
    dt = 0.5 * (with_contact.sharp_s + without.sharp_s)
    check_time_step(dt, without, False)  # fine for the bonds alone
    with pytest.raises(StabilityError, match="sharp stable limit"):
        check_time_step(dt, with_contact, False)


def crushing_scenario():
    """A pin crushing a small block whose broken bonds push and whose points touch."""
    return make_scenario(
        body={"points": [10, 8, 2], "spacing_m": 0.1}, boundary={"fixed_faces": ["x-"], "fixed_layers": 2},
        material={"broken_bond_compression": "capped"}, contact={**CONTACT, "friction": 0.3},
        time={"dt_s": 1e-5, "duration_s": 1.0},
        cylinders={"pin": {"diameter_m": 0.5, "axis": [0.0, 0.0, 1.0], "center_m": [1.3, 0.35, 0.0],
                           "standoff_m": 0.0, "speed_m_s": 5.0, "direction": [-1.0, 0.0, 0.0]}})


def crushing_run(device):
    sim = Sim(crushing_scenario(), device, 8)
    state = sim.state
    forces = []
    for _ in range(300):
        sim.step()
        forces.append(state.cylinder_forces_N(sim.model, sim.dt_s)[0, 0])
    return np.array(forces), state.broken_count.numpy().sum(), state.u.numpy()


def test_crushing_with_contact_repeats_bit_for_bit_on_the_cpu():
    a, b = crushing_run("cpu"), crushing_run("cpu")
    assert a[1] > 0
    assert np.array_equal(a[0], b[0]) and a[1] == b[1] and np.array_equal(a[2], b[2])


@pytest.mark.skipif(len(DEVICES) < 2, reason="needs a CUDA device beside the CPU")
def test_cpu_and_cuda_agree_on_a_contact_run():
    # The same 300 steps: float32 rounding differs between the devices' kernels, and a bond that
    # breaks a step earlier shifts the local history, so integrated quantities are compared:
    # 2% on the broken bonds and on the mean load, 1% of max |u| on the displacements.
    (f_cpu, broken_cpu, u_cpu), (f_gpu, broken_gpu, u_gpu) = crushing_run("cpu"), crushing_run(DEVICES[1])
    assert broken_cpu > 0
    assert broken_gpu == pytest.approx(broken_cpu, rel=0.02)
    assert f_gpu.mean() == pytest.approx(f_cpu.mean(), rel=0.02)
    assert np.abs(u_gpu - u_cpu).max() <= 0.01 * np.abs(u_cpu).max()


@pytest.mark.skipif(len(DEVICES) < 2, reason="a CUDA graph needs a CUDA device")
def test_contact_steps_run_through_a_cuda_graph():
    """A block of short-range contact steps is one CUDA graph (the list's rebuild a conditional
    node), not plain launches, and gives the plain launches' series to round-off. (With
    wp.HashGrid's build in the conditional node the graph failed to instantiate on the H100;
    the cell buckets are plain kernels.)"""
    cfg = crushing_scenario()
    graphed, plain = Sim(cfg, DEVICES[1], 8), Sim(cfg, DEVICES[1], 8)
    notes = []
    stepper = graphed.stepper(block=50)
    stepper.warn = notes.append
    stepper.run(100)
    plain.step(100)
    assert stepper.use_graph and not notes, notes
    u, v = graphed.state.u.numpy(), plain.state.u.numpy()
    assert np.abs(u - v).max() <= 1e-6 * np.abs(v).max()
