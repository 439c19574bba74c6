"""results.h5: the time series of a run, appended and flushed as it goes.

The file is opened in SWMR mode (single writer, multiple readers): every flush leaves it
readable, so a killed run keeps everything up to its last flush and can be watched live.
"""

from __future__ import annotations

import h5py
import numpy as np

# dataset path -> (history column or per-body column key, unit, description)
SERIES_UNITS = {
    "time": ("s", "simulated time"),
    "structure/force": ("N", "ice load on the structure along the drift direction"),
    "structure/u": ("m", "structure displacement (SDOF) along the drift direction"),
    "structure/v": ("m/s", "structure velocity"),
    "structure/a": ("m/s^2", "structure acceleration"),
    "structure/contacts": ("1", "points relocated by the structure in the step"),
    "damage_mean": ("1", "mean damage index over all points (Eq 9)"),
    "broken_bonds": ("1", "bonds broken so far"),
}


class SeriesWriter:
    def __init__(self, path, body_name: str, cylinder_names: list[str], attrs: dict):
        self.path = path
        self.body = body_name
        self.cylinders = cylinder_names
        self.file = h5py.File(path, "w", libver="latest")
        for key, value in attrs.items():
            self.file.attrs[key] = value
        self.datasets = {}
        for name, (unit, doc) in SERIES_UNITS.items():
            group_name = f"{body_name}/{name}" if name in ("damage_mean", "broken_bonds") else name
            self._create(group_name, unit, doc)
        for c in cylinder_names:
            self._create(f"cylinders/{c}/force", "N", f"contact load on cylinder {c} along its load direction")
            self._create(f"cylinders/{c}/contacts", "1", f"points relocated by cylinder {c} in the step")
        self.file.swmr_mode = True

    def _create(self, name, unit, doc):
        ds = self.file.create_dataset(name, shape=(0,), maxshape=(None,), dtype="f8", chunks=(4096,))
        ds.attrs["unit"] = unit
        ds.attrs["description"] = doc
        self.datasets[name] = ds

    def append(self, columns: dict[str, np.ndarray]) -> None:
        """Append equal-length columns keyed like the datasets, then flush."""
        for name, values in columns.items():
            ds = self.datasets[name]
            n = ds.shape[0]
            ds.resize((n + len(values),))
            ds[n:] = values
        self.file.flush()

    def set_attrs(self, **attrs) -> None:
        for k, v in attrs.items():
            self.file.attrs[k] = v
        self.file.flush()

    def close(self) -> None:
        if self.file.id.valid:
            self.file.close()
