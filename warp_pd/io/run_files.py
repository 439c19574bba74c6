"""Reading a run directory back: its scenario, every time series of results.h5 and, once it
finished, its summary. One reader for `stats`, `plot` and the accuracy study."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import Scenario, load_scenario_text
from ..errors import WarpPdError
from .hdf5_writer import open_results


@dataclass(frozen=True)
class RunFiles:
    run_dir: Path
    config: Scenario  # the scenario the run was started with (results.h5's copy)
    series: dict[str, np.ndarray]  # dataset path -> values, every dataset of results.h5
    attrs: dict  # results.h5's attributes (provenance)
    summary: dict | None  # summary.json, None while the run has not finished

    @property
    def time_s(self) -> np.ndarray:
        return self.series["time"]


def read_run(run_dir: Path) -> RunFiles:
    run_dir = Path(run_dir)
    path = run_dir / "results.h5"
    if not path.is_file():
        raise WarpPdError(f"no results.h5 in {run_dir}")
    with open_results(path) as f:
        config = load_scenario_text(f.attrs["scenario_toml"], str(path)).config
        names: list[str] = []
        f.visititems(lambda n, o: names.append(n) if hasattr(o, "shape") else None)
        series = {n: f[n][:] for n in names}
        attrs = dict(f.attrs)
    summary_path = run_dir / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else None
    return RunFiles(run_dir=run_dir, config=config, series=series, attrs=attrs, summary=summary)
