"""The host loop sends the device on to the next block before it writes and checks a step's
readings (warp_pd/runner.py): the results are those of a loop that waits, each reading is
that of its step, and what needs the live state (a checkpoint) is taken with the device
stopped at its step."""

import re
import subprocess
import sys

import h5py
import numpy as np
import warp as wp

from warp_pd import outputs
from warp_pd.config import load_scenario_text
from warp_pd.readback import Readback
from warp_pd.runner import RunOptions, run_scenario
from warp_pd.solver import Stepper

from .conftest import DEVICES
from .test_cli import GOOD
from .test_time_step_limits import scene

# 40 steps of 1e-5 s, a flush every 5 (the device block is then 5 steps too)
TEXT = GOOD.replace("duration_s = 2.0e-4", "duration_s = 4.0e-4").replace("[output]", "[output]\nflush_interval_s = 5.0e-5")
# every class that defines ahead_safe (Operation itself included): patched, none lets the device run ahead
AHEAD_SAFE = [kind for kind in vars(outputs).values()
              if isinstance(kind, type) and issubclass(kind, outputs.Operation) and "ahead_safe" in vars(kind)]


def test_a_readback_keeps_the_values_at_its_start(device):
    a = wp.array(np.arange(5.0), dtype=wp.float64, device=device)
    reading = Readback({"a": a})
    reading.start()
    a.fill_(7.0)  # enqueued behind the copy, on the same stream
    assert reading.values()["a"].tolist() == [0.0, 1.0, 2.0, 3.0, 4.0]
    assert reading.values()["a"].tolist() == [7.0] * 5  # none pending: read now


def run_logged(monkeypatch, out, device, wait: bool, checkpoint_every_s=None):
    """A run of TEXT; the log holds ('steps', steps the loop sent to the device so far) after
    each send, ('flush', step) at each flush's act and ('checkpoint', step) at each save. With
    `wait`, no output is ahead-safe: the loop before the device ran ahead."""
    log, sent = [], [0]
    run, act, save = Stepper.run, outputs.SeriesFlush.act, outputs.Checkpoints.save
    made = outputs.SeriesFlush.__init__

    def made_before_the_loop(self, *args):  # after the run's warm-up steps (report.estimate_step_time)
        made(self, *args)
        sent[0] = 0

    def logged_run(self, n):
        run(self, n)
        sent[0] += n
        log.append(("steps", sent[0]))

    def logged_act(self, span):
        log.append(("flush", span.done))
        act(self, span)

    def logged_save(self, step):
        log.append(("checkpoint", step))
        save(self, step)

    with monkeypatch.context() as patch:
        patch.setattr(Stepper, "run", logged_run)
        patch.setattr(outputs.SeriesFlush, "__init__", made_before_the_loop)
        patch.setattr(outputs.SeriesFlush, "act", logged_act)
        patch.setattr(outputs.Checkpoints, "save", logged_save)
        if wait:
            for kind in AHEAD_SAFE:
                patch.setattr(kind, "ahead_safe", lambda self, span: False)
        run_scenario(load_scenario_text(TEXT, "tiny"),
                     RunOptions(device=device, out_dir=out, quiet=True, checkpoint_every_s=checkpoint_every_s))
    return log


def series(path):
    with h5py.File(path / "results.h5") as f:
        return {name: f[name][:] for name in f if isinstance(f[name], h5py.Dataset)}


def test_the_device_runs_ahead_of_the_flushes_with_the_same_results(monkeypatch, tmp_path, device):
    ahead = run_logged(monkeypatch, tmp_path / "ahead", device, wait=False)
    waited = run_logged(monkeypatch, tmp_path / "waited", device, wait=True)
    flushes = [step for what, step in ahead if what == "flush"]
    assert flushes == [5, 10, 15, 20, 25, 30, 35, 40]
    sent_at = {}
    for log, name in ((ahead, "ahead"), (waited, "waited")):
        sent = 0
        for what, step in log:
            if what == "steps":
                sent = step
            elif what == "flush":
                sent_at[name, step] = sent
    # every flush but the last acts with the next block (5 steps) already sent; waiting, none does
    assert [sent_at["ahead", k] - k for k in flushes] == [5] * 7 + [0]
    assert [sent_at["waited", k] - k for k in flushes] == [0] * 8
    a, b = series(tmp_path / "ahead"), series(tmp_path / "waited")
    assert sorted(a) == sorted(b) and len(a["time"]) == 41
    for name in a:
        assert np.array_equal(a[name], b[name]), name  # bit for bit


def test_a_checkpoint_is_taken_with_the_device_at_its_step(monkeypatch, tmp_path, device):
    log = run_logged(monkeypatch, tmp_path / "run", device, wait=False, checkpoint_every_s=1e-9)
    sent, saved = 0, []
    for what, step in log:
        if what == "steps":
            sent = step
        elif what == "checkpoint":
            assert sent == step  # nothing sent past the state it saves
            saved.append(step)
    assert saved == [5, 10, 15, 20, 25, 30, 35, 40, 40]  # each flush, and the end


def test_an_instability_found_while_the_device_runs_ahead_leaves_the_rows_up_to_its_step(tmp_path):
    """The monitors act on their own step's readings, with the next block already sent: the
    message names that step and results.h5 holds every row before it, none after."""
    path, sharp = scene(tmp_path, elastic=True)
    out = tmp_path / "forced"
    forced = subprocess.run([sys.executable, "-m", "warp_pd.cli", "scenario", str(path), "--out", str(out), "--quiet",
                             "--device", DEVICES[0], "--set", f"time.dt_s={1.1 * sharp!r}",
                             "--set", "time.allow_unstable_dt=true", "--set", f"output.flush_interval_s={20 * sharp!r}"],
                            capture_output=True, text=True, timeout=600)
    assert forced.returncode == 2, forced.stderr
    # the energy check or the non-finite check, whichever sees it first, at a flush
    step = int(re.search(r"(?:before|at) step ([\d,]+)", forced.stderr).group(1).replace(",", ""))
    with h5py.File(out / "results.h5") as f:
        assert f["time"].shape[0] == step  # rows of steps 0 .. step - 1
        assert np.isfinite(f["time"][:]).all()
