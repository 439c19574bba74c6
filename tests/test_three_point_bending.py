"""The beam validation case: geometry, Eq 21-22, the pin's reported force, and pre-crack
stiffness of a coarse beam against beam theory."""


import numpy as np
import pytest

from warp_pd.config import load_scenario
from warp_pd.model import build_model

E, RHO = 6.81e9, 896.977


def test_scenario_builds_as_specified(device):
    cfg = load_scenario("three_point_bending").config
    model = build_model(cfg, device)
    assert cfg.body.shape == (93, 10, 10) and model.n_points == 9300
    assert cfg.body.dx == pytest.approx(0.007)
    b = model.cylinders
    centers = dict(zip(b.names, b.center0.numpy()))
    span = centers["support_right"][0] - centers["support_left"][0]
    assert span == pytest.approx(0.6, abs=1e-12)
    mid = 0.5 * (model.x0_host[:, 0].min() + model.x0_host[:, 0].max())
    assert centers["pin"][0] == pytest.approx(mid) and centers["pin"][2] > model.x0_host[:, 2].max()
    assert centers["support_left"][2] < model.x0_host[:, 2].min()
    # every cylinder starts touching the beam (standoff 1 nm): no gap to close, no impact
    for name, r in zip(b.names, b.radius_m):
        rel = model.x0_host - centers[name]
        d = np.hypot(rel[:, 0], rel[:, 2]) - r
        assert d.min() == pytest.approx(1e-9, abs=1e-12)
    pin = cfg.cylinders["pin"]
    assert pin.speed_m_s == pytest.approx(0.763e-3 * SPEED_FACTOR) and pin.direction == (0.0, 0.0, -1.0)
    assert b.load_direction_host[b.names.index("pin")].tolist() == [0.0, 0.0, 1.0]  # reaction, upwards


SPEED_FACTOR = 50  # the scenario's default pin speed over the test's 0.763 mm/s


def test_tensile_strength_from_eq21_22():
    cfg = load_scenario("three_point_bending").config
    h = cfg.body.shape[2] * cfg.body.dx
    sigma_t = cfg.material.tensile_strength_from_flexural(h)
    assert round(sigma_t / 1e6, 2) == 2.31  # the paper's 2.31 MPa
    s0, sc = cfg.critical_stretch()
    assert s0 == pytest.approx(sigma_t / E) and sc == pytest.approx(-4 * s0)


# The coarse beam: 47 x 5 x 5 points at dx = 14 mm (the same span, supports and pin).
COARSE = ["body.spacing_m=0.014", "body.points=[47, 5, 5]", "cylinders.pin.center_m=[0.329, 0.035, 0.08]",
          "cylinders.support_left.center_m=[0.029, 0.035, -0.01]",
          "cylinders.support_right.center_m=[0.629, 0.035, -0.01]",
          "probes.midspan_deflection.point_m=[0.329, 0.035, 0.0]",
          "probes.over_left_support.point_m=[0.029, 0.035, 0.0]",
          "probes.over_right_support.point_m=[0.629, 0.035, 0.0]",
          "boundary.regions.symmetry.box_min_m=[0.325, -1.0, -1.0]",
          "boundary.regions.symmetry.box_max_m=[0.333, 1.0, 1.0]",
          "time.dt_s=5e-6", "output.snapshot_interval_s=0.0", "output.flush_interval_s=0.002"]


def timoshenko_stiffness():
    """P/delta of the simply supported beam (L = 0.6 m, b = h = 0.07 m) under a mid-span load,
    with the shear term: delta = P L^3 / (48 E I) + P L / (4 kappa G A), kappa = 5/6,
    G = E / (2 (1 + 1/4)); about 2.909e6 N/m."""
    from warp_pd.accuracy import beam_stiffness_theory

    k = beam_stiffness_theory(load_scenario("three_point_bending", COARSE).config)
    inertia = 0.07**4 / 12
    assert k == pytest.approx(1.0 / (0.6**3 / (48 * E * inertia) + 0.6 / (4 * (5 / 6) * (E / 2.5) * 0.07**2)))
    return k


@pytest.fixture(scope="module")
def coarse_elastic_run(tmp_path_factory):
    from warp_pd.runner import RunOptions, run_scenario, with_duration

    from .conftest import DEVICES

    # Elastic (no yield, no failure) and at 20x the test speed: 0.15 mm of pin travel in 10 ms,
    # a few periods of the beam's first mode (~240 Hz), which the fit over the window averages out.
    loaded = load_scenario("three_point_bending", COARSE + [
        "material.yield_strength_Pa=1e12", "material.flexural_strength_Pa=1e12",
        f"cylinders.pin.speed_m_s={20 * 0.763e-3}"])
    out = tmp_path_factory.mktemp("beam")
    return run_scenario(with_duration(loaded, 0.01), RunOptions(device=DEVICES[0], out_dir=out / "run", quiet=True))


def test_pin_force_is_the_summed_contact_force(coarse_elastic_run):
    import h5py

    with h5py.File(f"{coarse_elastic_run['run_dir']}/results.h5") as f:
        pin, left, right = f["pin/force"][:], f["support_left/force"][:], f["support_right/force"][:]
        contacts = f["pin/contacts"][:]
    assert pin.max() > 0 and contacts.max() > 0
    # The pin's load is the sum of Eq 15 over the points it relocated; with no other load on the
    # beam, momentum balance over the run makes the two supports carry it on average:
    # |mean(pin) - mean(left + right)| is the beam's mean momentum change, small against it.
    assert abs(pin.mean() - (left + right).mean()) < 0.1 * pin.mean()


def test_coarse_beam_stiffness_against_beam_theory(coarse_elastic_run):
    import h5py

    with h5py.File(f"{coarse_elastic_run['run_dir']}/results.h5") as f:
        t, force, deflection = f["time"][:], f["pin/force"][:], f["beam/midspan_deflection"][:]
    # (dF/dt) / (d delta/dt) over the window after the first 2 ms, as the summary computes it
    w = t > 2e-3
    k = np.polyfit(t[w], force[w], 1)[0] / np.polyfit(t[w], deflection[w], 1)[0]
    ratio = k / timoshenko_stiffness()
    # The elastic PD beam is softer than Timoshenko's: the study in docs/results.md measured
    # k/k_theory = 0.801 (5 points through the height) and 0.834 (10 points), elastic at 20x,
    # and 0.817-0.823 from 1x to 20x with plasticity at 5 points. This 5-point beam must lie in
    # its range, 0.801-0.823, widened by the scatter between fit windows (+-0.02).
    assert 0.78 < ratio < 0.84


def test_pin_force_is_the_sum_of_its_points_momentum_change(device):
    from .conftest import Sim

    cfg = load_scenario("three_point_bending", COARSE + [f"cylinders.pin.speed_m_s={20 * 0.763e-3}"]).config
    sim = Sim(cfg, device)
    model, state = sim.model, sim.state
    mass = RHO * model.volume_m3
    pin = model.cylinders.names.index("pin")
    top = model.x0_host[:, 2] > 0.035  # the pin touches only the upper half
    for _ in range(30):
        v_before = state.v.numpy().copy()
        sim.step()
        predicted = v_before + state.acceleration() * cfg.time.dt_s
        # Eq 15-16: F = -sum_k rho V (v_corrected - v_predicted) / dt over the pin's points, along
        # z (in x the symmetry plane also resets velocities, which is no contact force)
        expected = -(mass * (state.v.numpy() - predicted))[top].sum(axis=0) / cfg.time.dt_s
        assert state.cylinder_force.numpy()[pin][2] == pytest.approx(expected[2], rel=1e-4, abs=1e-6)
    assert state.contacts.numpy()[pin] > 0


def test_plot_writes_the_beam_figures(coarse_elastic_run):
    from typer.testing import CliRunner

    from warp_pd.cli import app

    result = CliRunner().invoke(app, ["plot", coarse_elastic_run["run_dir"]])
    assert result.exit_code == 0, result.output
    for name in ["load_deflection.png", "deflection_time.png"]:
        png = f"{coarse_elastic_run['run_dir']}/plots/{name}"
        assert open(png, "rb").read(8) == b"\x89PNG\r\n\x1a\n"


def test_stats_gives_the_beams_pin_load(coarse_elastic_run):
    # A scene whose loaded cylinder has no oscillator: stats gives the load statistics of the
    # summary's cylinder (the pin), with the summary's values, and no displacement columns.
    from typer.testing import CliRunner

    from warp_pd.cli import app

    result = CliRunner().invoke(app, ["stats", coarse_elastic_run["run_dir"]])
    assert result.exit_code == 0, result.output
    assert coarse_elastic_run["structure"] in result.output.splitlines()[0]
    row = [cell.strip() for cell in result.output.splitlines()[3].strip("|").split("|")]
    assert len(row) == 3  # until, F_max, F_mean
    assert float(row[1]) == pytest.approx(coarse_elastic_run["F_max_N"], rel=1e-3)  # printed to 4 digits
    assert float(row[2]) == pytest.approx(coarse_elastic_run["F_mean_N"], rel=1e-3)


def test_beam_theory_failure_load():
    # P = 2 sigma_t b h^2 / (3 L): sigma_t = 2.31 MPa (Eq 21-22 from sigma_f, the paper's value),
    # b = h = 70 mm, L = 0.6 m between the supports' axes: 880.4 N.
    from warp_pd.accuracy import beam_failure_load_theory

    cfg = load_scenario("three_point_bending").config
    sigma_t = cfg.material.tensile_strength_from_flexural(0.07)
    assert beam_failure_load_theory(cfg) == pytest.approx(2 * sigma_t * 0.07 * 0.07**2 / (3 * 0.6), rel=1e-9)
    assert beam_failure_load_theory(cfg) == pytest.approx(880.4, abs=0.1)
