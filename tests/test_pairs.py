"""The CPU's pair evaluation: reverse slots, and bands that keep threads apart."""

import numpy as np
import pytest

from warp_pd.errors import ConfigError
from warp_pd.launch_plan import choose_bands, plan_pairs, reverse_slots
from warp_pd.model import build_model
from warp_pd.solver import Solver

from .conftest import make_scenario


def _point_major(model):
    return model.bond_partner.numpy().T, model.bond_count.numpy()


def test_reverse_slots_point_back():
    model = build_model(make_scenario(body={"points": [7, 5, 4]}), "cpu")
    partner, counts = _point_major(model)
    rev = reverse_slots(partner, counts)  # (n, max_bonds): the slot number at j of bond (j, i)
    width = model.max_bonds
    for i in range(model.n_points):
        for k in range(counts[i]):
            j, kr = partner[i, k], rev[i, k]
            assert partner[j, kr] == i and rev[j, kr] == k
    assert (rev[np.arange(width)[None, :] >= counts[:, None]] == -1).all()


@pytest.mark.parametrize("n,reach", [(10_648, 1_521), (97_336, 6_500), (24_300, 820), (9_300, 300), (120, 60), (5, 0),
                                     (100, 90)])
def test_bands_are_wide_enough_for_their_phases(n, reach):
    # With q + 1 phases a band may write into the q bands after it; bands of one phase are
    # q + 1 apart, so no two of them write one entry if every band holds >= reach / q points
    # (or if a phase holds a single band).
    q, per_phase = choose_bands(n, reach)
    band_size = -(-n // (per_phase * (q + 1)))
    assert 1 <= q <= 3 and per_phase >= 1 and (q * band_size >= reach or per_phase == 1)
    assert per_phase * (q + 1) <= 64


def test_phases_cover_every_point_once_in_order():
    model = build_model(make_scenario(body={"points": [24, 10, 8]}), "cpu")
    partner, counts = _point_major(model)
    for threads in (1, 2, 5):
        plan = plan_pairs(partner, counts, threads, "cpu")
        seen = np.concatenate([o.numpy() for launches in plan.phases for o in launches])
        assert sorted(seen.tolist()) == list(range(model.n_points))
        for launches in plan.phases:
            for order in launches:
                assert (np.diff(order.numpy()) > 0).all()  # a launch walks its bands in order
        q = len(plan.phases) - 1
        reach = max(int(partner[i, k]) - i for i in range(model.n_points) for k in range(counts[i]))
        assert q * plan.band_size >= reach


def solver_of(cfg, device):
    return Solver(build_model(cfg, device), cfg.numerics)


def test_pairs_are_refused_on_cuda_and_with_lanes(device):
    if device.startswith("cuda"):
        with pytest.raises(ConfigError, match="CPU only"):
            solver_of(make_scenario(numerics={"bond_evaluation": "pairs"}), device)
    else:
        with pytest.raises(ConfigError, match="bond_lanes"):
            solver_of(make_scenario(numerics={"bond_evaluation": "pairs", "bond_lanes": 4}), device)
        assert solver_of(make_scenario(numerics={"bond_lanes": 4}), device).plan.pair_plan is None
