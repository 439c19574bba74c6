"""results.h5: the time series of a run, appended as it goes.

Each flush opens the file, appends in SWMR mode (single writer, multiple readers: the file
stays consistent at every point of the write) and closes it again. Between flushes the file
is closed and clean, so a run killed then leaves a results.h5 that any HDF5 reader opens,
holding every step up to the last flush. A kill during the few milliseconds of a flush leaves
it flagged as open: `open_results` (or `h5clear -s`) still reads it.
"""

from __future__ import annotations

import os
from pathlib import Path

import h5py
import numpy as np

from ..errors import WarpPdError

def open_results(path):
    """Open a results.h5 for reading, also one whose writer was killed during a flush."""
    try:
        return h5py.File(path, "r")
    except OSError:
        return h5py.File(path, "r", libver="latest", swmr=True)


class SeriesWriter:
    def __init__(self, path, units: dict[str, tuple[str, str]], attrs: dict, keep_rows: int | None = None):
        """Create the file with one empty, growable dataset per `units` entry (path -> unit, doc).

        With `keep_rows`, rewrite an existing file instead with every dataset cut back to its
        first `keep_rows` rows (a resumed run drops what came after its checkpoint). The file is
        read with `open_results`, so one left flagged open by a kill mid-flush is recovered."""
        self.path = path
        if keep_rows is not None:
            with open_results(path) as old:
                kept = {name: old[name][:keep_rows] for name in units}
                attrs = {**{k: v for k, v in old.attrs.items() if k != "finished"}, **attrs}
            if any(len(v) < keep_rows for v in kept.values()):
                raise WarpPdError(f"{path} holds fewer rows than its checkpoint ({keep_rows}); it cannot be resumed")
            tmp = Path(str(path) + ".tmp")
            with h5py.File(tmp, "w", libver="latest") as f:
                for key, value in attrs.items():
                    f.attrs[key] = value
                for name, (unit, doc) in units.items():
                    self._create(f, name, unit, doc)
                    f[name].resize((keep_rows,))
                    f[name][:] = kept[name]
            os.replace(tmp, path)
            return
        with h5py.File(path, "w", libver="latest") as f:
            for key, value in attrs.items():
                f.attrs[key] = value
            for name, (unit, doc) in units.items():
                self._create(f, name, unit, doc)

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

    def read(self, names) -> dict[str, np.ndarray]:
        with h5py.File(self.path, "r") as f:
            return {n: f[n][:] for n in names}

    def set_attrs(self, **attrs) -> None:
        with h5py.File(self.path, "a", libver="latest") as f:
            for k, v in attrs.items():
                f.attrs[k] = v
