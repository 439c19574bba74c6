"""`warp-pd sweep`: run directories per case, a gathered table, resumability, failures kept to
their case, and a two-worker Dask LocalCluster agreeing with the sequential sweep."""

import json
from pathlib import Path

import pytest

from warp_pd.config import load_scenario
from warp_pd.sweep import Sweep, make_cases, parse_grid, read_table, split_values

# A coarse, short ice case: 2.6 m x 2.6 m sheet at the base case's dx, 30 ms of contact.
SMALL = ["body.points=[30, 30, 3]", "body.size_m=[2.6, 2.6, 0.26]", "cylinders.structure.center_m=[3.6, 1.3, 0.0]",
         "output.snapshot_interval_s=0.0", "output.flush_interval_s=0.01"]
GRID = ["cylinders.structure.diameter_m=1.2,2.0", "body.layers=2,3"]


def sweep(out: Path, grid=GRID, workers=0) -> list[dict]:
    return Sweep("ice_column", parse_grid(grid), out, SMALL, "cpu", 0.03, workers).run(say=lambda s: None)


def test_grid_values_split_outside_brackets():
    assert split_values("1.2,[1, 2, 3],'a,b'") == ["1.2", "[1, 2, 3]", "'a,b'"]


def test_thickness_in_layers_and_metres_keeps_the_spacing():
    base = load_scenario("ice_column")
    dx = base.config.body.dx
    for grid, layers in ((["body.layers=4"], 4), (["body.thickness_m=0.35"], 4), (["body.thickness_m=0.26"], 3)):
        (case,) = make_cases(base, parse_grid(grid), [])
        body = load_scenario("ice_column", list(case.overrides)).config.body
        assert body.shape == (90, 90, layers)
        assert body.dx == pytest.approx(dx, rel=1e-12)
        assert body.size_m[2] == pytest.approx(layers * dx, rel=1e-12)


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    return out, sweep(out)


def test_sweep_writes_one_run_per_case_and_a_table_of_their_summaries(finished):
    out, records = finished
    assert [r["status"] for r in records] == ["ran"] * 4
    rows = read_table(out)
    assert len(rows) == 4 and (out / "sweep.h5").is_file()
    for row in rows:
        run = out / row["case"]
        summary = json.loads((run / "summary.json").read_text())
        assert (run / "results.h5").is_file()
        for key in ("F_max_N", "F_mean_N", "u_max_m", "velocity_coefficient"):
            assert row[key] == pytest.approx(summary[key], rel=1e-12)
        config = load_scenario(str(run / "scenario.toml")).config
        assert row["D_m"] == config.cylinders["structure"].diameter_m
        assert row["layers"] == config.body.shape[2]
    # Thicker ice carries a larger load: the same cylinder crushes more points at once.
    by = {(r["D_m"], r["layers"]): r for r in rows}
    assert by[(2.0, 3)]["F_max_N"] > by[(2.0, 2)]["F_max_N"]


def test_rerunning_a_finished_sweep_does_no_work(finished):
    out, _ = finished
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("*/summary.json")}
    records = sweep(out)
    assert [r["status"] for r in records] == ["skipped"] * 4
    assert {p: p.stat().st_mtime_ns for p in out.glob("*/summary.json")} == stamps


def test_a_bad_value_is_refused_before_any_case_runs(tmp_path):
    from warp_pd.errors import WarpPdError

    with pytest.raises(WarpPdError, match="diameter_m") as err:
        sweep(tmp_path / "sw", ["cylinders.structure.diameter_m=2.0,-1.0"])
    assert "1 of 2 cases" in str(err.value) and "> 0" in str(err.value)
    assert not (tmp_path / "sw").exists() or not any(p.is_dir() for p in (tmp_path / "sw").iterdir())


def test_local_dask_cluster_gives_the_sequential_table(finished, tmp_path):
    pytest.importorskip("dask.distributed")
    out, sequential = finished
    parallel = sweep(tmp_path, workers=2)
    assert [r["status"] for r in parallel] == ["ran"] * 4
    keys = ("F_max_N", "F_mean_N", "u_max_m", "u_mean_m", "a_max_m_s2", "broken_bonds")
    for a, b in zip(sequential, parallel):
        assert a["case"] == b["case"]
        for k in keys:  # the same kernels on the same device: the same numbers
            assert b[k] == pytest.approx(a[k], rel=1e-6, abs=1e-12), k


def test_sweep_plots_the_paper_figures(finished):
    from warp_pd.sweep_plots import plot_sweep

    out, _ = finished
    names = {p.name for p in plot_sweep(out)}
    assert {"forces_vs_diameter.png", "forces_vs_thickness.png", "displacements_vs_diameter.png",
            "pressure_vs_area.png", "peak_ratio_vs_speed_over_thickness.png"} <= names
    assert all((out / "plots" / n).stat().st_size > 1000 for n in names)


def test_a_sweep_of_any_field_has_figures(tmp_path):
    """A sweep that varies no D, T or v0 (the bar over its duration) still plots each metric
    against the swept field, with generic labels."""
    from warp_pd.sweep_plots import plot_sweep

    Sweep("bar", parse_grid(["time.duration_s=0.002,0.003"]), tmp_path, ["output.snapshot_interval_s=0.0"]).run(
        say=lambda text: None)
    names = {p.name for p in plot_sweep(tmp_path)}
    assert "F_max_N_vs_time_duration_s.png" in names
