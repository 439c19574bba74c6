"""The Python API: load with changed fields, run on a device, read the run back; the example
script runs as a user would run it."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import warp_pd
from warp_pd.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]


def test_load_applies_changes_of_any_toml_type():
    sc = warp_pd.load("ice_column", {"time.duration_s": 0.25, "body.points": (30, 30, 3),
                                     "body.size_m": [2.6, 2.6, 0.26], "numerics.precision": "float64",
                                     "output.energy_series": True})
    c = sc.config
    assert c.time.duration_s == 0.25 and c.body.shape == (30, 30, 3)
    assert c.numerics.precision == "float64" and c.output.energy_series is True
    with pytest.raises(ConfigError, match="time.dt_s"):
        warp_pd.load("ice_column", {"time.dt_s": -1.0})


def test_run_returns_the_summary_and_the_series(device, tmp_path):
    sc = warp_pd.load("bar", {"time.duration_s": 0.001, "output.snapshot_interval_s": 0.0})
    run = warp_pd.run(sc, device=device, out=tmp_path / "run")
    assert run.summary["steps"] == 100 and run.summary["device"] == device
    assert len(run.time_s) == 101 and np.allclose(np.diff(run.time_s), sc.config.time.dt_s)  # t = 0 ... 100 dt
    # the platen pushes the bar: a load on it from the first contact
    assert run.series["platen/force"].max() > 0
    again = warp_pd.open_run(tmp_path / "run")
    assert again.summary == run.summary and np.array_equal(again.series["platen/force"], run.series["platen/force"])


def test_the_example_script_writes_its_figure(tmp_path):
    out = tmp_path / "example"
    done = subprocess.run([sys.executable, str(ROOT / "examples" / "ice_load_history.py"), "--duration", "0.03",
                           "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert (out / "ice_load_history.png").stat().st_size > 10_000 and "F_max" in done.stdout
