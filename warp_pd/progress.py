"""A progress bar with ETA for long runs (rich, on stderr), shown only on a terminal."""

from __future__ import annotations

import sys


class Progress:
    def __init__(self, total_steps: int, enabled: bool = True, dt_s: float | None = None):
        self.total = total_steps
        self.dt_s = dt_s
        self.enabled = enabled and sys.stderr.isatty()
        self._bar = None
        self._done = 0

    def __enter__(self):
        if self.enabled:
            from rich.console import Console
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress as RichProgress,
                                       TextColumn, TimeElapsedColumn, TimeRemainingColumn)

            self._bar = RichProgress(TextColumn("steps"), BarColumn(), MofNCompleteColumn(),
                                     TextColumn("{task.fields[simulated]}"), TimeElapsedColumn(),
                                     TextColumn("ETA"), TimeRemainingColumn(), transient=False,
                                     console=Console(stderr=True))
            self._bar.__enter__()
            self._task = self._bar.add_task("run", total=self.total, simulated=self._simulated(0))
        return self

    def _simulated(self, done_steps: int) -> str:
        return "" if self.dt_s is None else f"t = {done_steps * self.dt_s:.4g} s"

    def update(self, done_steps: int) -> None:
        self._done = done_steps
        if self._bar is not None:
            self._bar.update(self._task, completed=done_steps, simulated=self._simulated(done_steps))

    def __exit__(self, *exc):
        if self._bar is not None:
            if exc[0] is None and self._done < self.total:  # stopped early (a beam at failure): end at 100%
                self._bar.update(self._task, total=self._done, completed=self._done)
            self._bar.__exit__(*exc)
        return False
