"""Bond forces on the CPU in packets of eight points along one lattice axis (called x here: the
one that fills the most lanes, warp_pd/packet_plan.py), so that the bond law runs in SIMD
registers (AVX: eight float32 lanes).

The pair kernel (kernels/pairs.py) walks one point's bonds at a time: scalar arithmetic, one
square root after another. On a full lattice box every point of a packet, points (a..a+7, b, c),
has its partner across the same offset (dx, dy, dz) in the same relative place: the packet of
row (b + dy, c + dz), shifted by dx lanes and spilling into the packet beside it. So the
displacements are kept as packets (per axis, eight values of consecutive x in one vector; rows
padded to whole packets, ghost lanes have no bonds), and each offset is evaluated for eight
bonds at once: the partners' eight lanes are one unaligned vector load (and their halves one
unaligned add) through a view of the packets shifted by dx lanes (shifted_of), where a blend
of two packets, lane by lane, took 1.28x the time (docs/performance.md). The eight bonds of an
offset share one reference vector d dx, so it and its length come from a table per offset
(computed in float64, rounded once), not from positions: one square root a lane, and the
stretch as (r^2 - r0^2) / (r0 (r + r0)), which is exactly 0 at rest and has no cancellation.
Against the pair kernel's (r - r0) / r0 from x0_j - x0_i (two rounded positions) that moves s
by round-off.

The bond state stays where every other kernel, the checkpoints and the outputs read it: the
per-slot plastic stretch. The kernel reads a copy of it in its own layout, eight stretches a
vector per packet and offset (PacketStretch, gathered from the slots once and again after the
state is assigned), and writes a bond that breaks or yields into both, the copy and the two
directed slots (tables give, per offset and lane, the flat index of the slot at the bond's
lower end and of its reverse slot: -1, no bond), as the pair kernel does.
Forces go to per-packet sums, the partner's half shifted back into its packets; `unpack`
turns them into the per-point acceleration.

Threads: a packet writes only into its own and later packets within the stencil's reach, so the
packets are cut into chunks of at least that reach, and chunk c adds the partners' halves (and
their broken bonds) into buffer c % 2: chunks c and c + 2 never write one entry, so all chunks
run at once, with no phase between them (each barrier between phases cost the two-core CPU
more than it saved). `unpack` adds the two buffers. The counts of broken bonds are integers,
exact in any order; the forces are sums in a fixed order, the same bits on 1 or 16 threads,
but not the pair kernel's order: the two agree to round-off.
"""


import functools
from dataclasses import dataclass

import warp as wp

from .fixed_point import damage_quanta
from .types import BROKEN_BELOW, BROKEN_STRETCH, HELD_ELASTIC

LANES = 8  # points per packet: one AVX register of float32


def _simd_flags() -> str:
    """Warp's CPU flags without its cap on the SLP vectorizer's tree depth (4, against LLVM's 12):
    with the cap most of the lanes' arithmetic stays scalar, 12.63 ms a launch against 5.95 ms
    without it (one thread of a 2-core AMD EPYC, the bench's 1e4 block,
    benchmarks/packet_forces_check.py with and without --slp-cap)."""
    flags = wp.config.cpu_compiler_flags
    flags = "-march=native" if flags is None else flags
    return " ".join(f for f in flags.split() if not f.startswith("-mllvm=-slp-recursion-max-depth"))


def packet_types(scalar):
    return wp.types.vector(LANES, scalar), wp.types.vector(LANES, wp.int32)


@dataclass
class PacketPlan:
    """The packet layout of a lattice box and the chunks its launches walk."""

    reach_x: int  # largest |dx| of the stencil [lattice steps]
    halo: int  # packets before the first real one (and after the last), never evaluated
    group: wp.array  # int32 (2 reach_x + 2): offsets of dx = g - reach_x are group[g]..group[g+1]-1
    delta: wp.array  # int32 per upper offset: packet distance to the partner's row
    linear: wp.array  # int32 per upper offset: j - i
    own: wp.array  # vec8i (offsets, packets + 2 halo): flat index of the lower end's slot, -1 none
    rev: wp.array  # vec8i, the same shape: flat index of the upper end's slot
    point_id: wp.array  # vec8i per packet: the point in each lane, -1 for ghost lanes
    point_lane: wp.array  # int32 per point: its packet x LANES + lane
    reference: wp.array  # (upper offsets, 5): the bond's x0_j - x0_i [m], |x0_j - x0_i| [m], 1 / that [1/m]
    u: wp.array  # vecN, the same shape: displacements, packed each step [m]
    acc_own: wp.array  # vecN, the same shape: forces on the lower ends / density [m/s^2]
    acc_partner: wp.array  # vecN (6, packets + 2 halo): forces on the upper ends / density, axis + 3 (chunk % 2) [m/s^2]
    broken_partner: wp.array  # int32 (2, points): bonds broken at the upper end, by chunk % 2
    chunk_size: int  # packets per chunk (warp_pd/packet_plan.py: plan_chunks)
    n_chunks: int
    launches: list[wp.array]  # per thread t, chunks t, t + threads, ...: int32 packet numbers (from 0, no halo)

    def __post_init__(self):
        self.u_lanes = lanes_of(self.u)  # the same memory as (3, packets x LANES) scalars, for the per-point pack
        # and as the partners' packets, each lane shift dx one view, for the kernel
        self.u_shifted, self.partner_shifted = (shifted_of(a, self.reach_x) for a in (self.u, self.acc_partner))


@dataclass
class PacketStretch:
    """A state's plastic stretch in the packet kernel's layout, (packets + 2 halo, upper offsets)
    vectors, beside the per-slot one that stays the state: the kernel reads this (vector loads,
    not eight gathers: 1.4x faster on the bench's 1e4 block; a packet's offsets side by side, one
    stream of loads, not one per offset) and writes a change into both.
    `synced` is False until gathered from the slots, and again after anything else wrote them
    (warp_pd.state.State.bond_state_changed)."""

    plan: PacketPlan
    source: wp.array  # the per-slot plastic stretch it mirrors, (max_bonds, n)
    flat: wp.array  # the same memory as one run (entry k slot_stride + i point_stride), as the kernel indexes it
    array: wp.array  # vecN (packets + 2 halo, upper offsets)
    synced: bool = False


def lanes_of(packets: wp.array) -> wp.array:
    """A (3, packets) array of LANES-vectors as (3, packets x LANES) scalars: the same memory."""
    scalar = packets.dtype._wp_scalar_type_
    return wp.array(ptr=packets.ptr, dtype=scalar, shape=(packets.shape[0], packets.shape[1] * LANES),
                    device=packets.device, copy=False)


def shifted_of(packets: wp.array, reach_x: int) -> wp.array:
    """A (rows, packets) array of LANES-vectors as (2 reach_x + 1, rows, packets) vectors: entry
    (g, row, q) is the LANES lanes from lane g - reach_x of packet q on, spilling into the packet
    before or after, the same memory (an unaligned load where a blend of two packets would be;
    the halo keeps it inside the array)."""
    lane = wp.types.type_size_in_bytes(packets.dtype._wp_scalar_type_)
    return wp.array(ptr=packets.ptr - reach_x * lane, dtype=packets.dtype, shape=(2 * reach_x + 1, *packets.shape),
                    strides=(lane, *packets.strides), device=packets.device, copy=False)


@functools.cache
def packet_force_kernel(scalar, parabolic: bool, breaks_in_compression: bool, protected_points: bool, reach_x: int):
    """The MP + damage law (broken bonds marked in the plastic stretch) on packets."""
    vecn, veci = packet_types(scalar)
    groups = 2 * reach_x + 1

    @wp.kernel(module="unique", enable_backward=False, module_options={"cpu_compiler_flags": _simd_flags()})
    def packet_forces(
        reference: wp.array2d(dtype=scalar),
        u: wp.array2d(dtype=vecn),
        u_shifted: wp.array3d(dtype=vecn),
        group: wp.array(dtype=wp.int32),
        delta: wp.array(dtype=wp.int32),
        linear: wp.array(dtype=wp.int32),
        own: wp.array2d(dtype=veci),
        rev: wp.array2d(dtype=veci),
        point_id: wp.array(dtype=veci),
        bond_count: wp.array(dtype=wp.int32),
        unbreakable: wp.array(dtype=wp.uint8),
        stretch: wp.array(dtype=scalar),  # the plastic stretch, flat
        mirror: wp.array2d(dtype=vecn),  # the same per packet and offset (PacketStretch)
        c0: scalar,
        inv_delta2: scalar,
        volume: scalar,
        inv_density: scalar,
        s0: scalar,
        sc: scalar,
        s_yield: scalar,
        halo: wp.int32,
        order: wp.array(dtype=wp.int32),
        chunk_size: wp.int32,
        acc_own: wp.array2d(dtype=vecn),
        partner_shifted: wp.array3d(dtype=vecn),
        broken_partner: wp.array2d(dtype=wp.int32),
        broken: wp.array(dtype=wp.int32),
        broken_total: wp.array(dtype=wp.int64),
        damage_sum: wp.array(dtype=wp.int64),
    ):
        packet = order[wp.tid()]
        p = packet + halo
        chunk = packet / chunk_size
        parity = chunk % 2  # this chunk's partner buffers
        half = 3 * parity
        ua = u[0, p]
        va = u[1, p]
        wa = u[2, p]
        ids = point_id[p]
        fxa = vecn()
        fya = vecn()
        fza = vecn()
        newly = veci()
        quanta = wp.int64(0)
        for g in range(wp.static(groups)):
            for m in range(group[g], group[g + 1]):
                sp = mirror[p, m]  # a lane without a bond reads as broken
                intact = int(0)  # a count of selects: one vector compare and a mask, where a min is eight
                for l in range(wp.static(LANES)):
                    intact += wp.where(sp[l] < scalar(BROKEN_BELOW), 1, 0)
                if intact == 0:
                    continue  # no intact bond in the packet
                # The partner of lane l is lane l + dx of packet q (dx = g - reach_x), spilling into
                # the packet after (dx > 0) or before (dx < 0): one unaligned load of the shifted view.
                q = p + delta[m]
                ub = u_shifted[g, 0, q]
                vb = u_shifted[g, 1, q]
                wb = u_shifted[g, 2, q]
                ex = reference[m, 0]
                ey = reference[m, 1]
                ez = reference[m, 2]
                r0 = reference[m, 3]
                inv_r0 = reference[m, 4]
                c = c0
                if wp.static(parabolic):
                    c = c0 * (scalar(1.0) - r0 * r0 * inv_delta2)
                etax = ub - ua
                etay = vb - va
                etaz = wb - wa
                yx = etax + vecn(ex)
                yy = etay + vecn(ey)
                yz = etaz + vecn(ez)
                held = veci()
                if wp.static(protected_points):
                    for l in range(wp.static(LANES)):
                        if sp[l] < scalar(BROKEN_BELOW):
                            i = ids[l]
                            j = i + linear[m]
                            held[l] = wp.int32(unbreakable[i]) * 4 + wp.int32(unbreakable[j])
                gain = vecn()
                new_sp = vecn()
                changed = int(0)
                for l in range(wp.static(LANES)):
                    r = wp.sqrt(yx[l] * yx[l] + yy[l] * yy[l] + yz[l] * yz[l])
                    # s = (r - r0) / r0 = (r^2 - r0^2) / (r0 (r + r0)), r^2 - r0^2 = eta . (xi + y):
                    # no cancellation, and exactly 0 at rest (the table's r0 need not be |xi| as rounded
                    # here); one division for s and 1 / r, the latter = (r + r0) / (r (r + r0))
                    dr2 = etax[l] * (ex + yx[l]) + etay[l] * (ey + yy[l]) + etaz[l] * (ez + yz[l])
                    inv = scalar(1.0) / (r * (r + r0))
                    s = wp.where(r > scalar(0.0), dr2 * inv_r0 * (r * inv), scalar(-1.0))
                    inv_r = (r + r0) * inv
                    # integer selects, not branches or bools, so that the eight lanes stay one SIMD block
                    live = wp.where(sp[l] < scalar(BROKEN_BELOW), 1, 0)
                    over = wp.where(s >= s0, 1, 0)
                    if wp.static(breaks_in_compression):
                        over = wp.where(s <= sc, 1, over)
                    if wp.static(protected_points):
                        over = wp.where(held[l] == 0, over, 0)
                    broke = live * over
                    # Ice yields only in compression: s_p follows s so that s - s_p = -s_Y.
                    yields = wp.where(s - sp[l] < -s_yield, live - broke, 0)
                    if wp.static(protected_points):
                        elastic = wp.where(held[l] / 4 == HELD_ELASTIC, 1, wp.where(held[l] % 4 == HELD_ELASTIC, 1, 0))
                        yields = wp.where(elastic != 0, 0, yields)
                    plastic = wp.where(yields != 0, s + s_yield, sp[l])
                    new_sp[l] = wp.where(broke != 0, scalar(BROKEN_STRETCH), plastic)
                    pulls = wp.where(r > scalar(0.0), live - broke, 0)
                    gain[l] = wp.where(pulls != 0, c * (s - plastic) * volume * inv_r * inv_density, scalar(0.0))
                    newly[l] = newly[l] + broke
                    changed += wp.where(new_sp[l] != sp[l], 1, 0)
                fx = wp.cw_mul(gain, yx)
                fy = wp.cw_mul(gain, yy)
                fz = wp.cw_mul(gain, yz)
                fxa += fx
                fya += fy
                fza += fz
                # the partner's half, into its lanes l + dx of packet q (the same view)
                partner_shifted[g, half + 0, q] = partner_shifted[g, half + 0, q] - fx
                partner_shifted[g, half + 1, q] = partner_shifted[g, half + 1, q] - fy
                partner_shifted[g, half + 2, q] = partner_shifted[g, half + 2, q] - fz
                if changed > 0:  # a break or a yield (rare): the packet, and both directed slots as the pair kernel
                    mirror[p, m] = new_sp
                    slots = own[m, p]
                    back = rev[m, p]
                    for l in range(wp.static(LANES)):
                        if new_sp[l] != sp[l]:
                            stretch[slots[l]] = new_sp[l]
                            stretch[back[l]] = new_sp[l]
                            if new_sp[l] >= scalar(BROKEN_BELOW):
                                j = ids[l] + linear[m]
                                broken_partner[parity, j] = broken_partner[parity, j] + 1
                                quanta += damage_quanta(1, bond_count[j])
        acc_own[0, p] = fxa
        acc_own[1, p] = fya
        acc_own[2, p] = fza
        total = int(0)
        for l in range(wp.static(LANES)):
            if newly[l] > 0:
                i = ids[l]
                broken[i] = broken[i] + newly[l]
                quanta += damage_quanta(newly[l], bond_count[i])
                total += newly[l]
        if total > 0:
            broken_total[chunk] = broken_total[chunk] + wp.int64(2 * total)  # directed bonds, as on CUDA
            damage_sum[chunk] = damage_sum[chunk] + quanta

    return packet_forces


@functools.cache
def pack_kernels(scalar):
    vec3 = wp.types.vector(3, scalar)

    @wp.kernel(module="unique", enable_backward=False)
    def pack(u: wp.array(dtype=vec3), point_lane: wp.array(dtype=wp.int32), lanes: wp.array2d(dtype=scalar)):
        i = wp.tid()
        at = point_lane[i]
        d = u[i]
        lanes[0, at] = d[0]
        lanes[1, at] = d[1]
        lanes[2, at] = d[2]

    vecn, veci = packet_types(scalar)

    @wp.kernel(module="unique", enable_backward=False)
    def unpack(point_id: wp.array(dtype=veci), halo: wp.int32, own: wp.array2d(dtype=vecn),
               partner: wp.array2d(dtype=vecn), broken_partner: wp.array2d(dtype=wp.int32), acc: wp.array(dtype=vec3),
               broken: wp.array(dtype=wp.int32)):
        """acc = the own half + both chunk parities' partner halves, a packet at a time (eight lanes
        in a vector, then to their points), broken += both parities' counts; the partner buffers
        zeroed for the next step."""
        p = wp.tid() + halo
        ax = own[0, p] + partner[0, p] + partner[3, p]
        ay = own[1, p] + partner[1, p] + partner[4, p]
        az = own[2, p] + partner[2, p] + partner[5, p]
        for k in range(6):
            partner[k, p] = vecn()
        ids = point_id[p]
        for l in range(wp.static(LANES)):
            i = ids[l]
            if i >= 0:
                acc[i] = vec3(ax[l], ay[l], az[l])
                broken[i] = broken[i] + broken_partner[0, i] + broken_partner[1, i]
                broken_partner[0, i] = 0
                broken_partner[1, i] = 0

    @wp.kernel(module="unique", enable_backward=False)
    def gather(own: wp.array2d(dtype=veci), stretch: wp.array(dtype=scalar), mirror: wp.array2d(dtype=vecn)):
        """The plastic stretch per packet and offset from the per-slot one (flat); broken where no bond."""
        m, p = wp.tid()
        slots = own[m, p]
        v = vecn()
        for l in range(wp.static(LANES)):
            v[l] = wp.where(slots[l] >= 0, stretch[wp.max(slots[l], 0)], scalar(BROKEN_STRETCH))
        mirror[p, m] = v

    return pack, unpack, gather



def packet_stretch_of(state, plan: PacketPlan) -> PacketStretch:
    """`state`'s copy of its plastic stretch for `plan`, made at its first use and gathered again
    where the state's per-slot arrays were written since (State.bond_state_changed)."""
    mirror = state.packet_stretch
    source = state.plastic_stretch
    if mirror is None or mirror.plan is not plan or mirror.source is not source:
        flat = wp.array(ptr=source.ptr, dtype=source.dtype, shape=(source.size,), device=source.device, copy=False)
        mirror = state.packet_stretch = PacketStretch(plan, source, flat, wp.empty(
            plan.own.shape[::-1], dtype=plan.u.dtype, device=source.device))
    if not mirror.synced:
        gather = pack_kernels(source.dtype)[2]
        wp.launch(gather, dim=plan.own.shape, inputs=[plan.own, mirror.flat], outputs=[mirror.array],
                  device=source.device)
        mirror.synced = True
    return mirror
