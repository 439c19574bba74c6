"""The packet kernel's launches in one step of the bench's block (CPU), one a thread (the packets
have one phase): each launch alone (one after another), then all together on the plan's threads
as the step runs them, to see what the second thread gains.

    python benchmarks/packet_phases.py --size 10000 --threads 2 --rounds 20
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
from warp_pd.kernels import bonds  # noqa: E402
from warp_pd.model import build_model  # noqa: E402
from warp_pd.solver import Solver  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--size", type=int, default=10000, help="block size [points]")
ap.add_argument("--threads", type=int, default=2)
ap.add_argument("--rounds", type=int, default=20, help="evaluations timed [-]")
args = ap.parse_args()

config = block_scenario(args.size, "float32", evaluation="packets")
config = dataclasses.replace(config, numerics=dataclasses.replace(config.numerics, cpu_threads=args.threads))
model = build_model(config, "cpu")
with Solver(model, config.numerics) as solver:
    state = solver.new_state(history_rows=200)
    _precompress(model, state)
    for _ in range(50):
        solver.step(state, config.time.dt_s)
    phases = [solver.plan.packet_plan.launches]  # one phase: every chunk at once
    shipped = bonds.launch_together
    alone, together = [], []

    def one_by_one(pool, launch_band, items):
        for item in items:
            t0 = time.perf_counter()
            launch_band(item)
            alone.append(time.perf_counter() - t0)

    def at_once(pool, launch_band, items):
        def timed(item):
            t0 = time.perf_counter()
            launch_band(item)
            return time.perf_counter() - t0
        t0 = time.perf_counter()
        each = [f.result() for f in [pool.submit(timed, item) for item in items]]
        together.append((time.perf_counter() - t0, each))

    try:
        for replacement in (one_by_one, at_once):
            bonds.launch_together = replacement
            for _ in range(args.rounds):
                bonds.eval_bond_forces(model, state, solver.plan)
    finally:
        bonds.launch_together = shipped
    launches = sum(len(p) for p in phases)
    solo = np.array(alone).reshape(args.rounds, launches).min(axis=0) * 1e3
    print(f"{model.n_points:,} points, {len(phases)} phases of {[len(p) for p in phases]} launches, "
          f"{args.threads} threads; ms, min over {args.rounds} evaluations")
    print(f"  each launch alone: {', '.join(f'{x:.3f}' for x in solo)}; sum {solo.sum():.3f}")
    walls = np.array([w for w, _ in together]).reshape(args.rounds, len(phases)).min(axis=0) * 1e3
    each = np.array([e for _, e in together]).reshape(args.rounds, launches).min(axis=0) * 1e3
    print(f"  each launch beside the others of its phase: {', '.join(f'{x:.3f}' for x in each)}")
    print(f"  each phase's wall: {', '.join(f'{x:.3f}' for x in walls)}; sum {walls.sum():.3f}")
