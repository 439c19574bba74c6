"""The solver: one explicit step as a short list of named launches, the strategy those launches
follow (warp_pd/launch_plan.py), and blocks of steps replayed as a CUDA graph so that the host
is not involved between outputs."""

from __future__ import annotations

import time
import weakref
from typing import Protocol, Sequence

import warp as wp

from .config import Numerics
from .cuda_graph import graph_kernel_nodes, overlap_kernels
from .errors import warn
from .kernels.bonds import eval_bond_forces, takes_tail
from .kernels.integrate import integrate, relocate_into_cylinders
from .kernels.launch import LaunchPlan
from .kernels.short_range import check_skin, eval_contact_forces, update_pair_list
from .kernels.structure import RowLayout, advance, structures_of
from .launch_plan import CUDA_THREADS_WANTED, plan_launches
from .model import Model
from .state import State, new_state


class DeviceColumns(Protocol):
    """Columns of the time-series row that a device output fills in the step (e.g. energies)."""

    def units(self, body: str) -> dict[str, tuple[str, str]]:
        """dataset path -> (unit, description), one per column, in column order."""

    def prepare(self, model: Model, plan: LaunchPlan) -> None:
        """Allocate what `record` needs (once, before any step is captured)."""

    def record(self, model: Model, state: State, plan: LaunchPlan, every: int, first_column: int) -> None:
        """Launch whatever writes this output's columns of row n at a step n that is a multiple
        of `every` (the step counter is on the device; the launch must be graph-safe)."""


class Solver:
    """Steps a model: owns the launch plan (and its CPU threads: `close()`, or use `with`).

    `record_every`: a series row every this many steps; `device_columns`: outputs that fill
    extra columns of each row on the device; `fused` False launches the integrator and the
    relocation contact apart (the same arithmetic: for comparing).

    `update`, where the structures' update (the oscillator, the series row, the cylinders' next
    positions) runs: 'apart', its own one-thread launch after the bond forces; 'beside', one warp
    of the bond-force launch, alongside the bonds (it needs nothing of theirs but the row's
    broken-bond and damage counts, which the point update then writes); 'last', the end of the
    bond-force launch, in its last thread to finish (kernels/finish.py); 'auto', 'beside' on CUDA
    where it can run, for bodies of fewer than CUDA_THREADS_WANTED points, else 'apart'.
    'beside' and 'last' need a fused step whose bond forces are one launch (not the CPU's bands)
    and no output filling columns of the row in between. Fused, a CUDA step is then two kernels
    (three 'apart'): the bond forces, each point integrated and relocated out of the cylinders.
    Each choice does the same arithmetic in the same order.
    """

    UPDATES = ("auto", "apart", "beside", "last")

    def __init__(self, model: Model, numerics: Numerics | None = None, record_every: int = 1,
                 device_columns: Sequence[DeviceColumns] = (), fused: bool = True, update: str = "auto"):
        if update not in self.UPDATES:
            raise ValueError(f"update must be one of {', '.join(self.UPDATES)}, not {update!r}")
        self.model = model
        self.fused = fused  # integrator and relocation contact in one kernel (kernels/integrate.py)
        self.plan: LaunchPlan = plan_launches(model, numerics or Numerics())
        weakref.finalize(self, self.plan.close)  # the pool goes with the solver even without close()
        in_bond_launch = fused and takes_tail(self.plan) and not device_columns
        if update == "auto":
            # beside where a one-thread launch (a few us) is a share of the step: bodies below the
            # size from which the bond kernel runs one thread a point (and 'auto' takes the stencil);
            # in larger ones its warp's code cost the bond kernel more (about 1%, H100) than the
            # launch it saves (docs/performance.md)
            small = model.n_points < CUDA_THREADS_WANTED
            update = "beside" if in_bond_launch and small and wp.get_device(model.device).is_cuda else "apart"
        elif update != "apart" and not in_bond_launch:
            self.plan.close()
            raise ValueError("the structures' update can run in the bond-force launch only in a fused step whose "
                             "bond forces are one launch, with no output filling row columns in between")
        self.update = update
        self.record_every = record_every
        self.device_columns = list(device_columns)
        for output in self.device_columns:
            output.prepare(model, self.plan)
        widths = [len(c.units(model.body_name)) for c in self.device_columns]
        self.rows = RowLayout(model.cylinders.count, len(model.probe_names), sum(widths))
        self._first_columns = [self.rows.first_extra + sum(widths[:k]) for k in range(len(widths))]

    def new_state(self, history_rows: int = 1) -> State:
        """The initial state, with a ring of `history_rows` series rows."""
        return new_state(self.model, self.plan, history_rows, self.rows.width)

    def allocate(self, state: State) -> None:
        """Make now what a step makes at its first use (the placeholder arguments, the structures'
        argument), so that a graph captured next holds no memory nodes, whose graphs the driver
        cannot change edges of (warp_pd/cuda_graph.py)."""
        self.model.placeholders()
        structures_of(self.model, state)

    def step(self, state: State, dt_s: float) -> None:
        """Advance `state` from t(n) to t(n+1) = t(n) + dt_s."""
        m = self.model
        self._forces_and_row(state, dt_s, commit=True)
        if self.fused:
            counts_every = self.record_every if self.update == "beside" else None  # row n's counts
            integrate(m, state, self.plan.lanes, dt_s, relocate=True, counts_every=counts_every)  # u(n+1); F(n+1)
        else:
            integrate(m, state, self.plan.lanes, dt_s)  # v(n+1/2), u(n+1)
            relocate_into_cylinders(m, state, dt_s)  # contact at t(n+1): F(n+1)
        if m.short_range is not None:
            check_skin(m, state)  # flag a rebuild of the pair list for the next step

    def record_final_row(self, state: State, dt_s: float) -> None:
        """Row n of the series for the state the run ends in, t(n) = n dt, where n is a multiple
        of the recording interval: the first half of step n+1 (forces at u(n), which breaks
        and yields exactly the bonds step n+1 would, so a step taken after it does the same),
        the row written, nothing advanced."""
        self._forces_and_row(state, dt_s, commit=False)

    def _forces_and_row(self, state: State, dt_s: float, commit: bool) -> None:
        """The first half of a step: a(n) from u(n), row n, and (with `commit`) the oscillator
        and the cylinders to t(n+1)."""
        m, plan = self.model, self.plan
        contact = m.short_range is not None
        if contact:
            update_pair_list(m, state)  # only where a point has moved half the skin since the last build
        in_launch = commit and self.update != "apart"
        update = (dt_s, self.record_every) if in_launch else None
        eval_bond_forces(m, state, plan, update, beside=self.update == "beside")  # a(n) from u(n); breaks, yields
        if contact:
            eval_contact_forces(m, state, plan, dt_s)  # a(n) += contact between points without a bond
        for output, first in zip(self.device_columns, self._first_columns):
            output.record(m, state, plan, self.record_every, first)  # row n's extra columns, from u(n)
        if not in_launch:
            advance(m, state, dt_s, self.record_every, commit)  # oscillator to u_s(n+1) under F(n); row n; cylinders

    def close(self) -> None:
        self.plan.close()

    def __enter__(self) -> "Solver":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class Stepper:
    """Runs `state` in blocks of `block` steps of dt_s: a captured graph on CUDA, plain launches
    on the CPU."""

    def __init__(self, solver: Solver, state: State, dt_s: float, block: int, warn=warn):
        self.solver, self.state, self.dt_s, self.block = solver, state, dt_s, block
        self.graph = None
        self.overlapped_edges = 0  # programmatic edges in the graph
        self.use_graph = wp.get_device(solver.model.device).is_cuda
        self.warn = warn

    def _capture(self) -> None:
        self.solver.allocate(self.state)
        with wp.ScopedCapture(device=self.solver.model.device, force_module_load=True) as capture:
            for _ in range(self.block):
                self.solver.step(self.state, self.dt_s)
        self.graph = capture.graph
        # each kernel launched while the one before it finishes (warp_pd/cuda_graph.py)
        self.overlapped_edges = overlap_kernels(self.graph) if self.solver.plan.overlap else 0

    def kernels_per_step(self) -> float | None:
        """Kernel launches per step in the captured graph, as the CUDA driver counts its nodes;
        None before a capture or without the driver."""
        nodes = graph_kernel_nodes(self.graph) if self.graph is not None else None
        return None if nodes is None else nodes / self.block

    def timed(self, unit: int, min_s: float, max_steps: int | None = None) -> tuple[int, float]:
        """Run blocks of `unit` steps, the device synchronised after each, until min_s wall
        seconds have passed or max_steps were taken: (steps, wall seconds)."""
        device = self.solver.model.device
        steps, t0 = 0, time.perf_counter()
        while True:
            self.run(unit)
            wp.synchronize_device(device)
            steps += unit
            wall = time.perf_counter() - t0
            if wall >= min_s or (max_steps is not None and steps >= max_steps):
                return steps, wall

    def run(self, n_steps: int) -> None:
        """Take n_steps steps (whole blocks through the graph, the rest one by one)."""
        full, rest = divmod(n_steps, self.block)
        if self.use_graph and full and self.graph is None:
            self._capture()
            try:
                wp.capture_launch(self.graph)
                full -= 1
            except RuntimeError as e:
                if self.graph.graph_exec is not None:  # instantiated: a real launch error
                    raise
                # Capturing runs nothing, so the state is still at the block's start.
                self.use_graph, self.graph = False, None
                self.warn(f"the step's CUDA graph could not be instantiated ({e}); stepping by plain launches")
        if self.use_graph and full:
            for _ in range(full):
                wp.capture_launch(self.graph)
        else:
            rest += full * self.block
        for _ in range(rest):
            self.solver.step(self.state, self.dt_s)
