"""results.h5: the time series of a run, appended as it goes.

Each flush opens the file, appends in SWMR mode (single writer, multiple readers: the file
stays consistent at every point of the write) and closes it again. Between flushes the file
is closed and clean, so a run killed then leaves a results.h5 that any HDF5 reader opens,
holding every step up to the last flush. A kill during the few milliseconds of a flush leaves
it flagged as open: `open_results` (or `h5clear -s`) still reads it.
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


def open_results(path):
    """Open a results.h5 for reading, also one whose writer was killed during a flush."""
    try:
        return h5py.File(path, "r")
    except OSError:
        return h5py.File(path, "r", libver="latest", swmr=True)


class SeriesWriter:
    def __init__(self, path, body_name: str, cylinder_names: list[str], attrs: dict):
        self.path = path
        with h5py.File(path, "w", libver="latest") as f:
            for key, value in attrs.items():
                f.attrs[key] = value
            for name, (unit, doc) in SERIES_UNITS.items():
                group_name = f"{body_name}/{name}" if name in ("damage_mean", "broken_bonds") else name
                self._create(f, group_name, unit, doc)
            for c in cylinder_names:
                self._create(f, f"cylinders/{c}/force", "N", f"contact load on cylinder {c} along its load direction")
                self._create(f, f"cylinders/{c}/contacts", "1", f"points relocated by cylinder {c} in the step")

    @staticmethod
    def _create(f, name, unit, doc):
        ds = f.create_dataset(name, shape=(0,), maxshape=(None,), dtype="f8", chunks=(4096,))
        ds.attrs["unit"] = unit
        ds.attrs["description"] = doc

    def append(self, columns: dict[str, np.ndarray]) -> None:
        """Append equal-length columns keyed like the datasets."""
        with h5py.File(self.path, "a", libver="latest") as f:
            f.swmr_mode = True
            for name, values in columns.items():
                ds = f[name]
                n = ds.shape[0]
                ds.resize((n + len(values),))
                ds[n:] = values
            f.flush()

    def set_attrs(self, **attrs) -> None:
        with h5py.File(self.path, "a", libver="latest") as f:
            for k, v in attrs.items():
                f.attrs[k] = v
