"""The step's CUDA graph as the driver holds it: its kernel nodes counted, and the edges into
kernels that wait in hardware for the grid before them (kernels/grid_dependency.py)
made programmatic, so that each such kernel launches while the one before it finishes.

A programmatic edge from the upstream kernel's launch-order port lets the downstream grid launch
once every upstream block has started; the downstream kernel reads the model's arrays and then,
before anything of the state, waits (`griddepcontrol.wait`) until the upstream grid has finished
and its writes are visible. The results are those of plain edges, bit for bit (tests/test_graph_overlap.py).
Driver API through ctypes (CUDA 12.3+ for edge data); where anything is missing, the graph is
left as captured.
"""

from __future__ import annotations

import ctypes
import functools

import warp as wp

from .kernels.grid_dependency import WAITING_ARCH, waiting_kernels

CU_GRAPH_NODE_TYPE_KERNEL = 0  # CUgraphNodeType
CU_GRAPH_DEPENDENCY_TYPE_PROGRAMMATIC = 1  # CUgraphDependencyType
CU_GRAPH_KERNEL_NODE_PORT_LAUNCH_ORDER = 2  # active once all of the kernel's blocks have begun
KERNEL_NODE_PARAMS_BYTES = 128  # CUDA_KERNEL_NODE_PARAMS_v2 is 88 B; its first field is the CUfunction


class EdgeData(ctypes.Structure):
    """CUgraphEdgeData."""

    _fields_ = [("from_port", ctypes.c_ubyte), ("to_port", ctypes.c_ubyte), ("type", ctypes.c_ubyte),
                ("reserved", ctypes.c_ubyte * 5)]


_P, _SIZE = ctypes.c_void_p, ctypes.POINTER(ctypes.c_size_t)
_SIGNATURES = {
    "cuGraphGetNodes": [_P, _P, _SIZE],
    "cuGraphNodeGetType": [_P, ctypes.POINTER(ctypes.c_int)],
    "cuGraphKernelNodeGetParams_v2": [_P, _P],
    "cuGraphNodeGetDependencies_v2": [_P, _P, _P, _SIZE],
    "cuGraphRemoveDependencies_v2": [_P, _P, _P, _P, ctypes.c_size_t],
    "cuGraphAddDependencies_v2": [_P, _P, _P, _P, ctypes.c_size_t],
}


@functools.cache
def _driver():
    """libcuda with the functions used here typed, or None where it or one of them is missing."""
    try:
        cuda = ctypes.CDLL("libcuda.so.1")
        for name, argtypes in _SIGNATURES.items():
            getattr(cuda, name).argtypes = argtypes
    except (OSError, AttributeError):
        return None
    return cuda


def _nodes(cuda, graph) -> list[int] | None:
    count = ctypes.c_size_t(0)
    if cuda.cuGraphGetNodes(graph, None, ctypes.byref(count)) != 0:
        return None
    nodes = (ctypes.c_void_p * count.value)()
    if cuda.cuGraphGetNodes(graph, nodes, ctypes.byref(count)) != 0:
        return None
    return list(nodes[: count.value])


def _is_kernel(cuda, node) -> bool:
    kind = ctypes.c_int()
    return cuda.cuGraphNodeGetType(node, ctypes.byref(kind)) == 0 and kind.value == CU_GRAPH_NODE_TYPE_KERNEL


def _function(cuda, node) -> int | None:
    params = (ctypes.c_ubyte * KERNEL_NODE_PARAMS_BYTES)()
    if cuda.cuGraphKernelNodeGetParams_v2(node, params) != 0:
        return None
    return ctypes.c_void_p.from_buffer(params).value


def dependencies(cuda, node) -> list[tuple[int, EdgeData]] | None:
    """(upstream node, edge data) of each edge into `node`."""
    count = ctypes.c_size_t(0)
    if cuda.cuGraphNodeGetDependencies_v2(node, None, None, ctypes.byref(count)) != 0:
        return None
    if count.value == 0:  # a root node
        return []
    upstream, data = (ctypes.c_void_p * count.value)(), (EdgeData * count.value)()
    if cuda.cuGraphNodeGetDependencies_v2(node, upstream, data, ctypes.byref(count)) != 0:
        return None
    return list(zip(upstream[: count.value], data[: count.value]))


def graph_kernel_nodes(graph) -> int | None:
    """Kernel nodes of a captured Warp graph; None where the driver cannot be asked."""
    cuda = _driver()
    nodes = _nodes(cuda, graph.graph) if cuda is not None else None
    return None if nodes is None else sum(_is_kernel(cuda, node) for node in nodes)


def waiting_functions(device) -> set[int]:
    """The CUfunctions on `device` of the kernels marked by kernels/grid_dependency.waits_first,
    where their module was compiled for an architecture that has the wait."""
    d = wp.get_device(device)
    functions = set()
    for kernel in waiting_kernels():
        # Warp keeps one module exec per (context, block size) a kernel was launched with
        for (context, _), module_exec in list(kernel.module.execs.items()):
            if context != d.context or (module_exec.compile_arch or 0) < WAITING_ARCH:
                continue
            try:
                functions.add(int(module_exec.get_kernel_hooks(kernel).forward))
            except (RuntimeError, KeyError, TypeError):
                continue
    return functions


def overlap_kernels(graph) -> int:
    """Make each edge between two kernel nodes of the (not yet instantiated) Warp graph whose
    downstream kernel waits (kernels/grid_dependency.waits_first), and has that edge alone,
    programmatic from the upstream's launch-order port. Returns the edges made so; 0 on a card
    older than compute capability 9.0, or where the graph holds memory nodes."""
    d = graph.device
    cuda = _driver()
    if cuda is None or not d.is_cuda or d.arch < WAITING_ARCH or graph.graph_exec is not None:
        return 0
    nodes = _nodes(cuda, graph.graph) or []
    waiting = waiting_functions(d)
    changed = 0
    for node in nodes:
        if not _is_kernel(cuda, node) or _function(cuda, node) not in waiting:
            continue
        edges = dependencies(cuda, node)
        if edges is None or len(edges) != 1 or edges[0][1].type != 0 or not _is_kernel(cuda, edges[0][0]):
            continue
        upstream, downstream = ctypes.c_void_p(edges[0][0]), ctypes.c_void_p(node)
        edge = EdgeData(from_port=CU_GRAPH_KERNEL_NODE_PORT_LAUNCH_ORDER, to_port=0,
                        type=CU_GRAPH_DEPENDENCY_TYPE_PROGRAMMATIC)
        if cuda.cuGraphRemoveDependencies_v2(graph.graph, ctypes.byref(upstream), ctypes.byref(downstream), None,
                                             1) != 0:
            continue
        if cuda.cuGraphAddDependencies_v2(graph.graph, ctypes.byref(upstream), ctypes.byref(downstream),
                                          ctypes.byref(edge), 1) != 0:
            # put the plain edge back, or the kernel would no longer wait for the one before it
            if cuda.cuGraphAddDependencies_v2(graph.graph, ctypes.byref(upstream), ctypes.byref(downstream),
                                              None, 1) != 0:
                raise RuntimeError("could not restore an edge of the step's CUDA graph")
            continue
        changed += 1
    return changed
