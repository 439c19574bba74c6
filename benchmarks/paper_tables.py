"""The paper's Tables 3-7 beside ours, from three sweeps of ice_column, and its claimed trends
marked as reproduced or not by our numbers.

    warp-pd sweep ice_column --device cuda --grid cylinders.structure.diameter_m=1.2,1.6,2.0,2.4 --out runs/sw/diameter
    warp-pd sweep ice_column --device cuda --grid body.layers=3,4,5,6 --out runs/sw/thickness
    warp-pd sweep ice_column --device cuda --grid cylinders.structure.speed_m_s=0.3,0.5,0.7,0.9 --out runs/sw/speed
    python benchmarks/paper_tables.py runs/sw
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from warp_pd.reference import JIA_JU_WANG_SWEEPS as PAPER
from warp_pd.sweep import read_table

COLS = [("F_max_N", 1e-3, "kN"), ("F_mean_N", 1e-3, "kN"), ("u_max_m", 1e3, "mm"), ("u_mean_m", 1e3, "mm")]


def table(rows, key, label, extra=()):
    cols = COLS + list(extra)
    head = [label] + [f"{c} ours / paper [{u}]" for c, _, u in cols]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in sorted(rows, key=lambda r: r[key]):
        ref = PAPER[key].get(r[key] if key != "layers" else int(r[key]), {})
        cells = [f"{r[key]:g}" + (f" ({r['T_m']:.3f} m)" if key == "layers" else "")]
        for c, s, _ in cols:
            p = ref.get(c)
            cells.append(f"{r[c] * s:.4g} / {p * s:.4g}" if p is not None else f"{r[c] * s:.4g} / -")
        print("| " + " | ".join(cells) + " |")
    print()


def trend(name, xs, ys, sign=+1):
    """Reproduced if the Spearman-like sign agreement is total: every step moves the claimed way."""
    order = np.argsort(xs)
    steps = np.sign(np.diff(np.asarray(ys)[order])) * sign
    verdict = "reproduced" if np.all(steps > 0) else ("partly (not monotone)" if steps.sum() > 0 else "not reproduced")
    print(f"- {name}: {verdict} ({', '.join(f'{y:.4g}' for y in np.asarray(ys)[order])})")


def main():
    root = Path(sys.argv[1])
    sweeps = {k: [r for r in read_table(root / k) if r["status"] != "failed"] for k in ("diameter", "thickness", "speed")}
    d, t, v = sweeps["diameter"], sweeps["thickness"], sweeps["speed"]
    device = {r.get("device_name") for s in sweeps.values() for r in s}
    print(f"Device: {', '.join(sorted(map(str, device)))}; duration {d[0]['duration_s']:g} s per case\n")
    print("Tables 3-4 (structure diameter D, T = 0.26 m, v0 = 0.5 m/s)\n")
    table(d, "D_m", "D [m]")
    print("Table 5 (ice thickness in layers of dx = 0.0867 m, D = 2 m)\n")
    table(t, "layers", "layers")
    print("Tables 6-7 (ice speed v0, D = 2 m, T = 0.26 m)\n")
    table(v, "v0_m_s", "v0 [m/s]", [("v_mean_abs_m_s", 1e3, "mm/s"), ("velocity_coefficient", 1.0, "-")])
    print("Trends the paper claims:\n")
    for name, rows, key in (("D", d, "D_m"), ("T", t, "T_m"), ("v0", v, "v0_m_s")):
        xs = [r[key] for r in rows]
        trend(f"F_max rises with {name}", xs, [r["F_max_N"] for r in rows])
        trend(f"F_mean rises with {name}", xs, [r["F_mean_N"] for r in rows])
    both = d + t
    area = [r["D_m"] * r["T_m"] for r in both]
    trend("effective pressure F_mean/(D T) falls with contact area D T", area,
          [r["F_mean_N"] / (r["D_m"] * r["T_m"]) for r in both], -1)
    trend("F_max/F_mean falls with D/T", [r["D_m"] / r["T_m"] for r in both],
          [r["F_max_N"] / r["F_mean_N"] for r in both], -1)
    trend("F_max/F_mean falls with v0/T", [r["v0_m_s"] / r["T_m"] for r in v + t],
          [r["F_max_N"] / r["F_mean_N"] for r in v + t], -1)
    vc = [r["velocity_coefficient"] for r in v]
    inside = all(0.010 <= x <= 0.014 for x in vc)
    print(f"- velocity coefficient within 0.010-0.014: {'reproduced' if inside else 'not reproduced'} "
          f"({', '.join(f'{x:.4g}' for x in vc)})")


if __name__ == "__main__":
    main()
