"""Stability at the extremes: each case either runs with bounded output or is refused up front
with a message naming the limit it violates; never a silent NaN.

A small sheet (2.6 m x 2.6 m, the base case's dx) and 0.04 s of contact keep each run short.
Bound on the load: the contact pressure cannot exceed the acoustic impact pressure rho c v plus
the crushing strength sigma_c, over the contact area D T (c = sqrt(E/rho)); a factor of 3
allows for the lattice's stress concentrations at first contact.
"""

import math

import numpy as np
import pytest

from warp_pd.config import load_scenario
from warp_pd.errors import StabilityError
from warp_pd.runner import RunOptions, run_scenario, with_duration

from .conftest import Sim, make_scenario

SMALL = ["body.points=[30, 30, 3]", "body.size_m=[2.6, 2.6, 0.26]", "cylinders.structure.center_m=[3.6, 1.3, 0.0]",
         "output.snapshot_interval_s=0.0", "output.flush_interval_s=0.01"]


def run(tmp_path, *sets, duration=0.04):
    loaded = with_duration(load_scenario("ice_column", SMALL + list(sets)), duration)
    return loaded.config, run_scenario(loaded, RunOptions(device="cpu", out_dir=tmp_path / "run", quiet=True))


def load_bound(config, speed) -> float:
    m = config.material
    c = math.sqrt(m.youngs_modulus_Pa / m.density_kg_m3)
    area = config.cylinders["structure"].diameter_m * config.body.shape[2] * config.body.dx
    return 3.0 * (m.density_kg_m3 * c * speed + m.compressive_strength_Pa) * area


def assert_bounded(config, summary, speed):
    for k in ("F_max_N", "F_mean_N", "u_max_m", "a_max_m_s2"):
        assert np.isfinite(summary[k]), k
    assert 0 <= summary["F_max_N"] < load_bound(config, speed)


@pytest.mark.parametrize("speed", [0.01, 10.0])
def test_ice_speed_extremes_stay_bounded(tmp_path, speed):
    # 0.01 m/s would need 1 s to close the 1 cm gap: start in contact instead
    config, summary = run(tmp_path, f"cylinders.structure.speed_m_s={speed}", "cylinders.structure.standoff_m=0.0")
    assert_bounded(config, summary, speed)
    assert summary["F_max_N"] > 0


@pytest.mark.parametrize("layers", [1, 2])
def test_one_and_two_layer_sheets_stay_bounded(tmp_path, layers):
    config, summary = run(tmp_path, f"body.points=[30, 30, {layers}]", f"body.size_m=[2.6, 2.6, {layers * 2.6 / 30!r}]")
    assert_bounded(config, summary, 0.5)


def test_soft_ice_runs_and_stiff_ice_is_refused_at_the_base_dt(tmp_path):
    config, summary = run(tmp_path, "material.youngs_modulus_Pa=0.1e9")
    assert_bounded(config, summary, 0.5)
    # E = 10 GPa: the sharp limit scales as 1/sqrt(E), to ~0.42e-4 s, below dt = 1e-4 s
    with pytest.raises(StabilityError, match="sharp stable limit"):
        run(tmp_path / "stiff", "material.youngs_modulus_Pa=10e9")
    config, summary = run(tmp_path / "stiff_ok", "material.youngs_modulus_Pa=10e9", "time.dt_s=3e-5")
    assert_bounded(config, summary, 0.5)


@pytest.mark.parametrize("stiffness", [1e6, 1e11])
def test_structure_stiffness_extremes_stay_bounded(tmp_path, stiffness):
    config, summary = run(tmp_path, f"cylinders.structure.sdof.stiffness_N_m={stiffness}")
    assert_bounded(config, summary, 0.5)
    # the structure moves no more than the static deflection under the largest load, twice over
    assert abs(summary["u_max_m"]) <= 2.0 * summary["F_max_N"] / stiffness + 1e-12


def test_a_structure_too_light_for_dt_is_refused(tmp_path):
    # M = 1 kg, K = 5e8 N/m: 2/omega = 2/sqrt(5e8) = 8.9e-5 s < dt = 1e-4 s
    with pytest.raises(StabilityError, match="oscillator"):
        run(tmp_path, "cylinders.structure.sdof.mass_kg=1.0")


def test_a_barely_touching_cylinder_runs(tmp_path):
    config, summary = run(tmp_path, "cylinders.structure.standoff_m=0.0", duration=0.005)
    assert_bounded(config, summary, 0.5)


def test_a_cylinder_advancing_a_horizon_per_step_is_refused(tmp_path):
    # delta = 0.26 m per 1e-4 s step: 2600 m/s
    with pytest.raises(StabilityError, match="more than the lattice spacing"):
        run(tmp_path, "cylinders.structure.speed_m_s=2600.0")


def test_a_body_too_large_for_the_device_is_refused_before_allocating(monkeypatch):
    """The estimate (per bond slot 8 B of partner index and search scratch in the explicit
    layout, none in the stencil, plus 4 B of plastic stretch; per point 300 B) against the device's free memory: refused with both numbers
    where even the stencil layout does not fit."""
    import warp_pd.memory as memory
    from warp_pd.errors import WarpPdError
    from warp_pd.model import build_model

    cfg = load_scenario("ice_column").config
    assert memory.estimate_bytes(cfg) == 24_300 * 122 * (8 + 4) + 24_300 * 300  # m = 3: 122 bonds an interior point
    need = memory.estimate_bytes(cfg, "stencil")
    assert need == 24_300 * 122 * 4 + 24_300 * 300
    monkeypatch.setattr(memory, "free_bytes", lambda device: need)  # 90% of it is usable: too little
    with pytest.raises(WarpPdError, match="need about 0.02 GB"):
        build_model(cfg, "cpu")


def test_free_memory_is_known_on_the_cpu_without_psutil(monkeypatch):
    """Warp's CPU free_memory reads 0 without psutil (a plain install has none): the host's own
    figure is used, so no body is refused for want of it."""
    import warp as wp

    from warp_pd.memory import free_bytes

    monkeypatch.setattr(type(wp.get_device("cpu")), "free_memory", property(lambda self: 0))
    free = free_bytes("cpu")
    assert free is None or free > 100 * 2**20


@pytest.mark.parametrize("precision", ["float32", "float64"])
@pytest.mark.parametrize("value", [np.inf, -np.inf, np.nan])
def test_the_integrator_flags_a_displacement_that_is_not_finite(device, precision, value):
    """state.nonfinite is set when u becomes inf or NaN, and stays clear for the largest finite
    values, in either precision (the test is |u| <= the largest finite value)."""
    from warp_pd.kernels.integrate import integrate

    sim = Sim(make_scenario(numerics={"precision": precision}), device)
    model, state = sim.model, sim.state
    dtype = np.dtype(precision)
    u = np.zeros((model.n_points, 3), dtype=dtype)
    u[1, 2] = np.finfo(dtype).max  # finite: no flag
    u[2, 0] = -np.finfo(dtype).max
    state.u.assign(u)
    integrate(model, state, 1, 0.0)
    assert int(state.nonfinite.numpy()[0]) == 0
    u[model.n_points // 2, 1] = value
    state.u.assign(u)
    integrate(model, state, 1, 0.0)
    assert int(state.nonfinite.numpy()[0]) == 1
