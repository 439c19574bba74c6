"""`warp-pd bench` records: what each number is computed from, and baselines on the same lattice."""

import dataclasses

import pytest

from warp_pd.bench import block_scenario, bytes_per_step, run_bench
from warp_pd.model import build_model
from warp_pd.solver import Solver


def test_bench_records_are_consistent(device):
    records = run_bench(device, [1000], ["float32", "float64"], ice=False, numpy_max=1000, lammps_max=0,
                        min_time_s=0.05, say=lambda s: None)
    ours = [r for r in records if "baseline" not in r]
    numpy_rec = next(r for r in records if r.get("baseline") == "numpy")
    assert [r["precision"] for r in ours] == ["float32", "float64"]
    for r in ours:
        # bond updates per second = directed bonds x steps / wall time
        assert r["bond_updates_per_s"] == pytest.approx(r["bonds"] / r["step_s"], rel=1e-12)
        assert r["simulated_s_per_wall_s"] == pytest.approx(r["dt_s"] / r["step_s"], rel=1e-12)
        # Bond arrays hold a 4 B partner and a plastic stretch, which also marks broken bonds, per
        # slot (padding only adds).
        per_slot = 4 + (4 if r["precision"] == "float32" else 8)
        assert r["bytes_per_bond_bond_arrays"] >= per_slot
        assert r["bytes_per_bond_bond_arrays"] <= per_slot * 1.6  # a 10^3 block pads short interior rows
        assert r["finite"] and r["warmup_s"] > 0 and r["neighbor_build_s"] > 0
    # The numpy baseline runs the same lattice: the same directed bonds.
    assert numpy_rec["bonds"] == ours[0]["bonds"] and numpy_rec["particles"] == ours[0]["particles"]
    assert ours[1]["fp64_over_fp32_step_time"] == pytest.approx(ours[1]["step_s"] / ours[0]["step_s"])


def test_bytes_moved_per_step_follow_the_layout(device):
    m32 = build_model(block_scenario(1000, "float32"), device)
    m64 = build_model(block_scenario(1000, "float64"), device)
    # per bond 4 (partner) + sizeof(s_p), which also marks broken bonds; per point
    # (6 + 3 L) + (12 + 3 L) scalars for L lanes + 4 B of count (no cylinders)
    for m, s in ((m32, 4), (m64, 8)):
        lanes = Solver(m).plan.lanes
        assert bytes_per_step(m, lanes) == m.n_bonds * (4 + s) + m.n_points * ((18 + 6 * lanes) * s + 4)
    cfg = block_scenario(1000, "float32")
    brittle = build_model(dataclasses.replace(cfg, material=dataclasses.replace(cfg.material, yield_strength_Pa=None)),
                          device)
    lanes = Solver(brittle).plan.lanes
    assert not brittle.plastic and bytes_per_step(brittle, lanes) == brittle.n_bonds * 5 + brittle.n_points * (
        (18 + 6 * lanes) * 4 + 4)  # a 1 B flag per bond, no stretch
    stencil = build_model(block_scenario(1000, "float32", layout="stencil"), device)
    lanes = Solver(stencil).plan.lanes
    # no partner streamed: the stencil's tables are a few kB that stay in cache
    assert bytes_per_step(stencil, lanes) == stencil.n_bonds * 4 + stencil.n_points * ((18 + 6 * lanes) * 4 + 4)


def test_the_largest_block_is_bound_by_memory_or_by_32_bit_strides(monkeypatch):
    """The capacity sweep's largest cube: the side whose estimate (warp_pd/memory.py) is within
    90% of the free memory, and whose per-slot row of n x 8 B stays within a 32-bit stride; no
    longer the 2^31 - 1 slots of flat arrays (122 slots a point: 260^3 points)."""
    import warp_pd.bench as bench
    import warp_pd.memory as memory

    monkeypatch.setattr(memory, "free_bytes", lambda device: 2e9)
    side, bound = bench.largest_block("float32", "explicit", "cpu")
    fits = lambda n, layout: memory.estimate_bytes(block_scenario(n**3, "float32", layout=layout), layout) <= 1.8e9
    assert bound == "memory" and fits(side, "explicit") and not fits(side + 1, "explicit")
    side_s, _ = bench.largest_block("float32", "stencil", "cpu")
    assert side_s > side and fits(side_s, "stencil") and not fits(side_s + 1, "stencil")
    monkeypatch.setattr(memory, "free_bytes", lambda device: 80e9)  # an 80 GB card: memory binds
    side, bound = bench.largest_block("float32", "stencil", "cpu")
    on_card = lambda n: memory.estimate_bytes(block_scenario(n**3, "float32", layout="stencil"), "stencil") <= 72e9
    assert bound == "memory" and side**3 * 122 > 2**31 - 1 and on_card(side) and not on_card(side + 1)
    monkeypatch.setattr(memory, "free_bytes", lambda device: 1e15)
    side, bound = bench.largest_block("float32", "stencil", "cpu")
    assert bound == "32-bit array strides" and side**3 * 8 <= 2**31 - 1 < (side + 1) ** 3 * 8


def test_automatic_bond_lanes(device):
    # One thread a point on the CPU; on CUDA enough lanes for 2^18 threads, at least 12 slots
    # each: the H100 sweep's best counts for the 1e4 block, the ice case, 1e5 and 1e6 points.
    from warp_pd.launch_plan import choose_bond_lanes

    cases = {(10_648, 122): 8, (24_300, 78): 4, (97_336, 122): 4, (1_000_000, 122): 1}
    for (n, max_bonds), lanes in cases.items():
        expected = lanes if device.startswith("cuda") else 1
        assert choose_bond_lanes(0, n, max_bonds, device) == expected
        assert choose_bond_lanes(16, n, max_bonds, device) == 16  # an explicit request stands


def test_one_wave_grids_take_more_registers(device):
    # A float32 bond launch that fits the device at once at 80 registers a thread (3 blocks of
    # 256 in a multiprocessor) takes 80 in blocks of 256; one block more takes the multi-wave
    # shape, 56 registers in blocks of 128; float64 keeps its cap in blocks of 256.
    import warp as wp

    from warp_pd.kernels.bonds import CUDA_REGISTERS, bond_launch_shape, one_wave

    fits = 3 * 256 * wp.get_device(device).sm_count
    assert bond_launch_shape(wp.float32, fits + 256, device) == (56, 128)
    assert bond_launch_shape(wp.float64, fits + 256, device) == (CUDA_REGISTERS[wp.float64], 256)
    if device.startswith("cuda"):
        assert bond_launch_shape(wp.float32, fits, device) == (80, 256)
        assert bond_launch_shape(wp.float32, 24_300 * 4 + 32, device) == (80, 256)  # the ice case, 4 lanes
        # 9 blocks of 128 at 56 registers a multiprocessor (9 * 128 * 56 <= 65536 < 10 * 128 * 56)
        resident = 9 * 128 * wp.get_device(device).sm_count
        assert one_wave(resident, 56, device, 128) and not one_wave(resident + 1, 56, device, 128)
    assert bond_launch_shape(wp.float64, 100, device) == (CUDA_REGISTERS[wp.float64], 256)
    assert bond_launch_shape(wp.float32, 100, device) == ((80, 256) if device.startswith("cuda") else (56, 128))


def test_a_lammps_that_does_not_load_is_skipped_with_a_warning(monkeypatch):
    # An installed `lammps` module whose shared library cannot be opened (libmpi missing) must
    # not end the bench after its own timings: the baseline is skipped, and the user told why.
    import warp_pd.bench_baselines as baselines

    def broken_lammps(cmdargs):
        raise OSError("libmpi.so.12: cannot open shared object file")

    monkeypatch.setattr(baselines, "_load_lammps", lambda: broken_lammps)
    with pytest.warns(RuntimeWarning, match="libmpi.so.12"):
        assert baselines.lammps_baseline(block_scenario(1000, "float32"), bonds=1) is None


def test_fast_math_is_recorded_where_it_compiles(device):
    # numerics.fast_math reaches only the CUDA compiler: on the CPU the 'fast' timing is exact math.
    records = run_bench(device, [1000], ["float32"], ice=False, numpy_max=0, lammps_max=0, min_time_s=0.05,
                        say=lambda s: None, maths=("exact", "fast"))
    assert [r["math"] for r in records] == ["exact", "fast" if device.startswith("cuda") else "exact"]
    assert records[0]["bonds"] == records[1]["bonds"] and all(r["finite"] for r in records)


def test_the_ice_case_at_finer_resolutions_keeps_its_sheet_and_a_stable_step():
    # The paper's sheet (7.8 x 7.8 x 0.26 m) at k points through its thickness: 30 k a side, one
    # spacing dx = 0.26 m / k in every direction, and dt = 1e-4 s x 3 / k, since the sharp limit
    # 2 / omega_max scales with dx (omega_max ~ wave speed / dx): below it at every k.
    from warp_pd.bench import ice_case_name, ice_scenario
    from warp_pd.model import build_model
    from warp_pd.stability import stable_steps

    assert ice_case_name(3) == "ice_column" and ice_case_name(10) == "ice-10lay"
    for k in (3, 4, 10):
        cfg = ice_scenario("float32", layers=k)
        assert tuple(cfg.body.points) == (30 * k, 30 * k, k)
        dx = [cfg.body.size_m[a] / cfg.body.points[a] for a in range(3)]
        assert max(dx) - min(dx) < 1e-12 * max(dx) and dx[2] == pytest.approx(0.26 / k, rel=1e-12)
        assert cfg.time.dt_s == pytest.approx(1e-4 * 3 / k, rel=1e-12)
    ratios = [ice_scenario("float32", layers=k).time.dt_s /
              stable_steps(build_model(ice_scenario("float32", layers=k), "cpu")).sharp_s for k in (3, 4)]
    assert all(0.6 < r < 0.8 for r in ratios), ratios  # the paper's 0.71 kept, not drifting toward 1


def test_settling_times_the_ice_in_motion():
    # At 0.5 m/s the cylinder closes its 1 cm standoff in 0.02 s; the elastic wave (sqrt(E / rho)
    # = 980 m/s) then crosses the 7.8 m sheet in about 8 ms. Only the held points stay exactly at
    # rest: 3 layers on the x- face and on both y faces, (3 x 90 + 2 x 3 x 87) x 3 of 24,300.
    from warp_pd.bench import bench_case, ice_scenario

    cfg = ice_scenario("float32")
    still = bench_case("ice_column", cfg, "cpu", min_time_s=0.01)
    moving = bench_case("ice_column", cfg, "cpu", min_time_s=0.01, settle_s=0.04)
    assert still["settled_s"] == 0.0 and still["at_rest_share"] == 1.0
    assert moving["settled_s"] == pytest.approx(0.04, rel=1e-9)
    held = (3 * 90 + 2 * 3 * 87) * 3 / 24_300
    assert held <= moving["at_rest_share"] < held + 0.01, moving["at_rest_share"]
