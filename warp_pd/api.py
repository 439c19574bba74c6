"""The Python API: load a scenario, change fields, run it on a device, read what it wrote.

    import warp_pd

    scenario = warp_pd.load("ice_column", {"time.duration_s": 0.5, "cylinders.structure.speed_m_s": 0.3})
    run = warp_pd.run(scenario, device="cuda", out="runs/slow")
    run.summary["F_mean_N"]                 # the summary.json statistics
    run.series["structure/force"]           # every time series of results.h5, as arrays
    run.time_s                              # their time axis [s]
    again = warp_pd.open_run("runs/slow")   # the same, from the files of a finished run

Field names are the scenario's TOML keys (`warp-pd fields` lists them with units); every run
writes the same files as `warp-pd scenario`.
"""

from __future__ import annotations

from pathlib import Path

import tomlkit

from .config import LoadedScenario, builtin_names, load_scenario
from .io.run_files import RunFiles, read_run

__all__ = ["load", "run", "open_run", "builtin_names", "LoadedScenario", "RunFiles"]


def _override(key: str, value) -> str:
    """`key=value` with the value as TOML (numbers, strings, booleans, lists, tables)."""
    if isinstance(value, tuple):
        value = list(value)
    return f"{key}={tomlkit.item(value).as_string()}"


def load(scenario: str | Path, changes: dict | None = None) -> LoadedScenario:
    """A built-in scenario by name, or a TOML file by path, with `changes` (field key ->
    value, e.g. {"body.points": [90, 90, 4]}) applied and validated; raises
    warp_pd.errors.ConfigError naming the field on a bad value."""
    return load_scenario(str(scenario), [_override(k, v) for k, v in (changes or {}).items()])


def run(scenario: LoadedScenario | str | Path, device: str = "cpu", out: str | Path | None = None,
        quiet: bool = True, checkpoint_every_s: float | None = None) -> RunFiles:
    """Run a scenario (a loaded one, or a name or path as `load` takes) on `device` ("cpu",
    "cuda", "cuda:N") into `out` (a new or empty directory; by default runs/<name>-<time>),
    and return its files read back. Stops with warp_pd.errors.WarpPdError on a refusal."""
    from .runner import RunOptions, run_scenario

    loaded = scenario if isinstance(scenario, LoadedScenario) else load(scenario)
    summary = run_scenario(loaded, RunOptions(device=device, out_dir=None if out is None else Path(out),
                                              quiet=quiet, checkpoint_every_s=checkpoint_every_s))
    return read_run(Path(summary["run_dir"]))


def open_run(run_dir: str | Path) -> RunFiles:
    """A run directory's scenario, time series, provenance and (once finished) summary."""
    return read_run(Path(run_dir))
