"""What one flush of the series costs the host: `SeriesWriter.append` of the rows of one flush
interval (the ice case: 0.1 s of ice at dt = 1e-4 s, 1000 rows) into a results.h5 with the ice
case's datasets, timed over many flushes, in the calling thread: what the device would wait for if the
runner's writer did not append on a thread of its own.

    python benchmarks/flush_cost.py [--rows 1000] [--flushes 50]
"""
import argparse
import pathlib
import tempfile
import time

import h5py
import numpy as np

from warp_pd.config import load_scenario
from warp_pd.io.hdf5_writer import SeriesWriter
from warp_pd.runner import RunOptions, run_scenario

ap = argparse.ArgumentParser()
ap.add_argument("--rows", type=int, default=1000, help="rows per flush")
ap.add_argument("--flushes", type=int, default=50)
args = ap.parse_args()

# The ice case's datasets and units, from a run of two steps.
out = pathlib.Path(tempfile.mkdtemp())
run_scenario(load_scenario("ice_column", ["time.duration_s=0.0002"]), RunOptions(device="cpu", out_dir=out / "r", quiet=True))
with h5py.File(out / "r" / "results.h5", "r") as f:
    units = {}

    def collect(name, obj):  # visititems stops at the first non-None return
        if isinstance(obj, h5py.Dataset):
            units[name] = (obj.attrs["units"], obj.attrs["description"])

    f.visititems(collect)
writer = SeriesWriter(out / "series.h5", units, {})
rows = {name: np.arange(args.rows, dtype=np.float64) for name in units}
spent = []
for _ in range(args.flushes):
    t0 = time.perf_counter()
    writer.append(rows)
    spent.append(time.perf_counter() - t0)
print(f"{len(units)} datasets, {args.rows} rows a flush: median {np.median(spent) * 1e3:.2f} ms, "
      f"min {min(spent) * 1e3:.2f} ms per append, {args.flushes} flushes")
