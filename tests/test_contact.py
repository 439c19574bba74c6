"""Relocation contact (Eq 12-16): points that the cylinder overtakes end on its surface, and
the force on the cylinder equals minus the momentum change of the relocated points over dt."""

import numpy as np
import pytest

from .conftest import Sim, make_scenario


@pytest.mark.parametrize("axis", [(0.0, 0.0, 1.0), (0.0, 1.0, 0.0)])
def test_relocation_and_momentum_force(device, axis):
    dx, dt, speed = 0.1, 1e-4, 20.0  # the cylinder advances 2 mm per step
    axis_v = np.asarray(axis)
    cfg = make_scenario(
        body={"points": [3, 3, 3], "spacing_m": dx, "horizon_ratio": 1.0},
        time={"dt_s": dt, "duration_s": 10 * dt},
        numerics={"precision": "float64"},
        cylinders={"pin": {"diameter_m": 1.0, "axis": list(axis), "center_m": [0.25 + 0.5 + 0.001, 0.15, 0.15],
                           "speed_m_s": speed, "direction": [-1.0, 0.0, 0.0]}},
    )
    sim = Sim(cfg, device, 4)
    model, state = sim.model, sim.state
    radius = 0.5
    for n in range(3):
        v_before = state.v.numpy().copy()
        sim.step()
        v_after = state.v.numpy()
        y = model.x0_host + state.u.numpy()
        center = state.cylinder_center.numpy()[0]
        rel = y - center
        radial = rel - np.outer(rel @ axis_v, axis_v)
        dist = np.linalg.norm(radial, axis=1)
        assert dist.min() >= radius * (1 - 1e-12)  # nobody is left inside
        moved = state.contacts.numpy()[0]
        # Eq 15-16, with v_before + a dt the predicted velocity (a = bond forces / rho)
        predicted = v_before + state.acceleration() * dt
        expected = -(cfg.material.density_kg_m3 * model.volume_m3 * (v_after - predicted)).sum(0) / dt
        force = state.cylinder_forces_N(model, dt)[0]
        # fixed point (kernels/fixed_point.py): each relocated point's term is within q / (2 dt^2)
        assert force == pytest.approx(expected, rel=1e-9, abs=1e-9 + moved * model.push_quantum_kg_m / (2 * dt**2))
        if n == 0:
            # the first contact: the three points on the cylinder's line of approach, 1 mm in
            assert moved == 3
            assert force[0] == pytest.approx(3 * 920.0 * dx**3 * 1e-3 / dt**2, rel=1e-9)
        if moved:
            assert np.isclose(dist, radius, rtol=1e-9).sum() >= moved  # the moved ones lie on it
        assert force[0] >= 0.0  # the body pushes the cylinder back along +x
