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


def test_fixed_point_bounds():
    """The contact quantum q = n m R / 2^62 keeps the largest possible sum (every point of the
    body shifted by the radius) at 2^62 quanta, below int64's 2^63; a bond of a point with
    `count` bonds is round(2^32 / count) damage quanta, so a point with all bonds broken is
    within count / 2 quanta of 2^32."""
    from warp_pd.kernels.fixed_point import DAMAGE_ONE, MAX_POINTS, push_quantum_kg_m

    n, m, r = 24_300, 0.6, 1.0
    q = push_quantum_kg_m(n, m, r)
    assert n * m * r / q == pytest.approx(2.0**62, rel=1e-12) and 2.0**62 < 2.0**63 - 1
    for count in (1, 7, 118, 122, 980):
        whole = count * round(DAMAGE_ONE / count)
        assert abs(whole - DAMAGE_ONE) <= count / 2
    # n points fully damaged, each at most count/2 quanta over 2^32: below int64's range
    assert MAX_POINTS * (DAMAGE_ONE + 1000) < 2**63


def test_a_body_beyond_the_fixed_point_range_is_refused(monkeypatch):
    import warp_pd.model as model_module
    from warp_pd.errors import WarpPdError

    from .conftest import make_scenario

    monkeypatch.setattr(model_module, "MAX_POINTS", 100)
    with pytest.raises(WarpPdError, match="at most 100"):
        model_module.build_model(make_scenario(), "cpu")  # 6 x 5 x 4 = 120 points
