"""Compare two runs of the same scenario (e.g. on the CPU and on CUDA).

    python benchmarks/compare_runs.py RUN_DIR_A RUN_DIR_B [--until 0.03 0.05 1.0]

Prints the summaries' load statistics side by side and, for each time T, the largest
difference in the structure's displacement up to T relative to its largest value; with
`--window W`, each run's mean ice load, mean count of points in contact and unloaded share
(F <= 0) over consecutive windows of W seconds, to see when two runs part.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from warp_pd.io.hdf5_writer import open_results

KEYS = ["F_max_N", "F_mean_N", "u_max_m", "broken_bonds", "device_name"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--until", type=float, nargs="*", default=[0.03, 0.05, 0.1, 0.5, 1.0])
    ap.add_argument("--structure", default="structure")
    ap.add_argument("--window", type=float, default=0.0, help="window of the per-window means [s]; 0: none")
    args = ap.parse_args()
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (args.a, args.b))
    print(f"| quantity | {args.a.name} | {args.b.name} |\n|---|---|---|")
    for k in KEYS:
        print(f"| {k} | {sa.get(k)} | {sb.get(k)} |")
    with open_results(args.a / "results.h5") as fa, open_results(args.b / "results.h5") as fb:
        t = fa["time"][:]
        ua, ub = fa[f"{args.structure}/u"][:], fb[f"{args.structure}/u"][:]
        series = [(f[f"{args.structure}/force"][:], f[f"{args.structure}/contacts"][:]) for f in (fa, fb)]
    n = min(len(ua), len(ub))
    for end in args.until:
        m = t[:n] <= end + 1e-12
        if m.any():
            rel = np.abs(ua[:n][m] - ub[:n][m]).max() / max(np.abs(ua[:n][m]).max(), 1e-300)
            print(f"max |u_a - u_b| / max |u_a| up to {end:g} s: {rel:.3g}")
    if args.window > 0:
        print_windows(t[:n], [(f[:n], c[:n]) for f, c in series], args.window, (args.a.name, args.b.name))


def print_windows(t, series, window_s: float, names) -> None:
    """Per window [k W, (k + 1) W): mean F [N], mean points in contact, share of rows with F <= 0."""
    print(f"\n| window [s] | {names[0]}: F mean [N], contacts, unloaded | {names[1]}: the same |\n|---|---|---|")
    for k in range(int(np.ceil(t[-1] / window_s - 1e-9))):
        m = (t >= k * window_s) & (t < (k + 1) * window_s)
        cells = [f"{f[m].mean():.0f}, {c[m].mean():.2f}, {(f[m] <= 0).mean():.2f}" for f, c in series]
        print(f"| {k * window_s:g}-{(k + 1) * window_s:g} | {cells[0]} | {cells[1]} |")


if __name__ == "__main__":
    main()
