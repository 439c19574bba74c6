"""Repeatability: two default runs of a contact case give bit-identical series on any device.
The contact force and the damage sums are integer (fixed-point) sums, which add exactly in
whatever order CUDA's threads arrive (kernels/fixed_point.py); the lanes of the bond forces
are added in a fixed order."""

import h5py
import numpy as np
import pytest

from warp_pd.config import load_scenario
from warp_pd.runner import RunOptions, run_scenario, with_duration

KEYS = ("structure/force", "structure/u", "structure/a", "ice/damage_mean", "ice/broken_bonds")


def series(device, out, *sets):
    loaded = with_duration(load_scenario("ice_column", [
        "body.points=[30, 30, 3]", "body.size_m=[2.6, 2.6, 0.26]", "cylinders.structure.center_m=[3.6, 1.3, 0.0]",
        "output.snapshot_interval_s=0.0", "output.flush_interval_s=0.01", *sets]), 0.04)
    run_scenario(loaded, RunOptions(device=device, out_dir=out, quiet=True))
    out_series = {}
    with h5py.File(out / "results.h5", "r") as f:
        f.visititems(lambda k, v: out_series.__setitem__(k, v[()]) if isinstance(v, h5py.Dataset) else None)
    return out_series


def test_default_runs_repeat_bit_identically(device, tmp_path):
    a = series(device, tmp_path / "a")
    b = series(device, tmp_path / "b")
    assert a["structure/force"].max() > 0  # the cylinder crushed ice: the contact sums were exercised
    assert a["ice/broken_bonds"].max() > 0  # and bonds broke: the damage sums too
    assert sorted(a) == sorted(b)
    for k in a:
        assert np.array_equal(a[k], b[k]), k


def test_deterministic_mode_makes_the_energy_series_repeat(device, tmp_path):
    """The energy series' sums are the one float atomic left; numerics.deterministic orders them."""
    sets = ("output.energy_series=true", "numerics.deterministic=true")
    a = series(device, tmp_path / "a", *sets)
    b = series(device, tmp_path / "b", *sets)
    energy = [k for k in a if "energy" in k]
    assert energy
    for k in energy + list(KEYS):
        assert np.array_equal(a[k], b[k]), k


def test_the_contact_sum_at_its_bound(device):
    """Every point of a block shifted out by almost the whole radius, all along +x: the largest
    sum a body can put on a cylinder, n m R, which the quantum q = n m R_max / 2^62 maps to
    just under 2^62 quanta (int64 holds 2^63). The decoded force must be the float64 sum
    F = -sum_k m d_k / dt^2 to within the rounding, n q / (2 dt^2), with no overflow."""
    from warp_pd.kernels.integrate import relocate_into_cylinders

    from .conftest import Sim, make_scenario

    cfg = make_scenario(numerics={"precision": "float64"},
                        cylinders={"pin": {"diameter_m": 2.0, "axis": [0.0, 0.0, 1.0], "center_m": [3.0, 0.25, 0.0]}})
    sim = Sim(cfg, device)
    model, state, dt = sim.model, sim.state, sim.dt_s
    center, radius = state.cylinder_center.numpy()[0], 1.0
    x0 = model.x0_host
    offset = 1e-6 * (1.0 + np.arange(model.n_points) / model.n_points)  # each just +x of the axis
    target = np.column_stack([np.full(model.n_points, center[0]) + offset, np.full(model.n_points, center[1]),
                              x0[:, 2]])
    state.u.assign(target - x0)
    relocate_into_cylinders(model, state, dt)
    shift_x = radius - offset  # each point moved out along +x by R - d0
    expected = -model.point_mass_kg * shift_x.sum() / dt**2
    force = state.cylinder_forces_N(model, dt)[0]
    q = model.push_quantum_kg_m
    assert abs(state.cylinder_push.numpy()[0]) > 0.99 * 2**62  # at the bound, and it held
    assert force[0] == pytest.approx(expected, rel=1e-12, abs=model.n_points * q / (2 * dt**2))
    assert force[1] == pytest.approx(0.0, abs=model.n_points * q / (2 * dt**2))


def test_damage_quanta_stay_in_range():
    """A bond of a point with `count` bonds is round(2^32 / count) damage quanta, so a fully
    damaged point is within count / 2 quanta of 2^32, and MAX_POINTS of them fit int64."""
    from warp_pd.kernels.fixed_point import DAMAGE_ONE, MAX_POINTS

    for count in (1, 7, 118, 122, 980):
        assert abs(count * round(DAMAGE_ONE / count) - DAMAGE_ONE) <= count / 2
    assert MAX_POINTS * (DAMAGE_ONE + 1000) < 2**63


def test_a_body_beyond_the_fixed_point_range_is_refused(monkeypatch):
    import warp_pd.model as model_module
    from warp_pd.errors import WarpPdError

    from .conftest import make_scenario

    monkeypatch.setattr(model_module, "MAX_POINTS", 100)
    with pytest.raises(WarpPdError, match="at most 100"):
        model_module.build_model(make_scenario(), "cpu")  # 6 x 5 x 4 = 120 points
