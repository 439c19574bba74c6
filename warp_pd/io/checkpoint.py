"""checkpoint.h5: the complete State of a run, plus what is needed to go on from it.

Written to a temporary file, flushed to disk and renamed over the last one, whose previous
version is kept as checkpoint.prev.h5: a kill during a write leaves the last good checkpoint
intact, and a damaged one is detected (a CRC-32 of every array) and passed over for the
previous one.
"""

from __future__ import annotations

import os
import zlib
from pathlib import Path

import h5py
import numpy as np

from ..errors import WarpPdError

CHECKPOINT = "checkpoint.h5"
PREVIOUS = "checkpoint.prev.h5"


def write_checkpoint(run_dir: Path, arrays: dict[str, np.ndarray], attrs: dict,
                     series: dict[str, np.ndarray]) -> Path:
    """Write the state's arrays (name -> host array), the time series so far (dataset path ->
    values; a resume rewrites results.h5 from them, whatever state a kill left it in) and
    attrs atomically as RUN_DIR/checkpoint.h5."""
    run_dir = Path(run_dir)
    tmp = run_dir / (CHECKPOINT + ".tmp")
    with h5py.File(tmp, "w") as f:
        for key, value in attrs.items():
            f.attrs[key] = value
        for group_name, content in (("state", arrays), ("series", series)):
            group = f.create_group(group_name)
            for name, arr in content.items():
                ds = group.create_dataset(name.replace("/", "|"), data=arr)
                ds.attrs["crc32"] = zlib.crc32(np.ascontiguousarray(arr).tobytes())
        f.attrs["complete"] = True
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    final = run_dir / CHECKPOINT
    if final.exists():
        # Keep the last checkpoint as the previous one by a hard link, so that checkpoint.h5
        # exists at every instant (old, then new): each rename is atomic.
        link = run_dir / (PREVIOUS + ".tmp")
        link.unlink(missing_ok=True)
        os.link(final, link)
        os.replace(link, run_dir / PREVIOUS)
    os.replace(tmp, final)
    return final


def _read(path: Path) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], dict]:
    with h5py.File(path, "r") as f:
        if not f.attrs.get("complete", False):
            raise ValueError("incomplete")
        out = []
        for group_name in ("state", "series"):
            arrays = {}
            for name, ds in f[group_name].items():
                arr = ds[()]
                if zlib.crc32(np.ascontiguousarray(arr).tobytes()) != int(ds.attrs["crc32"]):
                    raise ValueError(f"checksum mismatch in {name}")
                arrays[name.replace("|", "/")] = arr
            out.append(arrays)
        return out[0], out[1], dict(f.attrs)


def read_checkpoint(run_dir: Path):
    """(state arrays, series, attrs, path used, warnings): the newest checkpoint that reads back intact."""
    run_dir = Path(run_dir)
    warnings, problems = [], []
    for name in (CHECKPOINT, PREVIOUS):
        path = run_dir / name
        if not path.exists():
            continue
        try:
            arrays, series, attrs = _read(path)
            return arrays, series, attrs, path, warnings
        except (OSError, ValueError, KeyError) as err:
            problems.append(f"{path.name}: {err}")
            warnings.append(f"{path} is damaged ({err}); trying the previous checkpoint")
    if problems:
        raise WarpPdError(f"no usable checkpoint in {run_dir}: " + "; ".join(problems))
    raise WarpPdError(f"no checkpoint in {run_dir} (runs write one with --checkpoint-every SECONDS)")
