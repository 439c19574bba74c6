"""Output paths checked before any work: a clear refusal, not a traceback after the build."""

from __future__ import annotations

import os
from pathlib import Path

from .errors import WarpPdError
from .lock import RUN_LOCK


def check_output_dir(out: Path, what: str = "--out", must_be_empty: bool = True) -> Path:
    """`out` as a directory this process can create or write into: not a file, empty where a
    fresh run needs it, on a writable file system (checked on its nearest existing ancestor)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise WarpPdError(f"{what} {out} is a file, not a directory; choose another {what}")
    if must_be_empty and out.is_dir() and any(p.name != RUN_LOCK for p in out.iterdir()):
        raise WarpPdError(f"output directory {out} exists and is not empty; choose another {what}")
    existing = out
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise WarpPdError(f"{what} {out}: {existing} is a file, not a directory")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise WarpPdError(f"{what} {out}: cannot write in {existing} (read-only or not ours)")
    return out
