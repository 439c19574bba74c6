"""results.h5: the time series of a run, appended as it goes.

The file keeps to HDF5 1.10's format (libver bounds v110), so that the HDF5 tools of older
distributions read it: SWMR needs no newer one. Each dataset has `units` (the CF and xarray
name) and `description`; `time` is a dimension scale attached to every other series; counts
(broken bonds, relocated points) are integers.

Each flush opens the file, appends in SWMR mode (single writer, multiple readers: the file
stays consistent at every point of the write) and closes it again. Between flushes the file
is closed and clean, so a run killed then leaves a results.h5 that any HDF5 reader opens,
holding every step up to the last flush. A kill during the few milliseconds of a flush leaves
it flagged as open: `open_results` still reads it when the kill fell inside the SWMR write
(else `h5clear -s`, or `warp-pd resume`, which rewrites it from the checkpoint). Readers may
hold the file open meanwhile; with `swmr=True` they see the new rows as they land.

With `background`, each append runs on a thread of the writer's own, one at a time and in
order, so that the device steps on meanwhile (on a GPU a flush's HDF5 calls cost several
milliseconds, in which the card would otherwise wait). A failed append raises at the next
call of the writer (`append`, `wait`, `set_attrs`, `close`).
"""

from __future__ import annotations

import os
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import h5py
import numpy as np

from .write_errors import reported_as


LIBVER = ("v110", "v110")
# The writer takes no HDF5 file lock: the run folder's own lock already keeps one writer per
# file, and with HDF5's lock any reader holding results.h5 open at a flush (a viewer, a script
# watching the run) would make that flush fail and stop the run.
WRITER_OPEN = {"libver": LIBVER, "locking": False}
INTEGER_SERIES = ("/broken_bonds", "/contacts")  # dataset names ending so hold counts


def open_results(path):
    """Open a results.h5 for reading, also one whose writer was killed during a flush."""
    try:
        return h5py.File(path, "r")
    except OSError:
        return h5py.File(path, "r", swmr=True)


def is_count(name: str) -> bool:
    return name.endswith(INTEGER_SERIES)


class SeriesWriter:
    def __init__(self, path, units: dict[str, tuple[str, str]], attrs: dict,
                 initial: dict[str, np.ndarray] | None = None, background: bool = False):
        """Create the file (written to a temporary name and renamed over any old one) with one
        growable dataset per `units` entry (path -> unit, doc), holding `initial` values if
        given: a resumed run rewrites results.h5 from its checkpoint this way."""
        self.path = path
        tmp = Path(str(path) + ".tmp")
        with reported_as(path, leftover=tmp):
            self._write_new(tmp, units, attrs, initial)
        os.replace(tmp, path)
        self._thread = ThreadPoolExecutor(1, thread_name_prefix="results.h5") if background else None
        self._pending: Future | None = None

    def _write_new(self, tmp, units, attrs, initial) -> None:
        with h5py.File(tmp, "w", libver=LIBVER) as f:
            for key, value in attrs.items():
                f.attrs[key] = value
            for name, (unit, doc) in units.items():
                self._create(f, name, unit, doc)
                if initial is not None:
                    f[name].resize((len(initial[name]),))
                    f[name][:] = self._values(name, initial[name])
            if "time" in f:
                f["time"].make_scale("time")
                for name in units:
                    if name != "time":
                        f[name].dims[0].attach_scale(f["time"])

    @staticmethod
    def _values(name, values):
        return np.rint(values).astype(np.int64) if is_count(name) else values

    @staticmethod
    def _create(f, name, unit, doc):
        dtype = "i8" if is_count(name) else "f8"
        ds = f.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dtype, chunks=(4096,))
        ds.attrs["units"] = unit
        ds.attrs["description"] = doc

    def append(self, columns: dict[str, np.ndarray]) -> None:
        """Append equal-length columns keyed like the datasets (arrays the caller no longer
        changes: in the background they are written later)."""
        if self._thread is None:
            self._append(columns)
            return
        self.wait()  # one append in flight at most, so they land in order
        self._pending = self._thread.submit(self._append, columns)

    def wait(self) -> None:
        """Return once every append handed over is in the file; raise the error of one that failed."""
        pending, self._pending = self._pending, None
        if pending is not None:
            pending.result()

    def close(self) -> None:
        """Wait for the appends, then stop the writer's thread."""
        try:
            self.wait()
        finally:
            if self._thread is not None:
                self._thread.shutdown()
                self._thread = None

    def _append(self, columns: dict[str, np.ndarray]) -> None:
        with reported_as(self.path, sum(np.asarray(v).nbytes for v in columns.values())), \
                h5py.File(self.path, "a", **WRITER_OPEN) as f:
            f.swmr_mode = True
            for name, values in columns.items():
                ds = f[name]
                n = ds.shape[0]
                ds.resize((n + len(values),))
                ds[n:] = self._values(name, values)
            f.flush()

    def set_attrs(self, **attrs) -> None:
        self.wait()
        with reported_as(self.path), h5py.File(self.path, "a", **WRITER_OPEN) as f:
            for k, v in attrs.items():
                f.attrs[k] = v
