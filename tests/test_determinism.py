"""Repeatability: in deterministic mode two runs of a contact case give bit-identical series
on any device; the CPU always does (its atomics are plain ordered adds)."""

import h5py
import numpy as np
import pytest

from warp_pd.config import load_scenario
from warp_pd.runner import RunOptions, run_scenario, with_duration

KEYS = ("structure/force", "structure/u", "structure/a", "ice/damage_mean", "ice/broken_bonds")


def series(device, out, deterministic):
    loaded = with_duration(load_scenario("ice_column", [
        "body.points=[30, 30, 3]", "body.size_m=[2.6, 2.6, 0.26]", "cylinders.structure.center_m=[3.6, 1.3, 0.0]",
        "output.snapshot_interval_s=0.0", "output.flush_interval_s=0.01",
        f"numerics.deterministic={'true' if deterministic else 'false'}"]), 0.04)
    run_scenario(loaded, RunOptions(device=device, out_dir=out, quiet=True))
    with h5py.File(out / "results.h5", "r") as f:
        return {k: f[k][:] for k in KEYS}


def test_deterministic_mode_repeats_bit_identically(device, tmp_path):
    a = series(device, tmp_path / "a", True)
    b = series(device, tmp_path / "b", True)
    assert a["structure/force"].max() > 0  # the cylinder crushed ice: contact atomics were exercised
    for k in KEYS:
        assert np.array_equal(a[k], b[k]), k


def test_default_mode_agrees_with_deterministic_mode(device, tmp_path):
    """Without it, CUDA adds the contact forces in arrival order: the load differs in the last
    bits and the chaotic crushing can let that grow, so only the statistics are compared. On an
    H100 the 10 s ice case gave F_max identical in both modes and F_mean 0.6% apart; round-off
    alone spreads F_max by 2% and F_mean by 12% over 10 s (docs/accuracy.md), less over this
    0.04 s run, so 5% bounds the chaos here."""
    a = series(device, tmp_path / "a", True)
    b = series(device, tmp_path / "b", False)
    assert b["structure/force"].max() == pytest.approx(a["structure/force"].max(), rel=0.05)
    assert b["structure/force"].mean() == pytest.approx(a["structure/force"].mean(), rel=0.05)
