"""The host's record of a run: every series row flushed so far, and the work the prescribed
cylinders did on the body, which the energy check and the energy balance read."""

from __future__ import annotations

import numpy as np

from .series import SeriesLayout


class SeriesRecord:
    def __init__(self, layout: SeriesLayout, dt_row_s: float, initial: dict[str, np.ndarray] | None = None):
        self.layout = layout
        self.dt_row_s = dt_row_s  # simulated time between rows [s]
        self._parts: dict[str, list[np.ndarray]] = {name: [] for name in layout.units()}
        self._joined: dict[str, np.ndarray] | None = None
        self.work_J = 0.0  # done on the body by the cylinders so far [J]
        if initial is not None:
            self.append(initial)

    def append(self, columns: dict[str, np.ndarray]) -> None:
        for name, values in columns.items():
            self._parts[name].append(values)
        self._joined = None
        self.work_J += self.work_over(columns)

    def work_over(self, columns: dict[str, np.ndarray]) -> float:
        """Work the prescribed cylinders did on the body over these rows: sum of load x speed x dt [J]."""
        lay = self.layout
        return float(sum(np.sum(columns[f"{n}/force"]) * lay.speed[n] * self.dt_row_s for n in lay.cylinders))

    def columns(self) -> dict[str, np.ndarray]:
        """dataset path -> every value so far."""
        if self._joined is None:
            self._joined = {name: np.concatenate(parts) if parts else np.zeros(0) for name, parts in self._parts.items()}
        return self._joined
