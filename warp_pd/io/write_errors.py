"""A write that fails (a full disk, a quota, a file-size limit) stops the run with one message
naming the file and the space it needed, instead of a trail of HDF5 tracebacks."""

from __future__ import annotations

import contextlib
import shutil
from pathlib import Path

from ..errors import WarpPdError


class OutputWriteError(WarpPdError):
    """An output file could not be written; the files written before it are kept."""


def write_failure(path: Path, err: BaseException, needed_bytes: int | None = None) -> OutputWriteError:
    path = Path(path)
    try:
        free = f"{shutil.disk_usage(path.parent).free / 1e6:,.1f} MB free there"
    except OSError:
        free = "free space unknown"
    need = f", about {needed_bytes / 1e6:,.1f} MB needed" if needed_bytes else ""
    return OutputWriteError(f"could not write {path} ({free}{need}): {err}. The files written before it are "
                            "kept; free some space and resume (warp-pd resume) or rerun")


@contextlib.contextmanager
def reported_as(path: Path, needed_bytes: int | None = None, leftover: Path | None = None):
    """Turn a failed write inside the block (OSError, or the RuntimeError h5py raises for one)
    into an OutputWriteError naming `path`; `leftover`, a temporary file, is removed."""
    try:
        yield
    except (OSError, RuntimeError) as err:
        if leftover is not None:
            Path(leftover).unlink(missing_ok=True)
        raise write_failure(path, err, needed_bytes) from None
