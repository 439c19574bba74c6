"""The CPU's bond-force launchers: each bond evaluated once, in bands of points shared by the
threads (kernels/pairs.py), or eight points at a time in packets (kernels/packets.py). The same
forces, breaks and yields as the directed kernel (kernels/bonds.py), which dispatches to them."""

from .launch import LaunchPlan, launch, launch_together
from .packets import pack_kernels, packet_force_kernel, packet_stretch_of
from .pairs import pair_force_kernel
from .types import ModelArrays, StateArrays


def pair_force_launch(model: ModelArrays, state: StateArrays, plan: LaunchPlan):
    """(kernel, inputs, outputs) of the pair kernel; each band's launch adds its point order and
    the band size to the inputs."""
    m, pairs = model, plan.pair_plan
    kernel = pair_force_kernel(m.scalar, m.parabolic, m.plastic, m.damage, m.breaks_in_compression,
                               m.unbreakable is not None, m.broken_bonds_push, m.bond_factor is not None,
                               stencil=m.stencil is not None)
    inputs = [m.x0, state.u, m.partner_input, m.bond_count, pairs.reverse, pairs.first_upper,
              *m.layout_inputs, *m.pair_layout_inputs, state.bond_alive, state.plastic_stretch, m.unbreakable,
              m.bond_factor, m.c0, m.inv_delta2, m.volume_m3, 1.0 / m.density_kg_m3, m.s0, m.sc, m.s_yield, m.s_cap]
    return kernel, inputs, [state.acc, state.broken_count, state.broken_total, state.damage_sum]


def eval_pair_forces(model: ModelArrays, state: StateArrays, plan: LaunchPlan) -> None:
    """The same as the directed kernel, each bond evaluated once (kernels/pairs.py): the bands
    of each phase run on the CPU threads at once, the phases one after the other."""
    kernel, inputs, outputs = pair_force_launch(model, state, plan)
    band_size = plan.pair_plan.band_size
    state.acc.zero_()  # both ends of a bond add into it

    def launch_band(order):
        launch(kernel, order.shape[0], inputs + [order, band_size], outputs, model.device, state)

    for launches in plan.pair_plan.phases:
        launch_together(plan.pool, launch_band, launches)


def eval_packet_forces(model, state, plan) -> None:
    """acc <- the bond forces over density, through the packets: the stretch's copy gathered where
    the state's is new or was written (State.bond_state_changed), pack u, every chunk on the CPU
    threads at once (kernels/packets.py), unpack."""
    m, pk = model, plan.packet_plan
    pack, unpack, _ = pack_kernels(m.scalar)
    d = m.device
    mirror = packet_stretch_of(state, pk)
    launch(pack, m.n_points, [state.u, pk.point_lane], [pk.u_lanes], d, state)
    kernel = packet_force_kernel(m.scalar, m.parabolic, m.breaks_in_compression, m.unbreakable is not None,
                                 pk.reach_x)
    inputs = [pk.reference, pk.u, pk.u_shifted, pk.group, pk.delta, pk.linear, pk.own, pk.rev, pk.point_id,
              m.bond_count, m.unbreakable, mirror.flat, mirror.array, m.c0, m.inv_delta2, m.volume_m3,
              1.0 / m.density_kg_m3, m.s0, m.sc, m.s_yield, pk.halo]
    outputs = [pk.acc_own, pk.partner_shifted, pk.broken_partner, state.broken_count, state.broken_total,
               state.damage_sum]

    def launch_chunks(order):
        launch(kernel, order.shape[0], inputs + [order, pk.chunk_size], outputs, d, state)

    launch_together(plan.pool, launch_chunks, pk.launches)
    real_packets = pk.u.shape[1] - 2 * pk.halo
    launch(unpack, real_packets, [pk.point_id, pk.halo, pk.acc_own, pk.acc_partner, pk.broken_partner],
           [state.acc, state.broken_count], d, state)
