"""The stepper: a block of steps whose CUDA graph cannot be instantiated is stepped by plain
launches instead, from the state it started in, with a warning (a capture runs nothing)."""

import numpy as np
import pytest
import warp as wp

from .conftest import Sim, make_scenario


class _Uninstantiable:
    graph_exec = None  # what Warp leaves when cudaGraphInstantiate fails


def test_a_graph_that_cannot_be_instantiated_falls_back_to_plain_launches(monkeypatch):
    cfg = make_scenario(body={"points": [6, 4, 3]}, time={"dt_s": 1e-5, "duration_s": 1e-3},
                        cylinders={"pin": {"diameter_m": 0.4, "axis": [0.0, 0.0, 1.0], "center_m": [0.8, 0.15, 0.0],
                                           "speed_m_s": 20.0, "direction": [-1.0, 0.0, 0.0]}})
    reference, fallen = Sim(cfg, "cpu"), Sim(cfg, "cpu")
    reference.step(25)

    def fail(graph, stream=None):
        raise RuntimeError("Graph creation error: invalid argument")

    stepper = fallen.stepper(block=10)
    monkeypatch.setattr(stepper, "_capture", lambda: setattr(stepper, "graph", _Uninstantiable()))
    monkeypatch.setattr(wp, "capture_launch", fail)
    stepper.use_graph = True  # as on CUDA
    notes = []
    stepper.warn = notes.append
    stepper.run(25)
    assert not stepper.use_graph and stepper.graph is None
    assert len(notes) == 1 and "could not be instantiated" in notes[0] and "invalid argument" in notes[0]
    assert int(fallen.state.step.numpy()[0]) == 25
    assert np.array_equal(fallen.state.u.numpy(), reference.state.u.numpy())
    assert np.array_equal(fallen.state.history.numpy(), reference.state.history.numpy())
    stepper.run(10)  # and stays on plain launches, without warning again
    assert int(fallen.state.step.numpy()[0]) == 35 and len(notes) == 1


@pytest.mark.parametrize("precision", ["float32", "float64"])
@pytest.mark.parametrize("value", [np.inf, -np.inf, np.nan])
def test_the_integrator_flags_a_displacement_that_is_not_finite(device, precision, value):
    """state.nonfinite is set when u becomes inf or NaN, and stays clear for the largest finite
    values, in either precision (the test is |u| <= the largest finite value)."""
    from warp_pd.kernels.integrate import integrate

    sim = Sim(make_scenario(numerics={"precision": precision}), device)
    model, state = sim.model, sim.state
    dtype = np.float32 if precision == "float32" else np.float64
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
