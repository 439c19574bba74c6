"""What acts on a run: between blocks of steps the outputs (the series flush, VTK snapshots,
checkpoints) and the monitors (finite values, contact-list capacity, energy, failure); inside
the step, outputs that fill columns of the series rows on the device (`EnergySeries`).

Each says when it is next due (`next_due`) and acts when it is (`act`); the host loop runs the
solver to the earliest due step and lets whoever is due act, in the order they were
registered (the flush first, so that the monitors see the rows up to that step). `finish`
runs once after the last step.

Before any acts, each due output `collect`s what it will read of the device at that step
(copies enqueued behind the steps: warp_pd/readback.py). Where every due output says it is
`ahead_safe` (its act reads only what it collected), the host loop enqueues the next block of
steps before the acts, so that the device runs on while the host writes and checks.
"""

from __future__ import annotations

import datetime as _dt
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import warp as wp

from .errors import InstabilityDetected, WarpPdError
from .failure import failed, smooth, window_rows
from .io.checkpoint import write_checkpoint
from .kernels.energy import energy_ranges, launch_kinetic_energy, record_energies
from .point_fields import PointFields
from .readback import Readback
from .record import SeriesRecord

NEVER = 2**62


@dataclass
class Span:
    """Steps done, and the step the run ends at (brought forward when the body fails)."""

    done: int
    end: int
    planned: int  # the scenario's step count


class Operation:
    """Acts every `period` steps (0: never by period) and, with `at_end`, at the last step."""

    period: int = 0
    at_end: bool = False

    def next_due(self, step: int) -> int:
        return (step // self.period + 1) * self.period if self.period else NEVER

    def due(self, step: int, span: Span) -> bool:
        return bool(self.period and step % self.period == 0) or (self.at_end and step == span.end)

    def collect(self, span: Span) -> None:
        """Enqueue what `act` reads of the device at this step, before any later step is."""

    def ahead_safe(self, span: Span) -> bool:
        """Whether the device may run past this step before `act`: whether `act` reads only what
        `collect` took and leaves the run's end where it is."""
        return False

    def act(self, span: Span) -> None:
        raise NotImplementedError

    def finish(self, span: Span) -> None:
        pass


class SeriesFlush(Operation):
    """Copies the rows of the steps since the last flush from the device ring into the record
    and results.h5."""

    at_end = True

    def __init__(self, state, record: SeriesRecord, writer, every: int, period: int, flushed: int):
        self.state, self.record, self.writer = state, record, writer
        self.every, self.period, self.flushed = every, period, flushed
        self.ring = Readback({"rows": state.history})

    def _rows_due(self, end: int) -> tuple[int, int]:
        """(first ring row, count) of the rows of the steps since the last flush, up to `end`."""
        start, every = self.flushed, self.every
        count = (end - 1) // every - (start - 1) // every if end > start else 0
        return ((start + every - 1) // every) % self.state.history.shape[0], count

    def collect(self, span: Span) -> None:
        if self._rows_due(span.done)[1] > 0:
            self.ring.start()

    def ahead_safe(self, span: Span) -> bool:
        return True

    def append_row_of(self, step: int) -> None:
        """The ring's row of `step` (a multiple of the interval, written but not yet flushed)."""
        row = (step // self.every) % self.state.history.shape[0]
        cols = self.record.layout.columns(self.ring.values()["rows"][row:row + 1].copy())
        self.record.append(cols)
        self.writer.append(cols)

    def act(self, span: Span) -> None:
        first, count = self._rows_due(span.done)
        self.flushed = span.done
        if count <= 0:
            return
        rows = self.ring.values()["rows"][first:first + count].copy()  # the buffer is the next collect's
        cols = self.record.layout.columns(rows)
        self.record.append(cols)
        self.writer.append(cols)

    def write_through(self, span: Span) -> None:
        """Flush, then wait until results.h5 holds every row (the writer appends on a thread of
        its own): what a stop or a failure leaves behind is complete before it is reported."""
        self.act(span)
        self.writer.wait()


class FiniteCheck(Operation):
    """Stops the run once a displacement became NaN or inf."""

    at_end = True

    def __init__(self, state, dt_s: float, sharp_s: float, period: int):
        self.state, self.dt_s, self.sharp_s, self.period = state, dt_s, sharp_s, period
        self.flag = Readback({"nonfinite": state.nonfinite})

    def collect(self, span: Span) -> None:
        self.flag.start()

    def ahead_safe(self, span: Span) -> bool:
        return True

    def act(self, span: Span) -> None:
        if int(self.flag.values()["nonfinite"][0]):
            raise InstabilityDetected(
                f"non-finite displacements appeared before step {span.done:,} (t = {span.done * self.dt_s:.6g} s); "
                f"the run is unstable (dt = {self.dt_s:.4g} s against the sharp limit {self.sharp_s:.4g} s). "
                "The results written so far stay readable; no summary was written.")


class PairCapacityCheck(Operation):
    """Stops the run once a point had more contact candidates than the pair list holds."""

    at_end = True

    def __init__(self, pairs, dt_s: float, period: int):
        self.pairs, self.dt_s, self.period = pairs, dt_s, period
        self.counts = Readback({"needed": pairs.needed, "most": pairs.buckets.most})

    def collect(self, span: Span) -> None:
        self.counts.start()

    def ahead_safe(self, span: Span) -> bool:
        return True

    def act(self, span: Span) -> None:
        # A cell bucket that overflowed lost points (kernels/cell_buckets.py); it has as many
        # entries as a point has candidates, so the same field raises both.
        counts = self.counts.values()
        candidates, crowded = int(counts["needed"][0]), int(counts["most"][0])
        needed = max(candidates, crowded)
        if needed > self.pairs.capacity:
            what = (f"a point had {candidates} contact candidates" if candidates >= crowded else
                    f"{crowded} points fell in one cell bucket of the contact search")
            raise WarpPdError(
                f"contact.pair_capacity = {self.pairs.capacity} is too small: {what} before step {span.done:,} "
                f"(t = {span.done * self.dt_s:.6g} s); set contact.pair_capacity to at least {needed} (or lower "
                "contact.skin_ratio). No summary was written.")


class EnergyCheck(Operation):
    """Kinetic energy may not exceed what the cylinders put in (x3 for the relocation's
    impulses); more is energy created by the integrator, i.e. an unstable time step. Not for
    scenes whose boundary sets drive points, whose work is not recorded."""

    at_end = True

    def __init__(self, model, state, record: SeriesRecord, dt_s: float, sharp_s: float, period: int):
        self.model, self.state, self.record = model, state, record
        self.dt_s, self.sharp_s, self.period = dt_s, sharp_s, period
        total = wp.zeros(1, dtype=wp.float64, device=model.device)
        self.reading = Readback({"kinetic": total}, fill=lambda: launch_kinetic_energy(model, state, total))

    def collect(self, span: Span) -> None:
        self.reading.start()

    def ahead_safe(self, span: Span) -> bool:
        return True

    def act(self, span: Span) -> None:
        kinetic, work = float(self.reading.values()["kinetic"][0]), self.record.work_J
        if kinetic > 3.0 * work + 1e-9:
            raise InstabilityDetected(
                f"the kinetic energy ({kinetic:.4g} J) at step {span.done:,} (t = {span.done * self.dt_s:.6g} s) "
                f"exceeds 3x the work the cylinders have done ({work:.4g} J): the integrator is creating energy, the "
                f"mark of a time step above the stability limit (dt = {self.dt_s:.4g} s, sharp limit "
                f"{self.sharp_s:.4g} s). The results written so far stay readable; no summary was written.")


class FailureWatch(Operation):
    """Brings the end forward to `run_on_s` after the body fails (failure.stop)."""

    at_end = True

    def __init__(self, failure, body: str, record: SeriesRecord, dt_s: float, period: int, say):
        self.failure, self.body, self.record = failure, body, record
        self.dt_s, self.period, self.say = dt_s, period, say

    def act(self, span: Span) -> None:
        if span.end != span.planned:
            return  # already seen
        f, cols = self.failure, self.record.columns()
        force = smooth(cols[f"{f.cylinder}/force"], window_rows(f, self.record.dt_row_s))
        if failed(force, cols[f"{self.body}/broken_bonds"], f):
            span.end = min(span.planned, span.done + int(round(f.run_on_s / self.dt_s)))
            self.say(f"failure detected at t = {span.done * self.dt_s:.6g} s; "
                     f"stopping at t = {span.end * self.dt_s:.6g} s")


class Snapshots(Operation):
    """VTK snapshots every `period` steps, and of the final state where none fell due."""

    def __init__(self, writer, model, state, dt_s: float, period: int):
        self.writer, self.model, self.state, self.dt_s, self.period = writer, model, state, dt_s, period
        self.fields = PointFields(model)

    def act(self, span: Span) -> None:
        self.write(span.done)

    def finish(self, span: Span) -> None:
        if span.done % self.period:
            self.write(span.done)

    def write(self, step: int) -> None:
        s, m = self.state, self.model
        damage = broken = None
        if s.broken_count is not None:
            broken = s.broken_count.numpy()
            damage = broken / np.maximum(m.bond_count.numpy(), 1)
        centers = s.cylinder_center.numpy()[: m.cylinders.count]
        self.writer.write(step * self.dt_s, m.x0_host, s.u.numpy(), s.v.numpy(), damage, broken, centers,
                          self.fields.of(s))


class WallClock:
    """Wall seconds of a run, counting those of the runs it resumes."""

    def __init__(self, before_s: float = 0.0):
        self.before_s, self.t0 = before_s, time.perf_counter()

    def total_s(self) -> float:
        return self.before_s + time.perf_counter() - self.t0


class Checkpoints(Operation):
    """A checkpoint at the first flush after every `every_s` wall seconds; `save` also on demand
    (a stop). At the end, one more where any was written or `save_at_end` asks for it: a run too
    short to reach the default interval leaves no checkpoint behind."""

    def __init__(self, out: Path, state, record: SeriesRecord, attrs: dict, snapshots: Snapshots | None,
                 clock: WallClock, every_s: float | None, period: int, save_at_end: bool = True):
        self.out, self.state, self.record, self.attrs, self.snapshots = out, state, record, attrs, snapshots
        self.clock, self.every_s, self.period = clock, every_s, period if every_s else 0
        self.last = time.perf_counter()
        self.save_at_end, self.saved = save_at_end, 0
        self.collected, self.saving_at = False, None  # `collect`'s choice, and its wall time

    def collect(self, span: Span) -> None:
        now = time.perf_counter()
        self.collected, self.saving_at = True, now if now - self.last >= self.every_s else None

    def ahead_safe(self, span: Span) -> bool:
        return self.saving_at is None  # a checkpoint reads the whole state at this step

    def act(self, span: Span) -> None:
        if not self.collected:
            self.collect(span)
        self.collected = False
        if self.saving_at is not None:
            self.save(span.done)
            self.last = self.saving_at

    def finish(self, span: Span) -> None:
        if self.every_s and (self.saved or self.save_at_end):
            self.save(span.done)

    def save(self, step: int) -> None:
        attrs = {"step": step, **self.attrs,
                 "snapshot_index": self.snapshots.writer.index if self.snapshots is not None else 0,
                 "wall_s": self.clock.total_s(), "written_at": _dt.datetime.now().isoformat(timespec="seconds")}
        write_checkpoint(self.out, self.state.checkpoint_arrays(), attrs,
                         self.record.columns())
        self.saved += 1


class EnergySeries:
    """The body's strain energy (from u(n)) and kinetic energy (from v(n - 1/2), leapfrog's
    velocity) in every series row, computed on the device (output.energy_series): one more
    directed pass over the bonds at each recorded step, in float64."""

    def __init__(self):
        self._sums = None

    def prepare(self, model, plan) -> None:
        # Scratch for the sums, two per range of points; allocated here, not in the step, which
        # a CUDA graph captures.
        self._sums = wp.zeros(2 * (len(energy_ranges(plan, model.n_points)) - 1), dtype=wp.float64,
                              device=model.device)

    def units(self, body: str) -> dict[str, tuple[str, str]]:
        return {f"{body}/strain_energy": ("J", "elastic strain energy of the body, sum of W_i V"),
                f"{body}/kinetic_energy": ("J", "kinetic energy of the body at the previous half step")}

    def record(self, model, state, plan, every: int, first_column: int) -> None:
        record_energies(model, state, plan, every, first_column, self._sums)
