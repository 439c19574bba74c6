"""What each optional component of the ice scene costs on the CPU: the same 500 steps of
ice_column with plasticity, damage or the oscillator switched off (compiled out).

    python benchmarks/component_cost.py
"""
import pathlib
import tempfile
from warp_pd.config import builtin_text, load_scenario_text
from warp_pd.runner import run_scenario, RunOptions
base = builtin_text("ice_column").replace("duration_s = 10.0", "duration_s = 0.05").replace("snapshot_interval_s = 0.5", "snapshot_interval_s = 0.0")
variants = {
  "full (plastic + damage + contact + SDOF)": base,
  "no plasticity": base.replace("yield_strength_Pa = 2.12e6        # sigma_s: s_Y = sigma_s / (3K), Eq 11\n", ""),
  "no damage": base.replace("compressive_strength_Pa = 3.07e6  # sigma_c: s_c = -sigma_c / E; s_0 = |s_c| / 4\n", ""),
  "rigid structure (no SDOF)": base.split("[cylinders.structure.sdof]")[0] + "[time]" + base.split("[time]")[1],
}
for rep in range(2):
    for name, text in variants.items():
        l = load_scenario_text(text, name)
        d = pathlib.Path(tempfile.mkdtemp()) / "r"
        s = run_scenario(l, RunOptions(device="cpu", out_dir=d, quiet=True))
        print(f"{rep} | {name} | {s['wall_s']/s['steps']*1e3:.2f} ms/step | bonds {s['bonds']} | broken {s['broken_bonds']:.0f}", flush=True)
