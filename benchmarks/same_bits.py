"""Run short pieces of every built-in scenario, or compare two such sets bit for bit.

    python benchmarks/same_bits.py run DIR [--device cpu] [--set KEY=VALUE ...]
    python benchmarks/same_bits.py compare DIR_A DIR_B

`run` writes DIR/<scenario>/ with results.h5, summary.json, the final checkpoint and the VTK
snapshots; `compare` checks every dataset of results.h5, every checkpoint array, every summary
entry (but the wall-clock ones) and every snapshot file for equality of bits. A refactoring
that keeps the physics must pass it.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import h5py
import numpy as np

# Long enough for first contact, yield, breaks and a snapshot or two in each scenario.
DURATIONS_S = {"bar": 0.004, "ice_column": 0.25, "ice_column_crushing": 0.25, "three_point_bending": 0.004}
# Entries that may differ between two runs of the same physics.
# Checkpoint arrays that were renamed: old -> new.
RENAMED = {"state|body_center": "state|cylinder_center", "state|body_force": "state|cylinder_force"}
VOLATILE = {"wall_s", "run_dir", "neighbor_build_s", "started_at", "finished_at", "written_at", "resumed_at",
            "warp_pd_version"}


def run(out: Path, device: str, overrides: list[str]) -> None:
    from warp_pd.config import load_scenario
    from warp_pd.runner import RunOptions, run_scenario, with_duration

    for name, duration in DURATIONS_S.items():
        overrides_here = ["output.snapshot_interval_s=%r" % (duration / 2), *overrides]
        loaded = with_duration(load_scenario(name, overrides_here), duration)
        run_scenario(loaded, RunOptions(device=device, out_dir=out / name, quiet=True, checkpoint_every_s=1e-9))
        print(f"{name}: done", file=sys.stderr)


def _datasets(path: Path) -> dict[str, np.ndarray]:
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda k, v: out.__setitem__(RENAMED.get(k.replace("/", "|", 1), k).replace("|", "/", 1), v[()])
                     if isinstance(v, h5py.Dataset) else None)
    return out


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def compare(a: Path, b: Path) -> int:
    failures = 0
    for name in DURATIONS_S:
        da, db = a / name, b / name
        bad = 0
        for h5 in ("results.h5", "checkpoint.h5"):
            xa, xb = _datasets(da / h5), _datasets(db / h5)
            for key in sorted(set(xa) | set(xb)):
                if key not in xa or key not in xb:
                    print(f"{name}/{h5}: {key} only in {'b' if key not in xa else 'a'}")
                    bad += 1
                elif xa[key].shape != xb[key].shape or xa[key].tobytes() != xb[key].tobytes():
                    print(f"{name}/{h5}: {key} differs")
                    bad += 1
        sa, sb = (json.loads((d / "summary.json").read_text()) for d in (da, db))
        for key in sorted(set(sa) | set(sb) - VOLATILE):
            if key not in VOLATILE and sa.get(key, "<absent>") != sb.get(key, "<absent>"):
                print(f"{name}/summary.json: {key}: {sa.get(key, '<absent>')} != {sb.get(key, '<absent>')}")
                bad += 1
        snaps = sorted(p.relative_to(da) for p in da.glob("snapshots/*"))
        if snaps != sorted(p.relative_to(db) for p in db.glob("snapshots/*")):
            print(f"{name}: the snapshot files differ in name")
            bad += 1
        for rel in snaps:
            if rel.suffix != ".pvd" and _digest(da / rel) != _digest(db / rel):
                print(f"{name}: {rel} differs")
                bad += 1
        print(f"{name}: {'same bits' if not bad else 'DIFFERENT'}")
        failures += bad
    return 1 if failures else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("out", type=Path)
    r.add_argument("--device", default="cpu")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a scenario override for every scenario, e.g. numerics.bond_evaluation='\"directed\"'")
    c = sub.add_parser("compare")
    c.add_argument("a", type=Path)
    c.add_argument("b", type=Path)
    args = ap.parse_args()
    if args.cmd == "run":
        run(args.out, args.device, args.set)
        return 0
    return compare(args.a, args.b)


if __name__ == "__main__":
    sys.exit(main())
