"""The stencil bond layout of a full box lattice: a point's partners as fixed offsets in the
lattice index, found from small tables shared by all points instead of a stored partner per
bond, and reference positions from the index instead of a gathered x0[j].

The slots are those of the explicit layout, in the same order: slot k of point i is its k-th
partner in ascending index. Offsets are sorted by their index offset lin(d), and a point near
a face keeps the offsets that stay inside the box, in that order: its "class" (per axis, how
far the point is from each face, clipped at the reach) picks the compacted row of offset
numbers. So per-bond state (plastic stretch, broken marks, surface factors) is laid out
identically in both layouts: a checkpoint of one resumes in the other as it is.

Positions come from per-axis tables of x0's own values (origin + (a + 1/2) dx, rounded to the
working precision), one table per index axis holding that coordinate in its physical
component and zeros elsewhere: x0_i is the sum of three entries, exactly x0[i], so a bond's
xi = x0_j - x0_i is the explicit kernel's to the last bit.

On CUDA the directed kernel instead takes each offset's reference vector d dx and length |d dx|
from a table of the stencil's own (`references`, computed in float64 and rounded once): no
positions gathered, no square root for r0. Those differ from x0_j - x0_i, a difference of two
rounded positions, by round-off (the table's are the nearer to the lattice's), which is what the
kernel's bound on the two layouts' agreement there allows. The same table holds each offset's
bond stiffness c(|xi|) V (the micromodulus at that length times the point volume, also from
float64), which the kernel would otherwise compute per bond, and |xi|^2, from which the kernel
takes a bond's squared length.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from .geometry import lattice_axes_order, lattice_bond_vectors
from .kernels.types import vec3_of
from .surface import bulk_offsets


@dataclass
class Stencil:
    """Tables of a box lattice's bond stencil (device arrays) and their host copies."""

    dims: tuple[int, int, int]  # points along the index axes, fastest first
    offsets_host: np.ndarray  # (S, 4) int32: index-axis offsets d0, d1, d2 and lin = d0 + n0 d1 + n0 n1 d2
    class_rows_host: np.ndarray  # (classes, S) int16: stencil number of compacted slot k; -1 past the count
    class_count_host: np.ndarray  # (classes,) int32: bonds of a point of this class
    point_class_host: np.ndarray  # (n,) int32
    offsets: wp.array  # vec4i per stencil offset
    class_rows: wp.array  # int16, classes * S
    # vec2i, classes * S: (stencil number, its lin) of compacted slot k, one 64-bit load on CUDA;
    # (-1, 0) past the count
    class_slots: wp.array
    class_step: wp.array  # int32 per axis coordinate (n0 + n1 + n2): its class times the axis's class stride
    class_first_upper: wp.array  # int32 per class: its first slot with lin > 0 (a partner of higher index)
    slot_of: wp.array  # int16, classes * S: compacted slot of stencil number s in the class, -1 if absent
    opposite: wp.array  # int32 per stencil number: that of -d
    coords: wp.array  # vec3 per axis coordinate (n0 + n1 + n2): x0's component along that axis [m]
    # vec4, two per stencil number k: [2k] its reference vector d dx [m] and length [m], [2k + 1]
    # its bond stiffness c(|d dx|) V [N/m^3] and squared length [m^2], then 0, 0 (16-byte entries,
    # for one 128-bit load on CUDA)
    references: wp.array

    @property
    def size(self) -> int:
        """Offsets in the stencil (S): the slots of an interior point."""
        return len(self.offsets_host)

    @property
    def inputs(self) -> list:
        """The tables in the order the bond kernels take them."""
        n0, n1, n2 = self.dims
        return [wp.vec3i(n0, n1, n2), self.size, self.offsets, self.class_rows, self.class_step, self.coords]

    @property
    def pair_inputs(self) -> list:
        """The further tables the pair kernel takes: where a bond's other end keeps it."""
        return [self.class_first_upper, self.slot_of, self.opposite]

    @property
    def device_arrays(self) -> list:
        """Every table on the device, for what the stencil holds in memory."""
        return [v for v in vars(self).values() if isinstance(v, wp.array)]


def _axis_classes(n: int, reach: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(class per coordinate, lowest and highest offset of each class): a coordinate's valid
    offsets are [-min(a, reach), min(n - 1 - a, reach)], and coordinates alike in that share a class."""
    a = np.arange(n)
    lo, hi = np.minimum(a, reach), np.minimum(n - 1 - a, reach)
    keys, cls = np.unique(lo * (reach + 1) + hi, return_inverse=True)
    return cls.astype(np.int64), keys // (reach + 1), keys % (reach + 1)


def build_stencil(shape, origin_m, dx_m: float, horizon_ratio: float, tolerance: float, scalar, device,
                  stiffness) -> Stencil:
    """The stencil of a cell-centred box lattice (warp_pd.geometry.lattice_points) whose bonds
    join points within horizon_ratio (1 + tolerance) spacings: the bulk family
    (warp_pd.surface.bulk_offsets) less the offsets no point of so thin a box can have.
    `stiffness(r0)`: the bond stiffness c V [N/m^3] at reference lengths r0 [m] (float64 arrays),
    as warp_pd.model.bond_stiffness gives it."""
    order = lattice_axes_order(shape)
    dims = tuple(int(shape[a]) for a in order)
    d = np.rint(bulk_offsets(horizon_ratio, tolerance)).astype(np.int64).reshape(-1, 3)
    d = d[(np.abs(d) < np.asarray(dims)).all(axis=1)]
    reach = [int(np.abs(d[:, p]).max(initial=0)) for p in range(3)]
    n0, n1, _ = dims
    lin = d[:, 0] + n0 * d[:, 1] + n0 * n1 * d[:, 2]
    by_lin = np.lexsort((d[:, 0], d[:, 1], d[:, 2], lin))  # ties cannot both be valid at one point
    d, lin = d[by_lin], lin[by_lin]
    offsets = np.column_stack([d, lin]).astype(np.int32)
    opposite = np.array([np.flatnonzero((d == -row).all(axis=1))[0] for row in d], dtype=np.int32)

    per_axis = [_axis_classes(n, r) for n, r in zip(dims, reach)]
    counts = [len(lo) for _, lo, _ in per_axis]
    strides = [1, counts[0], counts[0] * counts[1]]
    classes = int(np.prod(counts))
    S = len(d)
    rows = np.full((classes, S), -1, dtype=np.int16)
    slot_of = np.full((classes, S), -1, dtype=np.int16)
    class_count = np.zeros(classes, dtype=np.int32)
    first_upper = np.zeros(classes, dtype=np.int32)
    grid = np.array(np.meshgrid(*[np.arange(c) for c in counts], indexing="ij")).reshape(3, -1).T
    for c0, c1, c2 in grid:
        ok = np.ones(S, dtype=bool)
        for p, cp in enumerate((c0, c1, c2)):
            _, lo, hi = per_axis[p]
            ok &= (d[:, p] >= -lo[cp]) & (d[:, p] <= hi[cp])
        cls = c0 * strides[0] + c1 * strides[1] + c2 * strides[2]
        mine = np.flatnonzero(ok)
        rows[cls, : len(mine)] = mine
        slot_of[cls, mine] = np.arange(len(mine))
        class_count[cls] = len(mine)
        first_upper[cls] = int((lin[mine] < 0).sum())

    step = np.concatenate([cls * s for (cls, _, _), s in zip(per_axis, strides)]).astype(np.int32)
    cell = np.indices(dims)  # point i = a + n0 (b + n1 c): index axis 0 fastest, as ravel(order="F")
    point_class = sum(per_axis[p][0][cell[p].ravel(order="F")] * strides[p] for p in range(3))
    coords = np.zeros((sum(dims), 3))
    start = 0
    for p, axis in enumerate(order):
        # the same float64 expression as lattice_points, so the rounded values are x0's own
        coords[start:start + dims[p], axis] = np.asarray(origin_m)[axis] + (np.arange(dims[p]) + 0.5) * dx_m
        start += dims[p]
    np_scalar = wp.dtype_to_numpy(scalar)
    steps = np.zeros((S, 3), dtype=np.int64)
    steps[:, list(order)] = d  # index axis p is physical axis order[p]
    vectors = lattice_bond_vectors(steps, dx_m)
    references = np.zeros((2 * S, 4))
    references[0::2] = vectors
    references[1::2, 0] = stiffness(vectors[:, 3])
    references[1::2, 1] = vectors[:, 3] ** 2

    slots = np.zeros((classes, S, 2), dtype=np.int32)
    slots[..., 0] = rows
    slots[..., 1] = np.where(rows >= 0, lin[np.maximum(rows, 0)], 0)

    def arr(a, dtype):
        return wp.array(a, dtype=dtype, device=device)

    return Stencil(
        dims=dims, offsets_host=offsets, class_rows_host=rows, class_count_host=class_count,
        point_class_host=point_class.astype(np.int32),
        offsets=arr(offsets, wp.vec4i), class_rows=arr(rows.ravel(), wp.int16),
        class_slots=arr(slots.reshape(-1, 2), wp.vec2i), class_step=arr(step, wp.int32),
        class_first_upper=arr(first_upper, wp.int32), slot_of=arr(slot_of.ravel(), wp.int16),
        opposite=arr(opposite, wp.int32), coords=arr(coords.astype(np_scalar), vec3_of(scalar)),
        references=arr(references.astype(np_scalar), wp.types.vector(4, scalar)))

