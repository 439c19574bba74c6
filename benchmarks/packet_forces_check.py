"""One evaluation of the packet kernel (numerics.bond_evaluation = packets) against the pair kernel
on the same settled state: forces, breaks and stretch, then both timed (one thread)."""
import dataclasses, time, os
import numpy as np
import warp as wp
from warp_pd.warp_start import quiet_warp
quiet_warp(); wp.init()
import warp_pd.kernels.bonds as bonds
from warp_pd.bench import _precompress, block_scenario
from warp_pd.model import build_model
from warp_pd.solver import Solver
from warp_pd.packet_plan import plan_packets
size = int(os.environ.get("SIZE", "10000")); steps = int(os.environ.get("STEPS", "300"))
config = block_scenario(size, "float32")
config = dataclasses.replace(config, numerics=dataclasses.replace(config.numerics, cpu_threads=1, bond_evaluation="pairs"))
model = build_model(config, "cpu")
with Solver(model, config.numerics, config.output.series_every_steps) as solver:
    state = solver.new_state(history_rows=200)
    _precompress(model, state)
    for _ in range(steps):
        solver.step(state, config.time.dt_s)
    sp0 = state.plastic_stretch.numpy().copy(); bc0 = state.broken_count.numpy().copy()
    bonds.eval_pair_forces(model, state, solver.plan)
    a1 = state.acc.numpy().copy(); s1 = state.plastic_stretch.numpy().copy(); b1 = state.broken_count.numpy().copy()
    t1 = int(state.broken_total.numpy().sum()); d1 = int(state.damage_sum.numpy().sum())
    state.plastic_stretch.assign(sp0); state.broken_count.assign(bc0)
    pk = plan_packets(model, 1)
    plan = dataclasses.replace(solver.plan, packet_plan=pk, pool=None)
    state.broken_total.zero_(); state.damage_sum.zero_()
    state.broken_total = wp.zeros(pk.n_bands, dtype=wp.int64, device="cpu"); state.damage_sum = wp.zeros(pk.n_bands, dtype=wp.int64, device="cpu")
    bonds.eval_packet_forces(model, state, plan)
    a2 = state.acc.numpy().copy(); s2 = state.plastic_stretch.numpy().copy(); b2 = state.broken_count.numpy().copy()
    print("acc rel", np.abs(a1 - a2).max() / np.abs(a1).max(), "broken new pairs", int((b1 - bc0).sum()), "packets", int((b2 - bc0).sum()),
          "stretch equal", np.array_equal(s1, s2), "n diff", int((s1 != s2).sum()), "damage pk", int(state.damage_sum.numpy().sum()))
    w = np.argwhere(s1 != s2)[:5]
    for k, i in w: print(k, i, s1[k, i], s2[k, i], sp0[k, i])
    for name, f in (("pairs", lambda: bonds.eval_pair_forces(model, state, solver.plan)), ("packets", lambda: bonds.eval_packet_forces(model, state, plan))):
        f(); ts = []
        for _ in range(5):
            t = time.perf_counter()
            for _ in range(10): f()
            ts.append((time.perf_counter() - t) * 100)
        print(name, ["%.2f" % x for x in ts])
