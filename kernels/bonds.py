"""Bond forces: the micro-plastic bond law (Eq 2), compression-only yield (Eq 6-7, 11),
tension/compression failure (Eq 8, sec 3.1) and per-point damage counters (Eq 9).

Layout: point i owns its directed bonds in slots k = 0..bond_count[i)-1, entry [k, i] of the
per-slot arrays: bond-major on CUDA, so consecutive threads read consecutive words,
point-major on the CPU (kernels/slots.py). The partner of a slot and
its x0 are loaded (explicit layout) or, with `stencil`, computed from the lattice index and the
stencil's tables (warp_pd/stencil.py, kernels/stencil.py): the same slots, the same values, the
same arithmetic after. On CUDA the stencil's xi and |xi| come from its table per offset instead,
equal to round-off, and its bond's two directions take opposite table vectors. Both directions of a
bond are stored; each is evaluated from the same positions with the same arithmetic, so they
break and yield together and the sum over a point's own bonds obeys Newton's third law
without atomics. A broken bond is marked by a 1-byte flag, or, where the material also yields,
by BROKEN_STRETCH in its plastic stretch (kernels/types.py). Where broken bonds still push
(`capped`), a broken bond is evaluated too: compression-only, at most the intact bond's largest
compressive force c s_cap, s_cap = min(s_Y, |s_c|), so it is never stiffer than the intact bond
and leaves the stable time step alone.

A small body has too few points to keep a GPU busy one thread a point, so `lanes` threads
share each point's slots (lane l takes k = l, l + lanes, ...). Each lane writes its partial
acceleration to acc[l * n + i], and the integrator adds the lanes in a fixed order: the sum
needs no float atomics and stays the same run to run.
"""

import functools

import warp as wp

from .addressing import load_offset_record, load_slot_entry, point_load, point_slot_funcs, slot_load, slot_store
from .cpu_bonds import eval_packet_forces, eval_pair_forces
from .finish import last_to_finish
from .fixed_point import damage_quanta
from .grid_dependency import wait_for_prior_grids, waits_first
from .launch import BLOCK_THREADS, LaunchPlan, launch, launch_together
from .rounded import root_funcs, rounded_funcs
from .stencil import cell_class, cell_shift, lattice_cell, position_func
from .structure import LEAD_THREADS, NO_STRUCTURES, Structures, advance_func, structures_of
from .types import BROKEN_BELOW, BROKEN_STRETCH, ModelArrays, StateArrays, held_elastic, vec3_of


# Slots a thread loads before it evaluates any of them: independent gathers in flight hide
# their latency (on an H100, 2 lifted a 1e7-point block from 106 to 147 G bond updates/s).
UNROLL = 2
# Registers a thread of the kernel on CUDA: in float32 the compiler takes 69, which leaves room
# for 3 blocks of 256 threads a multiprocessor, and 64 fits 4 (H100, 1e7-point block: 155.4 ->
# 180.4 G bond updates/s explicit, 161.7 -> 191.6 stencil; the ice case the same). In float64
# 80 was the fastest of 64-96 (1e7: 84.5 -> 88.5 G explicit, 87.9 -> 104.6 stencil; the ice case
# 0.0501 -> 0.0418 ms a step). Fewer registers spill: docs/performance.md.
CUDA_REGISTERS = {wp.float32: 64, wp.float64: 80}
# Registers and threads a block for a multi-wave grid on CUDA: in float32, 56 in blocks of 128,
# so that 9 blocks (36 warps) fit a multiprocessor's 64 Ki registers, where blocks of 256 at 56
# or 64 fit 4 (32 warps) (H100, the stencil 1e7 block: 254.1 -> 267.7 G bond updates/s; 48
# registers spill, docs/performance.md).
CUDA_BLOCK = {wp.float32: (56, 128)}
# Where the whole grid is resident at once, the cap buys no occupancy: a float32 grid that fits
# one wave at 80 registers (3 blocks of 256 threads in a multiprocessor's 64 Ki registers) takes
# 80, for more loads in flight (H100, the base case: 1.565-1.577 -> 1.518-1.520 s; at 64 a
# multi-wave grid runs faster, docs/performance.md).
ONE_WAVE_REGISTERS = 80
REGISTERS_PER_SM = 65536  # sm_70 to sm_90


_load_row = point_load(wp.int16)


@wp.func
def offset_number(b: wp.int32, count: wp.int32, stencil_size: wp.int32, class_rows: wp.array(dtype=wp.int16),
                  row: wp.int32):
    """The stencil offset of slot b of a point with `count` slots in class row `row`."""
    if count == stencil_size:  # a point with the whole stencil: slot k is offset k
        return b
    return wp.int32(_load_row(class_rows, row + b))


@functools.cache
def bond_force_kernel(scalar, parabolic: bool, plastic: bool, damage: bool, breaks_in_compression: bool,
                      protected_points: bool, unroll: int = UNROLL,
                      capped: bool = False, corrected: bool = False, stencil: bool = False, tail: bool = False,
                      fast_math: bool = False, references: bool = False, max_registers: int = 0,
                      beside: bool = False, lanes: int = 1, one_division: bool = False, loads_ahead: bool = False):
    """With `tail`, the thread that finishes last then runs the structures' update
    (kernels/structure.py), which needs the whole launch's broken-bond counts: one launch. With
    `beside`, the launch's first warp runs that update instead, alongside the bonds, leaving the
    row's counts to the point update (`advance_func(counts=False)`): its threads from
    LEAD_THREADS on take the bonds.
    `fast_math` compiles it with approximate square roots and divisions (CUDA). With
    `references` (stencil only), xi, |xi|, |xi|^2 and c(|xi|) V come from the stencil's table per
    offset (warp_pd/stencil.py): no positions loaded, r from r0^2 + (r^2 - r0^2).
    `max_registers` (CUDA; 0: the compiler's choice) caps the registers a thread, for more
    threads resident per multiprocessor. `lanes`, the threads a point, is built in, so that the
    slot arithmetic is by a constant (H100: 1-2% a step on the ice case and the large blocks).
    With `one_division` (CUDA), the stretch and the force's 1/r come from one reciprocal,
    w = 1 / (denominator r): s = numerator (r w), 1/r = denominator w, each a few ulp from the
    exactly rounded quotient (`divides_once`); with `references`, s = numerator / denominator and
    r from the hardware's estimates (kernels/rounded.py: root_funcs). With `loads_ahead`, for a grid resident at once, a
    thread loads the model's values (x0, its bond count, its first partners) before it waits for the
    kernel before (kernels/grid_dependency.py), else it waits first: only the first wave starts during
    the kernel before, and in a grid of several the loads ahead cost (H100, the stencil 1e7 block:
    230.3 -> 228.9 G bond updates/s)."""
    references = references and stencil
    vec3 = vec3_of(scalar)
    length, reciprocal = rounded_funcs(scalar, branchless=not fast_math)  # kernels/rounded.py
    # the stencil's table: r from its square, with `one_division` from the hardware's estimates
    root_inverse, table_reciprocal = root_funcs(scalar, estimates=one_division and not fast_math)
    vec4 = wp.types.vector(4, scalar)
    advance_structures = advance_func(scalar, counts=not beside)
    cell_position = position_func(vec3)
    in_stretch = plastic and damage  # broken bonds marked in the plastic stretch, no flag array
    capped = capped and damage  # broken bonds still push in compression (material.broken_bond_compression)
    ints = wp.types.vector(unroll, wp.int32)
    scalars = wp.types.vector(unroll, scalar)
    vectors = wp.types.matrix((unroll, 3), scalar)
    # the inner loop's loads and stores, without Warp's negative-index wrap (kernels/addressing.py)
    load_vec3, load_vec4, load_offset = point_load(vec3), point_load(vec4), point_load(wp.vec4i)
    load_int = point_load(wp.int32)
    load_stretch = slot_load(scalar)
    stretch_slots_of, load_stretch_at, store_stretch_at = point_slot_funcs(scalar)
    load_flag, store_flag = slot_load(wp.uint8), slot_store(wp.uint8)
    partner_slots_of, load_partner_at, _ = point_slot_funcs(wp.int32)

    @wp.func
    def offset_record(reference: wp.array(dtype=vec4), number: wp.int32):
        """(xi [m], |xi| [m], c(|xi|) V [N/m^3], |xi|^2 [m^2]) of stencil offset `number`
        (warp_pd/stencil.py)."""
        if wp.static(scalar == wp.float32):
            r = load_offset_record(reference, number)  # one 128-bit load and one 64-bit on CUDA
            return vec3(r[0], r[1], r[2]), r[3], r[4], r[5]
        ref = load_vec4(reference, 2 * number)
        more = load_vec4(reference, 2 * number + 1)
        return vec3(ref[0], ref[1], ref[2]), ref[3], more[0], more[1]

    @wp.func
    def next_slot(b: wp.int32, i: wp.int32, partner: wp.array2d(dtype=wp.int32), partner_at: wp.uint64,
                  class_slots: wp.array(dtype=wp.vec2i), row: wp.int32):
        """(offset number, partner) of point i's slot b, as a batch ahead needs them: the stored
        partner (explicit; number 0; partner_at = partner_slots_of(partner, i)), or both from the
        stencil's class row (`references`); (0, 0) where the slot's offset is looked up as its
        positions are (the stencil without the table)."""
        if wp.static(references):
            # from the class row for every point, the number with its index offset in one load:
            # an interior point's row is 0, 1, ..., so this spares the predicated lookup that
            # `offset_number` issues for every slot, and the offset's own load
            entry = load_slot_entry(class_slots, row + b)
            return entry[0], i + entry[1]
        if wp.static(not stencil):
            return 0, load_partner_at(partner, partner_at, b)
        return 0, 0

    @wp.kernel(module="unique", enable_backward=False, module_options={"fast_math": fast_math},
               cuda_max_registers=max_registers or None)
    def bond_forces(
        x0: wp.array(dtype=vec3),
        u: wp.array(dtype=vec3),
        partner: wp.array2d(dtype=wp.int32),
        bond_count: wp.array(dtype=wp.int32),
        dims: wp.vec3i,
        stencil_size: wp.int32,
        offsets: wp.array(dtype=wp.vec4i),
        class_rows: wp.array(dtype=wp.int16),
        class_step: wp.array(dtype=wp.int32),
        coords: wp.array(dtype=vec3),
        reference: wp.array(dtype=vec4),
        class_slots: wp.array(dtype=wp.vec2i),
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
        first_point: wp.int32,
        points_here: wp.int32,
        slot: wp.int32,
        acc: wp.array(dtype=vec3),
        broken: wp.array(dtype=wp.int32),
        broken_total: wp.array(dtype=wp.int64),
        damage_sum: wp.array(dtype=wp.int64),
        structures: Structures,
        dt64: wp.float64,
        every: wp.int32,
        threads: wp.int32,
    ):
        if wp.static(not loads_ahead):
            wait_for_prior_grids()  # first, in every thread (kernels/grid_dependency.py)
        t = wp.tid()
        if wp.static(beside):
            if t < LEAD_THREADS:  # a warp of its own, so that no bond thread waits on it
                if wp.static(loads_ahead):
                    wait_for_prior_grids()
                if t == 0:
                    advance_structures(structures, u, dt64, every, 1)
                return
            t -= LEAD_THREADS
        lane = t / points_here  # consecutive threads: consecutive points, one lane
        i = t - lane * points_here + first_point
        # With `loads_ahead`, up to the wait only the model's arrays, which no kernel writes
        xi_i = vec3()
        if wp.static(not references):
            xi_i = load_vec3(x0, i)
        u_i = vec3()
        if wp.static(not loads_ahead):
            u_i = load_vec3(u, i)
        count = load_int(bond_count, i)
        cell = wp.vec3i()
        row = int(0)
        if wp.static(stencil):
            cell = lattice_cell(i, dims)
            row = cell_class(cell, dims, class_step) * stencil_size
        f = vec3()
        newly = int(0)
        # At s = 0 = s_p a bond breaks only if s_0 <= 0 or s_c >= 0 and yields only if s_Y < 0,
        # so with the thresholds a material has, a bond at rest does nothing (its c finite).
        rest_is_quiet = True
        if wp.static(damage):
            rest_is_quiet = s0 > scalar(0.0)
            if wp.static(breaks_in_compression):
                rest_is_quiet = rest_is_quiet and sc < scalar(0.0)
        if wp.static(plastic):
            rest_is_quiet = rest_is_quiet and s_yield >= scalar(0.0)
        k = lane
        sp_at = stretch_slots_of(plastic_stretch, i)  # the address of its slot 0's plastic stretch
        # The next batch's partners are loaded while this batch's positions arrive.
        partner_at = wp.uint64(0)
        if wp.static(not stencil):
            partner_at = partner_slots_of(partner, i)  # the address of its slot 0's partner
        next_partners = ints()
        next_numbers = ints()
        if count > 0:
            for q in range(unroll):
                number, j = next_slot(wp.min(lane + q * lanes, count - 1), i, partner, partner_at,
                                      class_slots, row)
                next_numbers[q] = number
                next_partners[q] = j
        if wp.static(loads_ahead):
            wait_for_prior_grids()
            u_i = load_vec3(u, i)
        while k < count:
            # Load `unroll` slots (k, k + lanes, ...), then their partners, then evaluate.
            slots = ints()
            partners = ints()
            live = ints()
            pushes_only = ints()  # a broken bond that still resists compression (capped)
            sp_old = scalars()
            x_j = vectors()  # with `references`: xi itself
            r0_table = scalars()
            stiffness = scalars()  # with `references`: c(|xi|) V from the table
            r0_squared = scalars()
            for q in range(unroll):
                kq = k + q * lanes
                b = wp.min(kq, count - 1)  # past the end: a valid slot, ignored
                slots[q] = b
                if wp.static(references):
                    xi_table, r0_entry, stiffness_entry, r0_squared_entry = offset_record(reference, next_numbers[q])
                    x_j[q] = xi_table
                    r0_table[q] = r0_entry
                    stiffness[q] = stiffness_entry
                    r0_squared[q] = r0_squared_entry
                    partners[q] = next_partners[q]
                elif wp.static(stencil):
                    offset = load_offset(offsets, offset_number(b, count, stencil_size, class_rows, row))
                    partners[q] = i + offset[3]
                    x_j[q] = cell_position(cell_shift(cell, offset), dims, coords)
                else:
                    partners[q] = next_partners[q]
                if q == 0 or kq < count:  # slot k itself is below the count (the loop test)
                    live[q] = 1
                if wp.static(plastic):
                    sp_old[q] = load_stretch_at(plastic_stretch, sp_at, b)
                dead = False
                if wp.static(in_stretch):
                    dead = sp_old[q] >= scalar(BROKEN_BELOW)
                elif wp.static(damage):
                    dead = load_flag(alive, b, i) == wp.uint8(0)
                if dead:
                    if wp.static(capped):
                        pushes_only[q] = 1
                    else:
                        live[q] = 0
            u_j = vectors()
            for q in range(unroll):
                if wp.static(not stencil):
                    x_j[q] = load_vec3(x0, partners[q])
                u_j[q] = load_vec3(u, partners[q])
            for q in range(unroll):
                number, j = next_slot(wp.min(k + (unroll + q) * lanes, count - 1), i, partner, partner_at,
                                      class_slots, row)
                next_numbers[q] = number
                next_partners[q] = j
            for q in range(unroll):
                j = partners[q]
                b = slots[q]
                eta = u_j[q] - u_i
                # s = numerator / denominator
                inv_r = scalar(0.0)
                if wp.static(references):
                    xi = x_j[q]
                    r0 = r0_table[q]
                    y = xi + eta
                    # the table's r0 need not be |xi| as rounded here: (r^2 - r0^2) / (r0 (r + r0)),
                    # r^2 - r0^2 = eta . (xi + y), is exactly 0 at rest (and has no cancellation);
                    # r^2 = r0^2 + that, one add for |y|^2's three products, good to a few ulp
                    # (r enters s only through r + r0, and the force's direction y / r)
                    numerator = wp.dot(eta, xi + y)
                    r_and_inverse = root_inverse(r0_squared[q] + numerator)
                    r = r_and_inverse[0]
                    inv_r = r_and_inverse[1]  # used where r > 0
                    denominator = r0 * r + r0_squared[q]  # r0 (r + r0)
                else:
                    xi = x_j[q] - xi_i
                    r0 = length(xi)
                    y = xi + eta
                    r = length(y)
                    numerator = r - r0
                    denominator = r0
                # At rest (s = 0, no plastic stretch) a bond pulls nothing and neither breaks nor
                # yields (rest_is_quiet): skipped, the same bits, and its law's arithmetic spared.
                # Every bond of a body at rest has s = 0 (the bench's ice case is timed so); in the
                # base case in contact, 6% of them do (docs/performance.md).
                moving = numerator != scalar(0.0)
                if wp.static(plastic):
                    moving = moving or sp_old[q] != scalar(0.0)
                if wp.static(capped):
                    if pushes_only[q] != 0:  # a broken bond in tension (s >= 0) does nothing either
                        moving = numerator < scalar(0.0)
                # The geometry above is computed for every slot, dead or past the end too, and the law
                # entered by a select: with the geometry inside a branch on `live`, the compiler sank the
                # first slot's gathers behind that slot's plastic-stretch load, a round trip more a batch
                # (H100: the ice case 0.0181 -> 0.0170 ms a step, the explicit 1e7 block 183 -> 200 G).
                go = wp.where(moving or not rest_is_quiet, live[q], 0)
                broke = False
                if go != 0:
                    if wp.static(one_division and references):
                        # denominator > 0, even at r = 0, where s = -r0^2 / r0^2 = -1 to round-off
                        s = numerator * table_reciprocal(denominator)
                    elif wp.static(one_division):
                        w = reciprocal(denominator * r)
                        s = wp.where(r > scalar(0.0), numerator * (r * w), scalar(-1.0))  # r = 0: s = -1
                        inv_r = denominator * w
                    else:
                        s = numerator / denominator
                    elastic = s
                    if pushes_only[q] != 0:
                        # Broken: no pull; a push of at most the intact bond's largest, c s_cap.
                        elastic = wp.max(wp.min(s, scalar(0.0)), -s_cap)
                    else:
                        if wp.static(damage):
                            broke = s >= s0
                            if wp.static(breaks_in_compression):
                                broke = broke or s <= sc
                            if wp.static(protected_points):
                                if unbreakable[i] != wp.uint8(0) or unbreakable[j] != wp.uint8(0):
                                    broke = False
                        if wp.static(plastic):
                            sp = sp_old[q]
                            # Ice yields only in compression: s_p follows s so that s - s_p = -s_Y
                            # (sp - s > s_Y is s - sp < -s_Y to the bit: a - b = -(b - a)).
                            yielded = wp.where(sp - s > s_yield, s + s_yield, sp)
                            if wp.static(protected_points):
                                if yielded != sp and held_elastic(unbreakable, i, j, True):
                                    yielded = sp
                            elastic = s - yielded  # a broken bond's is not used
                            # one store a bond at most, where its plastic stretch or mark changes
                            # (a yield to the same value would store the same bits)
                            marked = yielded
                            if wp.static(in_stretch):
                                marked = wp.where(broke, scalar(BROKEN_STRETCH), yielded)
                            if marked != sp:
                                store_stretch_at(plastic_stretch, sp_at, b, marked)
                        if wp.static(damage and not in_stretch):
                            if broke:
                                store_flag(alive, b, i, wp.uint8(0))
                    c = c0
                    if wp.static(references):
                        c = stiffness[q]  # c(|xi|) V, the volume in it
                    elif wp.static(parabolic):
                        c = c0 * (scalar(1.0) - r0 * r0 * inv_delta2)
                    if wp.static(corrected):
                        c = c * load_stretch(bond_factor, b, i)  # surface correction (kernels/surface.py)
                    pull = c * elastic
                    if wp.static(not references):
                        pull = pull * volume
                    # selected, not branched to (H100: 1.3-2.6% on the large blocks): a broken bond
                    # adds nothing. pull = 0 adds +-0, which leaves f's bits (f is never -0: it
                    # starts at +0, and a rounded sum is -0 only of two -0 terms)
                    adds = (not broke) and r > scalar(0.0)
                    if wp.static(one_division):
                        f = wp.where(adds, f + (pull * inv_r) * y, f)
                    else:
                        f = wp.where(adds, f + (pull / r) * y, f)
                if broke:
                    newly += 1
            k += unroll * lanes
        acc[lane * (acc.shape[0] / lanes) + i] = f * inv_density
        if wp.static(damage):
            if newly > 0:
                wp.atomic_add(broken, i, newly)  # lanes of one point may meet here
                wp.atomic_add(broken_total, slot, wp.int64(newly))
                wp.atomic_add(damage_sum, slot, damage_quanta(newly, count))  # fixed point: any order
        if wp.static(tail):
            if last_to_finish(structures.finished, threads, newly) != 0:  # its counts: the update reads them
                advance_structures(structures, u, dt64, every, 1)

    return waits_first(bond_forces)


def takes_reference_table(model: ModelArrays) -> bool:
    """Whether the directed kernel takes the stencil's xi and |xi| from its table per offset: on
    CUDA; on the CPU it takes the positions, so that there the two layouts agree bit for bit."""
    return model.stencil is not None and wp.get_device(model.device).is_cuda


def divides_once(model: ModelArrays) -> bool:
    """Whether the directed kernel takes a bond's stretch and 1/r from one reciprocal: on CUDA,
    where each exactly rounded division is a dozen instructions of a bond's ~140; on the CPU it
    divides twice, so that there the directed kernel repeats the pairs' and packets' arithmetic.
    The stretch moves by a few ulp, against float32's cancellation in r - r0 of about
    2 eps r0 / |r - r0| (docs/accuracy.md)."""
    return wp.get_device(model.device).is_cuda


def one_wave(threads: int, registers: int, device, block: int = BLOCK_THREADS) -> bool:
    """Whether a CUDA launch of `threads` threads at `registers` a thread, in blocks of `block`,
    is resident at once."""
    d = wp.get_device(device)
    return d.is_cuda and -(-threads // block) <= d.sm_count * (REGISTERS_PER_SM // (registers * block))


def bond_launch_shape(scalar, threads: int, device) -> tuple[int, int]:
    """The bond kernel's register cap and block size on CUDA for a launch of `threads` threads:
    ONE_WAVE_REGISTERS in blocks of 256 where a float32 grid fits the device in one wave with
    them; else CUDA_BLOCK's shape for the precision, or CUDA_REGISTERS in blocks of 256."""
    if scalar == wp.float32 and one_wave(threads, ONE_WAVE_REGISTERS, device):
        return ONE_WAVE_REGISTERS, BLOCK_THREADS
    return CUDA_BLOCK.get(scalar, (CUDA_REGISTERS[scalar], BLOCK_THREADS))


def takes_tail(plan: LaunchPlan) -> bool:
    """Whether the bond forces are one launch, which the structures' update can end."""
    return plan.pair_plan is None and plan.packet_plan is None and len(plan.partition_bounds) == 2


def eval_bond_forces(model: ModelArrays, state: StateArrays, plan: LaunchPlan,
                     update: tuple[float, int] | None = None, beside: bool = False) -> None:
    """acc <- sum_j f(eta, xi) V_j / rho for every point, in `plan.lanes` partial sums;
    breaks and yields bonds in place. With `update` = (dt [s], every), where `takes_tail`,
    the same launch commits the structures' update (kernels/structure.py: advance): in its
    last thread to finish, or, `beside`, in a warp of its own alongside the bonds, without the
    row's counts (kernels/structure.py: record_counts_of_last_step).

    On the CPU, Warp runs a launch on one thread but releases the GIL meanwhile. By default
    each bond is evaluated once, in bands of points shared by the threads (kernels/pairs.py);
    the directed kernel there splits the points into `plan.cpu_threads` contiguous ranges
    launched from as many threads, each counting its broken bonds in its own slot (CPU atomics
    are plain adds), summed later in a fixed order, so results do not depend on the timing.
    """
    m = model
    if plan.packet_plan is not None:
        eval_packet_forces(m, state, plan)
        return
    if plan.pair_plan is not None:
        eval_pair_forces(m, state, plan)
        return
    if update is None:
        structures, (dt_s, every), leading = NO_STRUCTURES, (0.0, 1), 0
    elif not takes_tail(plan):
        raise ValueError("the structures' update can run only in a bond-force step of one launch")
    else:
        structures, (dt_s, every), leading = structures_of(m, state), update, LEAD_THREADS if beside else 0
    bounds = plan.partition_bounds
    largest_launch = leading + max(hi - lo for lo, hi in zip(bounds[:-1], bounds[1:])) * plan.lanes
    registers, block = bond_launch_shape(m.scalar, largest_launch, m.device)
    kernel = bond_force_kernel(m.scalar, m.parabolic, m.plastic, m.damage, m.breaks_in_compression,
                               m.unbreakable is not None, capped=m.broken_bonds_push,
                               corrected=m.bond_factor is not None, stencil=m.stencil is not None,
                               tail=update is not None and not beside, fast_math=plan.fast_math,
                               references=takes_reference_table(m),
                               max_registers=registers,
                               beside=update is not None and beside,
                               lanes=plan.lanes, one_division=divides_once(m),
                               loads_ahead=one_wave(largest_launch, registers, m.device, block))
    inputs = [m.x0, state.u, m.partner_input, m.bond_count, *m.layout_inputs, m.reference_input, m.class_slot_input,
              state.bond_alive, state.plastic_stretch, m.unbreakable, m.bond_factor, m.c0, m.inv_delta2, m.volume_m3,
              1.0 / m.density_kg_m3, m.s0, m.sc, m.s_yield, m.s_cap]
    outputs = [state.acc, state.broken_count, state.broken_total, state.damage_sum]

    def launch_range(part):
        lo, hi = bounds[part], bounds[part + 1]
        threads = (hi - lo) * plan.lanes
        launch(kernel, leading + threads, inputs + [lo, hi - lo, part],
               outputs + [structures, float(dt_s), int(every), threads], m.device, state, block)

    launch_together(plan.pool, launch_range, range(len(bounds) - 1))
