"""The ice load on the structure against time, beside the paper's F_max and F_mean (Table 2):
the base case through the Python API, one figure.

    python examples/ice_load_history.py --duration 2 --device cuda --out runs/example
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import warp_pd  # noqa: E402
from warp_pd.reference import REFERENCES  # noqa: E402

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--duration", type=float, default=2.0, help="simulated seconds of ice [s]")
ap.add_argument("--device", default="cpu")
ap.add_argument("--out", default="runs/example", help="run directory (new or empty)")
args = ap.parse_args()

scenario = warp_pd.load("ice_column", {"time.duration_s": args.duration, "output.snapshot_interval_s": 0.0})
run = warp_pd.run(scenario, device=args.device, out=args.out)
t, force = run.time_s, run.series["structure/force"]
_, _, table2 = REFERENCES[scenario.config.scenario.reference]

fig, ax = plt.subplots(figsize=(9, 3.5))
ax.plot(t, force / 1e3, lw=0.6, label="warp-pd")
ax.axhline(run.summary["F_mean_N"] / 1e3, color="C0", ls="--", label=f"F_mean {run.summary['F_mean_N'] / 1e3:.2f} kN")
ax.axhline(table2["F_max_N"][0] / 1e3, color="k", ls=":", label=f"paper F_max {table2['F_max_N'][0] / 1e3:.1f} kN")
ax.axhline(table2["F_mean_N"][0] / 1e3, color="k", ls="--", label=f"paper F_mean {table2['F_mean_N'][0] / 1e3:.1f} kN")
ax.set(xlabel="time [s]", ylabel="ice load [kN]", title=f"ice_column, {args.duration:g} s on {run.summary['device_name']}")
ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
fig.tight_layout()
path = Path(args.out) / "ice_load_history.png"
fig.savefig(path, dpi=150)
print(f"F_max {run.summary['F_max_N'] / 1e3:.2f} kN, F_mean {run.summary['F_mean_N'] / 1e3:.2f} kN; figure: {path}")
