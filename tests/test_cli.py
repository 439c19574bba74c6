"""Bad input exits non-zero with one short message naming the field, no traceback, and no
output directory left behind."""

import json
import subprocess
import sys
import textwrap

import pytest

from .conftest import DEVICES

GOOD = textwrap.dedent("""
    [scenario]
    name = "tiny"
    [material]
    density_kg_m3 = 920.0
    youngs_modulus_Pa = 0.89e9
    compressive_strength_Pa = 3.07e6
    [body]
    points = [6, 5, 3]
    spacing_m = 0.1
    [cylinders.structure]
    diameter_m = 0.4
    center_m = [0.85, 0.25, 0.0]
    speed_m_s = 0.5
    direction = [-1.0, 0.0, 0.0]
    [time]
    dt_s = 1.0e-5
    duration_s = 2.0e-4
    [output]
    snapshot_interval_s = 0.0
""")


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "warp_pd.cli", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


@pytest.mark.parametrize("edit, field", [
    (("[body]", "[body]\ncolour = 3"), "body.colour"),
    (("youngs_modulus_Pa = 0.89e9", 'youngs_modulus_Pa = "stiff"'), "material.youngs_modulus_Pa"),
    (("points = [6, 5, 3]", "points = [6, -5, 3]"), "body.points"),
    (("spacing_m = 0.1", "spacing_m = 0.0"), "body.spacing_m"),
    (("diameter_m = 0.4", "diameter_m = -0.4"), "cylinders.structure.diameter_m"),
    (("center_m = [0.85, 0.25, 0.0]", "center_m = [0.5, 0.25, 0.0]"), "cylinders.structure.center_m"),
    (("dt_s = 1.0e-5", "dt_s = 1.0e-3\nduration_s = 2.0e-3"), "time.dt_s"),
    (("poisson_ratio", "poisson_ratio"), None),  # placeholder, replaced below
])
def test_bad_input_is_refused_cleanly(tmp_path, edit, field):
    if field is None:
        edit, field = ("density_kg_m3 = 920.0", "density_kg_m3 = 920.0\npoisson_ratio = 0.3"), "material.poisson_ratio"
    text = GOOD.replace(*edit)
    if "duration_s = 2.0e-3" in text:
        text = text.replace("duration_s = 2.0e-4\n", "")
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "run"
    result = run_cli("scenario", str(path), "--out", str(out), "--quiet", "--device", DEVICES[0])
    assert result.returncode == 2, result.stderr
    assert field in result.stderr
    assert "Traceback" not in result.stderr
    assert_one_line_refusal(result)
    assert not out.exists()


def assert_one_line_refusal(result):
    """Exit 2 and one line on stderr, ours: no traceback, no native notice from Warp about a
    missing CUDA driver before it."""
    assert result.returncode == 2, result.stderr
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr


def test_missing_file_is_refused(tmp_path):
    out = tmp_path / "run"
    result = run_cli("scenario", str(tmp_path / "nowhere.toml"), "--out", str(out))
    assert result.returncode == 2 and "file not found" in result.stderr and "Traceback" not in result.stderr
    assert not out.exists()


def test_check_validates_without_running(tmp_path):
    path = tmp_path / "good.toml"
    path.write_text(GOOD)
    result = run_cli("check", str(path))
    assert result.returncode == 0 and "valid" in result.stdout
    bad = run_cli("check", str(path), "--set", "time.dt_s=-1")
    assert bad.returncode == 2 and "time.dt_s" in bad.stderr


def test_scenarios_lists_builtins():
    result = run_cli("scenarios")
    assert result.returncode == 0 and "ice_column" in result.stdout


def test_stored_text_reproduces_overridden_scenario():
    from warp_pd.config import load_scenario, load_scenario_text

    loaded = load_scenario("ice_column", ["cylinders.structure.diameter_m=1.6", "body.points=[90, 90, 4]",
                                          "body.size_m=[7.8, 7.8, 0.34666666666666667]"])
    again = load_scenario_text(loaded.text, "stored")
    assert again.config == loaded.config
    assert again.config.cylinders["structure"].diameter_m == 1.6 and again.config.body.shape == (90, 90, 4)


def test_unavailable_device_is_refused(tmp_path):
    import warp as wp

    if wp.is_cuda_available():
        pytest.skip("a CUDA device is present")
    path = tmp_path / "good.toml"
    path.write_text(GOOD)
    result = run_cli("scenario", str(path), "--device", "cuda", "--out", str(tmp_path / "run"))
    assert_one_line_refusal(result)
    assert "not available" in result.stderr
    assert not (tmp_path / "run").exists()


HELD = GOOD.replace("[time]", '[boundary]\nfixed_faces = ["z-"]\nfixed_layers = 3\n[time]')  # 3 layers: all held


@pytest.mark.parametrize("command", ["scenario", "check"])
@pytest.mark.parametrize("text, words", [
    (HELD, "every point"),
    (GOOD.replace("dt_s = 1.0e-5", "dt_s = 1.0e-3").replace("duration_s = 2.0e-4", "duration_s = 2.0e-3"),
     "sharp stable limit"),
])
def test_check_refuses_what_a_run_refuses(tmp_path, command, text, words):
    path = tmp_path / "s.toml"
    path.write_text(text)
    out = tmp_path / "run"
    args = ["--out", str(out), "--quiet"] if command == "scenario" else []
    result = run_cli(command, str(path), *args)
    assert_one_line_refusal(result)
    assert words in result.stderr and not out.exists()


def test_an_out_that_is_a_file_is_refused_before_any_work(tmp_path):
    path = tmp_path / "good.toml"
    path.write_text(GOOD)
    taken = tmp_path / "taken"
    taken.write_text("someone's file")
    for args in (["scenario", str(path), "--out", str(taken)],
                 ["sweep", str(path), "--grid", "cylinders.structure.speed_m_s=0.4,0.5", "--out", str(taken)]):
        result = run_cli(*args)
        assert_one_line_refusal(result)
        assert "is a file" in result.stderr and taken.read_text() == "someone's file"


def test_a_cpu_command_prints_no_warp_notice(tmp_path):
    result = run_cli("check", "bar")
    assert result.returncode == 0 and "Warp" not in result.stderr, result.stderr


def test_version_and_units_in_help():
    from warp_pd import __version__

    assert run_cli("--version").stdout.strip() == f"warp-pd {__version__}"
    help_text = run_cli("scenario", "--help").stdout
    assert "simulated duration [s]" in " ".join(help_text.split())  # rich markup would eat "[s]"


def test_progress_goes_to_stderr_and_ends_at_the_step_it_stopped(monkeypatch, capsys):
    import sys as _sys

    from warp_pd.progress import Progress

    monkeypatch.setattr(_sys.stderr, "isatty", lambda: True, raising=False)
    with Progress(100, True, 1e-3) as bar:
        bar.update(40)  # a beam stopping at failure, 40 of 100 planned steps
    captured = capsys.readouterr()
    assert captured.out == ""
    assert "40/40" in captured.err and "t = 0.04 s" in captured.err


def test_a_bar_run_has_figures(tmp_path):
    out = tmp_path / "bar"
    assert run_cli("scenario", "bar", "--duration", "0.002", "--out", str(out), "--quiet").returncode == 0
    done = run_cli("plot", str(out), "--format", "pdf")
    assert done.returncode == 0, done.stderr
    assert {"cylinder_forces.pdf", "probes.pdf"} <= {p.name for p in (out / "plots").iterdir()}


def test_fields_shows_defaults_and_required():
    rows = {line.split()[0]: line for line in run_cli("fields").stdout.splitlines()[1:] if line.strip()}
    assert rows["material.density_kg_m3"].split()[2] == "required"
    assert rows["material.poisson_ratio"].split()[2] == "0.25"
    assert rows["output.checkpoint_every_s"].split()[2] == "300"
    assert rows["body.surface_correction"].split()[2] == '"none"'


@pytest.mark.parametrize("args, words", [
    (["bench", "--sizes", "-5"], "--sizes"),
    (["bench", "--min-time", "0", "--no-ice"], "--min-time"),
    (["bench", "--math", "approximate", "--no-ice"], "--math"),
    (["bench", "--evaluation", "scalar", "--no-ice"], "--evaluation"),
    (["sweep", "bar", "--grid", "time.duration_s=0.001", "--workers", "-3", "--out", "OUT"], "--workers"),
    (["scenario", "bar", "--checkpoint-every", "-5", "--out", "OUT"], "--checkpoint-every"),
    (["scenario", "bar", "--checkpoint-every", "nan", "--out", "OUT"], "--checkpoint-every"),
    (["scenario", "bar", "--duration", "inf", "--out", "OUT"], "time.duration_s"),
    (["scenario", "bar", "--set", 'scenario.name="../escape"', "--out", "OUT"], "scenario.name"),
    (["resume", "OUT"], "no run directory"),
    (["study", "bar", "--vary", "body.horizon_ratio=", "--out", "OUT"], "at least one value"),
    (["study", "bar", "--vary", "nonsense", "--out", "OUT"], "section.key=V1,V2"),
    (["stats", "OUT"], "no results.h5"),
    (["stats", "OUT", "--until", "nan"], "--until"),
    (["plot", "OUT"], "no results.h5"),
    (["check", "bar", "--set", "body.spacing_m=-1"], "body.spacing_m"),
    (["check", "bar", "--set", "time.dt_s=1e9"], "time.dt_s"),
    (["sweep", "bar", "--grid", "time.duration_s=", "--out", "OUT"], "at least one value"),
    (["scenario", "bar", "--set", "body.points=[1e12, 3, 3]", "--out", "OUT"], "body.points"),
    (["scenario", "bar", "--set", "time.dt_s=nan", "--out", "OUT"], "time.dt_s"),
    (["check", "bar", "--set", "time.duration_s=1e300"], "at most 2,147,483,647"),
    (["check", "LATIN1"], "not UTF-8"),
])
def test_hostile_option_values_are_refused_in_one_line(tmp_path, args, words):
    out = tmp_path / "out"
    latin1 = tmp_path / "latin1.toml"
    latin1.write_bytes(GOOD.replace("tiny", "t\xe9").encode("latin-1"))
    result = run_cli(*[str(out) if a == "OUT" else str(latin1) if a == "LATIN1" else a for a in args])
    assert_one_line_refusal(result)
    assert words in result.stderr and not out.exists()


def test_quiet_keeps_the_warnings_on_stderr(tmp_path):
    # the bar's dt is above Eq 20's bound (below the sharp limit): a warning, even with --quiet
    result = run_cli("scenario", "bar", "--duration", "0.001", "--out", str(tmp_path / "run"), "--quiet")
    assert result.returncode == 0 and result.stdout == ""
    assert result.stderr.startswith("warning: time.dt_s") and "Eq 20" in result.stderr


def test_short_flags_for_the_common_options(tmp_path):
    out = tmp_path / "run"
    result = run_cli("scenario", "bar", "-d", "cpu", "-o", str(out), "-s", "time.duration_s=0.001", "-q")
    assert result.returncode == 0, result.stderr
    assert json.loads((out / "summary.json").read_text())["steps"] == 100
