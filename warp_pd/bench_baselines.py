"""What a user would otherwise pick, on the same lattice in the same run: a vectorised numpy
step (the honest floor) and LAMMPS `peri/pmb` (elastic-brittle PMB, the nearest law LAMMPS
has; no plasticity). Neither is a dependency: LAMMPS comes from `pip install 'lammps[mpi]'`."""

from __future__ import annotations

import ctypes
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from .config import Scenario
from .geometry import lattice_points
from .model import BOND_TOLERANCE, micromodulus_scale

PRECOMPRESSION = 1.5e-3  # initial uniform strain of a block: beyond yield (1.19e-3), below s_c (3.45e-3)


def _pairs(points: np.ndarray, delta: float) -> tuple[np.ndarray, np.ndarray]:
    """Directed bonds (i, j) of a regular lattice, from integer offsets within the horizon."""
    dx = float(np.min(np.diff(np.unique(points[:, 0])))) if len(points) > 1 else 1.0
    idx = np.rint((points - points.min(axis=0)) / dx).astype(np.int64)
    shape = idx.max(axis=0) + 1
    lin = -np.ones(tuple(shape), dtype=np.int64)
    lin[tuple(idx.T)] = np.arange(len(points))
    r = int(np.ceil(delta / dx))
    ii, jj = [], []
    for o in np.array(np.meshgrid(*[np.arange(-r, r + 1)] * 3, indexing="ij")).reshape(3, -1).T:
        if not o.any() or np.linalg.norm(o * dx) > delta * (1 + BOND_TOLERANCE):
            continue
        tgt = idx + o
        ok = np.all((tgt >= 0) & (tgt < shape), axis=1)
        ii.append(np.flatnonzero(ok))
        jj.append(lin[tuple(tgt[ok].T)])
    return np.concatenate(ii), np.concatenate(jj)


def numpy_baseline(config: Scenario, min_time_s: float = 1.0) -> dict:
    """The same MP + damage law and leapfrog step, vectorised over a flat bond list (fp32)."""
    body, mat = config.body, config.material
    x0 = lattice_points(body)
    delta = body.horizon_ratio * body.dx
    i, j = _pairs(x0, delta)
    f32 = np.float32
    xi = (x0[j] - x0[i]).astype(f32)
    r0 = np.linalg.norm(xi, axis=1).astype(f32)
    c = (micromodulus_scale(config) * (1.0 - r0**2 / delta**2)).astype(f32)
    s0, sc = config.critical_stretch()
    if mat.compressive_failure != "total_stretch":
        sc = -np.inf
    sy = mat.yield_stretch
    vol, rho, dt = body.dx**3, mat.density_kg_m3, config.time.dt_s
    n = len(x0)
    u = (-PRECOMPRESSION * (x0 - x0.mean(axis=0))).astype(f32)
    v = np.zeros_like(u)
    alive = np.ones(len(i), dtype=bool)
    sp = np.zeros(len(i), dtype=f32)

    def step():
        nonlocal u, v, sp
        y = xi + (u[j] - u[i])
        r = np.linalg.norm(y, axis=1)
        s = (r - r0) / r0
        alive[(s >= s0) | (s <= sc)] = False
        sp = np.where(s - sp < -sy, s + sy, sp)
        w = np.where(alive, c * (s - sp) * vol / np.maximum(r, 1e-30), 0.0).astype(f32)
        acc = np.stack([np.bincount(i, weights=w * y[:, k], minlength=n) for k in range(3)], axis=1) / rho
        v = (v + dt * acc).astype(f32)
        u = (u + dt * v).astype(f32)

    step()
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < min_time_s or steps < 2:
        step()
        steps += 1
    step_s = (time.perf_counter() - t0) / steps
    return {"baseline": "numpy", "device": "cpu", "device_name": "numpy (1 thread)", "case": _case(n),
            "precision": "float32", "particles": n, "bonds": len(i), "bonds_per_point": len(i) / n,
            "steps": steps, "step_s": step_s, "bond_updates_per_s": len(i) / step_s,
            "simulated_s_per_wall_s": dt / step_s}


def _case(n: int) -> str:
    return f"block-{n:.0e}"


def _load_lammps():
    """The `lammps` module with its MPI library preloaded (the wheel's libmpi lives in the
    environment's lib/, which is not on the loader's path); None if not installed."""
    lib = Path(sys.prefix) / "lib" / "libmpi.so.12"
    if lib.is_file():
        ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
    try:
        from lammps import lammps
    except ImportError:
        return None
    return lammps


def lammps_baseline(config: Scenario, bonds: int, min_time_s: float = 1.0, threads: int | None = None) -> dict | None:
    """LAMMPS `peri/pmb` (with the OPENMP package's threads) on the same cube lattice.

    PMB has the constant micromodulus c = 18 K/(pi delta^4) and a tensile critical stretch;
    the block is precompressed like warp-pd's. Setup and the bond family build are excluded:
    `run 0` first, then timed runs with `pre no post no`. `bonds`: the directed bonds of the
    same lattice and horizon (warp-pd's count; LAMMPS's bond family holds the same pairs).
    """
    threads = threads or os.cpu_count() or 1
    lmp = lammps_block(config, threads)
    if lmp is None:
        return None
    n = int(lmp.get_natoms())
    steps, wall = time_lammps(lmp, min_time_s)
    lmp.close()
    step_s = wall / steps
    return {"baseline": f"lammps-{threads}t", "device": "cpu", "device_name": f"LAMMPS peri/pmb/omp, {threads} threads",
            "case": _case(n), "precision": "float64", "particles": n, "bonds": bonds, "bonds_per_point": bonds / n,
            "steps": steps, "step_s": step_s, "bond_updates_per_s": bonds / step_s,
            "simulated_s_per_wall_s": config.time.dt_s / step_s}


def time_lammps(lmp, min_time_s: float = 1.0, steps: int | None = None) -> tuple[int, float]:
    """Timed runs of a set-up LAMMPS block until min_time_s wall seconds, or exactly `steps`
    steps in one run where given: (steps, wall seconds)."""
    if steps is not None:
        t0 = time.perf_counter()
        lmp.command(f"run {steps} pre no post no")
        return steps, time.perf_counter() - t0
    steps, wall, chunk = 0, 0.0, 10
    while wall < min_time_s:
        t0 = time.perf_counter()
        lmp.command(f"run {chunk} pre no post no")
        wall += time.perf_counter() - t0
        steps += chunk
        chunk = min(chunk * 2, 1000)
    return steps, wall


def lammps_block(config: Scenario, threads: int):
    """A LAMMPS instance holding the bench's block, precompressed and run 10 steps (its setup and
    bond family built), or None where LAMMPS is not installed or does not load. Close it."""
    lammps = _load_lammps()
    if lammps is None:
        return None
    body, mat = config.body, config.material
    nx, ny, nz = body.shape
    dx = body.dx
    delta = body.horizon_ratio * dx * (1 + 1e-6)
    c = 18.0 * mat.bulk_modulus_Pa / (np.pi * (body.horizon_ratio * dx) ** 4)
    s0, _ = config.critical_stretch()
    try:
        lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite", "-sf", "omp", "-pk", "omp", str(threads)])
    except OSError as err:  # the module imports, its shared library (or libmpi) does not load
        warnings.warn(f"LAMMPS is installed but its library does not load ({err}); the LAMMPS baseline is "
                      "skipped (reinstall it with `pip install 'lammps[mpi]'`)", RuntimeWarning, stacklevel=2)
        return None
    half = [0.5 * PRECOMPRESSION * n * dx for n in (nx, ny, nz)]
    lmp.commands_string(f"""
units si
dimension 3
boundary s s s
atom_style peri
atom_modify map array
lattice sc {dx}
region box block -0.5 {nx - 0.5} -0.5 {ny - 0.5} -0.5 {nz - 0.5}
create_box 1 box
create_atoms 1 region box
pair_style peri/pmb
pair_coeff * * {c} {delta} {s0} 0.0
set group all density {mat.density_kg_m3}
set group all volume {dx ** 3}
neighbor {0.2 * dx} bin
neigh_modify delay 0 every 20 check yes
timestep {config.time.dt_s}
fix 1 all nve
run 0
displace_atoms all ramp x {half[0]} {-half[0]} x 0 {(nx - 1) * dx} units box
displace_atoms all ramp y {half[1]} {-half[1]} y 0 {(ny - 1) * dx} units box
displace_atoms all ramp z {half[2]} {-half[2]} z 0 {(nz - 1) * dx} units box
run 10 post no
""")
    return lmp
