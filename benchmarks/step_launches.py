"""What the CPU step's launches cost: each launch packed anew by wp.launch against replayed
from a recording (kernels/launch.py), and the integrator and the relocation contact as one
kernel or two (kernels/integrate.py), on the 1e4 block and the ice case, rounds interleaved
in one process. Then the parts of the 1e4 block's step: one pair-kernel launch of a single
point packed and replayed [us], the bond forces on 1 and 2 threads and the integrator [ms].

    python benchmarks/step_launches.py --rounds 3 --steps 300
"""
import argparse
import dataclasses
import time

import warp as wp

from warp_pd.warp_start import quiet_warp

quiet_warp()
wp.init()
import warp_pd.kernels.launch as launches  # noqa: E402
from warp_pd.bench import _precompress, block_scenario, ice_scenario  # noqa: E402
from warp_pd.kernels.bonds import eval_bond_forces  # noqa: E402
from warp_pd.kernels.cpu_bonds import pair_force_launch  # noqa: E402
from warp_pd.kernels.integrate import integrate  # noqa: E402
from warp_pd.model import build_model  # noqa: E402
from warp_pd.solver import Solver  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--rounds", type=int, default=3)
ap.add_argument("--steps", type=int, default=300)
args = ap.parse_args()

recorded = launches.RecordedLaunches.launch


def packed(self, kernel, dim, inputs, outputs, device):
    wp.launch(kernel, dim=dim, inputs=inputs, outputs=outputs, device=device)


VARIANTS = {"packed, 2 kernels": (packed, False), "recorded, 2 kernels": (recorded, False),
            "recorded, fused": (recorded, True)}
cases = {"block 1e4": block_scenario(10_000, "float32"), "ice_column": ice_scenario("float32")}
models = {name: build_model(cfg, "cpu") for name, cfg in cases.items()}
times = {}
for _ in range(args.rounds):
    for case, cfg in cases.items():
        for variant, (how, fused) in VARIANTS.items():
            launches.RecordedLaunches.launch = how
            with Solver(models[case], cfg.numerics, fused=fused) as solver:
                state = solver.new_state()
                _precompress(models[case], state)
                for _ in range(20):
                    solver.step(state, cfg.time.dt_s)
                t0 = time.perf_counter()
                for _ in range(args.steps):
                    solver.step(state, cfg.time.dt_s)
                times.setdefault((case, variant), []).append((time.perf_counter() - t0) / args.steps * 1e3)
print("| case | " + " | ".join(VARIANTS) + " |")
print("|---|" + "---|" * len(VARIANTS))
for case in cases:
    cells = []
    for variant in VARIANTS:
        t = times[(case, variant)]
        cells.append(", ".join(f"{x:.2f}" for x in t) + f"; **{min(t):.2f}**")
    print(f"| {case} ms/step (rounds; min) | " + " | ".join(cells) + " |")


def per_call(f, reps: int) -> float:
    """Seconds per call of f, after one call to warm up."""
    f()
    t0 = time.perf_counter()
    for _ in range(reps):
        f()
    return (time.perf_counter() - t0) / reps


launches.RecordedLaunches.launch = recorded
cfg = cases["block 1e4"]
print("\n| part of the block 1e4 step | time |\n|---|---|")
for threads in (1, 2):
    # the pair kernel by name: 'auto' takes the packets, whose launches this table does not time
    c = dataclasses.replace(cfg, numerics=dataclasses.replace(cfg.numerics, cpu_threads=threads,
                                                              bond_evaluation="pairs"))
    m = models["block 1e4"]
    with Solver(m, c.numerics) as solver:
        state = solver.new_state()
        _precompress(m, state)  # the same stretched block every call: no bond breaks twice
        ms = per_call(lambda: eval_bond_forces(m, state, solver.plan), args.steps) * 1e3
        print(f"| bond forces (pairs), {threads} thread{'s' * (threads > 1)} | {ms:.2f} ms |")
        if threads == 1:
            ms = per_call(lambda: integrate(m, state, 1, cfg.time.dt_s), args.steps) * 1e3
            print(f"| integrator | {ms:.3f} ms |")
            kernel, inputs, outputs = pair_force_launch(m, state, solver.plan)
            inputs = inputs + [wp.array([0], dtype=wp.int32, device="cpu"), solver.plan.pair_plan.band_size]
            for how in ("packed", "recorded"):
                launches.RecordedLaunches.launch = packed if how == "packed" else recorded
                fresh = launches.RecordedLaunches()
                us = per_call(lambda: fresh.launch(kernel, 1, inputs, outputs, "cpu"), 2000) * 1e6
                args_n = len(inputs) + len(outputs)
                print(f"| one pair-kernel launch of one point ({args_n} arguments), {how} | {us:.1f} us |")
            launches.RecordedLaunches.launch = recorded
