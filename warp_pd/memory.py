"""How much memory a model needs, told before anything is allocated, against what the device
has: a body too large is refused with both numbers instead of failing inside an allocation."""

from __future__ import annotations

import os

import numpy as np
import warp as wp

from .config import Scenario
from .errors import WarpPdError
from .kernels.cell_buckets import default_buckets
from .launch_plan import CUDA_THREADS_WANTED
from .surface import bulk_offsets

# Bytes per point: x0, u, v (3 x 4 B each at fp32, 8 B at fp64), the lanes' accelerations
# (up to 16 lanes on CUDA), counters and the host copies of x0 (float64) and masks.
POINT_BYTES_FP32, POINT_BYTES_FP64 = 300, 500
SHARE_OF_FREE = 0.9  # leave the rest for Warp's own buffers and the host's other needs


def family_size(horizon_ratio: float) -> int:
    """Bonds of an interior lattice point (the bulk family the neighbour search finds)."""
    from .model import BOND_TOLERANCE  # (model imports this module)

    return len(bulk_offsets(horizon_ratio, BOND_TOLERANCE))


def estimate_bytes(config: Scenario, layout: str = "explicit") -> int:
    """Peak memory of the model and state [bytes]: per bond slot, in the explicit layout, the
    partner index (4 B) and its neighbour search's scratch (4 B); in the stencil layout nothing
    (its surface factors and stability estimate read the stencil's tables); the plastic stretch
    (4 or 8 B) where the material yields, a flag (1 B) where it breaks and does not yield, the
    surface factor where on; per point POINT_BYTES, and with short-range contact its list and
    search (contact_bytes)."""
    body, mat = config.body, config.material
    n = int(np.prod(body.shape))
    wide = config.numerics.precision == "float64"
    scalar = 8 if wide else 4
    corrected = body.surface_correction != "none"
    per_bond = (8 if layout == "explicit" else 0) + (scalar if mat.plastic else 0)
    per_bond += (1 if mat.damage and not mat.plastic else 0) + (scalar if corrected else 0)
    per_point = POINT_BYTES_FP64 if wide else POINT_BYTES_FP32
    return n * family_size(body.horizon_ratio) * per_bond + n * per_point + contact_bytes(config, n)


def contact_bytes(config: Scenario, n: int) -> int:
    """The short-range contact's arrays (kernels/short_range.py, kernels/cell_buckets.py) [bytes]:
    per point its candidates' partners and bond slots (2 x 4 B x capacity), their count, the
    positions at the build (float32 and the model's precision); the search's buckets,
    `default_buckets(n)`, each a count and `capacity` point indices."""
    if not config.contact.short_range:
        return 0
    capacity = config.contact.pair_capacity
    wide = config.numerics.precision == "float64"
    buckets = default_buckets(n)
    return n * (8 * capacity + 4 + 12 + (24 if wide else 12)) + buckets * (4 + 4 * capacity)


def auto_layouts(n_points: int, is_cuda: bool) -> list[str]:
    """The layouts 'auto' tries, the faster first. On CUDA a body of one thread a point
    (launch_plan.CUDA_THREADS_WANTED points or more) takes only the stencil, which needs 8 B
    less per bond: on the H100 its steps were 4-6% faster in float32 and 10-16% in float64 on
    the 1e6- and 1e7-point blocks, and within 1.5% of the explicit layout's on a 900,000-point
    ice sheet at rest, once both spared their zero numerators the division. Elsewhere the
    explicit layout first: 3% faster in the float32 ice case (24,300 points, 4 lanes), and on
    the CPU the two give the same bits, the explicit the faster (docs/performance.md)."""
    if is_cuda and n_points >= CUDA_THREADS_WANTED:
        return ["stencil"]
    return ["explicit", "stencil"]


def choose_layout(config: Scenario, device: str) -> str:
    """numerics.bond_layout, with 'auto' resolved (`auto_layouts`): the first of its layouts
    that fits the device; the stencil needs 8 B less per bond at its peak and keeps no partners
    while it steps. Refuses a model that fits in neither."""
    asked = config.numerics.bond_layout
    n = int(np.prod(config.body.shape))
    free = free_bytes(device)
    usable = None if free is None else SHARE_OF_FREE * free
    layouts = auto_layouts(n, _is_cuda(device)) if asked == "auto" else [asked]
    for layout in layouts:
        if usable is None or estimate_bytes(config, layout) <= usable:
            return layout
    need = estimate_bytes(config, layouts[-1])
    hint = "" if layouts[-1] == "stencil" else ", numerics.bond_layout = 'stencil' (8 B less per bond)"
    raise WarpPdError(f"{config.body.name}: {n:,} points with {family_size(config.body.horizon_ratio)} bonds each "
                      f"need about {need / 1e9:,.2f} GB; {device} has {free / 1e9:,.2f} GB free. Use a coarser "
                      f"spacing, a smaller horizon_ratio, float32{hint}, or a larger device")


def _is_cuda(device: str) -> bool:
    try:
        return wp.get_device(device).is_cuda
    except (RuntimeError, ValueError):
        return False


def free_bytes(device: str) -> int | None:
    """Free memory of the device [bytes]; None where it cannot be told. On the CPU the kernel's
    MemAvailable (Warp's own figure needs psutil and reads 0 without it)."""
    try:
        dev = wp.get_device(device)
    except (RuntimeError, ValueError):
        return None
    if dev.is_cpu:
        return _host_available_bytes()
    try:
        free = int(dev.free_memory)
    except (AttributeError, RuntimeError, ValueError):
        return None
    return free if free > 0 else None


def _host_available_bytes() -> int | None:
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None
