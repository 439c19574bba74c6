"""Per-slot arrays (kernels/slots.py): [k, i] for slot k of point i in either memory order, and
addressable past 2^31 entries, where a flat array's 32-bit index would wrap."""

import numpy as np
import warp as wp

from warp_pd.kernels.slots import bond_major, from_storage, new_slot_array, storage_order


@wp.kernel
def mark_last_slots(a: wp.array2d(dtype=wp.uint8), first_point: wp.int32):
    i = first_point + wp.tid()
    k = a.shape[0] - 1
    a[k, i] = wp.uint8(k % 251 + 1)
    a[k - 1, i] = wp.uint8(7)


def test_memory_order_by_device_and_round_trip(device):
    a = new_slot_array(3, 5, wp.int32, device, fill=-1)
    assert a.shape == (3, 5) and a.is_transposed != bond_major(device)
    grid = np.arange(15, dtype=np.int32).reshape(3, 5)  # [k, i] = 5 k + i
    a.assign(grid)
    flat = storage_order(a.numpy(), bond_major(device))
    # memory order: k * n + i bond-major (CUDA), i * max_bonds + k point-major (CPU)
    expected = grid.ravel() if bond_major(device) else grid.T.ravel()
    assert np.array_equal(flat, expected)
    assert np.array_equal(from_storage(flat, 3, 5, bond_major(device)), grid)


def test_slots_past_2_to_the_31_are_addressed(device):
    """128 slots x (2^24 + 2) points = 2,147,483,904 entries > 2^31 - 1 (2.1 GB of uint8): the
    last points' last slots sit past the 32-bit range in either memory order; a kernel writes
    them by [k, i] and the host finds the values at their 64-bit offsets and nothing anywhere
    else (a 32-bit offset would have wrapped to another entry or out of the array)."""
    max_bonds, n = 128, 2**24 + 2
    assert max_bonds * n > 2**31 - 1
    a = new_slot_array(max_bonds, n, wp.uint8, device, fill=0)
    wp.launch(mark_last_slots, dim=2, inputs=[a, n - 2], device=device)
    host = a.numpy()  # (max_bonds, n): a view on the CPU, a copy from CUDA
    assert host[127, n - 1] == 127 % 251 + 1 and host[126, n - 2] == 7
    offset = (127 * n + n - 1) if bond_major(device) else ((n - 1) * max_bonds + 127)
    assert offset > 2**31 - 1
    flat = storage_order(host, bond_major(device))
    assert flat[offset] == 127 % 251 + 1
    assert int(flat.sum(dtype=np.int64)) == 2 * (127 % 251 + 1) + 2 * 7  # the four entries, nothing else
    del a, host, flat
