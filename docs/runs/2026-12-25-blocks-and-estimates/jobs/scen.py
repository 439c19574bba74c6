import json, subprocess, sys, tempfile
# alternate variants: python scen.py ROUNDS VAR... ; prints summary keys per run
import os
rounds, variants = int(sys.argv[1]), sys.argv[2:]
extra = [a for s in os.environ.get("SETS", "").split() for a in ("--set", s)]
for r in range(rounds):
    for v in variants:
        out = tempfile.mkdtemp(prefix=f"ice_{v}_")
        p = subprocess.run(["/tmp/pd", v, "scenario", "ice_column", "--device", "cuda", "--quiet", "--out", out,
                            "--set", "output.snapshot_interval_s=0.0"] + extra, capture_output=True, text=True)
        if p.returncode:
            print(v, "failed", p.stdout[-2000:], p.stderr[-2000:]); continue
        s = json.load(open(f"{out}/summary.json"))
        keep = {k: s.get(k) for k in ("wall_s", "F_max_N", "F_mean_N", "broken_bonds", "steps")}
        print(f"ice_column {extra} {v} r{r+1} {keep}", flush=True)
