"""A run's files as other tools read them: results.h5 in HDF5 1.10's format with CF units,
integer counts and time as a dimension scale; strict JSON in summary.json; a scenario.toml
that keeps its comments and parses back to the same scenario; sweep.h5 with numbers."""

import json
import shutil
import subprocess
from pathlib import Path

import h5py
import numpy as np
import pytest

from warp_pd.beam_layout import beam_overrides
from warp_pd.config import builtin_names, load_scenario, load_scenario_text
from warp_pd.runner import RunOptions, run_scenario, with_duration

ICE = ["body.points=[30, 30, 3]", "body.size_m=[2.6, 2.6, 0.26]", "cylinders.structure.center_m=[3.6, 1.3, 0.0]",
       "output.snapshot_interval_s=0.0", "output.flush_interval_s=0.01"]


def strict_json(path):
    """json.loads refusing NaN and Infinity, which strict JSON readers reject."""
    def refuse(name):
        raise ValueError(f"{name} is not JSON")
    return json.loads(path.read_text(), parse_constant=refuse)


@pytest.fixture(scope="module")
def ice_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("ice") / "run"
    run_scenario(with_duration(load_scenario("ice_column", ICE), 0.04), RunOptions(device="cpu", out_dir=out, quiet=True))
    return out


@pytest.fixture(scope="module")
def beam_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("beam") / "run"
    loaded = load_scenario("three_point_bending", beam_overrides(5) + ["output.snapshot_interval_s=0.0"])
    run_scenario(with_duration(loaded, 0.0005), RunOptions(device="cpu", out_dir=out, quiet=True))
    return out


def test_results_h5_units_counts_and_time_scale(ice_run):
    with h5py.File(ice_run / "results.h5", "r") as f:
        names = []
        f.visititems(lambda k, v: names.append(k) if isinstance(v, h5py.Dataset) else None)
        assert "time" in names and f["time"].is_scale
        for name in names:
            ds = f[name]
            assert "units" in ds.attrs and "description" in ds.attrs, name
            if name != "time":
                assert ds.dims[0][0] == f["time"], name  # the series are functions of time
        for name in ("ice/broken_bonds", "structure/contacts"):
            assert f[name].dtype.kind == "i", name
        assert f["ice/broken_bonds"][-1] > 0
        assert f.attrs["finished"] == 1
        for key in ("device_name", "python_version", "numpy_version", "h5py_version", "command_line"):
            assert str(f.attrs[key]), key


def test_every_hdf5_write_keeps_to_the_1_10_format(monkeypatch, tmp_path):
    """Every HDF5 file a run (with a checkpoint) writes or appends to is opened with libver
    bounds (v110, v110): the objects are then encoded as HDF5 1.10 reads them, where the
    default upper bound lets a newer library (this h5py links HDF5 2.x) use its own formats."""
    opened = []
    real_file = h5py.File

    def recording_file(name, mode="r", *args, **kwargs):
        if mode != "r":
            opened.append((Path(name).name, kwargs.get("libver")))
        return real_file(name, mode, *args, **kwargs)

    monkeypatch.setattr(h5py, "File", recording_file)
    loaded = with_duration(load_scenario("bar", ["output.snapshot_interval_s=0.0"]), 0.001)
    run_scenario(loaded, RunOptions(device="cpu", out_dir=tmp_path / "run", quiet=True, checkpoint_every_s=1e-9))
    names = {name for name, _ in opened}
    assert {"results.h5.tmp", "results.h5", "checkpoint.h5.tmp"} <= names
    assert all(libver == ("v110", "v110") for _, libver in opened), opened


@pytest.mark.skipif(shutil.which("h5dump") is None, reason="h5dump is not installed")
def test_h5dump_reads_every_attribute(ice_run):
    for name in ("results.h5", "checkpoint.h5"):
        path = ice_run / name
        if path.exists():
            done = subprocess.run(["h5dump", "-A", str(path)], capture_output=True, text=True)
            assert done.returncode == 0 and "error" not in done.stderr.lower(), done.stderr


def test_summary_json_is_strict_with_nulls_where_nothing_applies(beam_run, ice_run):
    beam = strict_json(beam_run / "summary.json")
    # the beam has no oscillator: its statistics do not apply
    for key in ("u_max_m", "u_mean_m", "a_max_m_s2", "velocity_coefficient"):
        assert beam[key] is None, key
    assert beam["dt_stable_sdof_s"] is None  # no oscillator: an infinite limit, not Infinity
    ice = strict_json(ice_run / "summary.json")
    assert isinstance(ice["u_max_m"], float) and ice["u_max_m"] > 0
    for summary in (beam, ice):
        assert isinstance(summary["steps"], int) and isinstance(summary["broken_bonds"], int)
        assert isinstance(summary["particles"], int)
    assert ice["scenario"] == "ice_column" and ice["scenario_source"] == "builtin:ice_column"
    assert ice["started_at"] <= ice["finished_at"]


@pytest.mark.parametrize("name", builtin_names())
def test_overrides_keep_the_toml_text_and_round_trip(name):
    loaded = load_scenario(name, ['scenario.description="""two\nlines with "quotes"."""', "time.duration_s=0.5",
                                  'numerics.precision="float64"', "output.flush_interval_s=0.01"])
    again = load_scenario_text(loaded.text, "stored")
    assert again.config == loaded.config
    assert again.config.scenario.description == 'two\nlines with "quotes".'
    # the built-in's comments survive: every comment line of the original is still there
    original = load_scenario(name).text
    comments = [ln.strip() for ln in original.splitlines() if ln.strip().startswith("#")]
    assert all(c in loaded.text for c in comments)


def test_sweep_h5_numbers_with_units(tmp_path):
    from warp_pd.sweep import write_tables

    records = [{"case": "a", "cylinders.structure.speed_m_s": "0.3", "body.layers": "3", "F_mean_N": 120.5,
                "status": "ran", "error": ""},
               {"case": "b", "cylinders.structure.speed_m_s": "0.5", "body.layers": "4", "F_mean_N": None,
                "status": "failed", "error": "boom"}]
    write_tables(tmp_path, records)
    with h5py.File(tmp_path / "sweep.h5", "r") as f:
        assert f["cylinders.structure.speed_m_s"][:].tolist() == [0.3, 0.5]
        assert f["cylinders.structure.speed_m_s"].attrs["units"] == "m/s"
        assert f["body.layers"].dtype.kind == "i" and f["body.layers"][:].tolist() == [3, 4]
        assert f["F_mean_N"].attrs["units"] == "N" and np.isnan(f["F_mean_N"][1])
        assert f["status"].asstr()[:].tolist() == ["ran", "failed"]
        assert "warp_pd_version" in f.attrs and "command_line" in f.attrs
