"""Plain launches of the bond kernel on the bench's precompressed block, for ncu. python prof.py POINTS LAYOUT DEVICE"""
import sys
import warp as wp
wp.config.quiet = True
wp.init()
from warp_pd.bench import block_scenario, _precompress
from warp_pd.model import build_model
from warp_pd.solver import Solver
from warp_pd.kernels.bonds import eval_bond_forces
points, layout, device = int(sys.argv[1]), sys.argv[2], sys.argv[3]
cfg = block_scenario(points, "float32", layout=layout)
model = build_model(cfg, device)
with Solver(model, cfg.numerics, cfg.output.series_every_steps) as solver:
    state = solver.new_state(history_rows=10)
    _precompress(model, state)
    for _ in range(3):
        eval_bond_forces(model, state, solver.plan)
    wp.synchronize_device(device)
    print(model.bond_layout, model.n_bonds, solver.plan.lanes, "ok")
