"""The host loop: build, check, estimate, then run blocks of steps on the device and let the
writers fire on their triggers (flush of the time series, VTK snapshots). The host touches
the device only at those triggers."""

from __future__ import annotations

import dataclasses
import datetime as _dt
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import warp as wp

from . import __version__
from .config import LoadedScenario, Scenario
from .errors import InstabilityDetected, WarpPdError
from .io import vtk_writer
from .io.hdf5_writer import SeriesWriter
from .io.summary import format_table, load_statistics, write_json_atomic
from .kernels.structure import HISTORY_FIXED_COLUMNS
from .model import Model, build_model
from .progress import Progress
from .solver import Stepper
from .stability import StableSteps, check_time_step, stable_steps
from .state import State, new_state


@dataclass(frozen=True)
class RunOptions:
    device: str = "cpu"
    out_dir: Path | None = None
    quiet: bool = False
    dry_run: bool = False
    runs_root: Path = Path("runs")


@dataclass(frozen=True)
class Schedule:
    """Step counts of the run and its triggers."""

    n_steps: int
    every: int  # record a series row every this many steps
    flush_steps: int  # steps between flushes (a multiple of `every`)
    snapshot_steps: int  # steps between VTK snapshots, 0 for none
    block: int  # steps per device block (a CUDA graph), dividing both trigger intervals


def schedule(config: Scenario) -> Schedule:
    dt = config.time.dt_s
    n_steps = max(1, int(round(config.time.duration_s / dt)))
    every = config.output.series_every_steps
    flush = max(1, int(round(config.output.flush_interval_s / dt)))
    flush = every * math.ceil(flush / every)
    snap = int(round(config.output.snapshot_interval_s / dt)) if config.output.snapshot_interval_s > 0 else 0
    g = math.gcd(flush, snap) if snap else flush
    block = max(d for d in range(1, min(g, 200) + 1) if g % d == 0)
    return Schedule(n_steps=n_steps, every=every, flush_steps=flush, snapshot_steps=snap, block=block)


def quiet_warp() -> None:
    """Keep Warp's start-up banner and per-module compile messages out of our report."""
    wp.config.quiet = True
    wp.config.log_level = wp.LOG_WARNING


def resolve_device(name: str) -> str:
    quiet_warp()
    wp.init()
    try:
        device = wp.get_device(name)
    except (RuntimeError, ValueError):
        available = ", ".join(str(d) for d in wp.get_devices())
        raise WarpPdError(f"device {name!r} is not available here (available: {available})") from None
    return str(device)


def estimate_step_time(model: Model, state: State, stepper: Stepper, budget_s: float = 0.5) -> float:
    """Wall seconds per step, measured on the real arrays, which are then restored.

    The first block compiles the kernels (and captures the graph on CUDA); it is not timed.
    """
    saved = state.clone()
    stepper.run(stepper.block if stepper.use_graph else 1)
    wp.synchronize_device(model.device)
    unit = stepper.block if stepper.use_graph else 1
    taken, t0 = 0, time.perf_counter()
    while True:
        stepper.run(unit)
        wp.synchronize_device(model.device)
        taken += unit
        elapsed = time.perf_counter() - t0
        if elapsed > budget_s or taken >= 20 * unit:
            break
    state.assign(saved)
    wp.synchronize_device(model.device)
    return elapsed / taken


def _versions() -> dict:
    return {"warp_pd_version": __version__, "warp_version": wp.config.version}


def _new_run_dir(config: Scenario, options: RunOptions) -> Path:
    if options.out_dir is not None:
        out = Path(options.out_dir)
        if out.exists() and any(out.iterdir()):
            raise WarpPdError(f"output directory {out} exists and is not empty; choose another --out")
    else:
        stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
        out = options.runs_root / f"{config.scenario.name}-{stamp}"
        k = 1
        while out.exists():
            out = options.runs_root / f"{config.scenario.name}-{stamp}-{k}"
            k += 1
    return out


def _say(options: RunOptions, text: str) -> None:
    if not options.quiet:
        print(text, file=sys.stderr, flush=True)


class Run:
    """One run of a scenario, from a validated config to its output directory."""

    def __init__(self, loaded: LoadedScenario, options: RunOptions):
        self.loaded, self.options = loaded, options
        self.config = loaded.config
        self.device = resolve_device(options.device)
        self.sched = schedule(self.config)
        self.model = build_model(self.config, self.device)
        self.steps: StableSteps = stable_steps(self.model)
        self.warnings = check_time_step(self.config.time.dt_s, self.steps, self.config.time.allow_unstable_dt)
        self.state = new_state(self.model, self.sched.flush_steps // self.sched.every)
        self.stepper = Stepper(self.model, self.state, self.sched.block)
        self.structure = self.config.structure_name
        self.rows: list[np.ndarray] = []

    # ----- reporting -------------------------------------------------------------------------
    def cost_report(self, step_s: float) -> str:
        m, s, st = self.model, self.sched, self.steps
        eta = step_s * s.n_steps
        lines = [
            f"scenario {self.config.scenario.name} on {m.device}: {m.n_points:,} points, "
            f"{m.n_bonds // 2:,} bonds (max {m.max_bonds} per point), {s.n_steps:,} steps of {m.dt_s:.4g} s",
            f"stable dt: sharp 2/omega_max = {st.sharp_s:.4g} s, Eq 20 bound = {st.eq20_s:.4g} s"
            + (f", SDOF 2/omega = {st.sdof_s:.4g} s" if math.isfinite(st.sdof_s) else "")
            + f"; dt = {m.dt_s / st.sharp_s:.2f} x sharp, {m.dt_s / st.eq20_s:.2f} x Eq 20",
            f"estimated wall time {eta:.1f} s ({step_s * 1e3:.3f} ms/step, "
            f"{m.n_bonds / step_s / 1e9:.3f} G bond updates/s)",
        ]
        return "\n".join(lines + [f"warning: {w}" for w in self.warnings])

    # ----- output ----------------------------------------------------------------------------
    def _attrs(self) -> dict:
        st = self.steps
        return {
            "scenario_toml": self.loaded.text, "scenario_source": self.loaded.source,
            "device": self.model.device, "dt_s": self.model.dt_s, "dt_stable_s": st.sharp_s,
            "dt_stable_eq20_s": st.eq20_s, "dt_stable_sdof_s": st.sdof_s,
            "started_at": _dt.datetime.now().isoformat(timespec="seconds"), **_versions(),
        }

    def _flush(self, writer: SeriesWriter, start: int, end: int) -> None:
        """Read the rows of steps [start, end) from the device ring and append them."""
        every = self.sched.every
        count = (end - 1) // every - (start - 1) // every if end > start else 0
        if count <= 0:
            return
        first = ((start + every - 1) // every) % self.state.history.shape[0]
        rows = self.state.history.numpy()[first:first + count].copy()  # on the CPU numpy() is a view
        self.rows.append(rows)
        b = self.model.bodies
        nb = b.count
        k = self.config.structure_name
        si = b.names.index(k) if k is not None else None
        cols = {
            "time": rows[:, 0], "structure/u": rows[:, 1], "structure/v": rows[:, 2],
            "structure/a": rows[:, 3],
            f"{self.config.body.name}/broken_bonds": rows[:, 4],
            f"{self.config.body.name}/damage_mean": rows[:, 5],
            "structure/force": rows[:, HISTORY_FIXED_COLUMNS + si] if si is not None else np.zeros(count),
            "structure/contacts": rows[:, HISTORY_FIXED_COLUMNS + nb + si] if si is not None else np.zeros(count),
        }
        for i, name in enumerate(b.names):
            cols[f"cylinders/{name}/force"] = rows[:, HISTORY_FIXED_COLUMNS + i]
            cols[f"cylinders/{name}/contacts"] = rows[:, HISTORY_FIXED_COLUMNS + nb + i]
        writer.append(cols)

    def _snapshot(self, snaps, step: int) -> None:
        if snaps is None:
            return
        s = self.state
        damage = broken = None
        if s.broken_count is not None:
            broken = s.broken_count.numpy()
            damage = broken / np.maximum(self.model.bond_count.numpy(), 1)
        centers = s.body_center.numpy()[: self.model.bodies.count]
        snaps.write(step * self.model.dt_s, self.model.x0_host, s.u.numpy(), s.v.numpy(), damage, broken, centers)

    def _check_finite(self, step: int) -> None:
        if int(self.state.nonfinite.numpy()[0]):
            t = step * self.model.dt_s
            raise InstabilityDetected(
                f"non-finite displacements appeared before step {step:,} (t = {t:.6g} s); the run is unstable "
                f"(dt = {self.model.dt_s:.4g} s against the sharp limit {self.steps.sharp_s:.4g} s). "
                "The results written so far stay readable; no summary was written.")

    # ----- the loop --------------------------------------------------------------------------
    def execute(self) -> dict | None:
        opts = self.options
        step_s = estimate_step_time(self.model, self.state, self.stepper)
        _say(opts, self.cost_report(step_s))
        if opts.dry_run:
            return None
        out = _new_run_dir(self.config, opts)
        out.mkdir(parents=True, exist_ok=True)
        (out / "scenario.toml").write_text(self.loaded.text)
        writer = SeriesWriter(out / "results.h5", self.config.body.name, self.model.bodies.names, self._attrs())
        snaps = None
        if self.sched.snapshot_steps:
            if vtk_writer.available():
                b = self.model.bodies
                snaps = vtk_writer.SnapshotWriter(
                    out / "snapshots", self.config.body.name,
                    [(n, b.radius_m[i], b.axis_host[i]) for i, n in enumerate(b.names)],
                    (self.model.x0_host.min(axis=0), self.model.x0_host.max(axis=0)))
            else:
                _say(opts, "warning: pyvista is not installed; VTK snapshots are skipped")
        s = self.sched
        t_start = time.perf_counter()
        done, flushed = 0, 0
        try:
            self._snapshot(snaps, 0)
            with Progress(s.n_steps, enabled=not opts.quiet) as bar:
                while done < s.n_steps:
                    stops = [s.n_steps, (done // s.flush_steps + 1) * s.flush_steps]
                    if s.snapshot_steps:
                        stops.append((done // s.snapshot_steps + 1) * s.snapshot_steps)
                    stop = min(stops)
                    self.stepper.run(stop - done)
                    done = stop
                    if done % s.flush_steps == 0 or done == s.n_steps:
                        self._flush(writer, flushed, done)
                        flushed = done
                        self._check_finite(done)
                    if s.snapshot_steps and done % s.snapshot_steps == 0:
                        self._snapshot(snaps, done)
                    bar.update(done)
            wp.synchronize_device(self.model.device)
            wall = time.perf_counter() - t_start
            summary = self._summary(wall, out)
            writer.set_attrs(finished=True, wall_s=wall)
        except BaseException:
            self._flush(writer, flushed, done)  # keep what the device computed since the last flush
            raise
        write_json_atomic(out / "summary.json", summary)
        if not opts.quiet:
            print(format_table(summary, self.config.scenario.reference))
            print(f"outputs in {out}")
        return summary

    def _summary(self, wall_s: float, out: Path) -> dict:
        rows = np.concatenate(self.rows) if self.rows else np.zeros((0, self.state.history.shape[1]))
        b = self.model.bodies
        nb, name = b.count, self.structure
        si = b.names.index(name) if name is not None else None
        force = rows[:, HISTORY_FIXED_COLUMNS + si] if si is not None else np.zeros(len(rows))
        speed = self.config.cylinders[name].speed_m_s if name is not None else 0.0
        stats = load_statistics(rows[:, 0], force, rows[:, 1], rows[:, 2], rows[:, 3], speed)
        m, st = self.model, self.steps
        return {
            **stats,
            "duration_s": self.sched.n_steps * m.dt_s,
            "steps": self.sched.n_steps,
            "dt_s": m.dt_s,
            "dt_stable_s": st.sharp_s,
            "dt_stable_eq20_s": st.eq20_s,
            "dt_stable_sdof_s": st.sdof_s if math.isfinite(st.sdof_s) else None,
            "particles": m.n_points,
            "bonds": m.n_bonds // 2,
            "broken_bonds": float(rows[-1, 4]) if len(rows) else 0.0,
            "damage_mean": float(rows[-1, 5]) if len(rows) else 0.0,
            "compressive_failure": self.config.material.compressive_failure,
            "precision": self.config.numerics.precision,
            "structure": name,
            "wall_s": wall_s,
            "neighbor_build_s": m.neighbor_build_s,
            "device": m.device,
            "device_name": wp.get_device(m.device).name,
            **_versions(),
            "run_dir": str(out),
        }


def run_scenario(loaded: LoadedScenario, options: RunOptions) -> dict | None:
    return Run(loaded, options).execute()


def with_duration(loaded: LoadedScenario, duration_s: float | None) -> LoadedScenario:
    if duration_s is None:
        return loaded
    cfg = loaded.config
    if duration_s <= 0:
        raise WarpPdError(f"--duration must be > 0, got {duration_s}")
    from .config import load_scenario_text

    return load_scenario_text(loaded.text, loaded.source, [f"time.duration_s={duration_s!r}"])
