"""`warp-pd resume RUN_DIR`: go on with an interrupted run from its last good checkpoint."""

from __future__ import annotations

import difflib
from pathlib import Path

from . import __version__
from .config import load_scenario_text
from .errors import WarpPdError, warn
from .io.checkpoint import read_checkpoint
from .lock import FolderLock
from .runner import Run, RunOptions


def _difference(old: str, new: str, limit: int = 8) -> str:
    lines = [ln for ln in difflib.unified_diff(old.splitlines(), new.splitlines(), "checkpoint", "scenario.toml",
                                               lineterm="", n=0) if not ln.startswith(("---", "+++", "@@"))]
    return "; ".join(lines[:limit]) + (" ..." if len(lines) > limit else "")


def resume_run(run_dir: Path, options: RunOptions, force: bool = False) -> dict:
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise WarpPdError(f"no run directory {run_dir}")
    with FolderLock(run_dir):  # one process per folder: a second resume is refused here
        return _resume_locked(run_dir, options, force)


def _resume_locked(run_dir: Path, options: RunOptions, force: bool) -> dict:
    if (run_dir / "summary.json").exists():
        raise WarpPdError(f"{run_dir} has finished (summary.json exists); nothing to resume")
    arrays, series, attrs, path, warnings = read_checkpoint(run_dir)
    for w in warnings:
        warn(w)
    text = str(attrs["scenario_toml"])
    problems = []
    if attrs.get("warp_pd_version") != __version__:
        problems.append(f"the checkpoint was written by warp-pd {attrs.get('warp_pd_version')}, this is {__version__}")
    current = run_dir / "scenario.toml"
    if current.is_file() and current.read_text() != text:
        problems.append(f"{current} differs from the scenario the run started with: "
                        + _difference(text, current.read_text()))
        if force:
            text = current.read_text()
    if problems and not force:
        raise WarpPdError("refusing to resume: " + " and ".join(problems) + ". Pass --force to resume anyway.")
    for p in problems:
        warn(f"(forced) {p}")
    loaded = load_scenario_text(text, str(current if current.is_file() else path))
    with Run(loaded, RunOptions(device=options.device, out_dir=run_dir, quiet=options.quiet,
                                checkpoint_every_s=options.checkpoint_every_s)) as run:
        return run.continue_from(run_dir, arrays, series, attrs)
