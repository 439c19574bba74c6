"""The last thread of a launch to finish (kernels/finish.py), on which the two-kernel CUDA step
runs the structures' update: exactly one thread is chosen, it sees every other thread's atomic
adds, and the counter is left at zero for the next launch."""

import pytest
import warp as wp

from warp_pd.kernels.finish import last_to_finish


@wp.kernel(module="unique", enable_backward=False)
def add_then_finish(total: wp.array(dtype=wp.int64), finished: wp.array(dtype=wp.int32), threads: wp.int32,
                    seen: wp.array(dtype=wp.int64), chosen: wp.array(dtype=wp.int32)):
    t = wp.tid()
    wrote = int(0)
    if t % 3 == 0:  # threads of a warp arrive apart; only these write what the last one reads
        wp.atomic_add(total, 0, wp.int64(t + 1))
        wp.atomic_add(total, 1, wp.int64(1))
        wrote = 1
    if last_to_finish(finished, threads, wrote) != 0:
        wp.atomic_add(chosen, 0, 1)
        seen[0] = wp.atomic_add(total, 0, wp.int64(0))
        seen[1] = wp.atomic_add(total, 1, wp.int64(0))


@pytest.mark.parametrize("threads", [1, 31, 100_003])
def test_one_thread_finishes_last_and_sees_every_add(device, threads):
    total = wp.zeros(2, dtype=wp.int64, device=device)
    finished = wp.zeros(1, dtype=wp.int32, device=device)
    seen = wp.zeros(2, dtype=wp.int64, device=device)
    chosen = wp.zeros(1, dtype=wp.int32, device=device)
    for launch in (1, 2):  # the counter was reset by the first launch's last thread
        wp.launch(add_then_finish, dim=threads, inputs=[total, finished, threads], outputs=[seen, chosen],
                  device=device)
        # m = ceil(n / 3) threads t = 3 q, q < m: sum (3 q + 1) = 3 m (m - 1) / 2 + m per launch
        m = -(-threads // 3)
        assert chosen.numpy()[0] == launch
        assert seen.numpy().tolist() == [launch * (3 * m * (m - 1) // 2 + m), launch * m]
        assert finished.numpy()[0] == 0


def test_the_counter_compiles_for_cuda_with_its_fences():
    """The CUDA side of the counter, compiled to PTX for sm_90 by Warp's NVRTC without a GPU:
    the fences, the warp's active mask, its popcount and the shuffle are all in the code."""
    import tempfile

    module = add_then_finish.module
    try:
        paths = wp.compile_aot_module(module, arch=90, use_ptx=True, module_dir=tempfile.mkdtemp())
    except Exception as e:  # a Warp build without NVRTC
        pytest.skip(f"no CUDA compiler in this Warp: {e}")
    ptx = paths[0].read_text()
    for instruction in ("membar.gl", "activemask", "popc", "shfl.sync", "atom.global.add"):
        assert instruction in ptx, instruction
    assert ptx.count("membar.gl") >= 2  # before the count, and after it in the last thread
