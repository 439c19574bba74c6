import numpy as np
import pytest

from warp_pd.model import BOND_TOLERANCE, build_model

from .conftest import make_scenario


def brute_force_bonds(points, delta):
    """All pairs with |x_j - x_i| <= delta (1 + tol), by an O(N^2) float64 search."""
    d = np.sqrt(((points[:, None, :] - points[None, :, :]) ** 2).sum(-1))
    np.fill_diagonal(d, np.inf)
    return [set(np.flatnonzero(row <= delta * (1 + BOND_TOLERANCE))) for row in d]


@pytest.mark.parametrize("m", [1.0, 2.5, 3.0])
def test_bond_list_equals_brute_force(device, m):
    model = build_model(make_scenario(body={"points": [9, 7, 5], "horizon_ratio": m}), device)
    n = model.n_points
    partner = model.bond_partner.numpy()
    count = model.bond_count.numpy()
    expected = brute_force_bonds(model.x0_host, model.horizon_m)
    for i in range(n):
        mine = [int(partner[k, i]) for k in range(count[i])]
        assert mine == sorted(expected[i]), f"point {i}"
    assert model.n_bonds == sum(len(e) for e in expected)
    assert model.max_bonds == max(len(e) for e in expected)


def test_interior_point_has_full_horizon(device):
    # On a cubic lattice, the points within 3 dx of a point (itself excluded) number 122.
    model = build_model(make_scenario(body={"points": [7, 7, 7]}), device)
    assert model.bond_count.numpy().max() == 122


def test_too_many_bond_slots_is_refused(device, monkeypatch):
    from warp_pd.errors import WarpPdError
    from warp_pd.kernels import slots

    monkeypatch.setattr(slots, "MAX_ROW_BYTES", 100)  # a row of 6*5*4 = 120 points x 8 B > 100 B
    with pytest.raises(WarpPdError, match="Warp array stride"):
        build_model(make_scenario(), device)
