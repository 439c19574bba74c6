"""The packet kernel (numerics.bond_evaluation = 'packets') against the pair kernel on one settled
state of the bench's block: the forces, breaks and stretches of one evaluation from the same
state, then both evaluations timed in turn on one thread. `--slp-cap` compiles the packets with
Warp's default CPU flags, which cap the SLP vectorizer's tree depth (kernels/packets.py:
_simd_flags), to time what the cap costs.

    python benchmarks/packet_forces_check.py --size 10000 --settle 300 --rounds 5
"""
import argparse
import dataclasses
import time

import numpy as np
import warp as wp

from warp_pd.warp_start import quiet_warp

quiet_warp()
wp.init()
from warp_pd.bench import _precompress, block_scenario  # noqa: E402
from warp_pd.kernels import packets as packets_module  # noqa: E402
from warp_pd.kernels.bonds import eval_bond_forces  # noqa: E402
from warp_pd.kernels.types import BROKEN_BELOW  # noqa: E402
from warp_pd.model import build_model  # noqa: E402
from warp_pd.packet_plan import plan_packets  # noqa: E402
from warp_pd.solver import Solver  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--size", type=int, default=10000, help="block size [points]")
ap.add_argument("--settle", type=int, default=300, help="steps (pair kernel) before the comparison")
ap.add_argument("--rounds", type=int, default=5)
ap.add_argument("--slp-cap", action="store_true", help="the packets with Warp's default CPU flags")
args = ap.parse_args()
if args.slp_cap:
    packets_module._simd_flags = lambda: wp.config.cpu_compiler_flags

config = block_scenario(args.size, "float32")
config = dataclasses.replace(config, numerics=dataclasses.replace(config.numerics, cpu_threads=1,
                                                                  bond_evaluation="pairs"))
model = build_model(config, "cpu")
with Solver(model, config.numerics, config.output.series_every_steps) as solver:
    state = solver.new_state(history_rows=200)
    _precompress(model, state)
    for _ in range(args.settle):
        solver.step(state, config.time.dt_s)
    packets = dataclasses.replace(solver.plan, packet_plan=plan_packets(model, 1), pool=None)
    # the broken-bond counters have a slot per band, and the two plans cut different bands
    slots = max(solver.plan.partitions, packets.partitions)
    state.broken_total, state.damage_sum = (wp.zeros(slots, dtype=wp.int64, device="cpu") for _ in range(2))
    saved = [a.numpy().copy() for a in (state.plastic_stretch, state.broken_count)]
    results = {}
    for name, plan in (("pairs", solver.plan), ("packets", packets)):
        state.plastic_stretch.assign(saved[0])
        state.broken_count.assign(saved[1])
        state.bond_state_changed()
        eval_bond_forces(model, state, plan)
        results[name] = [a.numpy().copy() for a in (state.acc, state.plastic_stretch, state.broken_count)]
    (a1, s1, b1), (a2, s2, b2) = results["pairs"], results["packets"]
    print(f"block of {model.n_points:,} points, {model.n_bonds:,} directed bonds; one evaluation from the same state:")
    per_slot, copy = (a.size * wp.types.type_size_in_bytes(a.dtype) / 2**20
                      for a in (state.plastic_stretch, state.packet_stretch.array))
    print(f"  the plastic stretch: {per_slot:.1f} MiB per slot, {copy:.1f} MiB the packets' copy")
    # Lanes the packet kernel evaluates: every lane of an offset's packet with one intact bond.
    live = state.packet_stretch.array.numpy() < BROKEN_BELOW  # (packets, offsets, lanes); no bond reads broken
    evaluated = live.any(axis=-1)
    print(f"  offset packets: {evaluated.mean():.1%} evaluated (one intact lane or more); of their lanes "
          f"{live[evaluated].mean():.1%} intact bonds, {int(live.sum()):,} intact bonds in all")
    per_packet = np.bincount(live[evaluated].sum(axis=-1), minlength=9)[1:] / evaluated.sum()
    print("  evaluated offset packets by intact lanes 1..8: " + ", ".join(f"{x:.1%}" for x in per_packet))
    print(f"  max |acc difference| / max |acc| = {np.abs(a1 - a2).max() / np.abs(a1).max():.2e}; "
          f"points' broken bonds equal: {np.array_equal(b1, b2)} ({int((b1 - saved[1]).sum())} new); "
          f"plastic stretches equal: {np.array_equal(s1, s2)}")
    times = {"pairs": [], "packets": []}
    for _ in range(args.rounds):
        for name, plan in (("pairs", solver.plan), ("packets", packets)):
            t0 = time.perf_counter()
            for _ in range(10):
                eval_bond_forces(model, state, plan)
            times[name].append((time.perf_counter() - t0) / 10 * 1e3)
    for name, t in times.items():
        print(f"  {name}: ms per evaluation {', '.join(f'{x:.2f}' for x in t)}; min {min(t):.2f}")
    print(f"  packets / pairs (mins): {min(times['packets']) / min(times['pairs']):.3f}")
