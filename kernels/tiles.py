"""Bond forces on CUDA, each bond evaluated once, in tiles of the lattice held in shared memory.

The directed kernel (kernels/bonds.py) evaluates every bond from both ends and gathers each
partner's displacement from global memory. Here a block of threads takes a tile of TA x TB x TC
lattice cells, one thread a cell, and loads the displacements of the tile and of its halo (the
cells its points' upper partners reach: lin(d) > 0, so the halo extends by the reach on both
sides of the two fast axes and on the upper side of the slow one) into shared memory. The
threads then walk the upper half of the stencil in one fixed order, all at the same offset d at
once: thread i evaluates bond (i, i + d) from the table's reference vector, adds its force to
its own sum and subtracts it from the shared partner sum of i + d. For one d the map i -> i + d
is one to one, so no two threads write the same entry, and a barrier between offsets orders
the writes: the sums are the same bits run to run without atomics.

A bond's stretch, break and yield are those the directed kernel computes from either end: from
j, xi, eta and y change sign, and eta . (xi + y) and |y| do not. Breaks and new plastic
stretches are written into both directed slots, so the stored state, and with it checkpoints, is
the directed kernel's.

The partner sums of the halo belong to other tiles' points: each block writes its whole
region's partner sums to `region_sums`, and `gather_tile_sums` adds, for each point, its own
sum and those of every region that holds it (at most 3 x 3 x 2), in a fixed order.
"""


import functools
from dataclasses import dataclass

import numpy as np
import warp as wp

from .addressing import point_load, slot_load, slot_store
from .fixed_point import damage_quanta
from .stencil import cell_class
from .types import BROKEN_BELOW, BROKEN_STRETCH, vec3_of


@dataclass(frozen=True)
class TileShape:
    """A block's tile of lattice cells and the region of shared memory it needs. An axis the tile
    spans whole needs no halo along it: there are no cells beyond the body's."""

    ta: int
    tb: int
    tc: int
    reach: int  # the stencil's largest |d| per axis
    halo: tuple[int, int, int]  # 1 along an axis cut into several tiles, else 0

    @property
    def threads(self) -> int:
        return self.ta * self.tb * self.tc

    @property
    def region(self) -> tuple[int, int, int]:
        """Cells of the region along each axis: the tile, and where there are other tiles, its
        halo below and above on the two fast axes, above on the slow one."""
        r, (ha, hb, hc) = self.reach, self.halo
        return self.ta + 2 * r * ha, self.tb + 2 * r * hb, self.tc + r * hc

    @property
    def region_entries(self) -> int:
        ra, rb, rc = self.region
        return ra * rb * rc

    @property
    def region_padded(self) -> int:
        """Region entries rounded up to a whole number of passes of the block's threads."""
        return -(-self.region_entries // self.threads) * self.threads


def tile_shape_for(dims: tuple[int, int, int], reach: int) -> TileShape | None:
    """About 256 threads a tile (8 x 8 x 4 in a large body: 37 KB of float32 shared memory), an
    axis shorter than that whole. None where a tile thinner than the reach would put a point's
    partner sums in regions beyond the next tile's (the gather looks one tile each way)."""
    extent = [min(n, t) for n, t in zip(dims, (8, 8, 4))]
    for axis in (2, 1, 0, 2, 1, 0):  # grow short tiles along the axes the body is long in
        if extent[0] * extent[1] * extent[2] * 2 <= 256 and extent[axis] * 2 <= dims[axis]:
            extent[axis] *= 2
    halo = tuple(int(t < n) for t, n in zip(extent, dims))
    if any(h and t < reach for h, t in zip(halo, extent)):
        return None
    return TileShape(*extent, reach, halo)


def upper_tables(offsets_host: np.ndarray, shape: TileShape) -> tuple[np.ndarray, np.ndarray]:
    """(stencil numbers with lin(d) > 0 in ascending lin, their shift in the region's index)."""
    upper = np.flatnonzero(offsets_host[:, 3] > 0).astype(np.int32)
    ra, rb, _ = shape.region
    d = offsets_host[upper, :3].astype(np.int64)
    return upper, (d[:, 0] + ra * (d[:, 1] + rb * d[:, 2])).astype(np.int32)


@functools.cache
def tiled_pair_kernel(scalar, parabolic: bool, breaks_in_compression: bool, shape: TileShape, max_registers: int = 0):
    """The MP + damage law with breaks marked in the plastic stretch (the bench's and the ice's
    model); other models take the directed kernel."""
    vec3 = vec3_of(scalar)
    vec4 = wp.types.vector(4, scalar)
    TA, TB, TC = shape.ta, shape.tb, shape.tc
    RLA, RLB = shape.reach * shape.halo[0], shape.reach * shape.halo[1]  # halo cells below the tile
    RA, RB, _ = shape.region
    SIZE = shape.region_padded
    PASSES = SIZE // shape.threads
    THREADS = shape.threads
    ENTRIES = SIZE + THREADS  # and one entry a thread, written where its bond is absent
    load_vec3, load_vec4, load_int, load_slot_number = point_load(vec3), point_load(vec4), point_load(wp.int32), \
        point_load(wp.int16)
    load_step, load_stretch, store_stretch = point_load(wp.vec2i), slot_load(scalar), slot_store(scalar)

    @wp.kernel(module="unique", enable_backward=False, cuda_max_registers=max_registers or None)
    def tiled_pairs(
        u: wp.array(dtype=vec3),
        bond_count: wp.array(dtype=wp.int32),
        dims: wp.vec3i,
        tiles: wp.vec3i,
        stencil_size: wp.int32,
        offsets: wp.array(dtype=wp.vec4i),
        class_step: wp.array(dtype=wp.int32),
        slot_of: wp.array(dtype=wp.int16),
        opposite: wp.array(dtype=wp.int32),
        reference: wp.array(dtype=vec4),
        walk: wp.array(dtype=wp.vec2i),
        plastic_stretch: wp.array2d(dtype=scalar),
        c0: scalar,
        inv_delta2: scalar,
        volume: scalar,
        s0: scalar,
        sc: scalar,
        s_yield: scalar,
        own_sums: wp.array(dtype=vec3),
        region_sums: wp.array(dtype=vec3),
        broken: wp.array(dtype=wp.int32),
        broken_total: wp.array(dtype=wp.int64),
        damage_sum: wp.array(dtype=wp.int64),
    ):
        block, t = wp.tid()
        tile_a = block % tiles[0]
        tile_b = (block / tiles[0]) % tiles[1]
        tile_c = block / (tiles[0] * tiles[1])
        a = tile_a * TA + t % TA
        b = tile_b * TB + (t / TA) % TB
        c = tile_c * TC + t / (TA * TB)
        inside = a < dims[0] and b < dims[1] and c < dims[2]
        u_s = wp.tile_zeros(shape=(SIZE,), dtype=vec3, storage="shared")
        f_s = wp.tile_zeros(shape=(ENTRIES,), dtype=vec3, storage="shared")
        for p in range(PASSES):
            e = t + p * THREADS
            ea = tile_a * TA - RLA + e % RA
            eb = tile_b * TB - RLB + (e / RA) % RB
            ec = tile_c * TC + e / (RA * RB)
            value = vec3()
            if ea >= 0 and ea < dims[0] and eb >= 0 and eb < dims[1] and ec < dims[2]:
                value = load_vec3(u, ea + dims[0] * (eb + dims[1] * ec))
            u_s[e] = value  # every thread, every pass: the assignment is a barrier
        here = (t % TA + RLA) + RA * ((t / TA) % TB + RLB + RB * (t / (TA * TB)))
        i = a + dims[0] * (b + dims[1] * c)
        row = int(0)
        count = int(0)
        u_i = vec3()
        if inside:
            row = cell_class(wp.vec3i(a, b, c), dims, class_step) * stencil_size
            count = load_int(bond_count, i)
            u_i = u_s[here]
        own = vec3()
        newly = int(0)
        damage_j = wp.int64(0)
        for h in range(walk.shape[0]):
            step = load_step(walk, h)  # the stencil number of the offset and its shift in the region
            number = step[0]
            there = here + step[1]
            fb = vec3()
            k = int(-1)
            if inside:
                k = number  # a point with the whole stencil: slot k is offset k
                if count != stencil_size:
                    k = wp.int32(load_slot_number(slot_of, row + number))
            if k >= 0:
                sp = load_stretch(plastic_stretch, k, i)
                if sp < scalar(BROKEN_BELOW):
                    ref = load_vec4(reference, number)
                    xi = vec3(ref[0], ref[1], ref[2])
                    r0 = ref[3]
                    eta = u_s[there] - u_i
                    y = xi + eta
                    r = wp.length(y)
                    s = wp.dot(eta, xi + y) / (r0 * (r + r0))  # as the directed kernel's table form
                    broke = s >= s0
                    if wp.static(breaks_in_compression):
                        broke = broke or s <= sc
                    j = int(0)
                    kr = int(-1)
                    if broke or s - sp < -s_yield:  # the other end's slot, for its copy of the state
                        d = offsets[number]
                        j = i + d[3]
                        cell_j = wp.vec3i(a + d[0], b + d[1], c + d[2])
                        kr = wp.int32(slot_of[cell_class(cell_j, dims, class_step) * stencil_size + opposite[number]])
                    if broke:
                        store_stretch(plastic_stretch, k, i, scalar(BROKEN_STRETCH))
                        store_stretch(plastic_stretch, kr, j, scalar(BROKEN_STRETCH))
                        newly += 1
                        wp.atomic_add(broken, j, 1)
                        damage_j += damage_quanta(1, bond_count[j])
                    else:
                        # Ice yields only in compression: s_p follows s so that s - s_p = -s_Y.
                        if s - sp < -s_yield:
                            sp = s + s_yield
                            store_stretch(plastic_stretch, k, i, sp)
                            store_stretch(plastic_stretch, kr, j, sp)
                        cb = c0
                        if wp.static(parabolic):
                            cb = c0 * (scalar(1.0) - r0 * r0 * inv_delta2)
                        if r > scalar(0.0):
                            fb = (cb * (s - sp) * volume / r) * y
            own += fb
            if k < 0:
                there = SIZE + t  # outside the body: a partner entry of its own, never read
            f_s[there] = f_s[there] - fb  # every thread, every offset: the barrier between offsets
        if inside:
            own_sums[i] = own
            if newly > 0:
                wp.atomic_add(broken, i, newly)
                wp.atomic_add(broken_total, 0, wp.int64(2 * newly))  # directed bonds, as counted elsewhere
            if newly > 0 or damage_j != wp.int64(0):
                wp.atomic_add(damage_sum, 0, damage_quanta(newly, count) + damage_j)
        for p in range(PASSES):
            e = t + p * THREADS
            region_sums[block * SIZE + e] = f_s[e]

    return tiled_pairs


@functools.cache
def gather_kernel(scalar, shape: TileShape):
    """acc[i] = (own sum + the partner sums of every region holding i) / density, in a fixed order."""
    vec3 = vec3_of(scalar)
    TA, TB, TC = shape.ta, shape.tb, shape.tc
    RLA, RLB = shape.reach * shape.halo[0], shape.reach * shape.halo[1]
    RA, RB, RC = shape.region
    SIZE = shape.region_padded

    @wp.kernel(module="unique", enable_backward=False)
    def gather_tile_sums(own_sums: wp.array(dtype=vec3), region_sums: wp.array(dtype=vec3), dims: wp.vec3i,
                         tiles: wp.vec3i, inv_density: scalar, acc: wp.array(dtype=vec3)):
        i = wp.tid()
        t = i / dims[0]
        a = i - t * dims[0]
        b = t - (t / dims[1]) * dims[1]
        c = t / dims[1]
        total = own_sums[i]
        for dc in range(-1, 1):  # the tile holding c and the one below, whose halo may reach c
            tc = c / TC + dc
            lc = c - tc * TC
            if tc >= 0 and lc < RC:
                for db in range(-1, 2):
                    tb = b / TB + db
                    lb = b - tb * TB + RLB
                    if tb >= 0 and tb < tiles[1] and lb >= 0 and lb < RB:
                        for da in range(-1, 2):
                            ta = a / TA + da
                            la = a - ta * TA + RLA
                            if ta >= 0 and ta < tiles[0] and la >= 0 and la < RA:
                                block = ta + tiles[0] * (tb + tiles[1] * tc)
                                total += region_sums[block * SIZE + la + RA * (lb + RB * lc)]
        acc[i] = total * inv_density

    return gather_tile_sums


@dataclass
class TilePlan:
    """The tiles of a stencil body and the buffers of their sums."""

    shape: TileShape
    tiles: tuple[int, int, int]  # tiles along each index axis
    walk: wp.array  # vec2i: the stencil numbers with lin(d) > 0 in the order every block walks them, and their shift in a region's index
    own_sums: wp.array  # vec3 per point: the forces a point's own bonds to higher indices give it [N m^-3]
    region_sums: wp.array  # vec3 per region entry of each block: the partner sums

    @property
    def blocks(self) -> int:
        return self.tiles[0] * self.tiles[1] * self.tiles[2]


def plan_tiles(stencil, scalar, device) -> TilePlan | None:
    """The tiles of a body with a stencil, or None where its reach does not fit the tiles."""
    reach = int(np.abs(stencil.offsets_host[:, :3]).max(initial=0))
    shape = tile_shape_for(stencil.dims, reach)
    if shape is None:
        return None
    tiles = tuple(-(-n // t) for n, t in zip(stencil.dims, (shape.ta, shape.tb, shape.tc)))
    upper, shift = upper_tables(stencil.offsets_host, shape)
    walk = np.stack([upper, shift], axis=1).astype(np.int32)
    vec3 = vec3_of(scalar)
    n = int(np.prod(stencil.dims))
    blocks = tiles[0] * tiles[1] * tiles[2]
    return TilePlan(shape, tiles, wp.array(walk, dtype=wp.vec2i, device=device), wp.zeros(n, dtype=vec3, device=device),
                    wp.zeros(blocks * shape.region_padded, dtype=vec3, device=device))


class _cpu_blocks:
    """Warp runs a CPU launch as blocks of cooperating threads (fibers) only where asked."""

    def __enter__(self):
        self.before = wp.config.enable_cpu_blocks
        wp.config.enable_cpu_blocks = True

    def __exit__(self, *exc):
        wp.config.enable_cpu_blocks = self.before


def eval_tile_forces(model, state, plan: TilePlan) -> None:
    """acc <- the bond forces over density through the tiles: the tiled kernel, then the gather."""
    m, st = model, model.stencil
    kernel = tiled_pair_kernel(m.scalar, m.parabolic, m.breaks_in_compression, plan.shape)
    dims, tiles = wp.vec3i(*st.dims), wp.vec3i(*plan.tiles)
    inputs = [state.u, m.bond_count, dims, tiles, st.size, st.offsets, st.class_step, st.slot_of, st.opposite,
              st.references, plan.walk, state.plastic_stretch, m.c0, m.inv_delta2, m.volume_m3,
              m.s0, m.sc, m.s_yield]
    outputs = [plan.own_sums, plan.region_sums, state.broken_count, state.broken_total, state.damage_sum]
    with _cpu_blocks():
        wp.launch_tiled(kernel, dim=[plan.blocks], inputs=inputs + outputs, block_dim=plan.shape.threads,
                        device=m.device)
    wp.launch(gather_kernel(m.scalar, plan.shape), dim=m.n_points,
              inputs=[plan.own_sums, plan.region_sums, dims, tiles, 1.0 / m.density_kg_m3, state.acc],
              device=m.device)
