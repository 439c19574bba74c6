"""`warp-pd sweep`: every combination of a grid of scenario values becomes an ordinary run
directory; the cases' summaries are gathered into sweep.csv and sweep.h5.

Cases run in this process one after another, or on a Dask cluster (a LocalCluster of N
worker processes, or an existing scheduler): one case per task, so a cluster of GPU workers
runs one case per GPU. A case whose summary.json exists and whose scenario text matches is
not run again; a case that fails is recorded with its error and the others go on.
"""

from __future__ import annotations

import csv
import datetime as _dt
import itertools
import json
import os
import shlex
import shutil
import sys
import time
import traceback
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .config import LoadedScenario, load_scenario
from .overrides import parse_override
from .errors import ConfigError, Interrupted, WarpPdError
from .lock import SWEEP_LOCK, FolderLock
from .paths import check_output_dir
from .signals import StopRequest

# Grid keys that are not scenario fields: the ice thickness as whole lattice layers at the
# scenario's spacing (the paper's 3, 4, 5, 6 layers), or in metres (rounded to whole layers);
# the time step as a fraction of the case's sharp stable limit 2/omega_max.
LAYERS_KEY = "body.layers"
THICKNESS_KEY = "body.thickness_m"
DT_FRACTION_KEY = "time.dt_fraction"

# What sweep.csv gathers from each summary, beside the case's own columns.
SUMMARY_KEYS = ("F_max_N", "F_mean_N", "u_max_m", "u_mean_m", "a_max_m_s2", "v_mean_abs_m_s",
                "velocity_coefficient", "unloaded_share", "dominant_load_frequency_Hz",
                "dissipated_per_swept_volume_J_m3", "P_fail_N", "stiffness_N_per_m", "broken_bonds", "damage_mean",
                "particles", "bonds", "steps", "duration_s", "wall_s", "device_name")
CASE_KEYS = ("D_m", "T_m", "v0_m_s", "layers")


def split_values(text: str) -> list[str]:
    """`1.2,1.6,[1,2,3]` -> ['1.2', '1.6', '[1,2,3]']: commas inside brackets or quotes stay."""
    out, depth, quote, cur = [], 0, None, ""
    for ch in text:
        if quote:
            quote = None if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append(cur.strip())
            cur = ""
            continue
        cur += ch
    if cur.strip():
        out.append(cur.strip())
    return out


def parse_grid(items: list[str]) -> list[tuple[str, list[str]]]:
    """`KEY=V1,V2,...` items -> [(key, [raw values])], in the order given."""
    grid = []
    for item in items:
        if "=" not in item:
            raise ConfigError(item, "a grid axis must look like section.key=V1,V2,...")
        key, raw = item.split("=", 1)
        key = key.strip()
        values = split_values(raw)
        if not values:
            raise ConfigError(key, "a grid axis needs at least one value")
        if key in (k for k, _ in grid):
            raise ConfigError(key, "appears twice in the grid")
        grid.append((key, values))
    return grid


def thickness_overrides(base: LoadedScenario, key: str, raw: str) -> list[str]:
    """`--set` items giving the body `n` layers at the base scenario's spacing.

    `body.layers=n`, or `body.thickness_m=T` with n = round(T/dx) (the lattice has whole layers;
    the thickness actually modelled, n dx, is reported in sweep.csv as T_m)."""
    body = base.config.body
    dx = body.dx
    value = parse_override(f"v={raw}")[1]
    if not isinstance(value, (int, float)) or isinstance(value, bool) or value <= 0:
        raise ConfigError(key, f"must be a positive number, got {raw!r}")
    if key == LAYERS_KEY:
        if int(value) != value:
            raise ConfigError(key, f"must be a whole number of layers, got {raw!r}")
        n = int(value)
    else:
        n = max(1, int(round(value / dx)))
    nx, ny, _ = body.shape
    sx, sy = nx * dx, ny * dx
    if body.points is not None:
        return [f"body.points=[{nx}, {ny}, {n}]", f"body.size_m=[{sx!r}, {sy!r}, {n * dx!r}]"]
    return [f"body.size_m=[{sx!r}, {sy!r}, {n * dx!r}]"]


@dataclass(frozen=True)
class Case:
    """One combination of the grid: its directory name, its values and the overrides that make it."""

    index: int
    values: tuple[tuple[str, str], ...]
    overrides: tuple[str, ...]

    @property
    def name(self) -> str:
        parts = [f"{key.split('.')[-1]}={_slug(raw)}" for key, raw in self.values]
        return f"{self.index:03d}-" + "-".join(parts)


def _slug(raw: str) -> str:
    keep = "".join(ch if ch.isalnum() or ch in ".+-_" else "_" for ch in raw.strip("\"'"))
    return keep[:40]


def spacing_overrides(base: LoadedScenario, raw: str) -> list[str]:
    """`body.spacing_m=dx` on a body given by size_m and points: the points that fill the same
    box at that spacing (each edge rounded to whole spacings)."""
    body = base.config.body
    dx = parse_override(f"v={raw}")[1]
    if not isinstance(dx, (int, float)) or dx <= 0:
        raise ConfigError("body.spacing_m", f"must be a positive number, got {raw!r}")
    if body.points is None:
        return [f"body.spacing_m={raw}"]
    n = [max(1, int(round(sz / dx))) for sz in body.size_m]
    return [f"body.points=[{n[0]}, {n[1]}, {n[2]}]", f"body.size_m=[{n[0] * dx!r}, {n[1] * dx!r}, {n[2] * dx!r}]"]


def dt_fraction_override(scenario: str, overrides: list[str], raw: str, device: str = "cpu") -> str:
    """`time.dt_s` at a fraction of the sharp stable limit of the case as built with `overrides`
    (and of the oscillator's own limit), from the matrix-free Lanczos estimate on `device`."""
    from .model import build_model
    from .runner import resolve_device
    from .stability import stable_steps

    frac = parse_override(f"v={raw}")[1]
    if not isinstance(frac, (int, float)) or frac <= 0:
        raise ConfigError(DT_FRACTION_KEY, f"must be a positive number, got {raw!r}")
    config = load_scenario(scenario, overrides).config
    steps = stable_steps(build_model(config, resolve_device(device)), config.numerics.stiffness_iterations)
    return f"time.dt_s={frac * min(steps.sharp_s, steps.sdof_s)!r}"


def make_cases(base: LoadedScenario, grid: list[tuple[str, list[str]]], sets: list[str],
               scenario: str | None = None, device: str = "cpu") -> list[Case]:
    keys = [k for k, _ in grid]
    if LAYERS_KEY in keys and THICKNESS_KEY in keys:
        raise ConfigError(THICKNESS_KEY, f"give the thickness either as {LAYERS_KEY} or as {THICKNESS_KEY}")
    cases = []
    for i, combo in enumerate(itertools.product(*(vals for _, vals in grid))):
        overrides = list(sets)
        fraction = None
        for key, raw in zip(keys, combo):
            if key in (LAYERS_KEY, THICKNESS_KEY):
                overrides += thickness_overrides(base, key, raw)
            elif key == "body.spacing_m":
                overrides += spacing_overrides(base, raw)
            elif key == DT_FRACTION_KEY:
                fraction = raw
            else:
                overrides.append(f"{key}={raw}")
        if fraction is not None:  # last: the limit depends on the case's lattice and material
            overrides.append(dt_fraction_override(scenario or base.source, overrides, fraction, device))
        cases.append(Case(index=i, values=tuple(zip(keys, combo)), overrides=tuple(overrides)))
    return cases


@dataclass(frozen=True)
class Task:
    """What a worker needs to run one case: everything is plain data, so it pickles."""

    scenario: str
    case: Case
    run_dir: str
    device: str
    duration_s: float | None = None
    cpu_threads: int | None = None


def case_columns(loaded: LoadedScenario) -> dict:
    """D, T and v0 of a case, for the tables and figures of ice sweeps."""
    c = loaded.config
    name = c.structure_name
    shape = c.body.shape
    return {"D_m": c.cylinders[name].diameter_m if name else None,
            "T_m": shape[2] * c.body.dx, "layers": shape[2],
            "v0_m_s": c.cylinders[name].speed_m_s if name else None}


def _load_case(task: Task) -> LoadedScenario:
    from .runner import with_duration

    return with_duration(load_scenario(task.scenario, list(task.case.overrides)), task.duration_s)


def _sharing_cores(loaded: LoadedScenario, threads: int | None) -> LoadedScenario:
    """Workers sharing a CPU split its cores. The thread count changes no result, so it stays
    out of the stored scenario text, and a sweep rerun with other --workers still matches."""
    numerics = loaded.config.numerics
    if threads is None or numerics.cpu_threads:
        return loaded
    config = replace(loaded.config, numerics=replace(numerics, cpu_threads=threads))
    return replace(loaded, config=config)


def run_case(task: Task) -> dict:
    """Run (or skip, or resume) one case; never raises: a failure is returned as a record."""
    from .warp_start import quiet_warp

    quiet_warp()  # a Dask worker starts Warp here: without the banner and the no-driver notice
    record = {"case": task.case.name, **{k: raw for k, raw in task.case.values}, "status": "", "error": ""}
    t0 = time.perf_counter()
    run_dir = Path(task.run_dir)
    try:
        loaded = _load_case(task)
        record.update(case_columns(loaded))
        summary_path = run_dir / "summary.json"
        previous = run_dir / "scenario.toml"
        if previous.is_file() and previous.read_text() != loaded.text:
            raise WarpPdError(f"{run_dir} holds a run of a different scenario text; remove it or choose "
                              "another --out")
        if summary_path.is_file():
            record["status"] = "skipped"
        else:
            from .runner import RunOptions, run_scenario

            options = RunOptions(device=task.device, out_dir=run_dir, quiet=True)
            if (run_dir / "checkpoint.h5").is_file():
                from .resume import resume_run

                resume_run(run_dir, options)
                record["status"] = "resumed"
            else:
                if run_dir.exists():  # an earlier attempt that died before its first checkpoint
                    with FolderLock(run_dir):  # refused while another process runs it
                        pass
                    shutil.rmtree(run_dir)
                run_scenario(_sharing_cores(loaded, task.cpu_threads), options)
                record["status"] = "ran"
        summary = json.loads(summary_path.read_text())
        record.update({k: summary.get(k) for k in SUMMARY_KEYS})
    except Interrupted:  # a signal stops the whole sweep, not just this case
        raise
    except Exception as err:  # a failed case must not stop the sweep
        record["status"] = "failed"
        record["error"] = f"{type(err).__name__}: {err}"
        if not isinstance(err, WarpPdError):
            record["error"] += " | " + traceback.format_exc(limit=3).replace("\n", " ")
    record["case_wall_s"] = time.perf_counter() - t0
    return record


@dataclass
class Sweep:
    scenario: str
    grid: list[tuple[str, list[str]]]
    out: Path
    sets: list[str] = field(default_factory=list)
    device: str = "cpu"
    duration_s: float | None = None
    workers: int = 0
    scheduler: str | None = None

    def tasks(self) -> list[Task]:
        base = load_scenario(self.scenario, list(self.sets))
        cases = make_cases(base, self.grid, self.sets, self.scenario, self.device)  # each validated by run()
        threads = None
        if self.device == "cpu" and (self.workers > 1 or self.scheduler):
            threads = max(1, (os.cpu_count() or 1) // max(self.workers, 1))
        return [Task(self.scenario, c, str(self.out / c.name), self.device, self.duration_s, threads)
                for c in cases]

    def run(self, say=print) -> list[dict]:
        tasks = self.tasks()
        check_output_dir(self.out, "--out", must_be_empty=False)  # a sweep goes on in its folder
        self._check_cases(tasks)
        self.out.mkdir(parents=True, exist_ok=True)
        with FolderLock(self.out, SWEEP_LOCK):  # one sweep at a time in a folder
            return self._run_locked(tasks, say)

    @staticmethod
    def _check_cases(tasks: list[Task]) -> None:
        """Every case's scenario parses and validates, before the first case runs: a bad value in
        the grid is refused now, not when its case is reached hours later."""
        bad = []
        for task in tasks:
            try:
                _load_case(task)
            except WarpPdError as err:
                bad.append(f"case {task.case.name}: {err}")
        if bad:
            raise WarpPdError(f"{len(bad)} of {len(tasks)} cases are invalid, so none was run: " + "; ".join(bad[:3])
                              + (" ..." if len(bad) > 3 else ""))

    def _run_locked(self, tasks: list[Task], say) -> list[dict]:
        self._write_description(tasks)
        records: dict[str, dict] = {}

        def done(rec: dict) -> None:
            records[rec["case"]] = rec
            ordered = [records[t.case.name] for t in tasks if t.case.name in records]
            write_tables(self.out, ordered)
            detail = rec["error"] if rec["status"] == "failed" else _brief(rec)
            say(f"[{len(records)}/{len(tasks)}] {rec['case']}: {rec['status']} "
                f"({rec['case_wall_s']:.1f} s) {detail}")

        with StopRequest() as stop:
            try:
                if self.workers > 1 or self.scheduler:
                    self._run_dask(tasks, done, stop)
                else:
                    for task in tasks:
                        if stop.raised:
                            raise Interrupted(f"stopped by {stop.signal_name}")
                        done(run_case(task))
            except Interrupted as err:
                first = str(err).splitlines()[0]
                raise Interrupted(
                    f"sweep stopped ({first}); {len(records)} of {len(tasks)} cases are in {self.out / 'sweep.csv'}, "
                    f"the running case resumes from its checkpoint; go on with: {shlex.join(sys.argv)}") from None
        return [records[t.case.name] for t in tasks]

    def _run_dask(self, tasks: list[Task], done, stop: StopRequest) -> None:
        try:
            from dask.distributed import Client, LocalCluster, wait
        except ImportError:
            raise WarpPdError("--workers/--scheduler need dask.distributed: pip install 'dask[distributed]'") from None
        cluster = None
        if self.scheduler:
            client = Client(self.scheduler)
        else:
            cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
        try:
            pending = set(client.map(run_case, tasks, pure=False))
            while pending:
                try:
                    finished, pending = wait(pending, timeout=0.5, return_when="FIRST_COMPLETED")
                except TimeoutError:  # none finished in this half second: look at the signals
                    finished = set()
                for fut in finished:
                    done(fut.result())
                if stop.raised:  # the running cases restart from their last wall-clock checkpoint
                    client.cancel(list(pending))
                    raise Interrupted(f"stopped by {stop.signal_name}")
        finally:
            client.close()
            if cluster is not None:
                cluster.close()

    def _write_description(self, tasks: list[Task]) -> None:
        desc = {"scenario": self.scenario, "grid": [[k, v] for k, v in self.grid], "sets": self.sets,
                "duration_s": self.duration_s, "device": self.device, "cases": [t.case.name for t in tasks]}
        (self.out / "sweep.json").write_text(json.dumps(desc, indent=2) + "\n")


def _brief(rec: dict) -> str:
    parts = []
    for key, scale, unit in (("F_max_N", 1e-3, "kN"), ("F_mean_N", 1e-3, "kN"), ("P_fail_N", 1.0, "N")):
        if rec.get(key) is not None:
            parts.append(f"{key.split('_N')[0]} {rec[key] * scale:.4g} {unit}")
    return ", ".join(parts)


def columns_of(records: list[dict]) -> list[str]:
    cols: list[str] = []
    for rec in records:
        cols += [k for k in rec if k not in cols]
    return cols


def write_csv(path: Path, records: list[dict], cols: list[str]) -> None:
    """records as a CSV table with columns `cols` (None as an empty cell), written to a
    temporary file and renamed, so a kill leaves the last complete table."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for rec in records:
            w.writerow({k: ("" if rec.get(k) is None else rec.get(k)) for k in cols})
    os.replace(tmp, path)


# Units by the suffix of a column's name (longest first), as the summary names its keys.
SUFFIX_UNITS = (("_J_m3", "J/m^3"), ("_m_s2", "m/s^2"), ("_J_m2", "J/m^2"), ("_m_s", "m/s"), ("_kg_m3", "kg/m^3"),
                ("_N_m", "N/m"), ("_Pa", "Pa"), ("_Hz", "Hz"), ("_m3", "m^3"), ("_kg", "kg"), ("_J", "J"),
                ("_N", "N"), ("_m", "m"), ("_s", "s"))


def column_units(name: str) -> str:
    """The unit of a sweep column from its name's suffix; "1" for counts and ratios."""
    leaf = name.rsplit(".", 1)[-1]
    return next((unit for suffix, unit in SUFFIX_UNITS if leaf.endswith(suffix)), "1")


def numeric_column(values: list) -> np.ndarray | None:
    """A column's values as numbers (swept values are kept as their TOML text, "0.3" or "4"),
    integers where all are whole and none missing; None if any value is not a number."""
    parsed = []
    for v in values:
        if isinstance(v, str) and v != "":
            v = parse_override(f"v={v}")[1]
        if v is None or v == "":
            parsed.append(None)
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            parsed.append(v)
        else:
            return None
    if not any(v is not None for v in parsed):
        return None
    if all(isinstance(v, int) for v in parsed):
        return np.array(parsed, dtype=np.int64)
    return np.array([np.nan if v is None else float(v) for v in parsed])


def write_tables(out: Path, records: list[dict]) -> None:
    """sweep.csv and sweep.h5 (one dataset per column: numbers as numbers with `units`, text as
    strings; the software's versions and the command line as file attributes), each written to
    a temporary file and renamed, so a kill mid-sweep leaves the last complete table."""
    cols = columns_of(records)
    write_csv(out / "sweep.csv", records, cols)
    import h5py

    from .report import versions

    tmp = out / "sweep.h5.tmp"
    with h5py.File(tmp, "w", libver=("v110", "v110")) as f:
        for key, value in {**versions(), "command_line": shlex.join(sys.argv),
                           "written_at": _dt.datetime.now().isoformat(timespec="seconds")}.items():
            f.attrs[key] = value
        for k in cols:
            vals = [rec.get(k) for rec in records]
            numbers = numeric_column(vals)
            if numbers is not None:
                f[k] = numbers
                f[k].attrs["units"] = column_units(k)
            else:
                f[k] = np.array(["" if v is None else str(v) for v in vals], dtype=h5py.string_dtype())
    os.replace(tmp, out / "sweep.h5")


def read_table(sweep_dir: Path) -> list[dict]:
    """sweep.csv back as records, numbers as floats."""
    path = Path(sweep_dir) / "sweep.csv"
    if not path.is_file():
        raise WarpPdError(f"no sweep.csv in {sweep_dir}")
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    for row in rows:
        for k, v in row.items():
            try:
                row[k] = float(v) if v != "" else None
            except ValueError:
                pass
    return rows


def report_failures(records: list[dict], stream=sys.stderr) -> int:
    failed = [r for r in records if r["status"] == "failed"]
    for r in failed:
        print(f"case {r['case']} failed: {r['error']}", file=stream)
    return len(failed)
