"""The stepper: a block of steps whose CUDA graph cannot be instantiated is stepped by plain
launches instead, from the state it started in, with a warning (a capture runs nothing)."""

import numpy as np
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
