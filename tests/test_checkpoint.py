"""Checkpoints and resume: a run killed (SIGKILL) or stopped (SIGTERM) mid-way and resumed
gives the same time series and summary as an uninterrupted run, bit for bit on the CPU."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from .conftest import DEVICES
from .test_cli import GOOD

# GOOD with plasticity and an oscillator, so every part of the State matters; 3000 steps,
# flushed every 20 steps, with a checkpoint at every flush.
SCENE = (GOOD.replace("compressive_strength_Pa = 3.07e6", "compressive_strength_Pa = 3.07e6\nyield_strength_Pa = 2.12e6")
         .replace("direction = [-1.0, 0.0, 0.0]",
                  "direction = [-1.0, 0.0, 0.0]\n[cylinders.structure.sdof]\nmass_kg = 50.0\nstiffness_N_m = 1.0e6")
         .replace("duration_s = 2.0e-4", "duration_s = 3.0e-2")
         .replace("[output]", "[output]\nflush_interval_s = 2.0e-4\ncheckpoint_every_s = 1.0e-9"))
PHYSICS = ["F_max_N", "F_mean_N", "u_max_m", "u_mean_m", "a_max_m_s2", "velocity_coefficient", "broken_bonds",
           "damage_mean", "steps", "duration_s", "t_first_contact_s"]


def cli(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "warp_pd.cli", *args, "--quiet", "--device", DEVICES[0]],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, **kw)


def series(run_dir):
    with h5py.File(f"{run_dir}/results.h5") as f:
        out = {}
        f.visititems(lambda n, o: out.__setitem__(n, o[:]) if isinstance(o, h5py.Dataset) else None)
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    root = tmp_path_factory.mktemp("ckpt")
    (root / "scene.toml").write_text(SCENE)
    proc = cli("scenario", str(root / "scene.toml"), "--out", str(root / "whole"))
    assert proc.wait(timeout=600) == 0, proc.stderr.read()
    return root, json.loads((root / "whole" / "summary.json").read_text()), series(root / "whole")


def start_and_stop(root, name, sig, min_step=600):
    """Start the scenario, wait for a checkpoint past `min_step`, send `sig`."""
    out = root / name
    proc = cli("scenario", str(root / "scene.toml"), "--out", str(out))
    deadline = time.time() + 300
    while time.time() < deadline:
        time.sleep(0.05)
        try:
            with h5py.File(out / "checkpoint.h5", "r") as f:
                if int(f.attrs["step"]) >= min_step:
                    break
        except (OSError, KeyError):
            pass
        assert proc.poll() is None, proc.stderr.read()
    proc.send_signal(sig)
    proc.wait(timeout=120)
    return out, proc


def assert_same_run(run_dir, reference):
    _, summary, whole = reference
    resumed = json.loads((run_dir / "summary.json").read_text())
    for key in PHYSICS:
        assert resumed[key] == summary[key], key
    got = series(run_dir)
    assert sorted(got) == sorted(whole)
    for name, values in whole.items():
        assert np.array_equal(got[name], values), name  # no gaps, no duplicates, same bits


@pytest.mark.skipif(DEVICES[0] != "cpu", reason="bit-identical resume is checked on the CPU")
def test_sigkill_then_resume_is_bit_identical(reference):
    root = reference[0]
    out, proc = start_and_stop(root, "killed", signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL and not (out / "summary.json").exists()
    (out / "results.h5").write_bytes(b"damaged by the kill")  # the checkpoint carries the series too
    resumed = cli("resume", str(out))
    assert resumed.wait(timeout=600) == 0, resumed.stderr.read()
    assert_same_run(out, reference)


@pytest.mark.skipif(DEVICES[0] != "cpu", reason="bit-identical resume is checked on the CPU")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])  # SIGHUP: the terminal was closed
def test_sigterm_checkpoints_and_exits_cleanly(reference, sig):
    root = reference[0]
    out, proc = start_and_stop(root, f"stopped_{sig.name}", sig)
    err = proc.stderr.read()
    assert proc.returncode == 3, err
    assert "warp-pd resume" in err and "Traceback" not in err
    with h5py.File(out / "checkpoint.h5") as f, h5py.File(out / "results.h5") as r:
        assert r["time"].shape[0] == int(f.attrs["step"])  # the series reaches the final checkpoint
    resumed = cli("resume", str(out))
    assert resumed.wait(timeout=600) == 0, resumed.stderr.read()
    assert_same_run(out, reference)


@pytest.mark.skipif(DEVICES[0] != "cpu", reason="bit-identical resume is checked on the CPU")
def test_damaged_checkpoint_falls_back_to_the_previous(reference):
    root = reference[0]
    out, _ = start_and_stop(root, "damaged", signal.SIGKILL)
    newest = out / "checkpoint.h5"
    head = newest.read_bytes()[:2000]
    newest.unlink()  # (it may share its inode with checkpoint.prev.h5 for a moment)
    newest.write_bytes(head)  # the newest checkpoint, truncated
    resumed = cli("resume", str(out))
    assert resumed.wait(timeout=600) == 0
    assert "damaged" in resumed.stderr.read()
    assert_same_run(out, reference)
    # with both gone bad, resume refuses with a clear message
    for name in ["checkpoint.h5", "checkpoint.prev.h5"]:
        (out / name).write_bytes(b"not hdf5")
    (out / "summary.json").unlink()
    refused = cli("resume", str(out))
    assert refused.wait(timeout=120) == 2 and "no usable checkpoint" in refused.stderr.read()


def test_resume_refuses_a_changed_scenario(reference):
    root = reference[0]
    out, _ = start_and_stop(root, "changed", signal.SIGKILL, min_step=100)
    scenario = out / "scenario.toml"
    scenario.write_text(scenario.read_text().replace("diameter_m = 0.4", "diameter_m = 0.5"))
    refused = cli("resume", str(out))
    err = refused.stderr.read()
    assert refused.wait(timeout=120) == 2
    assert "differs" in err and "diameter_m = 0.5" in err and "--force" in err
    forced = cli("resume", str(out), "--force")
    assert forced.wait(timeout=600) == 0, forced.stderr.read()
    assert json.loads((out / "summary.json").read_text())["steps"] == 3000


@pytest.mark.skipif(DEVICES[0] != "cpu", reason="bit-identical resume is checked on the CPU")
def test_a_checkpoint_resumes_in_the_other_bond_layout_bit_for_bit(reference):
    """Both layouts keep a bond's state in the same slot and evaluate it with the same
    arithmetic, so a run checkpointed with stored partners and resumed with the stencil is the
    uninterrupted run to the last bit."""
    root = reference[0]
    out, proc = start_and_stop(root, "relaid", signal.SIGTERM)
    assert proc.returncode == 3
    with h5py.File(out / "checkpoint.h5") as f:
        assert f.attrs["bond_layout"] == "explicit"  # 'auto' where the model fits
    scenario = out / "scenario.toml"
    scenario.write_text(scenario.read_text() + '\n[numerics]\nbond_layout = "stencil"\n')
    resumed = cli("resume", str(out), "--force")
    assert resumed.wait(timeout=600) == 0, resumed.stderr.read()
    assert_same_run(out, reference)


@pytest.mark.skipif(DEVICES != ["cpu", "cuda:0"], reason="needs both devices")
def test_a_cpu_checkpoint_resumes_on_cuda(reference):
    """The CPU stores bond slots point-major, CUDA bond-major: resume rearranges them. The
    resumed CUDA run must match the CPU run as closely as CPU and CUDA runs agree anyway."""
    root, summary, _ = reference
    out, proc = start_and_stop(root, "moved", signal.SIGTERM)
    assert proc.returncode == 3
    done = subprocess.run([sys.executable, "-m", "warp_pd.cli", "resume", str(out), "--quiet", "--device", "cuda:0"],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    resumed = json.loads((out / "summary.json").read_text())
    assert resumed["broken_bonds"] == pytest.approx(summary["broken_bonds"], rel=0.02)
    assert resumed["F_max_N"] == pytest.approx(summary["F_max_N"], rel=0.05)


def test_bond_slots_are_rearranged_between_layouts():
    from types import SimpleNamespace

    from warp_pd.io.checkpoint import rearrange_bond_slots

    n, nb = 5, 3
    # slot k of point i holds 10 i + k
    point_major = np.array([10 * i + k for i in range(n) for k in range(nb)])
    bond_major = np.array([10 * i + k for k in range(nb) for i in range(n)])
    cuda = SimpleNamespace(n_points=n, max_bonds=nb, slot_stride=n, point_stride=1)
    cpu = SimpleNamespace(n_points=n, max_bonds=nb, slot_stride=1, point_stride=nb)
    moved = rearrange_bond_slots({"plastic_stretch": point_major, "u": np.zeros(3)}, (1, nb), cuda)
    assert np.array_equal(moved["plastic_stretch"], bond_major) and moved["u"].shape == (3,)
    back = rearrange_bond_slots({"bond_alive": bond_major}, (n, 1), cpu)
    assert np.array_equal(back["bond_alive"], point_major)


def test_a_separate_broken_flag_is_adopted_into_the_stretch():
    # A checkpoint with a flag array resumes into a model that marks broken bonds in the plastic
    # stretch: every flagged slot gets the mark, every other keeps its stretch.
    from types import SimpleNamespace

    from warp_pd.kernels.types import BROKEN_STRETCH
    from warp_pd.io.checkpoint import adopt_broken_flags

    stretch = np.array([0.0, -1e-4, 2e-5, 0.0])
    alive = np.array([1, 0, 1, 0], dtype=np.uint8)
    out = adopt_broken_flags({"bond_alive": alive, "plastic_stretch": stretch}, SimpleNamespace(broken_in_stretch=True))
    assert "bond_alive" not in out
    assert out["plastic_stretch"].tolist() == [0.0, BROKEN_STRETCH, 2e-5, BROKEN_STRETCH]
    assert stretch.tolist() == [0.0, -1e-4, 2e-5, 0.0]  # the input is left alone


def test_counters_fold_into_this_devices_slots():
    # The CPU counts broken bonds and damage per band, CUDA in one slot: a checkpoint moved
    # between them keeps the totals.
    from types import SimpleNamespace

    from warp_pd.io.checkpoint import fold_counters

    cpu = {"broken_total": np.array([4, 0, 6], dtype=np.int64), "damage_sum": np.array([2**31, 2**30, 0])}
    out = fold_counters(cpu, SimpleNamespace(partitions=1))
    assert out["broken_total"].tolist() == [10] and out["damage_sum"].tolist() == [3 * 2**30]
    back = fold_counters(out, SimpleNamespace(partitions=3))
    assert back["broken_total"].tolist() == [10, 0, 0] and back["damage_sum"].tolist() == [3 * 2**30, 0, 0]
    same = fold_counters(cpu, SimpleNamespace(partitions=3))
    assert same["broken_total"] is cpu["broken_total"]  # a matching layout is left alone


def test_old_array_names_are_renamed_on_resume():
    # Checkpoints written before the cylinders' arrays were renamed resume with the new names.
    from types import SimpleNamespace

    from warp_pd.io.checkpoint import fit_checkpoint

    model = SimpleNamespace(slot_stride=1, point_stride=3, broken_in_stretch=False, push_quantum_kg_m=1e-9)
    old = {"body_center": np.ones((1, 3)), "body_force": np.array([[2.0, 0.0, -0.5]]), "u": np.zeros((2, 3)),
           "damage_sum": np.array([0.75]), "broken_total": np.array([10], dtype=np.int32)}
    out = fit_checkpoint(old, {"slot_stride": 1, "point_stride": 3}, model, SimpleNamespace(partitions=1), 1e-4)
    assert sorted(out) == ["broken_total", "cylinder_center", "cylinder_push", "damage_sum", "u"]
    assert out["cylinder_center"].tolist() == [[1.0, 1.0, 1.0]]
    # float64 sums become fixed point: F dt^2 / q, and the damage sum in 2^-32
    assert out["cylinder_push"].tolist() == [20, 0, -5] and out["cylinder_push"].dtype == np.int64
    assert out["damage_sum"].tolist() == [3 * 2**30] and out["broken_total"].dtype == np.int64


@pytest.mark.skipif(DEVICES[0] != "cpu", reason="bit-identical resume is checked on the CPU")
def test_a_stopped_sweep_keeps_its_rows_and_goes_on(reference):
    """SIGTERM to a sweep stops the whole sweep (exit 3, the command that goes on), not just the
    running case; the rerun finishes it, each case the same as an uninterrupted run."""
    root = reference[0]
    out = root / "sweep"
    args = ["sweep", str(root / "scene.toml"), "--grid", "cylinders.structure.speed_m_s=0.5,0.5000001",
            "--out", str(out)]
    proc = subprocess.Popen([sys.executable, "-m", "warp_pd.cli", *args, "--device", DEVICES[0]],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 300
    while time.time() < deadline and not list(out.glob("*/checkpoint.h5")):
        time.sleep(0.05)
    time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=120) == 3
    err = proc.stderr.read()
    assert "go on with:" in err and "Traceback" not in err
    rows = (out / "sweep.csv").read_text().splitlines()[1:] if (out / "sweep.csv").exists() else []
    assert len(rows) < 2  # it stopped: not every case ran
    again = subprocess.run([sys.executable, "-m", "warp_pd.cli", *args, "--device", DEVICES[0]],
                           capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    first = sorted(p for p in out.iterdir() if p.is_dir())[0]
    assert_same_run(first, reference)


def test_a_flipped_attribute_is_caught(tmp_path):
    """Every attribute is covered by a checksum: a changed `step` makes the checkpoint damaged,
    and the previous one is used."""
    from warp_pd.io.checkpoint import read_checkpoint, write_checkpoint

    arrays, series = {"u": np.zeros((2, 3))}, {"time": np.arange(3.0)}
    write_checkpoint(tmp_path, arrays, {"step": 300, "scenario_toml": "x = 1"}, series)
    write_checkpoint(tmp_path, arrays, {"step": 600, "scenario_toml": "x = 1"}, series)
    assert int(read_checkpoint(tmp_path)[2]["step"]) == 600
    with h5py.File(tmp_path / "checkpoint.h5", "a") as f:  # (the previous one is another file)
        f.attrs["step"] = 6000  # a flipped byte, as a damaged disk would leave it
    _, _, attrs, path, warnings = read_checkpoint(tmp_path)
    assert path.name == "checkpoint.prev.h5" and int(attrs["step"]) == 300
    assert warnings and "attributes" in warnings[0]


def test_runs_checkpoint_by_default_and_short_ones_leave_none(tmp_path):
    """A checkpoint every 5 wall minutes unless told otherwise; a run that ends before the first
    leaves no checkpoint file behind (nothing to resume), one given an interval ends with one."""
    from warp_pd.config import DEFAULT_CHECKPOINT_EVERY_S, load_scenario
    from warp_pd.runner import RunOptions, run_scenario, with_duration

    loaded = with_duration(load_scenario("bar", ["output.snapshot_interval_s=0.0"]), 0.001)
    assert loaded.config.output.checkpoint_every_s == DEFAULT_CHECKPOINT_EVERY_S == 300.0
    run_scenario(loaded, RunOptions(device="cpu", out_dir=tmp_path / "default", quiet=True))
    assert not (tmp_path / "default" / "checkpoint.h5").exists()
    run_scenario(loaded, RunOptions(device="cpu", out_dir=tmp_path / "asked", quiet=True, checkpoint_every_s=3600.0))
    assert (tmp_path / "asked" / "checkpoint.h5").exists()


def test_a_run_folder_in_use_is_refused_and_a_stale_lock_taken_over(tmp_path):
    from warp_pd.errors import WarpPdError
    from warp_pd.lock import RUN_LOCK, FolderLock

    with FolderLock(tmp_path):
        # the same folder from another process: refused, the owner named
        done = subprocess.run([sys.executable, "-c", "import sys; from warp_pd.lock import FolderLock; "
                               f"FolderLock(sys.argv[1]).acquire()", str(tmp_path)], capture_output=True, text=True)
        assert done.returncode != 0 and "is in use by process" in done.stderr
        with pytest.raises(WarpPdError, match="in use"):  # and from this one, a second time
            FolderLock(tmp_path).acquire()
    assert not (tmp_path / RUN_LOCK).exists()  # released
    # a lock whose owner has exited (a kill -9) is taken over
    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    import json
    import socket
    (tmp_path / RUN_LOCK).write_text(json.dumps({"pid": int(gone.stdout), "host": socket.gethostname()}))
    with FolderLock(tmp_path) as lock:
        assert lock.held


@pytest.mark.skipif(DEVICES[0] != "cpu", reason="checked on the CPU")
def test_two_resumes_of_one_folder(reference):
    """While one resume runs, a second of the same folder is refused and changes nothing."""
    root = reference[0]
    out, proc = start_and_stop(root, "twice", signal.SIGKILL)
    # the kill left the first run's lock behind: its owner is gone, so the resume takes it over
    first = cli("resume", str(out))
    deadline = time.time() + 120
    while time.time() < deadline:
        try:
            if json.loads((out / "warp-pd.lock").read_text())["pid"] == first.pid:
                break
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.02)
    second = subprocess.run([sys.executable, "-m", "warp_pd.cli", "resume", str(out), "--quiet"],
                            capture_output=True, text=True, timeout=300)
    assert second.returncode == 2 and "in use by process" in second.stderr
    assert first.wait(timeout=600) == 0, first.stderr.read()
    assert_same_run(out, reference)


@pytest.mark.skipif(DEVICES[0] != "cpu", reason="bit-identical resume is checked on the CPU")
def test_snapshots_after_a_resume_are_those_of_an_uninterrupted_run(tmp_path):
    """Checkpoints at every flush and a snapshot at every flush, so the last checkpoint falls on a
    snapshot step: a kill and resume give the same snapshot files, names and bits as an
    uninterrupted run (none skipped, none renumbered)."""
    import hashlib

    from warp_pd.io import vtk_writer

    if not vtk_writer.available():
        pytest.skip("pyvista is not installed")
    scene = (SCENE.replace("snapshot_interval_s = 0.0", "snapshot_interval_s = 1.0e-3")
             .replace("flush_interval_s = 2.0e-4", "flush_interval_s = 1.0e-3"))
    assert "flush_interval_s = 1.0e-3" in scene
    (tmp_path / "scene.toml").write_text(scene)
    whole = cli("scenario", str(tmp_path / "scene.toml"), "--out", str(tmp_path / "whole"))
    assert whole.wait(timeout=600) == 0, whole.stderr.read()
    out, proc = start_and_stop(tmp_path, "killed", signal.SIGKILL, min_step=700)
    resumed = cli("resume", str(out))
    assert resumed.wait(timeout=600) == 0, resumed.stderr.read()

    def files(run):
        snaps = run / "snapshots"
        return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(snaps.iterdir())}

    a, b = files(tmp_path / "whole"), files(out)
    assert sorted(a) == sorted(b)
    for name in a:
        if name != "series.pvd":
            assert a[name] == b[name], name
    assert (out / "snapshots" / "series.pvd").read_text() == (tmp_path / "whole" / "snapshots" / "series.pvd").read_text()


def test_a_full_disk_stops_with_one_message_and_keeps_the_files(tmp_path):
    """A file-size limit (RLIMIT_FSIZE, which CI can set where it cannot mount a small tmpfs)
    makes the checkpoint's write fail as a full disk would: one line naming the file and the
    space needed, no stray temporary file, a results.h5 that opens."""
    import resource

    def small_files():
        resource.setrlimit(resource.RLIMIT_FSIZE, (3_000_000, 3_000_000))  # the checkpoint needs ~8 MB

    command = [sys.executable, "-m", "warp_pd.cli", "scenario", "ice_column", "--duration", "0.01", "--quiet",
               "--checkpoint-every", "1e-9", "--set", "output.snapshot_interval_s=0"]
    # once without the limit, so that Warp's compile cache (whose files are larger) holds its kernels
    subprocess.run(command + ["--out", str(tmp_path / "warm")], check=True, capture_output=True, timeout=600)
    out = tmp_path / "full"
    done = subprocess.run(command + ["--out", str(out)], preexec_fn=small_files, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 2, done.stderr
    lines = [ln for ln in done.stderr.splitlines() if not ln.startswith("warning: ")]  # (the case's dt warning)
    assert len(lines) == 1 and "could not write" in lines[0] and "checkpoint.h5" in lines[0] and "MB needed" in lines[0]
    assert "free some space" in lines[0]
    assert not list(out.glob("*.tmp"))
    with h5py.File(out / "results.h5", "r") as f:
        assert f["time"].shape[0] > 0


def test_a_failed_write_says_what_to_do_by_its_cause():
    """Only a full disk (or quota, or file-size limit) is answered with "free some space"; a
    folder without write access, or another cause (a lock, say), gets its own advice."""
    import errno

    from warp_pd.io.write_errors import write_failure

    def message(err):
        return str(write_failure(Path("/tmp/x/results.h5"), err, 1000))

    assert "free some space" in message(OSError(errno.ENOSPC, "No space left on device"))
    assert "free some space" in message(RuntimeError("unable to extend file properly, errno = 27, "
                                                     "error message = 'File too large'"))
    assert "make the folder writable" in message(OSError(errno.EROFS, "Read-only file system"))
    assert "make the folder writable" in message(PermissionError(errno.EACCES, "Permission denied"))
    locked = message(OSError(errno.EAGAIN, "Unable to synchronously open file (unable to lock file)"))
    assert "free some space" not in locked and "writable" not in locked and "results.h5" in locked
