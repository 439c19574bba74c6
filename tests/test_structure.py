"""SDOF free vibration (Eq 17) by central difference against the damped closed form
u = u0 exp(-zeta w t) (cos w_d t + zeta / sqrt(1 - zeta^2) sin w_d t)."""

import math

import numpy as np
import pytest

from .conftest import Sim, make_scenario


def test_sdof_free_vibration(device):
    M, K, zeta = 3.0e5, 5.0e8, 0.03
    omega = math.sqrt(K / M)
    dt = 0.05 / omega  # omega dt = 0.05
    n = int(round(5 * 2 * math.pi / omega / dt))  # five periods
    cfg = make_scenario(
        body={"points": [1, 1, 1]}, time={"dt_s": dt, "duration_s": n * dt},
        cylinders={"structure": {"diameter_m": 1.0, "center_m": [10.0, 0.0, 0.0], "direction": [-1.0, 0.0, 0.0],
                                 "sdof": {"mass_kg": M, "stiffness_N_m": K, "damping_ratio": zeta}}},
    )
    sim = Sim(cfg, device, n)
    state = sim.state
    u0 = 1e-3
    # u(-dt) from the Taylor series with v(0) = 0 and a(0) = -K u0 / M
    state.sdof_state.assign(np.array([u0 * (1 - 0.5 * (omega * dt) ** 2), u0]))
    sim.stepper(block=n).run(n)
    h = state.history.numpy()
    t, u = h[:, 0], h[:, 1]
    wd = omega * math.sqrt(1 - zeta**2)
    exact = u0 * np.exp(-zeta * omega * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    # Central difference shortens the period by (omega dt)^2 / 24 (relative); after five periods
    # the phase error is 5 * 2 pi * (omega dt)^2 / 24 rad, and the amplitude error is of the same
    # order. Allow twice that, in units of u0.
    phase_error = 5 * 2 * math.pi * (omega * dt) ** 2 / 24
    assert np.abs(u - exact).max() < 2 * phase_error * u0
    # Period from upward zero crossings, decay from successive peaks
    up = np.flatnonzero((u[:-1] < 0) & (u[1:] >= 0))
    tc = t[up] - u[up] * dt / (u[up + 1] - u[up])
    period = np.diff(tc).mean()
    assert period == pytest.approx(2 * math.pi / wd, rel=(omega * dt) ** 2 / 24 * 2 + 1e-4)
    peaks = [u[i] for i in range(1, len(u) - 1) if u[i] > u[i - 1] and u[i] >= u[i + 1] and u[i] > 0]
    decrement = np.log(peaks[0] / peaks[1])
    assert decrement == pytest.approx(2 * math.pi * zeta / math.sqrt(1 - zeta**2), rel=0.02)
    # v and a recorded beside u are the central differences of u
    v = h[:, 2]
    assert np.allclose(v[1:-1], (u[2:] - u[:-2]) / (2 * dt), rtol=1e-9, atol=1e-12)
