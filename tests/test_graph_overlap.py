"""Each step kernel launched while the one before it finishes (kernels/grid_dependency.py,
warp_pd/cuda_graph.py): the same series, displacements and breaks as plain edges, bit for bit,
and the programmatic edges exactly where the downstream kernel waits for the one before."""

import dataclasses

import numpy as np
import pytest
import warp as wp

from warp_pd.kernels.grid_dependency import wait_for_prior_grids, waits_first

from .conftest import Sim
from .test_contact import _pushed_plate

BLOCK = 100


def _run(sim, cfg, overlap: bool, update: str):
    from warp_pd.solver import Solver, Stepper

    numerics = dataclasses.replace(cfg.numerics, launch_overlap=overlap)
    with Solver(sim.model, numerics, 1, update=update) as solver:
        state = solver.new_state(history_rows=300)
        stepper = Stepper(solver, state, cfg.time.dt_s, block=BLOCK)
        stepper.run(300)
        return (state.history.numpy().copy(), state.u.numpy().copy(), state.v.numpy().copy(),
                state.plastic_stretch.numpy().copy(), int(state.broken_total.numpy().sum())), stepper


def _edge_types(stepper) -> list[tuple[bool, int]]:
    """(downstream kernel waits, edge type) of every edge between two kernel nodes."""
    from warp_pd.cuda_graph import _driver, _function, _is_kernel, _nodes, dependencies, waiting_functions

    cuda = _driver()
    waiting = waiting_functions(stepper.graph.device)
    edges = []
    for node in _nodes(cuda, stepper.graph.graph):
        if _is_kernel(cuda, node):
            for upstream, data in dependencies(cuda, node):
                if _is_kernel(cuda, upstream):
                    edges.append((_function(cuda, node) in waiting, data.type))
    return edges


@pytest.mark.parametrize("one_wave", [True, False])
@pytest.mark.parametrize("update", ["beside", "apart"])
def test_overlapped_launches_give_the_plain_graphs_results(device, update, one_wave, monkeypatch):
    """The pushed plate breaks and yields bonds within its 300 steps: overlapped launches read
    the same inputs in the same order, so everything equals the plain graph's run bit for bit;
    with the bond kernel of a grid of one wave (the model's loads before the wait) and of one of
    several (the wait first; the plate's grid taken for one by patching kernels/bonds.one_wave). In
    the graph, beside: bond forces and point update, 2 kernels a step, every edge but the first
    node's programmatic (2 x 100 - 1); apart: bond forces, the structures' one-thread update
    (which does not wait: its incoming edge stays plain), point update: 2 a step less one."""
    if not wp.get_device(device).is_cuda:
        pytest.skip("CUDA graphs only: the CPU launches each kernel plainly, overlap or not")
    if not one_wave:
        monkeypatch.setattr("warp_pd.kernels.bonds.one_wave", lambda *args: False)
    cfg = _pushed_plate()
    sim = Sim(cfg, device)
    (plain, _), (overlapped, stepper) = _run(sim, cfg, False, update), _run(sim, cfg, True, update)
    for a, b in zip(plain, overlapped):
        assert np.array_equal(a, b)
    assert plain[4] > 0 and np.abs(plain[3]).max() > 0  # bonds broke and yielded
    d = wp.get_device(device)
    if d.arch < 90:
        assert stepper.overlapped_edges == 0
        return
    assert stepper.overlapped_edges == 2 * BLOCK - 1
    edges = _edge_types(stepper)
    programmatic = [waits for waits, kind in edges if kind == 1]
    assert len(programmatic) == 2 * BLOCK - 1 and all(programmatic)
    plain_edges = len(edges) - len(programmatic)
    assert plain_edges == (0 if update == "beside" else BLOCK)  # apart: each edge into the update


@wp.kernel
def _add_one(a: wp.array(dtype=wp.float32)):
    wait_for_prior_grids()
    i = wp.tid()
    a[i] = a[i] + wp.float32(1.0)


def test_a_graph_that_allocates_keeps_its_plain_edges(device):
    """Three launches of a kernel that waits: captured alone, their two edges become programmatic
    and the graph adds 3; captured with an allocation first (memory nodes, whose graphs the driver
    will not change edges of), the graph is left as captured and still adds 3."""
    from warp_pd.cuda_graph import overlap_kernels

    d = wp.get_device(device)
    if not d.is_cuda:
        pytest.skip("CUDA graphs only")
    waits_first(_add_one)
    a = wp.zeros(256, dtype=wp.float32, device=device)
    for allocates in (False, True):
        with wp.ScopedCapture(device=device, force_module_load=True) as capture:
            if allocates:
                wp.zeros(256, dtype=wp.float32, device=device)
            for _ in range(3):
                wp.launch(_add_one, dim=256, inputs=[a], device=device)
        edges = overlap_kernels(capture.graph)
        assert edges == (0 if allocates or d.arch < 90 else 2)
        wp.capture_launch(capture.graph)
        assert np.array_equal(a.numpy(), np.full(256, 3.0 * (1 + allocates), dtype=np.float32))
