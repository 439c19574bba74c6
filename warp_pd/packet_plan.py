"""The packet layout of the CPU's SIMD bond forces (kernels/packets.py), built on the host from
the model's bond list: which bodies it takes, its tables, its bands."""

from __future__ import annotations

import itertools

import numpy as np
import warp as wp

from .errors import ConfigError
from .kernels.packets import LANES, PacketPlan, packet_types
from .launch_plan import plan_pairs, reverse_slots

FIELD = "numerics.bond_evaluation"


def lattice_cells(x0: np.ndarray, dx_m: float) -> np.ndarray | None:
    """(n, 3) lattice coordinates of the points, the axis that runs fastest in the point index
    first, if they fill a box in index order i = a + n0 (b + n1 c); else None."""
    cells = np.rint((x0 - x0.min(axis=0)) / dx_m).astype(np.int64)
    n = x0.shape[0]
    for order in itertools.permutations(range(3)):
        c = cells[:, order]
        dims = c.max(axis=0) + 1
        if int(np.prod(dims)) == n and np.array_equal(c[:, 0] + dims[0] * (c[:, 1] + dims[1] * c[:, 2]), np.arange(n)):
            return c
    return None


def check_law(model) -> None:
    """The packet kernel carries the MP + damage law with broken bonds marked in the stretch."""
    if not model.broken_in_stretch:
        raise ConfigError(FIELD, "'packets' needs a material that both yields and breaks (the micro-plastic law with "
                                 "damage); use 'pairs' for this one")
    if model.broken_bonds_push or model.bond_factor is not None:
        raise ConfigError(FIELD, "'packets' does not carry material.broken_bond_compression = 'capped' or the "
                                 "surface correction; use 'pairs'")


def plan_packets(model, threads: int) -> PacketPlan:
    """Tables and bands of `model` (a CPU warp_pd.model.Model on a full lattice box)."""
    check_law(model)
    n = model.n_points
    cells = lattice_cells(model.x0_host, model.dx_m)
    if cells is None:
        raise ConfigError(FIELD, "'packets' needs a body that fills a lattice box in index order; use 'pairs'")
    dims = cells.max(axis=0) + 1
    rows_packets = -(-int(dims[0]) // LANES)  # packets per row of x, the row padded to whole packets
    partner = np.ascontiguousarray(model.bond_partner.numpy().T)  # (n, max_bonds)
    counts = model.bond_count.numpy()
    i, k = np.nonzero(np.arange(partner.shape[1])[None, :] < counts[:, None])
    j = partner[i, k].astype(np.int64)
    kr = reverse_slots(partner, counts)[i, k]
    upper = j > i
    i, k, j, kr = i[upper], k[upper], j[upper], kr[upper]
    d = cells[j] - cells[i]
    reach_x = int(np.abs(d[:, 0]).max(initial=0))
    linear = j - i
    offsets, which = np.unique(np.stack([d[:, 0], linear], axis=1), axis=0, return_inverse=True)  # by dx, then j - i
    which = which.ravel()
    first_of = np.unique(which, return_index=True)[1]
    dyz = d[first_of][:, 1:]
    delta = (dyz[:, 0] + dims[1] * dyz[:, 1]) * rows_packets
    halo = int(delta.max(initial=0)) + 2
    real = rows_packets * int(dims[1] * dims[2])
    total = real + 2 * halo
    packet = halo + (cells[:, 1] + dims[1] * cells[:, 2]) * rows_packets + cells[:, 0] // LANES
    lane = cells[:, 0] % LANES
    own = np.full((len(offsets), total, LANES), -1, np.int32)
    rev = np.full_like(own, -1)
    own[which, packet[i], lane[i]] = k * model.slot_stride + i * model.point_stride
    rev[which, packet[i], lane[i]] = kr * model.slot_stride + j * model.point_stride
    ids = np.full((total, LANES), -1, np.int32)
    ids[packet, lane] = np.arange(n)
    group = np.searchsorted(offsets[:, 0], np.arange(-reach_x, reach_x + 2)).astype(np.int32)

    scalar = model.scalar
    vecn, veci = packet_types(scalar)
    x0 = np.zeros((3, total, LANES), np.float32 if scalar is wp.float32 else np.float64)
    x0[:, packet, lane] = model.x0.numpy().T

    def arr(a, dtype):
        return wp.array(a, dtype=dtype, device=model.device)

    bands = plan_pairs(None, np.zeros(real, np.int32), threads, model.device, int(delta.max(initial=0)) + 1)
    return PacketPlan(reach_x=reach_x, halo=halo, n_packets=real, group=arr(group, wp.int32),
                      delta=arr(delta.astype(np.int32), wp.int32), linear=arr(offsets[:, 1].astype(np.int32), wp.int32),
                      own=arr(own, veci), rev=arr(rev, veci), point_id=arr(ids, veci),
                      point_lane=arr((packet * LANES + lane).astype(np.int32), wp.int32), x0=arr(x0, vecn),
                      u=wp.zeros((3, total), dtype=vecn, device=model.device),
                      acc_own=wp.zeros((3, total), dtype=vecn, device=model.device),
                      acc_partner=wp.zeros((3, total), dtype=vecn, device=model.device),
                      band_size=bands.band_size, n_bands=bands.n_bands, phases=bands.phases)
