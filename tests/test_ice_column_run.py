"""A short run of the paper's scenario writes every output; CPU and CUDA agree."""

import json

import h5py
import numpy as np
import pytest

from warp_pd.config import load_scenario
from warp_pd.io import vtk_writer
from warp_pd.runner import RunOptions, run_scenario, with_duration

DURATION = 0.03  # [s]: 300 steps, the cylinder meets the ice at ~0.02 s


def short_run(device, out):
    loaded = with_duration(load_scenario("ice_column", ["output.snapshot_interval_s=0.01",
                                                         "output.flush_interval_s=0.005"]), DURATION)
    return run_scenario(loaded, RunOptions(device=device, out_dir=out, quiet=True))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    from .conftest import DEVICES

    return {d: (short_run(d, tmp_path_factory.mktemp(d.replace(":", ""))), ) for d in DEVICES}


def test_short_run_writes_every_output(runs, device):
    summary = runs[device][0]
    out = summary["run_dir"]
    on_disk = json.loads(open(f"{out}/summary.json").read())
    for key in ["F_max_N", "F_mean_N", "u_max_m", "u_mean_m", "a_max_m_s2", "velocity_coefficient",
                "duration_s", "steps", "dt_s", "dt_stable_s", "dt_stable_eq20_s", "particles", "bonds",
                "wall_s", "device"]:
        assert key in on_disk
    assert on_disk["steps"] == 300 and on_disk["particles"] == 24300
    assert on_disk["F_max_N"] > 0  # the structure was hit
    with h5py.File(f"{out}/results.h5", "r") as f:
        t = f["time"][:]
        # rows at t = 0, dt, ..., 300 dt: the series ends at the final state, as the snapshots do
        assert len(t) == 301 and np.allclose(np.diff(t), 1e-4) and t[-1] == pytest.approx(0.03)
        for name in ["structure/force", "structure/u", "structure/v", "structure/a", "ice/damage_mean",
                     "ice/broken_bonds"]:
            assert f[name].shape == (301,) and "units" in f[name].attrs
        assert f["structure/force"][:].max() == pytest.approx(on_disk["F_max_N"])
        assert "[cylinders.structure]" in f.attrs["scenario_toml"]
        assert f.attrs["dt_stable_s"] == pytest.approx(on_disk["dt_stable_s"])
    if vtk_writer.available():
        check_paraview_series(f"{out}/snapshots", [0.0, 0.01, 0.02, 0.03], on_disk["particles"])


def check_paraview_series(directory, times, n_points):
    """What ParaView shows on opening series.pvd: one multiblock per time with blocks named
    `ice` and `structure`, `damage` the active scalar, each file's TimeValue its time, the
    cylinder as long as the sheet is thick (0.26 m along its z axis) and centred on it."""
    import pyvista

    reader = pyvista.PVDReader(f"{directory}/series.pvd")
    assert reader.time_values == pytest.approx(times)
    for t in (times[0], times[-1]):
        reader.set_active_time_value(t)
        step = reader.read()[0]
        assert step.keys() == ["ice", "structure"]
        ice, structure = step["ice"], step["structure"]
        assert ice.n_points == n_points and ice.active_scalars_name == "damage"
        for field in ["displacement_m", "velocity_m_s", "damage", "broken_bonds", "reference_position_m",
                      "point_id", "strain_energy_density_J_m3", "plastic_stretch_mean"]:
            assert field in ice.point_data, field
        # the held faces x-, y-, y+ are marked (a scene that holds nothing has no such field)
        assert 0 < ice.point_data["held"].sum() < n_points
        for block in (ice, structure):
            assert block.field_data["TimeValue"][0] == pytest.approx(t)
        z_lo, z_hi = structure.bounds[4], structure.bounds[5]
        assert z_hi - z_lo == pytest.approx(0.26, rel=1e-6) and 0.5 * (z_lo + z_hi) == pytest.approx(0.13, rel=1e-6)


def test_cpu_and_cuda_agree(runs):
    if "cuda:0" not in runs or "cpu" not in runs:
        pytest.skip("needs both the CPU and a CUDA device")
    cpu, gpu = runs["cpu"][0], runs["cuda:0"][0]
    with h5py.File(f"{cpu['run_dir']}/results.h5") as a, h5py.File(f"{gpu['run_dir']}/results.h5") as b:
        u_cpu, u_gpu = a["structure/u"][:], b["structure/u"][:]
    # Until bonds start breaking the two differ only by float32 rounding (~1e-6 relative);
    # after, a bond that breaks a step earlier on one device moves the force locally. Over
    # 300 steps the structure displacement (an integral of the force) stays within 1%.
    assert np.abs(u_cpu - u_gpu).max() <= 0.01 * np.abs(u_cpu).max()
    assert gpu["F_max_N"] == pytest.approx(cpu["F_max_N"], rel=0.02)
    assert gpu["broken_bonds"] == pytest.approx(cpu["broken_bonds"], rel=0.02)


def test_stats_command_reproduces_the_summary(runs, device):
    from typer.testing import CliRunner

    from warp_pd.cli import app

    summary = runs[device][0]
    result = CliRunner().invoke(app, ["stats", summary["run_dir"], "--until", "0.025"])
    assert result.exit_code == 0, result.output
    rows = [line for line in result.output.splitlines() if line.startswith("| ")]
    last = rows[-1].strip("|").split("|")
    assert "points relocated per row" in result.output
    assert float(last[0]) == pytest.approx(DURATION)
    assert float(last[2]) == pytest.approx(summary["F_mean_N"], rel=1e-3)  # 4 significant digits


def test_plot_writes_the_ice_figures(runs, device):
    from pathlib import Path

    from warp_pd.plots import plot_run

    written = plot_run(Path(runs[device][0]["run_dir"]))
    names = sorted(p.name for p in written)
    assert {"cylinder_forces.png", "ice_force.png", "structure_acceleration.png", "structure_displacement.png",
            "ice_force_spectrum.png"} <= set(names)
    from warp_pd.io import vtk_writer

    if vtk_writer.available():
        assert "damage_top_view.png" in names  # the run has snapshots and its ice breaks
    assert all(p.stat().st_size > 10_000 for p in written)
    if vtk_writer.available():  # the damage map at chosen times: one panel per time asked for
        picked = plot_run(Path(runs[device][0]["run_dir"]), damage_times_s=[0.03, 0.01])
        assert any(p.name == "damage_top_view.png" for p in picked)
    # vector formats too, at the resolution asked for
    svg = [p for p in plot_run(Path(runs[device][0]["run_dir"]), "svg", 100) if p.name != "damage_render.png"]
    assert svg and all(p.suffix == ".svg" and p.read_text().lstrip().startswith("<?xml") for p in svg)


def test_plot_refuses_a_format_it_cannot_write(runs, device):
    from pathlib import Path

    from warp_pd.errors import WarpPdError
    from warp_pd.plots import plot_run

    with pytest.raises(WarpPdError, match="--format"):
        plot_run(Path(runs[device][0]["run_dir"]), "bmp")


def test_plot_renders_the_damage_in_3d_or_says_why_not(runs, device):
    """pyvista's off-screen render: one panel per snapshot (t = 0, 0.01, 0.02, 0.03 s: a 2 x 2
    grid), the crushed points drawn dark (inferno_r: damage 1 is near black) where at t = 0
    nothing is broken; without an OpenGL context, a warning that says so and no file."""
    from pathlib import Path

    import matplotlib.pyplot as plt
    import numpy as np

    from warp_pd.damage_render import PANEL_PX
    from warp_pd.io import vtk_writer
    from warp_pd.plots import plot_run

    if not vtk_writer.available():
        pytest.skip("pyvista is not installed: no snapshots, nothing to render")
    import pyvista

    run_dir = Path(runs[device][0]["run_dir"])
    notes = []
    written = plot_run(run_dir, warn=notes.append)
    render = run_dir / "plots" / "damage_render.png"
    if render not in written:
        assert not render.exists() and any("3-D damage render" in n for n in notes), notes
        pytest.skip(f"no off-screen rendering here: {notes}")
    img = plt.imread(render)[..., :3]
    w, h = PANEL_PX
    assert img.shape[:2] == (2 * h, 2 * w)
    last = pyvista.read(run_dir / "snapshots" / "step_000003.vtm")["ice"]
    crushed = int((np.asarray(last.point_data["damage"]) > 0.5).sum())
    # dark pixels in the middle half of each panel, where the camera looks (the damaged zone),
    # clear of the time label and the scalar bar
    dark = [int((img[r * h + h // 4:r * h + 3 * h // 4, c * w + w // 4:c * w + 3 * w // 4].max(axis=2) < 0.3).sum())
            for r in range(2) for c in range(2)]
    assert crushed > 0  # the run's ice breaks by 0.03 s (test_plot_writes_the_ice_figures)
    assert dark[3] > dark[0], (dark, crushed)
