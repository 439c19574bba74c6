"""What the columns of the device's time-series rows mean, and where they go in results.h5.

The row layout is kernels/structure.py's `RowLayout`, shared with the kernel that writes it.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .kernels.structure import RowLayout
from .model import Model


class SeriesLayout:
    def __init__(self, model: Model, rows: RowLayout, device_columns: Sequence = ()):
        c = model.cylinders
        self.rows = rows
        self.body = model.body_name
        self.cylinders = c.names
        self.sdof = c.names[c.sdof_cylinder] if c.sdof_cylinder >= 0 else None
        self.probes = model.probe_names
        self.speed = dict(zip(c.names, c.speed_m_s))
        # How far the oscillator's u moves the cylinder along its motion direction.
        self.u_along_motion = {n: float(c.load_direction_host[i] @ c.motion_host[i]) for i, n in enumerate(c.names)}
        self.extra = {}
        for output in device_columns:
            self.extra.update(output.units(self.body))

    def units(self) -> dict[str, tuple[str, str]]:
        """dataset path -> (unit, description)."""
        out = {"time": ("s", "simulated time"),
               f"{self.body}/broken_bonds": ("1", "bonds broken so far"),
               f"{self.body}/damage_mean": ("1", "mean damage index over all points (Eq 9)")}
        for n in self.cylinders:
            out[f"{n}/force"] = ("N", f"contact load on cylinder {n} against its motion (the ice load along "
                                      "the drift; a loading pin's reaction)")
            out[f"{n}/contacts"] = ("1", f"points relocated by cylinder {n} in the step")
            out[f"{n}/displacement"] = ("m", f"travel of cylinder {n} along its motion direction")
        if self.sdof is not None:
            out[f"{self.sdof}/u"] = ("m", "oscillator displacement along the drift (Eq 17)")
            out[f"{self.sdof}/v"] = ("m/s", "oscillator velocity")
            out[f"{self.sdof}/a"] = ("m/s^2", "oscillator acceleration")
        for p in self.probes:
            out[f"{self.body}/{p}"] = ("m", f"displacement of probe {p} along its direction")
        return {**out, **self.extra}

    def columns(self, rows: np.ndarray) -> dict[str, np.ndarray]:
        """dataset path -> values for a block of rows."""
        r = self.rows
        t = rows[:, r.TIME]
        out = {"time": t, f"{self.body}/broken_bonds": rows[:, r.BROKEN], f"{self.body}/damage_mean": rows[:, r.DAMAGE]}
        for i, n in enumerate(self.cylinders):
            out[f"{n}/force"] = rows[:, r.force(i)]
            out[f"{n}/contacts"] = rows[:, r.contacts(i)]
            travel = self.speed[n] * t
            if n == self.sdof:
                travel = travel + self.u_along_motion[n] * rows[:, r.U]
            out[f"{n}/displacement"] = travel
        if self.sdof is not None:
            out[f"{self.sdof}/u"], out[f"{self.sdof}/v"], out[f"{self.sdof}/a"] = (rows[:, r.U], rows[:, r.V],
                                                                                   rows[:, r.A])
        for k, p in enumerate(self.probes):
            out[f"{self.body}/{p}"] = rows[:, r.probe(k)]
        for k, name in enumerate(self.extra):
            out[name] = rows[:, r.first_extra + k]
        return out
