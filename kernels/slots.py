"""Per-bond-slot arrays: 2-D, [k, i] is slot k of point i, whatever the memory order.

Warp indexes an array with 32-bit integers per dimension but computes the byte offset in 64
bits, so a (max_bonds, n) array addresses far more than 2^31 slots where a flat one could not
(1e10 directed bonds need it). The memory order is in the strides: bond-major on CUDA (k * n + i:
neighbouring threads, neighbouring points, read neighbouring words) and point-major on the CPU
(i * max_bonds + k: one thread walks one point's bonds as one contiguous run). A kernel reads
`a[k, i]` in both. Checkpoints store the memory order flat (`storage_order`).
"""

from __future__ import annotations

import numpy as np
import warp as wp

# The row of a bond-major array is n entries, its byte stride an int32 in Warp's arrays.
MAX_ROW_BYTES = 2**31 - 1


def bond_major(device) -> bool:
    """CUDA keeps slots bond-major, the CPU point-major."""
    return wp.get_device(device).is_cuda


def check_slot_shape(n_points: int, max_bonds: int, itemsize: int = 8) -> None:
    """OverflowError where a (max_bonds, n) array of `itemsize`-byte entries has a row stride
    Warp's 32-bit strides cannot hold."""
    if max(n_points, max_bonds) * itemsize > MAX_ROW_BYTES:
        raise OverflowError(
            f"{n_points:,} points x {max_bonds} bonds: a per-slot row of {max(n_points, max_bonds) * itemsize:,} B "
            f"is above the 2^31-1 B of a Warp array stride; coarsen the lattice or reduce the horizon")


def new_slot_array(max_bonds: int, n_points: int, dtype, device, fill=0) -> wp.array:
    """A (max_bonds, n) array (at least 1 x 1) filled with `fill`, in the device's memory order."""
    rows, cols = max(max_bonds, 1), max(n_points, 1)
    if bond_major(device):
        return wp.full((rows, cols), fill, dtype=dtype, device=device)
    return wp.full((cols, rows), fill, dtype=dtype, device=device).transpose()


def clone_slots(a: wp.array) -> wp.array:
    """A copy of a per-slot array in the same memory order (wp.clone would make it contiguous)."""
    if a.is_transposed:
        return wp.clone(a.transpose()).transpose()
    return wp.clone(a)


def storage_order(grid: np.ndarray, bond_major: bool) -> np.ndarray:
    """(max_bonds, n) values flat in memory order: k * n + i bond-major, i * max_bonds + k else."""
    return np.ascontiguousarray(grid if bond_major else grid.T).ravel()


def from_storage(flat: np.ndarray, max_bonds: int, n_points: int, bond_major: bool) -> np.ndarray:
    """The inverse of storage_order: flat slots of a memory order as (max_bonds, n) (a view)."""
    rows, cols = max(max_bonds, 1), max(n_points, 1)
    flat = np.asarray(flat).ravel()[: rows * cols]
    return flat.reshape(rows, cols) if bond_major else flat.reshape(cols, rows).T
