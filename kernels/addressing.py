"""Array elements addressed without Warp's index arithmetic, for the bond kernels' inner loop.

Warp's `a[b, i]` wraps negative indices (i < 0 counts from the end) and multiplies each index
by its stride in 64 bits: three integer instructions a dimension for the wrap and a 64 x 64-bit
product, per load. The bond loops index only from 0 up, so these take the address as
data + b * stride0 + i * stride1 with unsigned 32 x 32 -> 64-bit products. A point's slot row
(`point_slot_funcs`) takes data + i * stride1 once per point and each slot from it. On CUDA the
1-D and row products are PTX's mul.wide.u32, which the assembler fuses with the add into one
wide multiply-add; with plain C the compiler widened the loop-invariant stride to 64 bits outside
the loop and then added its zero high word at every load. The strides are the array's own, so
any layout (bond-major, point-major, a view) is addressed as Warp would address it; the values
loaded are the same.
"""

import functools

import warp as wp

_WIDE = """
#if defined(__CUDA_ARCH__)
#define WPD_WIDE(x, y, out) asm("mul.wide.u32 %0, %1, %2;" : "=l"(out) : "r"((unsigned)(x)), "r"((unsigned)(y)))
#else
#define WPD_WIDE(x, y, out) (out = (unsigned long long)(unsigned)(x) * (unsigned)(y))
#endif
"""
_PART_1D = _WIDE + """
    unsigned long long oi;
    WPD_WIDE(i, a.strides[0], oi);
"""
_AT_2D = "(*(decltype(a.data))((char*)a.data + (size_t)(unsigned)b * (unsigned)a.strides[0] + (size_t)(unsigned)i * (unsigned)a.strides[1]))"
_AT_1D = "(*(decltype(a.data))((char*)a.data + oi))"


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
    @wp.func_native(_PART_1D + f"return {_AT_1D};")
    def load(a: wp.array(dtype=dtype), i: wp.int32) -> dtype: ...
    return load


vec6f = wp.types.vector(6, wp.float32)
_OFFSET_RECORD = _WIDE + """
unsigned long long oi;
WPD_WIDE(i, 2 * sizeof(wp::vec4f), oi);
const char* p = (const char*)a.data + oi;
wp::vec_t<6, float> r;
#if defined(__CUDA_ARCH__)
const float4 v = *(const float4*)p;
const float2 w = *(const float2*)(p + sizeof(wp::vec4f));
r[0] = v.x; r[1] = v.y; r[2] = v.z; r[3] = v.w; r[4] = w.x; r[5] = w.y;
#else
for (int k = 0; k < 6; ++k) r[k] = ((const float*)p)[k];
#endif
return r;
"""


@wp.func_native(_OFFSET_RECORD)
def load_offset_record(a: wp.array(dtype=wp.vec4f), i: wp.int32) -> vec6f:
    """(a[2i][0..3], a[2i + 1][0..1]) for i >= 0: on CUDA one 128-bit load and one 64-bit load
    from the same address register. `a` must be contiguous (a whole array of Warp's, whose
    allocations also put its entries on the 16-byte boundaries the 128-bit load needs)."""
    ...


_SLOT_ENTRY = _PART_1D + """
const char* p = (const char*)a.data + oi;
#if defined(__CUDA_ARCH__)
const int2 v = *(const int2*)p;
return wp::vec2i(v.x, v.y);
#else
return wp::vec2i(((const int*)p)[0], ((const int*)p)[1]);
#endif
"""


@wp.func_native(_SLOT_ENTRY)
def load_slot_entry(a: wp.array(dtype=wp.vec2i), i: wp.int32) -> wp.vec2i:
    """a[i] for i >= 0, on CUDA in one 64-bit load. `a` must be contiguous (Warp's allocations put
    its entries on the 8-byte boundaries the load needs)."""
    ...


_PTX = {wp.float32: ("f32", "f", "float"), wp.float64: ("f64", "d", "double"), wp.int32: ("s32", "r", "int")}


@functools.cache
def point_slot_funcs(dtype):
    """(slots_of, load_at, store_at) for a 2-D per-slot array of `dtype` (float32, float64, int32): slots_of(a, i)
    is the address of a[0, i], once per point; load_at(a, at, b) and store_at(a, at, b, value)
    reach a[b, i] from it in one wide multiply-add (global loads and stores on CUDA)."""
    suffix, constraint, c_type = _PTX[dtype]
    base = _WIDE + "unsigned long long oi;\nWPD_WIDE(i, a.strides[1], oi);\nreturn (unsigned long long)a.data + oi;\n"
    row = _WIDE + "unsigned long long ob;\nWPD_WIDE(b, a.strides[0], ob);\n"
    load = row + (f"#if defined(__CUDA_ARCH__)\n{c_type} v;\n"
                  f'asm("ld.global.{suffix} %0, [%1];" : "={constraint}"(v) : "l"(at + ob));\nreturn v;\n'
                  "#else\nreturn *(decltype(a.data))(at + ob);\n#endif\n")
    store = row + ("#if defined(__CUDA_ARCH__)\n"
                   f'asm volatile("st.global.{suffix} [%0], %1;" :: "l"(at + ob), "{constraint}"(value) : "memory");\n'
                   "#else\n*(decltype(a.data))(at + ob) = value;\n#endif\n")

    @wp.func_native(base)
    def slots_of(a: wp.array2d(dtype=dtype), i: wp.int32) -> wp.uint64: ...

    @wp.func_native(load)
    def load_at(a: wp.array2d(dtype=dtype), at: wp.uint64, b: wp.int32) -> dtype: ...

    @wp.func_native(store)
    def store_at(a: wp.array2d(dtype=dtype), at: wp.uint64, b: wp.int32, value: dtype): ...

    return slots_of, load_at, store_at
