"""A kernel that may start before the one before it has finished (CUDA, compute capability 9.0+).

In a CUDA graph each kernel normally starts only once the kernel before it has finished and its
writes are flushed: the card drains, then fills again with the next grid. A graph edge of the
programmatic kind (warp_pd/cuda_graph.py) lets the next grid launch as soon as every block of
the one before it has started, so that its blocks are placed on the multiprocessors while the
last blocks before them still run. Before `wait_for_prior_grids`, the hardware's wait for the
whole grid before it to finish with its writes visible (`griddepcontrol.wait`), such a kernel
may read only what no kernel of a step writes (the model's arrays: reference positions,
partners, bond counts, boundary sets, the cylinders' axes and radii) and write nothing: the
kernel before it, and the one before that, may still be running. Every thread that reads or
writes the state waits before it does, so that the kernel's own end implies the end of everything
before it, as a plain edge does. Loading the model's values first overlaps their round trips with
the kernel before (H100, the base case: 1.434-1.444 s with the wait first, 1.341-1.345 s with the
model's loads before it; docs/performance.md).

Launched plainly (no such edge, an older card, the CPU) the wait does nothing.
"""

import weakref

import warp as wp

_WAIT = """
#if defined(__CUDA_ARCH__) && (__CUDA_ARCH__ >= 900)
    asm volatile("griddepcontrol.wait;" ::: "memory");
#endif
"""

# The architecture from which the wait is compiled in (sm_90).
WAITING_ARCH = 90


@wp.func_native(_WAIT)
def wait_for_prior_grids(): ...


# Kernels whose threads call wait_for_prior_grids before any load or store of the state: only an
# edge into one of these may be made programmatic.
_WAITING = weakref.WeakSet()


def waits_first(kernel):
    """Mark `kernel` as reading nothing but the model's arrays before wait_for_prior_grids in any
    thread; returns it."""
    _WAITING.add(kernel)
    return kernel


def waiting_kernels() -> list:
    """The kernels marked by `waits_first` that are still alive."""
    return list(_WAITING)
