"""A block whose bonds are all strained elastically, for comparing bond-force arithmetic."""

import numpy as np

from warp_pd.kernels.bonds import eval_bond_forces

from .conftest import Sim, make_scenario


def strained_block_accelerations(device, numerics: dict) -> np.ndarray:
    """The bond forces' accelerations [m/s^2] of a 9 x 8 x 7 block with random displacements of
    1e-5 m (|s| ~ 1e-4, below yield and failure: every bond contributes, none breaks or yields),
    as float64, under the `numerics` given (its precision among them)."""
    cfg = make_scenario(body={"points": [9, 8, 7], "spacing_m": 0.1}, numerics=numerics)
    sim = Sim(cfg, device)
    model, state = sim.model, sim.state
    rng = np.random.default_rng(11)
    u = 1e-5 * rng.standard_normal((model.n_points, 3))
    state.u.assign(u.astype(np.float32 if numerics["precision"] == "float32" else np.float64))
    eval_bond_forces(model, state, sim.solver.plan)
    assert int(state.broken_count.numpy().sum()) == 0
    return state.acceleration().astype(np.float64)
