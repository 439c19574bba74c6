"""Recorded CPU launches: a replayed launch acts on the arrays' current contents, a launch with
another array or value is recorded anew, and old entries go beyond the limit."""

import numpy as np
import warp as wp

from warp_pd.kernels.launch import RecordedLaunches, launch


@wp.kernel
def scale_add(x: wp.array(dtype=float), a: float, y: wp.array(dtype=float)):
    i = wp.tid()
    y[i] = y[i] + a * x[i]


class Holder:
    def __init__(self):
        self.recorded_launches = RecordedLaunches()


def test_replayed_launches_act_like_fresh_ones():
    x = wp.array(np.arange(4, dtype=np.float32), device="cpu")
    y = wp.zeros(4, dtype=float, device="cpu")
    state = Holder()
    for _ in range(3):
        launch(scale_add, 4, [x, 2.0], [y], "cpu", state)
    assert np.array_equal(y.numpy(), 6.0 * np.arange(4))  # y += 2 x, three times
    x.assign(np.ones(4, dtype=np.float32))  # new contents, same array: the recording reads them
    launch(scale_add, 4, [x, 2.0], [y], "cpu", state)
    assert np.array_equal(y.numpy(), 6.0 * np.arange(4) + 2.0)
    launch(scale_add, 4, [x, 0.5], [y], "cpu", state)  # another value: another entry
    z = wp.zeros(4, dtype=float, device="cpu")
    launch(scale_add, 4, [x, 1.0], [z], "cpu", state)  # another array: another entry
    assert np.array_equal(y.numpy(), 6.0 * np.arange(4) + 2.5) and np.array_equal(z.numpy(), np.ones(4))
    assert len(state.recorded_launches.entries) == 3


def test_entries_beyond_the_limit_are_dropped():
    recorded = RecordedLaunches()
    y = wp.zeros(1, dtype=float, device="cpu")
    x = wp.ones(1, dtype=float, device="cpu")
    for k in range(RecordedLaunches.LIMIT + 10):
        recorded.launch(scale_add, 1, [x, float(k)], [y], "cpu")
    assert len(recorded.entries) == RecordedLaunches.LIMIT
    assert y.numpy()[0] == sum(range(RecordedLaunches.LIMIT + 10))  # every launch ran once


@wp.struct
class Pair:
    x: wp.array(dtype=float)
    a: float


@wp.kernel
def scale_add_struct(p: Pair, y: wp.array(dtype=float)):
    i = wp.tid()
    y[i] = y[i] + p.a * p.x[i]


def test_a_struct_argument_is_recorded_once_and_read_anew():
    """A struct is keyed by its identity (its printed form would copy its arrays every launch)."""
    p = Pair()
    p.x, p.a = wp.array(np.arange(4, dtype=np.float32), device="cpu"), 2.0
    y = wp.zeros(4, dtype=float, device="cpu")
    state = Holder()
    for _ in range(3):
        launch(scale_add_struct, 4, [p], [y], "cpu", state)
    assert len(state.recorded_launches.entries) == 1
    p.x.assign(np.ones(4, dtype=np.float32))
    launch(scale_add_struct, 4, [p], [y], "cpu", state)
    assert np.array_equal(y.numpy(), 6.0 * np.arange(4) + 2.0)
