"""The host loop: build, check, estimate, then run blocks of steps on the device up to the
next step at which an output or monitor is due (warp_pd/outputs.py), and let those act. The
host touches the device only there, and where what acts reads only copies it took at that
step, the next block is sent first, so that the device steps on meanwhile."""

from __future__ import annotations

import datetime as _dt
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import warp as wp

from .config import DEFAULT_CHECKPOINT_EVERY_S, LoadedScenario, Scenario, load_scenario_text
from .errors import Interrupted, WarpPdError, warn
from .io import vtk_writer
from .io.checkpoint import fit_checkpoint
from .io.hdf5_writer import SeriesWriter
from .io.summary import format_table, write_json_atomic
from .lock import FolderLock
from .model import build_model
from .outputs import (Checkpoints, EnergyCheck, EnergySeries, FailureWatch, FiniteCheck, Operation,
                      PairCapacityCheck, SeriesFlush, Snapshots, Span, WallClock)
from .paths import check_output_dir
from .progress import Progress
from .record import SeriesRecord
from .report import cost_report, estimate_step_time, run_summary, versions
from .schedule import schedule
from .series import SeriesLayout
from .signals import StopRequest
from .solver import Solver, Stepper
from .stability import StableSteps, check_cylinder_advance, check_time_step, stable_steps
from .warp_start import find_device


@dataclass(frozen=True)
class RunOptions:
    device: str = "cpu"
    out_dir: Path | None = None
    quiet: bool = False
    dry_run: bool = False
    runs_root: Path = Path("runs")
    checkpoint_every_s: float | None = None  # wall seconds; None: the scenario's output.checkpoint_every_s


def resolve_device(name: str) -> str:
    device = find_device(name)
    if device is None:
        available = ", ".join(str(d) for d in wp.get_devices())
        raise WarpPdError(f"device {name!r} is not available here (available: {available})")
    return str(device)


def _new_run_dir(config: Scenario, options: RunOptions) -> Path:
    """--out, or runs/<scenario>-<time> (numbered where taken), checked to be a writable empty
    directory or creatable."""
    if options.out_dir is not None:
        return check_output_dir(Path(options.out_dir))
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    out = options.runs_root / f"{config.scenario.name}-{stamp}"
    k = 1
    while out.exists():
        out = options.runs_root / f"{config.scenario.name}-{stamp}-{k}"
        k += 1
    return check_output_dir(out)


def _say(options: RunOptions, text: str) -> None:
    if not options.quiet:
        print(text, file=sys.stderr, flush=True)


class Run:
    """One run of a scenario, from a validated config to its output directory."""

    def __init__(self, loaded: LoadedScenario, options: RunOptions):
        self.loaded, self.options = loaded, options
        self.started_at = _dt.datetime.now().isoformat(timespec="seconds")
        self.config = config = loaded.config
        self.device = resolve_device(options.device)
        check_cylinder_advance(config)
        self.sched = schedule(config)
        self.dt_s = config.time.dt_s
        self.timings: dict[str, float] = {}
        self.model = build_model(config, self.device, self.timings)
        self.steps: StableSteps = stable_steps(self.model, config.numerics.stiffness_iterations)
        self.warnings = check_time_step(self.dt_s, self.steps, config.time.allow_unstable_dt)
        device_columns = [EnergySeries()] if config.output.energy_series else []
        self.solver = Solver(self.model, config.numerics, self.sched.every, device_columns)
        self.state = self.solver.new_state(self.sched.flush_steps // self.sched.every)
        self.stepper = Stepper(self.solver, self.state, self.dt_s, self.sched.block)
        self.layout = SeriesLayout(self.model, self.solver.rows, device_columns)
        every = options.checkpoint_every_s
        self.checkpoint_every_s = config.output.checkpoint_every_s if every is None else every
        # the default interval only guards long runs; an interval someone chose also ends with one
        self.checkpoint_at_end = every is not None or config.output.checkpoint_every_s != DEFAULT_CHECKPOINT_EVERY_S

    def _attrs(self) -> dict:
        st = self.steps
        return {
            "scenario_toml": self.loaded.text, "scenario_source": self.loaded.source,
            "device": self.model.device, "device_name": wp.get_device(self.model.device).name,
            "command_line": shlex.join(sys.argv), "dt_s": self.dt_s, "dt_stable_s": st.sharp_s,
            "dt_stable_eq20_s": st.eq20_s, "dt_stable_sdof_s": st.sdof_s,
            "started_at": self.started_at, **versions(),
        }

    def _snapshot_writer(self, out: Path, start_index: int = 0):
        if not self.sched.snapshot_steps:
            return None
        if not vtk_writer.available():
            warn("pyvista is not installed; VTK snapshots are skipped")
            return None
        c = self.model.cylinders
        directory = out / "snapshots"
        return vtk_writer.SnapshotWriter(
            directory, self.config.body.name, [(n, c.radius_m[i], c.axis_host[i]) for i, n in enumerate(c.names)],
            (self.model.x0_host.min(axis=0) - 0.5 * self.model.dx_m,
             self.model.x0_host.max(axis=0) + 0.5 * self.model.dx_m), start_index=start_index,
            entries=vtk_writer.SnapshotWriter.read_entries(directory, start_index))

    def operations(self, out: Path, writer: SeriesWriter, record: SeriesRecord, snaps, flushed: int,
                   clock: WallClock) -> tuple[SeriesFlush, Checkpoints, list[Operation]]:
        """The outputs and monitors of this run, in the order they act at a step."""
        m, s, st, c = self.model, self.state, self.steps, self.config
        period = self.sched.flush_steps
        flush = SeriesFlush(s, record, writer, self.sched.every, period, flushed)
        snapshots = Snapshots(snaps, m, s, self.dt_s, self.sched.snapshot_steps) if snaps is not None else None
        checkpoint_attrs = {"slot_stride": m.slot_stride, "point_stride": m.point_stride, "bond_layout": m.bond_layout,
                            "scenario_toml": self.loaded.text, "scenario_source": self.loaded.source,
                            "device": m.device, "particles": m.n_points, **versions()}
        checkpoints = Checkpoints(out, s, record, checkpoint_attrs, snapshots, clock, self.checkpoint_every_s, period,
                                  self.checkpoint_at_end)
        bc = m.bc_velocity
        driven_by_boundary = bc is not None and bool(np.abs(bc.numpy()).max() > 0)
        ops = [flush, FiniteCheck(s, self.dt_s, st.sharp_s, period)]
        if s.pairs is not None:
            ops.append(PairCapacityCheck(s.pairs, self.dt_s, period))
        if not driven_by_boundary:
            ops.append(EnergyCheck(m, s, record, self.dt_s, st.sharp_s, period))
        if c.failure is not None and c.failure.stop:
            ops.append(FailureWatch(c.failure, c.body.name, record, self.dt_s, period,
                                    lambda text: _say(self.options, text)))
        # snapshots before the checkpoint of the same step: it then counts that snapshot as written,
        # and a resume from it neither skips nor renumbers one
        ops += ([snapshots] if snapshots is not None else []) + [checkpoints]
        return flush, checkpoints, ops

    def execute(self, out: Path | None) -> dict | None:
        """A fresh run into `out`, a new or empty directory whose lock the caller holds
        (run_scenario); with dry_run only the cost report."""
        opts = self.options
        for text in self.warnings:  # on stderr, --quiet or not
            warn(text)
        _say(opts, cost_report(self.config, self.model, self.sched.n_steps, self.steps,
                               estimate_step_time(self.stepper)))
        if opts.dry_run:
            return None
        (out / "scenario.toml").write_text(self.loaded.text)
        writer = SeriesWriter(out / "results.h5", self.layout.units(), self._attrs(), background=True)
        snaps = self._snapshot_writer(out)
        record = SeriesRecord(self.layout, self.dt_s * self.sched.every)
        if snaps is not None:
            Snapshots(snaps, self.model, self.state, self.dt_s, self.sched.snapshot_steps).write(0)
        return self._loop(out, writer, record, snaps, 0, WallClock())

    def continue_from(self, out: Path, arrays: dict[str, np.ndarray], series: dict[str, np.ndarray],
                      attrs: dict) -> dict:
        """Go on with a run from a checkpoint (its state arrays, time series and attributes) to
        its planned end (the caller holds the folder's lock: warp_pd/resume.py)."""
        for text in self.warnings:
            warn(text)
        arrays = fit_checkpoint(arrays, attrs, self.model, self.solver.plan, self.dt_s)
        try:
            self.state.load_checkpoint_arrays(arrays)
        except ValueError as err:
            raise WarpPdError(f"the checkpoint's {err} does not fit this model; was the scenario changed?") from None
        start = int(attrs["step"])
        if not 0 <= start <= self.sched.n_steps:
            raise WarpPdError(f"the checkpoint's step {start} is outside this run's 0..{self.sched.n_steps}; "
                              "it does not belong to this run")
        rows = -(-start // self.sched.every)  # rows at steps 0, every, ... below `start`
        if len(series.get("time", ())) != rows:
            raise WarpPdError(f"the checkpoint holds {len(series.get('time', ()))} series rows where step {start} "
                              f"gives {rows}; it is inconsistent")
        if sorted(series) != sorted(self.layout.units()):
            raise WarpPdError("the checkpoint's time series do not fit this scenario; was it changed?")
        writer = SeriesWriter(out / "results.h5", self.layout.units(),
                              {**self._attrs(), "resumed_at": _dt.datetime.now().isoformat(timespec="seconds")},
                              initial=series, background=True)
        record = SeriesRecord(self.layout, self.dt_s * self.sched.every, initial=series)
        snaps = self._snapshot_writer(out, int(attrs["snapshot_index"]))
        _say(self.options, f"resuming {out} at step {start:,} of {self.sched.n_steps:,} "
                           f"(t = {start * self.dt_s:.6g} s)")
        return self._loop(out, writer, record, snaps, start, WallClock(float(attrs["wall_s"])))

    def _loop(self, out: Path, writer: SeriesWriter, record: SeriesRecord, snaps, start: int,
              clock: WallClock) -> dict:
        span = Span(done=start, end=self.sched.n_steps, planned=self.sched.n_steps)
        flush, checkpoints, ops = self.operations(out, writer, record, snaps, start, clock)
        try:
            with StopRequest() as stop, Progress(span.planned, not self.options.quiet, self.dt_s) as bar:
                ahead = None  # the step the device was sent on to before the acts at span.done
                while span.done < span.end:
                    target = self._next_target(span, ops) if ahead is None else ahead
                    if ahead is None:
                        self.stepper.run(target - span.done)
                    span.done, ahead = target, None
                    due = [op for op in ops if op.due(span.done, span)]
                    for op in due:
                        op.collect(span)
                    if span.done < span.end and not stop.raised and all(op.ahead_safe(span) for op in due):
                        ahead = self._next_target(span, ops)
                        self.stepper.run(ahead - span.done)  # the device steps on while the host acts
                    for op in due:
                        op.act(span)
                    bar.update(span.done)
                    if stop.raised and ahead is None:
                        self._stop(stop, flush, checkpoints, span, out)
            if span.done % self.sched.every == 0:  # the series ends at the final state, t = n dt
                self.solver.record_final_row(self.state, self.dt_s)
                flush.append_row_of(span.done)  # the loop flushed every row before it at span.end
            for op in ops:
                op.finish(span)
            wp.synchronize_device(self.model.device)
            writer.wait()  # the run's wall time includes its last write
            summary = run_summary(self.config, self.model, self.state, record, self.steps, span.done,
                                  clock.total_s(), self.timings["neighbor_build_s"], str(out))
            summary.update(scenario=self.config.scenario.name, scenario_source=self.loaded.source,
                           started_at=self.started_at, finished_at=_dt.datetime.now().isoformat(timespec="seconds"))
            writer.set_attrs(finished=1, wall_s=summary["wall_s"], finished_at=summary["finished_at"])
        except Interrupted:
            raise
        except BaseException:
            try:
                flush.write_through(span)  # keep what the device computed since the last flush
            except WarpPdError:  # that write fails too (a full disk): the first error says why
                pass
            raise
        finally:
            writer.close()
        write_json_atomic(out / "summary.json", summary)
        if not self.options.quiet:
            print(format_table(summary, self.config.scenario.reference))
            print(f"outputs in {out}")
        return summary

    def _next_target(self, span: Span, ops: list[Operation]) -> int:
        """The next step the device runs to: the next due step, and at least every block so that
        a signal is seen soon."""
        return min([span.end, span.done + self.sched.block] + [op.next_due(span.done) for op in ops])

    def _stop(self, stop: StopRequest, flush: SeriesFlush, checkpoints: Checkpoints, span: Span, out: Path) -> None:
        flush.write_through(span)
        checkpoints.save(span.done)
        raise Interrupted(
            f"stopped by {stop.signal_name} at step {span.done:,} of {span.planned:,} "
            f"(t = {span.done * self.dt_s:.6g} s); the state is saved in {out / 'checkpoint.h5'}. "
            f"Go on with: warp-pd resume {out}")


    def close(self) -> None:
        self.solver.close()

    def __enter__(self) -> "Run":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def run_scenario(loaded: LoadedScenario, options: RunOptions) -> dict | None:
    """A fresh run of `loaded`: its output directory is checked, made and locked (one process
    per folder) before the model is built, and removed again if the run is refused before it
    writes anything."""
    if options.dry_run:
        with Run(loaded, options) as run:
            return run.execute(None)
    out = _new_run_dir(loaded.config, options)
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    lock = FolderLock(out).acquire()
    try:
        with Run(loaded, options) as run:
            return run.execute(out)
    finally:
        lock.release()
        if created and not any(out.iterdir()):  # refused before writing anything: leave nothing behind
            out.rmdir()


def with_duration(loaded: LoadedScenario, duration_s: float | None) -> LoadedScenario:
    if duration_s is None:
        return loaded
    if duration_s <= 0:
        raise WarpPdError(f"--duration must be > 0, got {duration_s}")
    return load_scenario_text(loaded.text, loaded.source, [f"time.duration_s={duration_s!r}"])
