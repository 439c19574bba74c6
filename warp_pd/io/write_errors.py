"""A write that fails (a full disk, a quota, a file-size limit) stops the run with one message
naming the file and the space it needed, instead of a trail of HDF5 tracebacks."""

from __future__ import annotations

import contextlib
import errno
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
                            f"kept; {remedy(err)} and resume (warp-pd resume) or rerun")


NO_SPACE = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG}
NO_ACCESS = {errno.EACCES, errno.EPERM, errno.EROFS}


def remedy(err: BaseException) -> str:
    """What the user can do, by the error's errno (or, for the RuntimeErrors h5py raises
    without one, its text): only a full disk is answered with "free some space"."""
    code, text = getattr(err, "errno", None), str(err).lower()
    if code in NO_SPACE or any(w in text for w in ("no space left", "quota", "file too large")):
        return "free some space"
    if code in NO_ACCESS or any(w in text for w in ("permission denied", "read-only file system")):
        return "make the folder writable"
    return "remove the cause"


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
