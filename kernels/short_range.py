"""Short-range contact between points, so that crushed ice keeps carrying load.

A pair of points with no intact bond between them (a broken bond, or points that were never
neighbours: fragments meeting) repels once closer than its contact distance
d_ij = min(0.9 |x0_j - x0_i|, d_max) (EMU, LAMMPS `peri`: a broken bond at rest is not pushed
apart; it must first be shortened by 10%). The force on i per unit volume is
k V_j (d_ij - r) / delta along -(y_j - y_i)/r, k = stiffness_ratio x 18 K / (pi delta^4).
With friction mu, the pair's tangential slip v_t is resisted by
min(mu |F_n|, m |v_t| / (4 dt)): Coulomb's law, except that friction never does more than
halve a pair's slip in one step (it cannot reverse it, so it only dissipates).

Each point evaluates its own pairs, from the same positions with the same arithmetic from
either end, so forces balance without atomics and sums are the same bits on every run.

Candidates come from a Verlet list: every pair within d_max + skin of each other when the
list was built, found by binning the current positions in cells of the list radius
(kernels/cell_buckets.py: plain kernels, so the rebuild can sit in a CUDA graph's conditional
node), held per point in
ascending partner order (so the sums do not depend on when the list was built), each with
the slot of its bond, if it has one. The list stays valid until a point has moved half the
skin since the build; a flag set by `check_skin` then makes the next step rebuild it.
"""


import functools
from dataclasses import dataclass

import warp as wp

from .cell_buckets import CellBuckets, bucket_of, build_cell_buckets, cell_of, new_cell_buckets
from .launch import LaunchPlan, launch_together
from .types import BROKEN_BELOW, ModelArrays, StateArrays, vec3_of

# Contact distance of a broken bond over its reference length (EMU, LAMMPS).
BROKEN_BOND_CONTACT_FRACTION = 0.9


@dataclass
class PairList:
    """The Verlet list of contact candidates and its bookkeeping (device arrays)."""

    buckets: CellBuckets  # the points binned by cell at the last build
    radius_m: float  # list radius d_max + skin [m]
    capacity: int  # candidates per point
    positions: wp.array  # vec3 float32, positions at the last build (the binned points) [m]
    built_at: wp.array  # positions at the last build, in the model's precision [m]
    partner: wp.array  # int32 (n * capacity), point-major, ascending within each point
    bond_slot: wp.array  # int32 (n * capacity): the slot number k at i of bond (i, j), or -1 if never bonded
    count: wp.array  # int32 per point, candidates held
    rebuild: wp.array  # int32[1], 1 when the next step must rebuild the list
    builds: wp.array  # int32[1], builds so far
    needed: wp.array  # int32[1], the most candidates any point had at a build (> capacity: overflow)


def new_pair_list(n_points: int, scalar, radius_m: float, capacity: int, device) -> PairList:
    slots = max(n_points * capacity, 1)
    if slots > 2**31 - 1:  # the list is flat, indexed i * capacity + k in 32 bits
        raise OverflowError(f"short-range contact: {n_points:,} points x {capacity} candidates is above the "
                            "2^31-1 entries its list addresses; lower contact.pair_capacity or coarsen the lattice")
    buckets = new_cell_buckets(n_points, radius_m, capacity, device)
    return PairList(buckets=buckets, radius_m=radius_m, capacity=capacity,
                    positions=wp.zeros(n_points, dtype=wp.vec3, device=device),
                    built_at=wp.zeros(n_points, dtype=vec3_of(scalar), device=device),
                    partner=wp.zeros(slots, dtype=wp.int32, device=device),
                    bond_slot=wp.zeros(slots, dtype=wp.int32, device=device),
                    count=wp.zeros(n_points, dtype=wp.int32, device=device),
                    rebuild=wp.ones(1, dtype=wp.int32, device=device),
                    builds=wp.zeros(1, dtype=wp.int32, device=device),
                    needed=wp.zeros(1, dtype=wp.int32, device=device))


@functools.cache
def pair_list_kernels(scalar):
    vec3 = vec3_of(scalar)

    @wp.kernel(module="unique", enable_backward=False)
    def gather_positions(x0: wp.array(dtype=vec3), u: wp.array(dtype=vec3), positions: wp.array(dtype=wp.vec3),
                         built_at: wp.array(dtype=vec3)):
        i = wp.tid()
        y = x0[i] + u[i]
        positions[i] = wp.vec3(y)
        built_at[i] = y

    @wp.kernel(module="unique", enable_backward=False)
    def fill_pairs(
        positions: wp.array(dtype=wp.vec3),
        radius: float,
        inv_cell: float,
        bucket_mask: wp.uint32,
        bucket_capacity: wp.int32,
        bucket_count: wp.array(dtype=wp.int32),
        bucket_points: wp.array(dtype=wp.int32),
        capacity: wp.int32,
        bond_partner: wp.array2d(dtype=wp.int32),
        bond_count: wp.array(dtype=wp.int32),
        partner: wp.array(dtype=wp.int32),
        bond_slot: wp.array(dtype=wp.int32),
        count: wp.array(dtype=wp.int32),
        needed: wp.array(dtype=wp.int32),
        rebuild: wp.array(dtype=wp.int32),
        builds: wp.array(dtype=wp.int32),
    ):
        i = wp.tid()
        base = i * capacity
        p = positions[i]
        home = cell_of(p, inv_cell)  # the cells' edge is the radius: the 27 around p cover it
        c = int(0)
        for n in range(27):
            cell = home + wp.vec3i(n % 3 - 1, (n / 3) % 3 - 1, n / 9 - 1)
            b = bucket_of(cell, bucket_mask)
            for e in range(wp.min(bucket_count[b], bucket_capacity)):
                j = bucket_points[b * bucket_capacity + e]
                q = positions[j]
                # Only the cell asked for: a bucket shared by several cells holds others too.
                if j != i and cell_of(q, inv_cell) == cell and wp.length(q - p) <= radius:
                    if c < capacity:
                        k = c  # insertion sort: ascending partners, whatever order the buckets give
                        while k > 0 and partner[base + k - 1] > j:
                            partner[base + k] = partner[base + k - 1]
                            k -= 1
                        partner[base + k] = j
                    c += 1
        held = wp.min(c, capacity)
        count[i] = held
        if c > capacity:
            wp.atomic_max(needed, 0, c)
        # The slot of each candidate's bond: a binary search of i's sorted bond partners.
        n_bonds = bond_count[i]
        for k in range(held):
            jj = partner[base + k]
            lo = int(0)
            hi = n_bonds
            while lo < hi:
                mid = (lo + hi) / 2
                if bond_partner[mid, i] < jj:
                    lo = mid + 1
                else:
                    hi = mid
            slot = int(-1)
            if lo < n_bonds:
                if bond_partner[lo, i] == jj:
                    slot = lo
            bond_slot[base + k] = slot
        if i == 0:
            rebuild[0] = 0
            builds[0] = builds[0] + 1

    @wp.kernel(module="unique", enable_backward=False)
    def check_skin(x0: wp.array(dtype=vec3), u: wp.array(dtype=vec3), built_at: wp.array(dtype=vec3),
                   half_skin_sq: scalar, rebuild: wp.array(dtype=wp.int32)):
        i = wp.tid()
        moved = x0[i] + u[i] - built_at[i]
        if wp.dot(moved, moved) > half_skin_sq:
            rebuild[0] = 1

    return gather_positions, fill_pairs, check_skin


@functools.cache
def contact_force_kernel(scalar, damage: bool, flags: bool, friction: bool):
    """flags: broken bonds are marked by a flag array (else by BROKEN_STRETCH in the plastic
    stretch); without damage every bond holds, so bonded pairs never touch."""
    vec3 = vec3_of(scalar)

    @wp.kernel(module="unique", enable_backward=False)
    def contact_forces(
        x0: wp.array(dtype=vec3),
        u: wp.array(dtype=vec3),
        v: wp.array(dtype=vec3),
        partner: wp.array(dtype=wp.int32),
        bond_slot: wp.array(dtype=wp.int32),
        count: wp.array(dtype=wp.int32),
        capacity: wp.int32,
        alive: wp.array2d(dtype=wp.uint8),
        plastic_stretch: wp.array2d(dtype=scalar),
        d_max: scalar,
        stiffness: scalar,
        mu: scalar,
        inv_4dt: scalar,
        first_point: wp.int32,
        acc: wp.array(dtype=vec3),
    ):
        i = wp.tid() + first_point
        base = i * capacity
        x_i = x0[i]
        u_i = u[i]
        a = vec3()
        for k in range(count[i]):
            b = bond_slot[base + k]
            if b >= 0:
                if wp.static(not damage):
                    continue
                if wp.static(flags):
                    if alive[b, i] != wp.uint8(0):
                        continue
                else:
                    if plastic_stretch[b, i] < scalar(BROKEN_BELOW):
                        continue
            j = partner[base + k]
            xi = x0[j] - x_i
            y = xi + (u[j] - u_i)
            r = wp.length(y)
            d = wp.min(scalar(BROKEN_BOND_CONTACT_FRACTION) * wp.length(xi), d_max)
            if r < d and r > scalar(0.0):
                n = y / r
                push = stiffness * (d - r)  # acceleration of i away from j [m/s^2]
                a -= push * n
                if wp.static(friction):
                    slip = v[i] - v[j]
                    slip = slip - wp.dot(slip, n) * n
                    speed = wp.length(slip)
                    if speed > scalar(0.0):
                        a -= (wp.min(mu * push, speed * inv_4dt) / speed) * slip
        acc[i] = acc[i] + a

    return contact_forces


def build_pair_list(model: ModelArrays, state: StateArrays) -> None:
    """Rebuild the Verlet list from the current positions (clears the rebuild flag)."""
    m, pl = model, state.pairs
    gather, fill, _ = pair_list_kernels(m.scalar)
    wp.launch(gather, dim=m.n_points, inputs=[m.x0, state.u], outputs=[pl.positions, pl.built_at], device=m.device)
    grid = pl.buckets
    build_cell_buckets(grid, pl.positions)
    wp.launch(fill, dim=m.n_points,
              inputs=[pl.positions, pl.radius_m, grid.inv_cell, grid.mask, grid.capacity, grid.count, grid.points,
                      pl.capacity, m.bond_partner, m.bond_count],
              outputs=[pl.partner, pl.bond_slot, pl.count, pl.needed, pl.rebuild, pl.builds], device=m.device)


def update_pair_list(model: ModelArrays, state: StateArrays) -> None:
    """Rebuild the list where the skin criterion asked for it; a conditional node inside a CUDA graph."""
    wp.capture_if(state.pairs.rebuild, on_true=lambda: build_pair_list(model, state))


def check_skin(model: ModelArrays, state: StateArrays) -> None:
    """Flag a rebuild once any point has moved more than half the skin since the last build."""
    m, pl = model, state.pairs
    _, _, check = pair_list_kernels(m.scalar)
    half_skin = 0.5 * m.short_range.skin_m
    wp.launch(check, dim=m.n_points, inputs=[m.x0, state.u, pl.built_at, half_skin * half_skin],
              outputs=[pl.rebuild], device=m.device)


def eval_contact_forces(model: ModelArrays, state: StateArrays, plan: LaunchPlan, dt_s: float) -> None:
    """acc[i] += the short-range contact accelerations of point i (lane 0 of the partial sums)."""
    m, pl, sr = model, state.pairs, model.short_range
    kernel = contact_force_kernel(m.scalar, m.damage, state.bond_alive is not None, sr.friction > 0)
    inputs = [m.x0, state.u, state.v, pl.partner, pl.bond_slot, pl.count, pl.capacity, state.bond_alive,
              state.plastic_stretch, sr.distance_m, sr.stiffness_s2, sr.friction, 0.25 / dt_s]
    # Each point writes only its own entry: on the CPU the threads take contiguous ranges.
    parts = plan.cpu_threads if plan.pool is not None else 1
    bounds = [round(k * m.n_points / parts) for k in range(parts + 1)]

    def launch(part):
        wp.launch(kernel, dim=bounds[part + 1] - bounds[part], inputs=inputs + [bounds[part]], outputs=[state.acc],
                  device=m.device)

    launch_together(plan.pool, launch, range(parts))

