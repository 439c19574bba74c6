import json, subprocess, sys, tempfile
# python others.py ROUNDS VAR... : the beam, the bar, the crushing case (1 s); summary keys per run
rounds, variants = int(sys.argv[1]), sys.argv[2:]
import os
CASES = [c for c in [("three_point_bending", []), ("bar", []), ("ice_column_crushing", ["--duration", "1"])] if c[0] in os.environ.get("CASES", "three_point_bending bar ice_column_crushing").split()]
for r in range(rounds):
    for name, extra in CASES:
        for v in variants:
            out = tempfile.mkdtemp(prefix=f"{name}_{v}_")
            p = subprocess.run(["/tmp/pd", v, "scenario", name, "--device", "cuda", "--quiet", "--out", out,
                                "--set", "output.snapshot_interval_s=0.0"] + extra, capture_output=True, text=True)
            if p.returncode:
                print(name, v, "failed", p.stdout[-1500:], p.stderr[-1500:], flush=True); continue
            s = json.load(open(f"{out}/summary.json"))
            keep = {k: s.get(k) for k in ("wall_s", "F_max_N", "F_mean_N", "broken_bonds", "P_fail_N", "steps")}
            print(f"{name} {extra} {v} r{r+1} {keep}", flush=True)
