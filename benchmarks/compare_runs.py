"""Compare two runs of the same scenario (e.g. on the CPU and on CUDA).

    python benchmarks/compare_runs.py RUN_DIR_A RUN_DIR_B [--until 0.03 0.05 1.0]

Prints the summaries' load statistics side by side and, for each time T, the largest
difference in the structure's displacement up to T relative to its largest value.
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
    args = ap.parse_args()
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (args.a, args.b))
    print(f"| quantity | {args.a.name} | {args.b.name} |\n|---|---|---|")
    for k in KEYS:
        print(f"| {k} | {sa.get(k)} | {sb.get(k)} |")
    with open_results(args.a / "results.h5") as fa, open_results(args.b / "results.h5") as fb:
        t = fa["time"][:]
        ua, ub = fa[f"{args.structure}/u"][:], fb[f"{args.structure}/u"][:]
    n = min(len(ua), len(ub))
    for end in args.until:
        m = t[:n] <= end + 1e-12
        if m.any():
            rel = np.abs(ua[:n][m] - ub[:n][m]).max() / max(np.abs(ua[:n][m]).max(), 1e-300)
            print(f"max |u_a - u_b| / max |u_a| up to {end:g} s: {rel:.3g}")


if __name__ == "__main__":
    main()
