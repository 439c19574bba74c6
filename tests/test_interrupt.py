"""A run killed mid-way leaves results.h5 readable up to its last flush and no summary.json,
so nothing that looks complete."""

import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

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


def test_rewriting_replaces_a_file_killed_mid_flush(tmp_path):
    from warp_pd.io.hdf5_writer import SeriesWriter

    path = tmp_path / "results.h5"
    units = {"time": ("s", "t"), "x/force": ("N", "f")}
    writer = SeriesWriter(path, units, {"scenario_toml": "x"})
    writer.append({"time": np.arange(10.0), "x/force": np.arange(10.0) * 2})
    # a writer that dies between opening the file and entering SWMR mode leaves it flagged as
    # open for writing: no reader opens it any more
    code = ("import h5py, os\n"
            f"f = h5py.File({str(path)!r}, 'a', libver='latest'); f['time'].resize((15,)); f.flush(); os._exit(0)\n")
    subprocess.run([sys.executable, "-c", code], check=True)
    try:
        open_results(path).close()
        unreadable = False
    except OSError:
        unreadable = True
    # a resume rewrites it from the checkpoint's copy of the series
    SeriesWriter(path, units, {"resumed_at": "now"}, initial={"time": np.arange(8.0), "x/force": np.zeros(8)})
    with h5py.File(path, "r") as f:
        assert f["time"][:].tolist() == list(range(8)) and f["x/force"].shape == (8,)
        assert f.attrs["resumed_at"] == "now"
    writer.append({"time": np.array([8.0]), "x/force": np.array([1.0])})  # and goes on appending
    with h5py.File(path, "r") as f:
        assert f["time"].shape == (9,)
    assert unreadable  # the case this test is about did arise


def test_a_reader_holding_the_file_open_does_not_stop_the_writer(tmp_path):
    """A viewer or a script watching results.h5 (with or without SWMR) may hold it open across
    a flush; the flush still lands and the reader's next look sees every row."""
    from warp_pd.io.hdf5_writer import SeriesWriter

    path = tmp_path / "results.h5"
    writer = SeriesWriter(path, {"time": ("s", "t")}, {})
    writer.append({"time": np.arange(3.0)})
    for swmr in (False, True):
        reader = subprocess.Popen(
            [sys.executable, "-c", f"import h5py, sys; f = h5py.File({str(path)!r}, 'r', swmr={swmr}); "
             "print('open', flush=True); sys.stdin.read()"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        try:
            assert reader.stdout.readline().strip() == "open"
            writer.append({"time": np.arange(3.0, 5.0)})
            writer.set_attrs(seen_by_reader=str(swmr))
        finally:
            reader.communicate("")
    with open_results(path) as f:
        assert f["time"][:].tolist() == [0.0, 1.0, 2.0, 3.0, 4.0, 3.0, 4.0]
        assert f.attrs["seen_by_reader"] == "True"


def test_background_appends_land_in_order_and_their_errors_surface(tmp_path, monkeypatch):
    """The run's writer appends on a thread of its own while the device steps on; every row
    lands, in order, by the time `wait` returns, and a failed append raises at the next call."""
    from warp_pd.io.hdf5_writer import SeriesWriter
    from warp_pd.io.write_errors import OutputWriteError

    path = tmp_path / "results.h5"
    writer = SeriesWriter(path, {"time": ("s", "t"), "x/contacts": ("1", "n")}, {}, background=True)
    for k in range(20):
        writer.append({"time": np.arange(10.0 * k, 10.0 * k + 10), "x/contacts": np.full(10, k)})
    writer.set_attrs(finished=1)  # waits for the appends first
    with open_results(path) as f:
        assert f["time"][:].tolist() == list(range(200)) and f["x/contacts"][:].tolist() == list(np.repeat(range(20), 10))
        assert f.attrs["finished"] == 1

    def full_disk(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(h5py, "File", full_disk)
    writer.append({"time": np.array([200.0]), "x/contacts": np.array([0])})  # handed over: no error yet
    with pytest.raises(OutputWriteError, match="results.h5"):
        writer.wait()
    writer.close()  # nothing left pending
