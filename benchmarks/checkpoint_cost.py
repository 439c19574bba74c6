"""Time and size of a checkpoint of the paper's ice case: its State, plus the time series of a
full 10 s run (100,000 rows of every dataset).

    python benchmarks/checkpoint_cost.py [--device cpu] [--points N] [--repeat 3]

With --points, the model is a free lattice block of about N points of the same ice (the
bench's block case) instead of the ice case: the largest checkpoint a card's memory allows.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from warp_pd.bench import block_scenario
from warp_pd.config import load_scenario
from warp_pd.io.checkpoint import write_checkpoint
from warp_pd.model import build_model
from warp_pd.runner import resolve_device
from warp_pd.series import SeriesLayout
from warp_pd.solver import Solver


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--points", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    config = block_scenario(args.points, "float32") if args.points else load_scenario("ice_column").config
    model = build_model(config, resolve_device(args.device))
    with Solver(model, config.numerics) as solver:
        state = solver.new_state(1000)
        units = SeriesLayout(model, solver.rows).units()
    out = Path(tempfile.mkdtemp())
    for label, rows in (("state only", 0), ("state + 10 s of series", 100_000)):
        series = {name: np.random.default_rng(0).random(rows) for name in units}
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            write_checkpoint(out, {k: a.numpy() for k, a in state.saved_arrays().items()}, {"step": 0}, series)
            wall = time.perf_counter() - t0
            size = os.path.getsize(out / "checkpoint.h5") / 1e6
            print(f"{label}: {wall:.3f} s, {size:.1f} MB ({model.device}, {model.n_points:,} points, "
                  f"{model.n_bonds:,} directed bonds)", flush=True)


if __name__ == "__main__":
    main()
