"""Bond forces on the CPU, each bond evaluated once for both of its ends.

The directed kernel (kernels/bonds.py) evaluates every bond from each end, which costs the GPU
nothing it can use and spares it atomics; a CPU core does the arithmetic twice. Here the
lower-index end i of a bond (i, j) evaluates it, adds its force to i and subtracts it from j,
and writes a break or a new plastic stretch into both directed slots (found through
`reverse`), so the stored state is exactly that of the directed kernel.

The bond law is written out here as in the directed kernel rather than shared through a
Warp function: the shared function cost 5-10% of a CPU step (measured, even forced inline).
`test_pairs_give_the_directed_forces` holds the two to the same breaks, yields and forces.

Threads without races or timing-dependent sums: the points are cut into bands of at least
reach/q points, reach = max(j - i), so a band writes only into itself and the q bands after
it. The bands run in q + 1 phases, band b in phase b mod (q + 1): the bands of one phase, q + 1
apart, never write the same entry and run at once; within a band the points go in order.
Every array entry is then written by one band per phase in a fixed order, whatever the number
of threads, so results are the same bits on 1 or 16 threads. Broken-bond counts go to one
slot per band. The bands are planned on the host (warp_pd/launch_plan.py).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import warp as wp

from .fixed_point import damage_quanta
from .stencil import cell_class, cell_shift, explicit_reverse, lattice_cell, position_func, stencil_reverse
from .types import BROKEN_BELOW, BROKEN_STRETCH, held_elastic, vec3_of


@dataclass
class PairPlan:
    """Bands of points and, per phase (band b in phase b mod (q + 1)), the point order of each
    launch."""

    reverse: wp.array  # int32 per slot, (max_bonds, n): the slot number of the same bond at its other end (explicit layout)
    first_upper: wp.array  # int32 per point: its first slot whose partner has a higher index (explicit layout)
    band_size: int  # points per band (the last may be shorter)
    n_bands: int
    phases: list[list[wp.array]]  # [phase][launch] int32 point indices, in processing order


@functools.cache
def pair_force_kernel(scalar, parabolic: bool, plastic: bool, damage: bool, breaks_in_compression: bool,
                      protected_points: bool, capped: bool = False, corrected: bool = False,
                      stencil: bool = False):
    vec3 = vec3_of(scalar)
    cell_position = position_func(vec3)
    reverse_of = stencil_reverse if stencil else explicit_reverse
    in_stretch = plastic and damage
    capped = capped and damage

    @wp.kernel(module="unique", enable_backward=False)
    def pair_forces(
        x0: wp.array(dtype=vec3),
        u: wp.array(dtype=vec3),
        partner: wp.array2d(dtype=wp.int32),
        bond_count: wp.array(dtype=wp.int32),
        reverse: wp.array2d(dtype=wp.int32),
        first_upper: wp.array(dtype=wp.int32),
        dims: wp.vec3i,
        stencil_size: wp.int32,
        offsets: wp.array(dtype=wp.vec4i),
        class_rows: wp.array(dtype=wp.int16),
        class_step: wp.array(dtype=wp.int32),
        coords: wp.array(dtype=vec3),
        class_first_upper: wp.array(dtype=wp.int32),
        slot_of: wp.array(dtype=wp.int16),
        opposite: wp.array(dtype=wp.int32),
        alive: wp.array2d(dtype=wp.uint8),
        plastic_stretch: wp.array2d(dtype=scalar),
        unbreakable: wp.array(dtype=wp.uint8),
        bond_factor: wp.array2d(dtype=scalar),
        c0: scalar,
        inv_delta2: scalar,
        volume: scalar,
        inv_density: scalar,
        s0: scalar,
        sc: scalar,
        s_yield: scalar,
        s_cap: scalar,
        order: wp.array(dtype=wp.int32),
        band_size: wp.int32,
        acc: wp.array(dtype=vec3),
        broken: wp.array(dtype=wp.int32),
        broken_total: wp.array(dtype=wp.int64),
        damage_sum: wp.array(dtype=wp.int64),
    ):
        i = order[wp.tid()]
        xi_i = x0[i]
        u_i = u[i]
        count = bond_count[i]
        f = vec3()
        newly = int(0)
        damage_j = wp.int64(0)
        cell = wp.vec3i()
        row = int(0)
        first = int(0)
        if wp.static(stencil):
            cell = lattice_cell(i, dims)
            cls = cell_class(cell, dims, class_step)
            row = cls * stencil_size
            first = class_first_upper[cls]
        else:
            first = first_upper[i]
        for k in range(first, count):  # the bonds to lower indices are evaluated there
            j = int(0)
            x_j = vec3()
            cell_j = wp.vec3i()
            number = int(0)  # the slot's offset in the stencil
            if wp.static(stencil):
                number = wp.int32(class_rows[row + k])
                offset = offsets[number]
                j = i + offset[3]
                cell_j = cell_shift(cell, offset)
                x_j = cell_position(cell_j, dims, coords)
            else:
                j = partner[k, i]
                x_j = x0[j]
            sp = scalar(0.0)
            if wp.static(plastic):
                sp = plastic_stretch[k, i]
            dead = False
            if wp.static(in_stretch):
                dead = sp >= scalar(BROKEN_BELOW)
            elif wp.static(damage):
                dead = alive[k, i] == wp.uint8(0)
            if wp.static(not capped):
                if dead:
                    continue
            xi = x_j - xi_i
            y = xi + (u[j] - u_i)
            r0 = wp.length(xi)
            r = wp.length(y)
            s = (r - r0) / r0
            if wp.static(capped):
                if dead:
                    # Broken: no pull; a push of at most the intact bond's largest, c s_cap.
                    c = c0
                    if wp.static(parabolic):
                        c = c0 * (scalar(1.0) - r0 * r0 * inv_delta2)
                    if wp.static(corrected):
                        c = c * bond_factor[k, i]
                    push = wp.max(wp.min(s, scalar(0.0)), -s_cap)
                    if r > scalar(0.0):
                        fb = (c * push * volume / r) * y
                        f += fb
                        acc[j] = acc[j] - fb * inv_density
                    continue
            if wp.static(damage):
                broke = s >= s0
                if wp.static(breaks_in_compression):
                    broke = broke or s <= sc
                if wp.static(protected_points):
                    if unbreakable[i] != wp.uint8(0) or unbreakable[j] != wp.uint8(0):
                        broke = False
                if broke:
                    kr = wp.static(reverse_of)(k, i, cell_j, number, reverse, dims, class_step,
                                               stencil_size, slot_of, opposite)
                    if wp.static(in_stretch):
                        plastic_stretch[k, i] = scalar(BROKEN_STRETCH)
                        plastic_stretch[kr, j] = scalar(BROKEN_STRETCH)
                    else:
                        alive[k, i] = wp.uint8(0)
                        alive[kr, j] = wp.uint8(0)
                    newly += 1
                    broken[j] = broken[j] + 1
                    damage_j += damage_quanta(1, bond_count[j])
                    continue
            elastic = s
            if wp.static(plastic):
                # Ice yields only in compression: s_p follows s so that s - s_p = -s_Y.
                if s - sp < -s_yield:
                    if not held_elastic(unbreakable, i, j, wp.static(protected_points)):
                        sp = s + s_yield
                        plastic_stretch[k, i] = sp
                        kr = wp.static(reverse_of)(k, i, cell_j, number, reverse, dims, class_step,
                                                   stencil_size, slot_of, opposite)
                        plastic_stretch[kr, j] = sp
                elastic = s - sp
            c = c0
            if wp.static(parabolic):
                c = c0 * (scalar(1.0) - r0 * r0 * inv_delta2)
            if wp.static(corrected):
                c = c * bond_factor[k, i]  # the same factor in both slots (kernels/surface.py)
            if r > scalar(0.0):
                fb = (c * elastic * volume / r) * y
                f += fb
                acc[j] = acc[j] - fb * inv_density
        acc[i] = acc[i] + f * inv_density
        if wp.static(damage):
            if newly > 0:
                band = i / band_size
                broken[i] = broken[i] + newly
                broken_total[band] = broken_total[band] + wp.int64(2 * newly)  # directed bonds, as on CUDA
                damage_sum[band] = damage_sum[band] + damage_quanta(newly, count) + damage_j

    return pair_forces
