"""A run killed mid-way leaves results.h5 readable up to its last flush and no summary.json,
so nothing that looks complete."""

import signal
import subprocess
import sys
import time

import h5py
import numpy as np

from warp_pd.io.hdf5_writer import open_results

from .conftest import DEVICES
from .test_cli import GOOD


def test_killed_run_leaves_readable_partial_results(tmp_path):
    path = tmp_path / "long.toml"
    path.write_text(GOOD.replace("duration_s = 2.0e-4", "duration_s = 10.0")
                    .replace("[output]", "[output]\nflush_interval_s = 1.0e-3"))
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "warp_pd.cli", "scenario", str(path), "--out", str(out),
                             "--quiet", "--device", DEVICES[0]], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    results = out / "results.h5"
    deadline = time.time() + 240
    rows = 0
    while time.time() < deadline and rows < 300:
        time.sleep(0.2)
        if results.exists():
            try:
                with h5py.File(results, "r", libver="latest", swmr=True) as f:
                    rows = f["time"].shape[0]
            except OSError:
                pass  # the writer is between creating the file and its first flush
        assert proc.poll() is None, proc.stderr.read().decode()
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert rows >= 300
    assert not (out / "summary.json").exists()
    with open_results(results) as f:
        t = f["time"][:]
        force = f["structure/force"][:]
        assert len(t) >= rows and len(force) == len(t)
        assert np.allclose(np.diff(t), 1e-5)  # whole rows, in order, no gaps
        assert "finished" not in f.attrs
