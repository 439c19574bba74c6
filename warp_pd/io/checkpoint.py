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
from typing import TYPE_CHECKING

import h5py
import numpy as np

from ..errors import WarpPdError
from ..kernels.fixed_point import DAMAGE_ONE
from ..kernels.types import BROKEN_STRETCH
from ..kernels.slots import from_storage, storage_order
from .write_errors import reported_as

if TYPE_CHECKING:
    from ..kernels.launch import LaunchPlan
    from ..model import Model

CHECKPOINT = "checkpoint.h5"
PREVIOUS = "checkpoint.prev.h5"


def write_checkpoint(run_dir: Path, arrays: dict[str, np.ndarray], attrs: dict,
                     series: dict[str, np.ndarray]) -> Path:
    """Write the state's arrays (name -> host array), the time series so far (dataset path ->
    values; a resume rewrites results.h5 from them, whatever state a kill left it in) and
    attrs atomically as RUN_DIR/checkpoint.h5."""
    run_dir = Path(run_dir)
    tmp = run_dir / (CHECKPOINT + ".tmp")
    needed = sum(np.asarray(a).nbytes for c in (arrays, series) for a in c.values())
    # a failed write keeps the last good checkpoint and leaves no stray .tmp
    with reported_as(run_dir / CHECKPOINT, needed, leftover=tmp), \
            h5py.File(tmp, "w", libver=("v110", "v110")) as f:  # HDF5 1.10 tools read it
        for key, value in attrs.items():
            f.attrs[key] = value
        for group_name, content in (("state", arrays), ("series", series)):
            group = f.create_group(group_name)
            for name, arr in content.items():
                ds = group.create_dataset(name.replace("/", "|"), data=arr)
                ds.attrs["crc32"] = zlib.crc32(np.ascontiguousarray(arr).tobytes())
        f.attrs["attrs_crc32"] = attrs_checksum(attrs)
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


def attrs_checksum(attrs: dict) -> int:
    """CRC-32 of the attributes (name, type and value of each, in name order), so that a flipped
    byte in `step` or the scenario text is caught like one in an array."""
    crc = 0
    for key in sorted(attrs):
        value = attrs[key]
        if isinstance(value, bytes):
            value = value.decode()
        elif isinstance(value, np.generic):
            value = value.item()
        crc = zlib.crc32(f"{key}={type(value).__name__}:{value!r};".encode(), crc)
    return crc


def _read(path: Path) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], dict]:
    with h5py.File(path, "r") as f:
        if not f.attrs.get("complete", False):
            raise ValueError("incomplete")
        attrs = {k: v for k, v in f.attrs.items() if k not in ("complete", "attrs_crc32")}
        if "attrs_crc32" in f.attrs and attrs_checksum(attrs) != int(f.attrs["attrs_crc32"]):
            raise ValueError("checksum mismatch in the attributes")
        out = []
        for group_name in ("state", "series"):
            arrays = {}
            for name, ds in f[group_name].items():
                arr = ds[()]
                if zlib.crc32(np.ascontiguousarray(arr).tobytes()) != int(ds.attrs["crc32"]):
                    raise ValueError(f"checksum mismatch in {name}")
                arrays[name.replace("|", "/")] = arr
            out.append(arrays)
        return out[0], out[1], attrs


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


# ----- adapting a checkpoint to the model that resumes it ------------------------------------

def rearrange_bond_slots(arrays: dict, saved: tuple[int, int], model: Model) -> dict:
    """A checkpoint's per-slot arrays, written with strides `saved` (bond-major on CUDA,
    point-major on the CPU), in `model`'s layout."""
    m = model
    if saved == (m.slot_stride, m.point_stride):
        return arrays
    out = dict(arrays)
    for name in ("bond_alive", "plastic_stretch"):
        if name in out and out[name].size == m.max_bonds * m.n_points:
            grid = from_storage(out[name], m.max_bonds, m.n_points, bond_major=saved == (m.n_points, 1))
            out[name] = storage_order(grid, bond_major=m.slot_stride == m.n_points)
    return out


def adopt_broken_flags(arrays: dict, model: Model) -> dict:
    """A checkpoint written with a separate broken flag per bond slot, for a model that marks
    broken bonds in the plastic stretch instead."""
    if not (model.broken_in_stretch and "bond_alive" in arrays and "plastic_stretch" in arrays):
        return arrays
    out = dict(arrays)
    stretch = np.array(out.pop("plastic_stretch"), copy=True)
    stretch[np.asarray(out.pop("bond_alive")) == 0] = BROKEN_STRETCH
    out["plastic_stretch"] = stretch
    return out


def fold_counters(arrays: dict, plan: LaunchPlan) -> dict:
    """The broken-bond and damage counters of a checkpoint, one per band or range of the device
    that wrote it, as this plan's slots: the totals in the first."""
    out = dict(arrays)
    for name in ("broken_total", "damage_sum"):
        if name in out and np.asarray(out[name]).shape != (plan.partitions,):
            folded = np.zeros(plan.partitions, dtype=np.int64)
            folded[0] = np.asarray(out[name], dtype=np.int64).sum()
            out[name] = folded
    return out


def adopt_fixed_point(arrays: dict, model: Model, dt_s: float) -> dict:
    """A checkpoint written when the contact force and the damage sums were float64: the same
    values in this model's fixed point (kernels/fixed_point.py), counters as int64."""
    out = dict(arrays)
    if "cylinder_force" in out:
        force = np.asarray(out.pop("cylinder_force"), dtype=np.float64).reshape(-1)
        out["cylinder_push"] = np.rint(force * dt_s**2 / model.push_quantum_kg_m).astype(np.int64)
    if "damage_sum" in out and np.asarray(out["damage_sum"]).dtype.kind == "f":
        out["damage_sum"] = np.rint(np.asarray(out["damage_sum"]) * DAMAGE_ONE).astype(np.int64)
    if "broken_total" in out:
        out["broken_total"] = np.asarray(out["broken_total"], dtype=np.int64)
    return out


# State arrays whose names changed: old name -> current name.
RENAMED = {"body_center": "cylinder_center", "body_force": "cylinder_force"}


def fit_checkpoint(arrays: dict, attrs: dict, model: Model, plan: LaunchPlan, dt_s: float) -> dict:
    """A checkpoint's state arrays as `model` stores them under `plan` at time step `dt_s` [s],
    whichever device and version wrote them: current names, fixed-point sums, bond slots in this
    device's layout, broken flags where this model keeps them, the counters in this plan's slots."""
    arrays = adopt_fixed_point({RENAMED.get(k, k): v for k, v in arrays.items()}, model, dt_s)
    saved = (int(attrs.get("slot_stride", model.slot_stride)), int(attrs.get("point_stride", model.point_stride)))
    return fold_counters(adopt_broken_flags(rearrange_bond_slots(arrays, saved, model), model), plan)
