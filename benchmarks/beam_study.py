"""Load-rate and resolution study of the three-point bending beam.

    python benchmarks/beam_study.py --device cuda --rates 1,5,10,20,50 --heights 10 \
        --resolution-rate 10 --resolution-heights 5,10,20 --out runs/beam_study
    python benchmarks/beam_study.py --rates 10 --resolution-heights 5,10 --out runs/beam_energy \
        --set 'body.surface_correction="energy"'

Each case is an ordinary run of the built-in `three_point_bending` scenario with `--set`
overrides: the pin speed as a multiple of the test's 0.763 mm/s, and the lattice as a number
of points through the 70 mm height (the length takes the odd point count nearest 0.65 m, so a
plane of points lies at mid-span; supports, pin, probe and symmetry plane follow; dt scales
with dx, keeping the same fraction of the stable limit). Prints a Markdown table, with beam
theory beside the PD results.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import h5py

from warp_pd.accuracy import beam_failure_load_theory, beam_stiffness_theory
from warp_pd.beam_layout import beam_overrides, contact_line_span_m
from warp_pd.config import load_scenario
from warp_pd.failure import failure_summary
from warp_pd.runner import RunOptions, run_scenario


def theory(config) -> dict:
    """Failure load 2 sigma_t b h^2 / (3 L) and Timoshenko stiffness (kappa = 5/6, nu = 1/4),
    L the case's contact-line span."""
    return {"P_sigma_t_N": beam_failure_load_theory(config), "k_N_per_m": beam_stiffness_theory(config),
            "span_m": contact_line_span_m(config)}


ELASTIC = ["material.yield_strength_Pa=1e12", "material.flexural_strength_Pa=1e12"]


def run_case(height_points, rate, device, out: Path, elastic: bool = False, extra: tuple = ()) -> dict:
    """Run a case (or take a finished one), its failure statistics recomputed from results.h5."""
    case = out / f"h{height_points}_rate{rate:g}{'_elastic' if elastic else ''}"
    overrides = beam_overrides(height_points, rate) + [
        f"time.duration_s={1.0 / rate!r}", "output.snapshot_interval_s=0.0",
        f"output.flush_interval_s={0.005 / rate!r}"] + list(extra)
    if elastic:  # 0.15 mm of pin travel at 20x: well short of failure, several beam periods
        overrides += ELASTIC + [f"time.duration_s={0.2 / rate!r}"]
    loaded = load_scenario("three_point_bending", overrides)
    if (case / "summary.json").is_file():
        summary = json.loads((case / "summary.json").read_text())
    else:
        summary = run_scenario(loaded, RunOptions(device=device, out_dir=case, quiet=True))
    cfg = loaded.config
    with h5py.File(case / "results.h5", "r") as f:
        cols = {k: f[k][:] for k in ("time", "pin/force", "beam/broken_bonds", "beam/midspan_deflection")}
    summary.update(failure_summary(cols["time"], cols["pin/force"], cols["beam/midspan_deflection"],
                                   cols["beam/broken_bonds"], cfg.failure, cfg.time.dt_s * cfg.output.series_every_steps))
    summary["theory"] = theory(cfg)
    return summary


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--rates", default="1,5,10,20,50")
    ap.add_argument("--heights", default="10", help="points through the height for the rate study")
    ap.add_argument("--resolution-rate", type=float, default=10.0)
    ap.add_argument("--resolution-heights", default="5,10,20")
    ap.add_argument("--out", default="runs/beam_study")
    ap.add_argument("--elastic", action="store_true",
                    help="no yield and no failure: the stiffness of the elastic PD beam (stops at 1 / (20 x rate) s)")
    ap.add_argument("--set", dest="sets", action="append", default=[],
                    help="a further override for every case, e.g. body.surface_correction='\"energy\"'")
    args = ap.parse_args()
    out = Path(args.out)
    cases = [(int(h), float(r)) for h in args.heights.split(",") for r in args.rates.split(",")]
    cases += [(int(h), args.resolution_rate) for h in args.resolution_heights.split(",")]
    rows = []
    for h, r in dict.fromkeys(cases):
        s = run_case(h, r, args.device, out, args.elastic, tuple(args.sets))
        rows.append((h, r, s))
        print(f"done: {h} points through the height, {r:g}x speed", flush=True)
    print("\nbeam theory per case: P(sigma_t) = 2 sigma_t b h^2 / (3 L), k Timoshenko, L the contact-line span\n")
    print("| points through h | pin speed | points | steps | span [m] | P_fail [N] | P/P(sigma_t) | max before break [N] "
          "| deflection at fail [mm] | t_fail [s] | k [N/m] | k/k_Timoshenko | wall [s] | device |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")

    def fmt(x, spec):
        return "-" if x is None else format(x, spec)

    for h, r, s in rows:
        p, k, d = s.get("P_fail_N"), s.get("stiffness_N_per_m"), s.get("deflection_at_fail_m")
        pt, kt = s["theory"]["P_sigma_t_N"], s["theory"]["k_N_per_m"]
        cells = [str(h), f"{r:g}x", str(s["particles"]), str(s["steps"]), f"{s['theory']['span_m']:.4f}",
                 fmt(p, ".1f"), fmt(None if p is None else p / pt, ".3f"),
                 fmt(s.get("P_peak_before_break_N"), ".1f"), fmt(None if d is None else d * 1e3, ".4f"),
                 fmt(s.get("t_fail_s"), ".4f"), fmt(k, ".4g"), fmt(None if k is None else k / kt, ".3f"),
                 f"{s['wall_s']:.1f}", s["device_name"]]
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
