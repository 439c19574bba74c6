"""Blocks of 256 threads of each built-in scene's bond launch on CUDA, against the 3 x 132 that an
H100 holds at once at 80 registers (kernels/bonds.py: bond_registers). The lanes are
warp_pd.launch_plan.choose_bond_lanes's CUDA rule, restated here so that it runs without a GPU;
the launch adds its lead warp (LEAD_THREADS). python one_wave.py"""
import warp as wp

wp.config.quiet = True
from warp_pd.config import load_scenario  # noqa: E402
from warp_pd.launch_plan import CUDA_THREADS_WANTED, MIN_SLOTS_PER_THREAD  # noqa: E402
from warp_pd.model import build_model  # noqa: E402
from warp_pd.kernels.structure import LEAD_THREADS  # noqa: E402

for name in ("ice_column", "ice_column_crushing", "three_point_bending", "bar"):
    m = build_model(load_scenario(name, []).config, "cpu")
    lanes = 1
    while lanes < 32 and m.n_points * lanes < CUDA_THREADS_WANTED and m.max_bonds >= MIN_SLOTS_PER_THREAD * 2 * lanes:
        lanes *= 2
    blocks = -(-(m.n_points * lanes + LEAD_THREADS) // 256)
    print(f"{name}: {m.n_points} points, {lanes} lanes, {blocks} blocks, one wave at 80: {blocks <= 3 * 132}")
