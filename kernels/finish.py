"""Which thread of a launch finishes last, so that work needing the whole launch's sums (the
structures' update after the bond forces' broken-bond counts) can run at the end of the same
kernel instead of in a launch of its own.

On CUDA a thread that wrote what the last thread will read (`wrote`: its atomic adds of broken
bonds) fences those writes before it is counted, so the thread that brings the count to
`threads` sees them once it fences again; the others skip the fence, which would stall them
until all their stores (the accelerations) had landed. The count is taken once per group of
threads of a warp running together (one atomic for up to 32 threads, not one per thread on a
single word). That thread resets the counter for
the next launch. On the CPU a launch runs its threads one after another, so the last thread is
the one that counts to `threads`.
"""

import warp as wp

_LAST_TO_FINISH = """
#if defined(__CUDA_ARCH__)
    if (wrote)
        __threadfence();
    unsigned int group = __activemask();
    int leader = __ffs(group) - 1;
    int lane = threadIdx.x & 31;
    int before = 0;
    if (lane == leader)
        before = atomicAdd(&finished[0], __popc(group));
    before = __shfl_sync(group, before, leader);
    int last = (lane == leader && before + __popc(group) == threads) ? 1 : 0;
    if (last) {
        __threadfence();
        finished[0] = 0;
    }
    return last;
#else
    finished[0] += 1;
    if (finished[0] != threads)
        return 0;
    finished[0] = 0;
    return 1;
#endif
"""


@wp.func_native(_LAST_TO_FINISH)
def last_to_finish(finished: wp.array(dtype=wp.int32), threads: wp.int32, wrote: wp.int32) -> wp.int32:
    """1 in the one thread of the launch that finishes last, 0 in the others; `finished` is an
    int32[1] counter, zero before the launch and reset by that thread; `threads` the launch size;
    `wrote` nonzero where this thread wrote what the last one reads."""
    ...
