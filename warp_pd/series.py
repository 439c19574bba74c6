"""What the columns of the device's time-series rows mean, and where they go in results.h5.

Layout of a row (kernels/structure.py): time, the oscillator's u, v, a, broken bonds, mean
damage, then each cylinder's load and contact count, then each probe's displacement.
"""

from __future__ import annotations

import numpy as np

from .kernels.structure import HISTORY_FIXED_COLUMNS
from .model import Model


class SeriesLayout:
    def __init__(self, model: Model):
        b = model.bodies
        self.body = model.config.body.name
        self.cylinders = b.names
        self.sdof = b.names[b.sdof_body] if b.sdof_body >= 0 else None
        self.probes = model.probe_names
        cyl = model.config.cylinders
        self.speed = {n: cyl[n].speed_m_s for n in b.names}
        # How far the oscillator's u moves the cylinder along its motion direction.
        self.u_along_motion = {}
        for i, n in enumerate(b.names):
            d = cyl[n].direction
            motion = np.asarray(d, float) / np.linalg.norm(d) if d is not None else np.zeros(3)
            self.u_along_motion[n] = float(b.load_direction_host[i] @ motion)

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
        return out

    def columns(self, rows: np.ndarray) -> dict[str, np.ndarray]:
        """dataset path -> values for a block of rows."""
        nb = len(self.cylinders)
        t = rows[:, 0]
        out = {"time": t, f"{self.body}/broken_bonds": rows[:, 4], f"{self.body}/damage_mean": rows[:, 5]}
        for i, n in enumerate(self.cylinders):
            out[f"{n}/force"] = rows[:, HISTORY_FIXED_COLUMNS + i]
            out[f"{n}/contacts"] = rows[:, HISTORY_FIXED_COLUMNS + nb + i]
            travel = self.speed[n] * t
            if n == self.sdof:
                travel = travel + self.u_along_motion[n] * rows[:, 1]
            out[f"{n}/displacement"] = travel
        if self.sdof is not None:
            out[f"{self.sdof}/u"], out[f"{self.sdof}/v"], out[f"{self.sdof}/a"] = rows[:, 1], rows[:, 2], rows[:, 3]
        for k, p in enumerate(self.probes):
            out[f"{self.body}/{p}"] = rows[:, HISTORY_FIXED_COLUMNS + 2 * nb + k]
        return out
