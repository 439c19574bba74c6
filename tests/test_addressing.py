"""The bond loops' own addressing (kernels/addressing.py) reaches the element Warp's a[b, i] and
a[i] reach, in either memory order of the per-slot arrays, in both precisions and past 2^31 bytes."""

import numpy as np
import warp as wp

import pytest

from warp_pd.kernels.addressing import load_offset_record, point_load, point_slot_funcs, slot_load, slot_store, vec6f
from warp_pd.kernels.slots import bond_major, new_slot_array, storage_order

load_f32, store_f32 = slot_load(wp.float32), slot_store(wp.float32)
load_u8, store_u8 = slot_load(wp.uint8), slot_store(wp.uint8)
load_vec3, load_i16 = point_load(wp.vec3), point_load(wp.int16)


@wp.kernel
def read_both_ways(a: wp.array2d(dtype=wp.float32), v: wp.array(dtype=wp.vec3), r: wp.array(dtype=wp.int16),
                   ours: wp.array2d(dtype=wp.float32), warps: wp.array2d(dtype=wp.float32),
                   moved: wp.array2d(dtype=wp.float32)):
    b, i = wp.tid()
    x = load_vec3(v, i)
    ours[b, i] = load_f32(a, b, i) + x[0] * 1000.0 + float(load_i16(r, i)) * 1e6
    warps[b, i] = a[b, i] + v[i][0] * 1000.0 + float(r[i]) * 1e6
    store_f32(moved, b, i, a[b, i])


def slot_array(values: np.ndarray, bond_major: bool, device, dtype=wp.float32) -> wp.array:
    """values (slots, n) in one memory order: k * n + i, or i * slots + k (a transposed view)."""
    if bond_major:
        return wp.array(values, dtype=dtype, device=device)
    return wp.array(np.ascontiguousarray(values.T), dtype=dtype, device=device).transpose()


def test_the_same_elements_as_warps_indexing_in_both_memory_orders(device):
    rng = np.random.default_rng(3)
    slots, n = 7, 13
    values = rng.standard_normal((slots, n)).astype(np.float32)
    v = wp.array(rng.standard_normal((n, 3)).astype(np.float32), dtype=wp.vec3, device=device)
    r = wp.array(rng.integers(-50, 50, n).astype(np.int16), dtype=wp.int16, device=device)
    for major in (True, False):
        a = slot_array(values, major, device)
        moved = slot_array(np.zeros_like(values), major, device)
        ours = wp.zeros((slots, n), dtype=wp.float32, device=device)
        warps = wp.zeros_like(ours)
        wp.launch(read_both_ways, dim=(slots, n), inputs=[a, v, r, ours, warps, moved], device=device)
        assert np.array_equal(ours.numpy(), warps.numpy())
        assert np.array_equal(moved.numpy(), values)  # stored where a[b, i] reads


@wp.kernel
def far_slots(a: wp.array2d(dtype=wp.uint8), first_point: wp.int32, seen: wp.array(dtype=wp.uint8)):
    i = first_point + wp.tid()
    k = a.shape[0] - 1
    store_u8(a, k, i, wp.uint8(i - first_point + 5))
    seen[wp.tid()] = load_u8(a, k, i)


def _last_slots_written_past_2_to_the_31_bytes(kernel, dtype, n, device):
    """Launch `kernel` on the last two points' last slot of a (128, n) per-slot array of `dtype`
    (it stores 5 and 6 there and reads them back) and check where they landed: past byte 2^31 in
    either memory order, where a signed 32-bit offset would wrap (beyond 2^32, which would take
    an array of over 4 GB, the products are 64-bit by construction: kernels/addressing.py)."""
    max_bonds = 128
    a = new_slot_array(max_bonds, n, dtype, device, fill=0)
    seen = wp.zeros(2, dtype=dtype, device=device)
    wp.launch(kernel, dim=2, inputs=[a, n - 2, seen], device=device)
    assert seen.numpy().tolist() == [5, 6]
    flat = storage_order(a.numpy(), bond_major(device))
    last = (127 * n + n - 1) if bond_major(device) else ((n - 1) * max_bonds + 127)
    assert last * flat.itemsize > 2**31 - 1 and flat[last] == 6
    assert flat.sum(dtype=np.float64) == 5 + 6  # the two entries, nothing written elsewhere
    del a, flat


def test_slots_past_2_to_the_31_bytes(device):
    """128 slots x (2^24 + 2) points of uint8, through slot_load and slot_store."""
    _last_slots_written_past_2_to_the_31_bytes(far_slots, wp.uint8, 2**24 + 2, device)


def point_slot_kernel(dtype):
    slots_of, load_at, store_at = point_slot_funcs(dtype)

    @wp.kernel(module="unique")
    def through_the_point(a: wp.array2d(dtype=dtype), ours: wp.array2d(dtype=dtype), moved: wp.array2d(dtype=dtype)):
        b, i = wp.tid()
        ours[b, i] = load_at(a, slots_of(a, i), b)
        store_at(moved, slots_of(moved, i), b, a[b, i] * dtype(2.0))

    return through_the_point


@pytest.mark.parametrize("precision", ["float32", "float64", "int32"])
def test_a_points_slots_from_its_first_slots_address(device, precision):
    """load_at / store_at from slots_of(a, i) reach a[b, i] (global loads and stores on CUDA)."""
    dtype, np_type = {"float32": (wp.float32, np.float32), "float64": (wp.float64, np.float64),
                      "int32": (wp.int32, np.int32)}[precision]
    values = (np.random.default_rng(4).standard_normal((9, 11)) * 1000).astype(np_type)
    for major in (True, False):
        a = slot_array(values, major, device, dtype)
        moved = slot_array(np.zeros_like(values), major, device, dtype)
        ours = wp.zeros((9, 11), dtype=dtype, device=device)
        wp.launch(point_slot_kernel(dtype), dim=(9, 11), inputs=[a, ours, moved], device=device)
        assert np.array_equal(ours.numpy(), values)
        assert np.array_equal(moved.numpy(), values * 2)  # x 2 is exact


@wp.kernel
def read_records(a: wp.array(dtype=wp.vec4f), out: wp.array(dtype=vec6f)):
    i = wp.tid()
    out[i] = load_offset_record(a, i)


def test_an_offsets_record_is_its_two_entries(device):
    """Record i: entry 2i whole and the first two words of entry 2i + 1 (the stencil's table)."""
    values = np.random.default_rng(5).standard_normal((2 * 37, 4)).astype(np.float32)
    a = wp.array(values, dtype=wp.vec4f, device=device)
    out = wp.zeros(37, dtype=vec6f, device=device)
    wp.launch(read_records, dim=37, inputs=[a, out], device=device)
    assert np.array_equal(out.numpy(), np.column_stack([values[0::2], values[1::2, :2]]))


slots_of32, load_at32, store_at32 = point_slot_funcs(wp.float32)


@wp.kernel
def far_stretch(a: wp.array2d(dtype=wp.float32), first_point: wp.int32, seen: wp.array(dtype=wp.float32)):
    i = first_point + wp.tid()
    at = slots_of32(a, i)
    store_at32(a, at, a.shape[0] - 1, wp.float32(i - first_point + 5))
    seen[wp.tid()] = load_at32(a, at, a.shape[0] - 1)


def test_a_points_slots_past_2_to_the_31_bytes(device):
    """128 slots x (2^22 + 2) points of float32, through a point's slot row."""
    _last_slots_written_past_2_to_the_31_bytes(far_stretch, wp.float32, 2**22 + 2, device)
