"""The packet layout of the CPU's SIMD bond forces (kernels/packets.py), built on the host from
the model's bond list: which bodies it takes, its tables, its chunks."""

from __future__ import annotations

import itertools

import numpy as np
import warp as wp

from .errors import ConfigError
from .geometry import lattice_bond_vectors
from .kernels.packets import LANES, PacketPlan, packet_types
from .launch_plan import BANDS_PER_PHASE_STEP, MAX_BANDS, reverse_slots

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


def packet_axes(dims) -> tuple[int, int, int]:
    """The axis the packets run along, then the rows' two axes (fewer points first, so that a
    bond's partner row is as few packets away as the box allows). Packets run along the axis
    that fills the most lanes (fewest packets): a 90 x 90 x 3 sheet's packets run along one
    of its 90-point sides, not through its 3 points (3 lanes of 8 live)."""
    points = int(np.prod(dims))

    def packets_along(a):
        return -(-int(dims[a]) // LANES) * (points // int(dims[a]))

    along = min(range(3), key=lambda a: (packets_along(a), a))
    rest = sorted((a for a in range(3) if a != along), key=lambda a: (int(dims[a]), a))
    return (along, *rest)


def refusal(model, cells: np.ndarray | None) -> str | None:
    """Why the packet kernel cannot evaluate `model` (whose lattice_cells are `cells`), or None:
    it carries the MP + damage law with broken bonds marked in the stretch, on a body that
    fills a lattice box."""
    if not model.broken_in_stretch:
        return "'packets' needs a material that both yields and breaks (the micro-plastic law with damage)"
    if model.broken_bonds_push or model.bond_factor is not None:
        return "'packets' does not carry material.broken_bond_compression = 'capped' or the surface correction"
    if model.n_bonds == 0 or cells is None:
        return "'packets' needs a body with bonds that fills a lattice box in index order"
    return None


def plan_chunks(packets: int, reach: int, threads: int, device) -> tuple[int, int, list[wp.array]]:
    """(chunk size, chunks, a launch per thread) for `packets` real packets whose writes reach
    `reach` packets past their own. Chunk c adds its partners' halves into buffer c % 2; with
    chunks of at least `reach` packets, chunks c and c + 2 write disjoint entries of one buffer,
    so every chunk runs at once, each buffer entry summed by one chunk in packet order: the same
    bits on any number of threads. The chunks come in multiples of BANDS_PER_PHASE_STEP where
    the body allows (2 or 4 threads share them evenly; the layout may not depend on threads)."""
    chunks = min(packets // max(reach, 1), MAX_BANDS)
    if chunks >= BANDS_PER_PHASE_STEP:
        chunks -= chunks % BANDS_PER_PHASE_STEP
    chunks = max(chunks, 1)
    size = -(-packets // chunks)
    chunks = -(-packets // size)
    use = max(1, min(threads, chunks))
    # Thread t takes chunks t, t + use, ... in order (every one holds a packet): strips across
    # the whole body, so that where the work is (broken bonds cost less than intact ones) it is shared.
    by_chunk = np.arange(chunks * size, dtype=np.int32).reshape(chunks, size)
    launches = []
    for t in range(use):
        order = by_chunk[t::use].ravel()
        launches.append(wp.array(order[order < packets], dtype=wp.int32, device=device))
    return size, chunks, launches


def plan_packets(model, threads: int, required: bool = True) -> PacketPlan | None:
    """Tables and chunks of `model` (a CPU warp_pd.model.Model on a full lattice box). Where the
    packets cannot carry it: ConfigError if `required`, else None ('auto' takes pairs)."""
    cells = lattice_cells(model.x0_host, model.dx_m) if model.broken_in_stretch else None
    why = refusal(model, cells)
    if why is not None:
        if required:
            raise ConfigError(FIELD, why + "; use 'pairs'")
        return None
    n = model.n_points
    dims = cells.max(axis=0) + 1  # index order: i = c0 + n0 (c1 + n1 c2)
    axes = packet_axes(dims)
    rows_packets = -(-int(dims[axes[0]]) // LANES)  # packets per row, the row padded to whole packets
    c = cells[:, axes]  # along the packets first, then the rows' two axes
    n_row = int(dims[axes[1]])
    position = (c[:, 1] + n_row * c[:, 2]) * rows_packets * LANES + c[:, 0]  # lane in the packets' order
    partner = np.ascontiguousarray(model.bond_partner.numpy().T)  # (n, max_bonds)
    counts = model.bond_count.numpy()
    i, k = np.nonzero(np.arange(partner.shape[1])[None, :] < counts[:, None])
    j = partner[i, k].astype(np.int64)
    kr = reverse_slots(partner, counts)[i, k]
    # Each bond from its end earlier in the packets' order: a packet writes only into itself and
    # later packets, which the chunks rely on.
    upper = position[j] > position[i]
    i, k, j, kr = i[upper], k[upper], j[upper], kr[upper]
    d = c[j] - c[i]
    reach_x = int(np.abs(d[:, 0]).max(initial=0))
    # Offsets by their lattice step (not by j - i alone, which two steps can share on a thin box),
    # sorted by the step along the packets; the index is linear in the lattice (lattice_cells), so
    # a step is one j - i.
    offsets, first_of, which = np.unique(d, axis=0, return_index=True, return_inverse=True)
    which = which.ravel()
    linear = (j - i)[first_of]
    delta = (offsets[:, 1] + n_row * offsets[:, 2]) * rows_packets
    halo = int(delta.max(initial=0)) + 2
    real = rows_packets * int(dims[axes[1]] * dims[axes[2]])
    total = real + 2 * halo
    packet = halo + position // LANES
    lane = position % LANES
    own = np.full((len(offsets), total, LANES), -1, np.int32)
    rev = np.full_like(own, -1)
    own[which, packet[i], lane[i]] = k * model.slot_stride + i * model.point_stride
    rev[which, packet[i], lane[i]] = kr * model.slot_stride + j * model.point_stride
    ids = np.full((total, LANES), -1, np.int32)
    ids[packet, lane] = np.arange(n)
    group = np.searchsorted(offsets[:, 0], np.arange(-reach_x, reach_x + 2)).astype(np.int32)

    scalar = model.scalar
    vecn, veci = packet_types(scalar)
    # each offset's x0_j - x0_i as its lattice vector, its length and the length's inverse
    vectors = lattice_bond_vectors(np.rint((model.x0_host[j[first_of]] - model.x0_host[i[first_of]]) / model.dx_m),
                                   model.dx_m)
    reference = np.column_stack([vectors, 1.0 / vectors[:, 3]]).astype(wp.dtype_to_numpy(scalar))

    def arr(a, dtype):
        return wp.array(a, dtype=dtype, device=model.device)

    # a packet p writes partner halves into packets p .. p + max(delta) + 1 (the spill of dx > 0)
    chunk_size, n_chunks, launches = plan_chunks(real, int(delta.max(initial=0)) + 1, threads, model.device)
    return PacketPlan(reach_x=reach_x, halo=halo, group=arr(group, wp.int32),
                      delta=arr(delta.astype(np.int32), wp.int32), linear=arr(linear.astype(np.int32), wp.int32),
                      own=arr(own, veci), rev=arr(rev, veci), point_id=arr(ids, veci),
                      point_lane=arr((packet * LANES + lane).astype(np.int32), wp.int32),
                      reference=wp.array(reference, dtype=scalar, device=model.device),
                      u=wp.zeros((3, total), dtype=vecn, device=model.device),
                      acc_own=wp.zeros((3, total), dtype=vecn, device=model.device),
                      acc_partner=wp.zeros((6, total), dtype=vecn, device=model.device),
                      broken_partner=wp.zeros((2, n), dtype=wp.int32, device=model.device),
                      chunk_size=chunk_size, n_chunks=n_chunks, launches=launches)
