"""The beam validation case: geometry, Eq 21-22, the pin's reported force, and pre-crack
stiffness of a coarse beam against beam theory."""


import numpy as np
import pytest

from warp_pd.beam_layout import beam_overrides, contact_line_span_m
from warp_pd.config import load_scenario
from warp_pd.kernels.types import HELD_ELASTIC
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
    assert span == pytest.approx(86 * 0.007, abs=1e-12)  # 43 spacings either side of mid-span
    mid = 0.5 * (model.x0_host[:, 0].min() + model.x0_host[:, 0].max())
    assert centers["pin"][0] == pytest.approx(mid) and centers["pin"][2] > model.x0_host[:, 2].max()
    assert centers["support_left"][2] < model.x0_host[:, 2].min()
    # every cylinder starts touching the beam (standoff 1 nm): no gap to close, no impact
    for name, r in zip(b.names, b.radius_m):
        rel = model.x0_host - centers[name]
        d = np.hypot(rel[:, 0], rel[:, 2]) - r
        assert d.min() == pytest.approx(1e-9, abs=1e-12)
    # held elastic within 15 mm of each cylinder: under a line contact the top row would
    # otherwise yield at sigma_s b dx and the pin sink in before the beam bends to failure
    zone = np.zeros(model.n_points, dtype=bool)
    for name, r in zip(b.names, b.radius_m):
        rel = model.x0_host - centers[name]
        zone |= np.hypot(rel[:, 0], rel[:, 2]) - r <= 0.015
    assert (model.unbreakable.numpy() == np.where(zone, HELD_ELASTIC, 0)).all() and zone.sum() > 0
    pin = cfg.cylinders["pin"]
    assert pin.speed_m_s == pytest.approx(0.763e-3 * SPEED_FACTOR) and pin.direction == (0.0, 0.0, -1.0)
    assert b.load_direction_host[b.names.index("pin")].tolist() == [0.0, 0.0, 1.0]  # reaction, upwards


SPEED_FACTOR = 10  # the scenario's default pin speed over the test's 0.763 mm/s


def test_tensile_strength_from_eq21_22():
    cfg = load_scenario("three_point_bending").config
    h = cfg.body.shape[2] * cfg.body.dx
    sigma_t = cfg.material.tensile_strength_from_flexural(h)
    assert round(sigma_t / 1e6, 2) == 2.31  # the paper's 2.31 MPa
    s0, sc = cfg.critical_stretch()
    assert s0 == pytest.approx(sigma_t / E) and sc == pytest.approx(-4 * s0)


# The coarse beam: 47 x 5 x 5 points at dx = 14 mm, supports 21 spacings either side of the
# mid-span column (0.588 m apart).
COARSE = beam_overrides(5) + ["output.snapshot_interval_s=0.0", "output.flush_interval_s=0.002"]


@pytest.mark.parametrize("height_points", [5, 10, 20, 40])
def test_pin_and_supports_sit_over_lattice_columns(height_points):
    cfg = load_scenario("three_point_bending", beam_overrides(height_points)).config
    body = cfg.body
    columns = body.origin_m[0] + (np.arange(body.shape[0]) + 0.5) * body.dx
    for name, cyl in cfg.cylinders.items():
        assert np.abs(columns - cyl.center_m[0]).min() < 1e-9 * body.dx, name
    mid = 0.5 * body.shape[0] * body.dx
    assert cfg.cylinders["pin"].center_m[0] == pytest.approx(mid, abs=1e-12)
    # the span is the whole number of spacings nearest the test's 0.6 m: within one dx of it
    assert abs(contact_line_span_m(cfg) - 0.6) <= body.dx


def test_the_shipped_beam_is_the_layout_at_ten_points():
    shipped = load_scenario("three_point_bending").config
    laid_out = load_scenario("three_point_bending", beam_overrides(10)).config
    assert shipped.body.shape == laid_out.body.shape and shipped.body.dx == pytest.approx(laid_out.body.dx)
    for name in shipped.cylinders:
        assert shipped.cylinders[name].center_m[0] == pytest.approx(laid_out.cylinders[name].center_m[0], abs=1e-12)
    for name in shipped.probes:
        assert shipped.probes[name].point_m == pytest.approx(laid_out.probes[name].point_m, abs=1e-12)
    assert shipped.time.dt_s == pytest.approx(laid_out.time.dt_s)


def test_beam_theory_uses_the_contact_lines():
    """A support whose axis is off the lattice touches the nearest column (or, halfway between
    two, both): theory's span is between the lines it touches, not between the axes."""
    base = load_scenario("three_point_bending", beam_overrides(5)).config
    dx = base.body.dx
    left = base.cylinders["support_left"].center_m[0]
    right = base.cylinders["support_right"].center_m[0]
    off = load_scenario("three_point_bending", beam_overrides(5) + [
        f"cylinders.support_left.center_m=[{left + 0.3 * dx!r}, 0.035, -0.01]",
        f"cylinders.support_right.center_m=[{right + 0.5 * dx!r}, 0.035, -0.01]"]).config
    assert contact_line_span_m(base) == pytest.approx(42 * dx)
    # left: still its column (0.3 dx away, the next is 0.7 dx); right: halfway, the two columns' middle
    assert contact_line_span_m(off) == pytest.approx(42.5 * dx)


@pytest.mark.parametrize("period_s", [0.6e-3, 1.1e-3, 2.0e-3])
@pytest.mark.parametrize("phase", [0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
def test_failure_load_is_read_off_the_trend_not_the_ringing(phase, period_s):
    """A load rising as P(t) = a t - b t^2 (bending over, as yield makes it) with ringing of
    amplitude A = 60 N and a period of 0.6-2 ms (3.7-12.5 periods in the fit's window): the
    quadratic fit over [t_fail/4, t_fail] leaves under 0.42 A of the ringing at its end (the
    residue of a least-squares quadratic against a sinusoid, worst case), where the largest
    value rides a peak."""
    from warp_pd.config import Failure
    from warp_pd.failure import failure_summary

    t = np.arange(0, 0.01, 1e-6)
    trend = 1e5 * t - 2e6 * t**2  # 800 N at t = 10 ms
    amplitude = 60.0
    force = trend + amplitude * np.sin(2 * np.pi * t / period_s + phase)
    broken = np.where(t >= t[-200], 5, 0)
    force[-200:] *= 0.2  # the crack: the load drops
    cfg = Failure(cylinder="pin", load_drop_fraction=0.5, smoothing_s=1e-4)
    out = failure_summary(t, force, None, broken, cfg, 1e-6)
    end = len(t) - 200
    assert out["t_fail_s"] == pytest.approx(t[end])
    assert abs(out["P_fail_N"] - trend[end]) < 0.42 * amplitude
    # the largest smoothed load before the break: the trend's end plus whatever peak is near it
    assert out["P_peak_before_break_N"] >= out["P_fail_N"] - 0.42 * amplitude


def timoshenko_stiffness():
    """P/delta of the simply supported beam (L = 0.588 m, b = h = 0.07 m) under a mid-span load,
    with the shear term: delta = P L^3 / (48 E I) + P L / (4 kappa G A), kappa = 5/6,
    G = E / (2 (1 + 1/4)); about 3.08e6 N/m."""
    from warp_pd.accuracy import beam_stiffness_theory

    k = beam_stiffness_theory(load_scenario("three_point_bending", COARSE).config)
    inertia, span = 0.07**4 / 12, 42 * 0.014
    assert k == pytest.approx(1.0 / (span**3 / (48 * E * inertia) + span / (4 * (5 / 6) * (E / 2.5) * 0.07**2)))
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
    # The elastic PD beam without surface correction is softer than Timoshenko's: the
    # quasi-static (5x) study in docs/results.md measured k/k_theory = 0.635 at 5 points through
    # the height and 0.798 at 10, supports over lattice columns. This 20x fit over 8 ms must lie
    # within the fit-window scatter of the ringing at 20x (+-0.05) of the 5x value.
    assert 0.585 < ratio < 0.685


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
        assert state.cylinder_forces_N(model, sim.dt_s)[pin][2] == pytest.approx(expected[2], rel=1e-4, abs=1e-6)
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
    # b = h = 70 mm, L = 86 dx = 0.602 m between the supports' contact lines: 877.4 N.
    from warp_pd.accuracy import beam_failure_load_theory

    cfg = load_scenario("three_point_bending").config
    sigma_t = cfg.material.tensile_strength_from_flexural(0.07)
    assert beam_failure_load_theory(cfg) == pytest.approx(2 * sigma_t * 0.07 * 0.07**2 / (3 * 0.602), rel=1e-9)
    assert beam_failure_load_theory(cfg) == pytest.approx(877.4, abs=0.1)
