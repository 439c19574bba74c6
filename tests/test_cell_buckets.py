"""The contact search's cell buckets (kernels/cell_buckets.py): every pair within the radius
found once, whatever the hash collisions; an overflowing bucket reported, never silent; points
flung far away keep a defined cell."""

import numpy as np
import pytest

from warp_pd.errors import WarpPdError
from warp_pd.kernels.cell_buckets import build_cell_buckets, new_cell_buckets
from warp_pd.kernels.short_range import build_pair_list
from warp_pd.outputs import PairCapacityCheck, Span

from .conftest import Sim, make_scenario


def test_few_buckets_still_give_each_pair_within_the_radius_once(device):
    # 64 buckets for 210 points scattered over ~100 cells: many cells share a bucket, and one
    # cell's 27 neighbours can hash to one bucket twice; each candidate must still appear once.
    cfg = make_scenario(body={"points": [7, 6, 5], "spacing_m": 0.1}, contact={"short_range": True})
    sim = Sim(cfg, device, 1)
    model, state = sim.model, sim.state
    pl = state.pairs
    pl.buckets = new_cell_buckets(model.n_points, pl.radius_m, pl.capacity, device, buckets=64)
    rng = np.random.default_rng(5)
    state.u.assign(0.08 * rng.standard_normal((model.n_points, 3)))
    build_pair_list(model, state)
    assert int(pl.buckets.most.numpy()[0]) == 0  # no bucket overflowed
    y = (model.x0_host + state.u.numpy()).astype(np.float32)
    r = np.linalg.norm(y[:, None] - y[None], axis=-1)
    count, partner = pl.count.numpy(), pl.partner.numpy().reshape(model.n_points, pl.capacity)
    for i in range(model.n_points):
        held = partner[i, :count[i]].tolist()
        # float32 distances on both sides; a pair within 1e-6 of the radius may go either way
        assert set(np.flatnonzero(r[i] <= pl.radius_m * (1 - 1e-6))) - {i} <= set(held)
        assert set(held) <= set(np.flatnonzero(r[i] <= pl.radius_m * (1 + 1e-6)))
        assert held == sorted(set(held))  # ascending, no duplicates


def test_an_overflowing_bucket_is_reported_and_stops_the_run(device):
    import warp as wp

    # 10 points in one cell, buckets of 4: the bucket keeps 4 and records that 10 came.
    grid = new_cell_buckets(10, 1.0, 4, device)
    build_cell_buckets(grid, wp.array(np.full((10, 3), 0.5, np.float32), dtype=wp.vec3, device=device))
    assert int(grid.most.numpy()[0]) == 10
    assert int(grid.count.numpy().max()) == 10
    kept = grid.points.numpy().reshape(grid.buckets, 4)[int(grid.count.numpy().argmax())]
    assert sorted(kept.tolist()) == sorted(set(kept.tolist())) and set(kept.tolist()) <= set(range(10))

    cfg = make_scenario(body={"points": [4, 3, 2], "spacing_m": 0.1}, contact={"short_range": True})
    pairs = Sim(cfg, device, 1).state.pairs
    pairs.buckets.most.fill_(pairs.capacity + 3)
    check = PairCapacityCheck(pairs, 1e-6, 1)
    with pytest.raises(WarpPdError, match=rf"{pairs.capacity + 3} points fell in one cell bucket.*pair_capacity"):
        check.act(Span(done=10, end=10, planned=10))


def test_points_flung_far_away_keep_a_cell(device):
    import warp as wp

    # Beyond 2^31 cells the conversion to int32 would be undefined; the cell is clamped.
    far = np.array([[1e30, -1e30, 0.0], [-1e30, 1e30, 3e38], [0.2, 0.2, 0.2], [0.3, 0.2, 0.2]], np.float32)
    grid = new_cell_buckets(4, 0.5, 8, device)
    build_cell_buckets(grid, wp.array(far, dtype=wp.vec3, device=device))
    assert int(grid.count.numpy().sum()) == 4 and int(grid.most.numpy()[0]) == 0
    with pytest.raises(ValueError, match="power of two"):
        new_cell_buckets(4, 0.5, 8, device, buckets=48)


def test_the_memory_estimate_counts_the_contact_arrays(device):
    from warp_pd import memory

    # The estimate is what refuses a body too large before anything is allocated: with
    # short-range contact it must cover every array of the pair list and its search.
    cfg = make_scenario(body={"points": [9, 7, 5], "spacing_m": 0.1}, contact={"short_range": True})
    pairs = Sim(cfg, device, 1).state.pairs
    arrays = [pairs.positions, pairs.built_at, pairs.partner, pairs.bond_slot, pairs.count, pairs.rebuild,
              pairs.builds, pairs.needed, pairs.buckets.count, pairs.buckets.points, pairs.buckets.most]
    allocated = sum(a.capacity for a in arrays)
    estimated = memory.contact_bytes(cfg, 9 * 7 * 5)
    assert estimated == allocated - 16  # all but the four one-word counters (rebuild, builds, needed, most)
    assert memory.estimate_bytes(cfg) - memory.estimate_bytes(make_scenario(body={"points": [9, 7, 5],
                                                                                  "spacing_m": 0.1})) == estimated
