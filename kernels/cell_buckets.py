"""Points binned by cell for the contact list's neighbour search, built from kernels alone.

Cells are cubes of edge `cell_m` (the list radius), so every point within that radius of a
point lies in its cell or one of the 26 around it. A cell's integer coordinates are hashed
into one of `buckets` (a power of two) buckets of `capacity` entries; a point takes an entry of
its bucket with an integer atomic. A query reads the 27 cells' buckets and keeps only the
points whose own cell is the one asked for, so hash collisions cost time, never correctness.

Why not wp.HashGrid: with its build (a radix sort whose scratch memory comes from Warp's
allocator during the capture, memsets, device copies) inside the conditional node of the
list's rebuild, taken only when the skin asks for it, the step's CUDA graph failed to
instantiate on the H100 ('invalid argument'). These buckets are two plain kernels, with no
allocation, memset or copy, so the rebuild holds nothing but kernels.

The order within a bucket depends on the atomics' order; the contact list sorts each
point's candidates (kernels/short_range.py), so nothing downstream depends on it. A bucket
that overflows keeps its first `capacity` points and records how many came (`most`): the
run stops with an error rather than lose candidates (warp_pd/outputs.py: PairCapacityCheck).
"""

from dataclasses import dataclass

import warp as wp

# Far beyond any body (2^30 cells of the list radius): a point flung out of the scene keeps a
# defined cell instead of overflowing the int32 conversion.
CELL_LIMIT = 1.0e9


@dataclass
class CellBuckets:
    """Device arrays of the binned points."""

    cell_m: float  # cell edge [m]
    buckets: int  # bucket count, a power of two
    capacity: int  # entries per bucket
    count: wp.array  # int32 per bucket: points that came at the last build (may exceed capacity)
    points: wp.array  # int32 (buckets * capacity): point indices, bucket-major
    most: wp.array  # int32[1]: the most points any bucket had to take at a build

    @property
    def inv_cell(self) -> float:
        """1 / cell edge [1/m]: one value for binning and for querying, so both see the same cells."""
        return 1.0 / self.cell_m

    @property
    def mask(self) -> wp.uint32:
        return wp.uint32(self.buckets - 1)


def default_buckets(n_points: int) -> int:
    """The first power of two >= n_points, at least 64 (a body's occupied cells are far fewer
    than its points, so few cells share a bucket)."""
    return max(64, 1 << max(n_points - 1, 0).bit_length())


def new_cell_buckets(n_points: int, cell_m: float, capacity: int, device, buckets: int = 0) -> CellBuckets:
    """Buckets for n_points, `default_buckets` of them unless a power of two is given."""
    if buckets <= 0:
        buckets = default_buckets(n_points)
    elif buckets & (buckets - 1):
        raise ValueError(f"the bucket count must be a power of two, not {buckets}")
    if buckets * capacity > 2**31 - 1:
        raise OverflowError(f"short-range contact: {buckets:,} cell buckets x {capacity} entries is above the "
                            "2^31-1 entries they address; lower contact.pair_capacity or coarsen the lattice")
    return CellBuckets(cell_m=cell_m, buckets=buckets, capacity=capacity,
                       count=wp.zeros(buckets, dtype=wp.int32, device=device),
                       points=wp.zeros(buckets * capacity, dtype=wp.int32, device=device),
                       most=wp.zeros(1, dtype=wp.int32, device=device))


@wp.func
def cell_of(p: wp.vec3, inv_cell: float):
    """The integer cell holding p."""
    c = p * inv_cell
    lim = float(CELL_LIMIT)
    return wp.vec3i(int(wp.floor(wp.clamp(c[0], -lim, lim))), int(wp.floor(wp.clamp(c[1], -lim, lim))),
                    int(wp.floor(wp.clamp(c[2], -lim, lim))))


@wp.func
def bucket_of(cell: wp.vec3i, mask: wp.uint32):
    """A cell's bucket: the three coordinates mixed by large odd multipliers (Teschner et al. 2003)."""
    h = (wp.uint32(cell[0]) * wp.uint32(73856093)) ^ (wp.uint32(cell[1]) * wp.uint32(19349663)) ^ (
        wp.uint32(cell[2]) * wp.uint32(83492791))
    return wp.int32(h & mask)


@wp.kernel(enable_backward=False)
def clear_buckets(count: wp.array(dtype=wp.int32)):
    count[wp.tid()] = 0


@wp.kernel(enable_backward=False)
def fill_buckets(positions: wp.array(dtype=wp.vec3), inv_cell: float, mask: wp.uint32, capacity: wp.int32,
                 count: wp.array(dtype=wp.int32), points: wp.array(dtype=wp.int32), most: wp.array(dtype=wp.int32)):
    i = wp.tid()
    b = bucket_of(cell_of(positions[i], inv_cell), mask)
    k = wp.atomic_add(count, b, 1)
    if k < capacity:
        points[b * capacity + k] = i
    else:
        wp.atomic_max(most, 0, k + 1)


def build_cell_buckets(grid: CellBuckets, positions: wp.array) -> None:
    """Bin `positions` (vec3, float32) afresh."""
    device = positions.device
    wp.launch(clear_buckets, dim=grid.buckets, inputs=[grid.count], device=device)
    wp.launch(fill_buckets, dim=positions.shape[0],
              inputs=[positions, grid.inv_cell, grid.mask, grid.capacity],
              outputs=[grid.count, grid.points, grid.most], device=device)
