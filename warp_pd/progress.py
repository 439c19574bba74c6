"""A progress bar with ETA for long runs (rich), shown only on a terminal."""

from __future__ import annotations

import sys


class Progress:
    def __init__(self, total_steps: int, enabled: bool = True):
        self.total = total_steps
        self.enabled = enabled and sys.stderr.isatty()
        self._bar = None

    def __enter__(self):
        if self.enabled:
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress as RichProgress,
                                       TextColumn, TimeElapsedColumn, TimeRemainingColumn)

            self._bar = RichProgress(TextColumn("steps"), BarColumn(), MofNCompleteColumn(),
                                     TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                                     transient=False)
            self._bar.__enter__()
            self._task = self._bar.add_task("run", total=self.total)
        return self

    def update(self, done_steps: int) -> None:
        if self._bar is not None:
            self._bar.update(self._task, completed=done_steps)

    def __exit__(self, *exc):
        if self._bar is not None:
            self._bar.__exit__(*exc)
        return False
