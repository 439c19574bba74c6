"""What a run reports: the cost estimate before it starts (a short timed run of the real
stepper) and the summary (summary.json) at its end."""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from . import __version__
from .config import Scenario
from .failure import beam_deflection, failure_summary
from .io.summary import crushing_energy, load_statistics
from .iso19906 import ice_geometry, iso19906_summary
from .kernels.energy import kinetic_energy, strain_energy_density
from .model import Model
from .record import SeriesRecord
from .solver import Stepper
from .stability import StableSteps
from .state import State


def versions() -> dict:
    """The software a run's numbers came from."""
    import platform

    import h5py

    return {"warp_pd_version": __version__, "warp_version": wp.config.version,
            "python_version": platform.python_version(), "numpy_version": np.__version__,
            "h5py_version": h5py.__version__, "hdf5_version": h5py.version.hdf5_version}


def estimate_step_time(stepper: Stepper, budget_s: float = 0.5) -> float:
    """Wall seconds per step, measured on the real arrays, which are then restored.

    The first block compiles the kernels (and captures the graph on CUDA); it is not timed.
    The final row's kernels are compiled too (those of a step that commits nothing, which may
    differ from a step's), so that a run's wall time counts no compilation.
    """
    state, device = stepper.state, stepper.solver.model.device
    saved = state.clone()
    unit = stepper.block if stepper.use_graph else 1
    stepper.run(unit)
    wp.synchronize_device(device)
    taken, elapsed = stepper.timed(unit, budget_s, 20 * unit)
    stepper.solver.record_final_row(state, stepper.dt_s)
    state.assign(saved)
    wp.synchronize_device(device)
    return elapsed / taken


def cost_report(config: Scenario, model: Model, n_steps: int, steps: StableSteps, step_s: float) -> str:
    m, dt = model, config.time.dt_s
    lines = [
        f"scenario {config.scenario.name} on {m.device}: {m.n_points:,} points, "
        f"{m.n_bonds // 2:,} bonds (max {m.max_bonds} per point), {n_steps:,} steps of {dt:.4g} s",
        f"stable dt: sharp 2/omega_max = {steps.sharp_s:.4g} s, Eq 20 bound = {steps.eq20_s:.4g} s"
        + (f", SDOF 2/omega = {steps.sdof_s:.4g} s" if math.isfinite(steps.sdof_s) else "")
        + f"; dt = {dt / steps.sharp_s:.2f} x sharp, {dt / steps.eq20_s:.2f} x Eq 20",
        f"estimated wall time {step_s * n_steps:.1f} s ({step_s * 1e3:.3f} ms/step, "
        f"{m.n_bonds / step_s / 1e9:.3f} G bond updates/s)",
    ]
    return "\n".join(lines)


def energy_balance(config: Scenario, model: Model, state: State, work_J: float, structure: str | None,
                   window_s: float) -> dict:
    """The energy balance of an ice run: the structure's work per volume of ice it swept over
    the statistics' window (from first contact)."""
    geom = ice_geometry(config)
    if geom is None or structure is None:
        return {}
    h, w = geom
    travel = config.cylinders[structure].speed_m_s * window_s
    density = wp.zeros(model.n_points, dtype=wp.float64, device=model.device)
    strain_energy_density(model, state, density)
    strain_J = float(density.numpy().sum()) * model.volume_m3
    return crushing_energy(work_J, kinetic_energy(model, state), strain_J, h * w * travel)


def run_summary(config: Scenario, model: Model, state: State, record: SeriesRecord, steps: StableSteps,
                steps_done: int, wall_s: float, neighbor_build_s: float, run_dir: str) -> dict:
    cols = record.columns()
    body, dt = config.body.name, config.time.dt_s
    t = cols["time"]
    name = config.structure_name
    force = cols[f"{name}/force"] if name is not None else np.zeros(len(t))
    speed = config.cylinders[name].speed_m_s if name is not None else 0.0
    u, v, a = (cols.get(f"{name}/{k}") for k in "uva")  # None where the structure is rigid
    summary = load_statistics(t, force, u, v, a, speed)
    f = config.failure
    if f is not None:
        deflection = beam_deflection(cols, body, f)
        summary.update(failure_summary(t, cols[f"{f.cylinder}/force"], deflection, cols[f"{body}/broken_bonds"], f,
                                       record.dt_row_s))
    summary.update(iso19906_summary(config))
    summary.update(energy_balance(config, model, state, record.work_J, name, summary["stats_window_s"]))
    if state.pairs is not None:
        summary["contact_list_builds"] = int(state.pairs.builds.numpy()[0])
    broken, damage = cols[f"{body}/broken_bonds"], cols[f"{body}/damage_mean"]
    return {
        **summary,
        "duration_s": steps_done * dt,
        "steps": steps_done,
        "dt_s": dt,
        "dt_stable_s": steps.sharp_s,
        "dt_stable_eq20_s": steps.eq20_s,
        "dt_stable_sdof_s": steps.sdof_s if math.isfinite(steps.sdof_s) else None,
        "particles": model.n_points,
        "bonds": model.n_bonds // 2,
        "broken_bonds": int(round(float(broken[-1]))) if len(t) else 0,
        "damage_mean": float(damage[-1]) if len(t) else 0.0,
        "compressive_failure": config.material.compressive_failure,
        "broken_bond_compression": config.material.broken_bond_compression,
        "short_range_contact": config.contact.short_range,
        "precision": config.numerics.precision,
        "structure": name,
        "wall_s": wall_s,
        "neighbor_build_s": neighbor_build_s,
        "device": model.device,
        "device_name": wp.get_device(model.device).name,
        **versions(),
        "run_dir": run_dir,
    }
