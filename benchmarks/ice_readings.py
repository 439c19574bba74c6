"""The readings of crushed ice side by side for the paper's base case: the compressive rule x
short-range contact, the sensitivity of the contact to its knobs, and repeats for the
round-off spread; each row with Table 2's statistics, ISO 19906, the load's character and the
energy the ice dissipated per volume swept.

    python benchmarks/ice_readings.py --device cuda --duration 10 --json runs/readings.json
    python benchmarks/ice_readings.py --device cuda --duration 10 --only sensitivity --json runs/sens.json
    python benchmarks/ice_readings.py --device cpu --duration 1 --only repeats   # other summation orders

Where a row's contact springs make the paper's dt = 1e-4 s unstable, it runs at 0.9 x the
sharp limit that counts them (the `dt` column says which).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import tempfile

from warp_pd.config import builtin_text, load_scenario_text
from warp_pd.model import build_model
from warp_pd.runner import RunOptions, run_scenario
from warp_pd.warp_start import quiet_warp
from warp_pd.stability import stable_steps

RULES = {
    "total stretch": ['material.compressive_failure="total_stretch"'],
    "no compressive failure": ['material.compressive_failure="never"'],
    "total stretch + capped broken bonds": ['material.compressive_failure="total_stretch"',
                                            'material.broken_bond_compression="capped"'],
}
CONTACT = ["contact.short_range=true"]
SENSITIVITY = {
    "contact.distance_ratio": (1.0, 1.35, 1.7),
    "contact.friction": (0.0, 0.1, 0.3),
    "contact.stiffness_ratio": (5.0, 15.0, 45.0),
}

# The same physics summed in other orders: the round-off spread where runs repeat bit for bit.
ROUNDOFF_VARIANTS = {
    "bonds in pairs (CPU default)": [],
    "bonds directed": ['numerics.bond_evaluation="directed"'],
    "float64": ['numerics.precision="float64"'],
}


def literal_bound_J_m3(config) -> float:
    """What the literal rule can dissipate per unit volume of ice crushed through its whole
    compressive path: 9 K [s_Y^2/2 + s_Y (|s_c| - s_Y)] (each bond's work, summed over a bulk
    point's family as the elastic energy density is) [J/m^3]."""
    m = config.material
    s_y, (_, sc) = m.yield_stretch, config.critical_stretch()
    return 9.0 * m.bulk_modulus_Pa * (0.5 * s_y**2 + s_y * (abs(sc) - s_y))


def readings() -> list[tuple[str, list[str]]]:
    rows = []
    for rule, sets in RULES.items():
        rows.append((f"{rule}, contact off", sets))
        rows.append((f"{rule}, contact on", sets + CONTACT))
    return rows


def sensitivity(base_rule: str, friction: float) -> list[tuple[str, list[str]]]:
    base = RULES[base_rule] + CONTACT + [f"contact.friction={friction!r}"]
    rows = []
    for key, values in SENSITIVITY.items():
        for v in values:
            rows.append((f"{base_rule}, contact, {key.split('.')[1]} = {v:g}", base + [f"{key}={v!r}"]))
    return rows


def stable_dt_sets(text: str, sets: list[str], device: str, paper_dt: float = 1e-4) -> tuple[list[str], float]:
    loaded = load_scenario_text(text, "readings", sets)
    sharp = stable_steps(build_model(loaded.config, device), loaded.config.numerics.stiffness_iterations).sharp_s
    if paper_dt <= sharp:
        return sets, paper_dt
    dt = float(f"{0.9 * sharp:.3g}")
    return sets + [f"time.dt_s={dt!r}"], dt


TEXT = builtin_text("ice_column").replace("snapshot_interval_s = 0.5", "snapshot_interval_s = 0.0")


def run_row(label: str, sets: list[str], device: str, duration: float) -> dict:
    sets, dt = stable_dt_sets(TEXT, sets + [f"time.duration_s={duration!r}"], device)
    loaded = load_scenario_text(TEXT, label, sets)
    out = pathlib.Path(tempfile.mkdtemp()) / "run"
    s = run_scenario(loaded, RunOptions(device=device, out_dir=out, quiet=True))
    iso = s.get("iso19906_load_N", {})
    return {"reading": label, "sets": sets, "dt_s": dt, **{k: s.get(k) for k in (
        "F_max_N", "F_mean_N", "u_max_m", "u_mean_m", "a_max_m_s2", "velocity_coefficient", "unloaded_share",
        "dominant_load_frequency_Hz", "work_per_swept_volume_J_m3", "dissipated_per_swept_volume_J_m3",
        "broken_bonds", "damage_mean", "contact_list_builds", "wall_s", "device_name", "duration_s")},
        "iso19906_load_N": iso, "literal_bound_J_m3": literal_bound_J_m3(loaded.config)}


def markdown(records: list[dict]) -> str:
    head = ["reading", "dt [s]", "F_max [kN]", "F_mean [kN]", "u_max [mm]", "u_mean [mm]", "a_max [m/s^2]",
            "vel. coeff.", "unloaded rows", "load freq. [Hz]", "F_max / F_G(1.8, 2.8 MPa)",
            "dissipated [kJ/m^3]", "wall [s]"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    def cell(value, spec, scale=1.0):  # "-" where a run too short to touch the ice has no value
        return "-" if value is None else format(value * scale, spec)

    for r in records:
        iso = list(r["iso19906_load_N"].values())
        lines.append("| " + " | ".join([
            r["reading"], f"{r['dt_s']:.3g}", f"{r['F_max_N'] / 1e3:.4g}", f"{r['F_mean_N'] / 1e3:.4g}",
            f"{r['u_max_m'] * 1e3:.3g}", f"{r['u_mean_m'] * 1e3:.3g}", f"{r['a_max_m_s2']:.3g}",
            f"{r['velocity_coefficient']:.3g}", cell(r.get("unloaded_share"), ".0%"),
            cell(r.get("dominant_load_frequency_Hz"), ".3g"),
            " / ".join(f"{r['F_max_N'] / f:.3f}" for f in iso),
            cell(r.get("dissipated_per_swept_volume_J_m3"), ".4g", 1e-3), f"{r['wall_s']:.2f}"]) + " |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds of ice per run [s]")
    ap.add_argument("--only", choices=("readings", "sensitivity", "repeats"), action="append",
                    help="which groups of rows (default: all)")
    ap.add_argument("--base", default="total stretch + capped broken bonds", choices=tuple(RULES),
                    help="the compressive rule of the sensitivity and repeat rows")
    ap.add_argument("--friction", type=float, default=0.0, help="contact.friction of the sensitivity base")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", type=pathlib.Path)
    ap.add_argument("--resume", action="store_true", help="keep the rows already in --json and run the rest")
    args = ap.parse_args()
    quiet_warp()
    groups = args.only or ["readings", "sensitivity", "repeats"]
    rows = []
    if "readings" in groups:
        rows += readings()
    if "sensitivity" in groups:
        rows += sensitivity(args.base, args.friction)
    if "repeats" in groups:
        base = RULES[args.base] + CONTACT + [f"contact.friction={args.friction!r}"]
        if args.device == "cpu":  # CPU runs repeat bit for bit: vary the summation order instead
            rows += [(f"{args.base}, contact, {name}", base + extra) for name, extra in ROUNDOFF_VARIANTS.items()]
        else:
            rows += [(f"{args.base}, contact, repeat {k + 1}", base) for k in range(args.repeats)]
    records = json.loads(args.json.read_text()) if args.resume and args.json and args.json.exists() else []
    done = {r["reading"] for r in records}
    for label, sets in rows:
        if label in done:
            continue
        config = load_scenario_text(TEXT, label, sets + [f"time.duration_s={args.duration!r}"]).config
        same = next((r for r in records if r.get("config") == repr(config)), None)
        if same is not None:  # the same physics under another label (a sensitivity row's middle value)
            records.append({**same, "reading": label})
        else:
            records.append({**run_row(label, sets, args.device, args.duration), "config": repr(config)})
        print(json.dumps(records[-1]), flush=True)
        if args.json:
            args.json.write_text(json.dumps(records, indent=1))
    print(markdown(records))
    print(f"\nliteral rule's dissipation bound: {records[0]['literal_bound_J_m3'] / 1e3:.4g} kJ/m^3; "
          f"device {records[0]['device_name']}, {args.duration:g} s of ice per run")


if __name__ == "__main__":
    main()
