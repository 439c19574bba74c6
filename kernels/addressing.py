"""Array elements addressed without Warp's index arithmetic, for the bond kernels' inner loop.

Warp's `a[b, i]` wraps negative indices (i < 0 counts from the end) and multiplies each index
by its stride in 64 bits: three integer instructions a dimension for the wrap and a 64 x 64-bit
product, per load. The bond loops index only from 0 up, so these take the address as
data + b * stride0 + i * stride1 with unsigned 32 x 32 -> 64-bit products (one multiply-add
each on CUDA). The strides are the array's own, so any layout (bond-major, point-major, a
view) is addressed as Warp would address it; the values loaded are the same.
"""

import functools

import warp as wp

_OFFSET_2D = "(size_t)(unsigned)b * (unsigned)a.strides[0] + (size_t)(unsigned)i * (unsigned)a.strides[1]"
_OFFSET_1D = "(size_t)(unsigned)i * (unsigned)a.strides[0]"
_AT_2D = f"(*(decltype(a.data))((char*)a.data + {_OFFSET_2D}))"
_AT_1D = f"(*(decltype(a.data))((char*)a.data + {_OFFSET_1D}))"


@functools.cache
def slot_load(dtype):
    """slot_load(dtype)(a, b, i) -> a[b, i], for a 2-D array of `dtype` and b, i >= 0."""
    @wp.func_native(f"return {_AT_2D};")
    def load(a: wp.array2d(dtype=dtype), b: wp.int32, i: wp.int32) -> dtype: ...
    return load


@functools.cache
def slot_store(dtype):
    """slot_store(dtype)(a, b, i, value): a[b, i] = value, for b, i >= 0."""
    @wp.func_native(f"{_AT_2D} = value;")
    def store(a: wp.array2d(dtype=dtype), b: wp.int32, i: wp.int32, value: dtype): ...
    return store


@functools.cache
def point_load(dtype):
    """point_load(dtype)(a, i) -> a[i], for a 1-D array of `dtype` and i >= 0."""
    @wp.func_native(f"return {_AT_1D};")
    def load(a: wp.array(dtype=dtype), i: wp.int32) -> dtype: ...
    return load
