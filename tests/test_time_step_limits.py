"""Runs at 0.9x and 1.1x the sharp stable limit 2/omega_max: the first stays bounded, the
second is refused up front, and when forced is stopped by the instability check with a clear
message, its results readable."""

import subprocess
import sys

import h5py
import numpy as np

from warp_pd.config import load_scenario
from warp_pd.model import build_model
from warp_pd.stability import stable_steps

from .conftest import DEVICES
from .test_cli import GOOD


def scene(tmp_path, elastic=False):
    path = tmp_path / "impact.toml"
    # the cylinder starts touching the block, held at its far face, and drives into it: every mode is excited
    text = (GOOD.replace("speed_m_s = 0.5", "speed_m_s = 2.0\nstandoff_m = 0.0")
            .replace("duration_s = 2.0e-4", "duration_s = 0.1")
            .replace("[cylinders.structure]", "[boundary]\nfixed_faces = [\"x-\"]\nfixed_layers = 1\n[cylinders.structure]"))
    if elastic:
        # Without bond failure the unstable mode grows until it overflows; with failure it would
        # break the bonds it stretches instead (spurious damage, which the up-front refusal prevents).
        text = text.replace("compressive_strength_Pa = 3.07e6\n", "")
    path.write_text(text)
    sharp = stable_steps(build_model(load_scenario(str(path)).config, DEVICES[0])).sharp_s
    return path, sharp


def run(path, out, dt, *extra):
    return subprocess.run([sys.executable, "-m", "warp_pd.cli", "scenario", str(path), "--out", str(out), "--quiet",
                           "--device", DEVICES[0], "--set", f"time.dt_s={dt!r}", *extra],
                          capture_output=True, text=True, timeout=600)


def test_just_under_the_sharp_limit_stays_bounded(tmp_path):
    path, sharp = scene(tmp_path)
    result = run(path, tmp_path / "under", 0.9 * sharp)
    assert result.returncode == 0, result.stderr
    with h5py.File(tmp_path / "under" / "results.h5") as f:
        force = f["structure/force"][:]
    # bounded: the load stays within a few times rho V v0 / dt per contact point, never inf/NaN
    assert np.isfinite(force).all()
    assert np.abs(force).max() < 1e3 * 920.0 * 0.1**3 * 2.0 / (0.9 * sharp)


def test_just_over_the_sharp_limit_is_refused_then_caught(tmp_path):
    path, sharp = scene(tmp_path, elastic=True)
    refused = run(path, tmp_path / "refused", 1.1 * sharp)
    assert refused.returncode == 2 and "sharp stable limit" in refused.stderr
    assert not (tmp_path / "refused").exists()
    forced = run(path, tmp_path / "forced", 1.1 * sharp, "--set", "time.allow_unstable_dt=true")
    assert forced.returncode == 2, forced.stderr
    assert "non-finite" in forced.stderr and "unstable" in forced.stderr and "Traceback" not in forced.stderr
    assert not (tmp_path / "forced" / "summary.json").exists()
    with h5py.File(tmp_path / "forced" / "results.h5") as f:
        assert f["time"].shape[0] > 0  # what was written before the blow-up stays readable


def test_energy_growth_is_caught_before_overflow(tmp_path):
    # Checked at every flush (here every 10 steps): the unstable mode's kinetic energy outgrows
    # the work the cylinder did long before the displacements overflow to inf/NaN.
    path, sharp = scene(tmp_path, elastic=True)
    forced = run(path, tmp_path / "forced", 1.1 * sharp, "--set", "time.allow_unstable_dt=true",
                 "--set", f"output.flush_interval_s={10 * 1.1 * sharp!r}")
    assert forced.returncode == 2, forced.stderr
    assert "kinetic energy" in forced.stderr and "creating energy" in forced.stderr
    assert not (tmp_path / "forced" / "summary.json").exists()
