"""Neighbour search with a Warp hash grid into the padded bond-major bond list.

Bonds join points with |x_j - x_i| <= delta (tested in float64, so the list is exactly that
of a brute-force search). Each point's neighbours are sorted by index, which makes the layout
the same on every device and run.
"""

import warp as wp

from .slots import bond_major, check_slot_shape, new_slot_array


@wp.kernel(enable_backward=False)
def count_neighbors(
    grid: wp.uint64,
    points: wp.array(dtype=wp.vec3),
    exact: wp.array(dtype=wp.vec3d),
    query_radius: float,
    delta: wp.float64,
    counts: wp.array(dtype=wp.int32),
):
    i = wp.tid()
    query = wp.hash_grid_query(grid, points[i], query_radius)
    j = int(0)
    c = int(0)
    while wp.hash_grid_query_next(query, j):
        if j != i and wp.length(exact[j] - exact[i]) <= delta:
            c += 1
    counts[i] = c


@wp.kernel(enable_backward=False)
def fill_neighbors(
    grid: wp.uint64,
    points: wp.array(dtype=wp.vec3),
    exact: wp.array(dtype=wp.vec3d),
    query_radius: float,
    delta: wp.float64,
    partner: wp.array2d(dtype=wp.int32),
):
    i = wp.tid()
    query = wp.hash_grid_query(grid, points[i], query_radius)
    j = int(0)
    c = int(0)
    while wp.hash_grid_query_next(query, j):
        if j != i and wp.length(exact[j] - exact[i]) <= delta:
            # Insertion sort into the point's slots keeps them ordered by index.
            k = c
            while k > 0 and partner[k - 1, i] > j:
                partner[k, i] = partner[k - 1, i]
                k -= 1
            partner[k, i] = j
            c += 1


def slot_strides(n_points: int, max_bonds: int, device) -> tuple[int, int]:
    """(slot_stride, point_stride) of the memory order (kernels/slots.py): slot k of point i is
    entry k * slot_stride + i * point_stride of the array's memory, as a checkpoint stores it.

    On CUDA bond-major (k * n + i): neighbouring threads read neighbouring words. On the CPU,
    where one thread walks one point's bonds after another, point-major (i * max_bonds + k):
    each point's bonds are one contiguous run.
    """
    return (n_points, 1) if bond_major(device) else (1, max_bonds)


def build_bond_list(points64, delta, device):
    """(partner, count, max_bonds, (slot_stride, point_stride)) for points given as an (N, 3)
    float64 numpy array [m]; partner is (max_bonds, N) (kernels/slots.py), -1 past a point's count."""
    import numpy as np

    n = len(points64)
    exact = wp.array(points64, dtype=wp.vec3d, device=device)
    points = wp.array(points64.astype(np.float32), dtype=wp.vec3, device=device)
    grid = wp.HashGrid(128, 128, 128, device=device)
    query_radius = float(delta) * (1.0 + 1e-4)  # a superset: the exact test is in float64
    grid.build(points, query_radius)
    counts = wp.zeros(n, dtype=wp.int32, device=device)
    wp.launch(count_neighbors, dim=n, inputs=[grid.id, points, exact, query_radius, float(delta)],
              outputs=[counts], device=device)
    max_bonds = int(counts.numpy().max()) if n else 0
    check_slot_shape(n, max_bonds)
    strides = slot_strides(n, max_bonds, device)
    partner = new_slot_array(max_bonds, n, wp.int32, device, fill=-1)
    wp.launch(fill_neighbors, dim=n, inputs=[grid.id, points, exact, query_radius, float(delta)],
              outputs=[partner], device=device)
    return partner, counts, max_bonds, strides
