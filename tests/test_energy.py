"""An elastic block without damage conserves energy.

For a linear system, leapfrog conserves H = sum 1/2 m v(n-1/2).v(n+1/2) + U(u(n)) exactly; the
bond law is linear up to the geometric nonlinearity, whose relative size is the strain
amplitude (1e-5 here). So in float64 H may drift by no more than ~1e-5 relative; we allow 1e-4.
"""

import numpy as np
import pytest
import warp as wp

from warp_pd.kernels.energy import strain_energy_density
from warp_pd.model import build_model
from warp_pd.stability import stable_steps

from .conftest import Sim, make_scenario


def test_elastic_block_conserves_energy(device):
    cfg = make_scenario(material={"yield_strength_Pa": None, "compressive_strength_Pa": None},
                        body={"points": [10, 6, 6]}, numerics={"precision": "float64"})
    sim = Sim(cfg, device, dt_s=0.5 * stable_steps(build_model(cfg, device)).sharp_s)
    model, state = sim.model, sim.state
    x = model.x0_host
    L = np.ptp(x[:, 0]) + model.dx_m
    u = np.zeros_like(x)
    u[:, 0] = 1e-5 * L / np.pi * np.sin(np.pi * (x[:, 0] - x[:, 0].min()) / L)  # strain ~1e-5
    state.u.assign(u)
    mass = cfg.material.density_kg_m3 * model.volume_m3
    w = wp.zeros(model.n_points, dtype=wp.float64, device=device)

    def potential():
        strain_energy_density(model, state, w)
        return w.numpy().sum() * model.volume_m3

    v_prev = state.v.numpy().copy()  # v(-1/2) = 0
    energies, kinetic = [], []
    for _ in range(300):
        U = potential()
        sim.step()
        v_next = state.v.numpy()
        kinetic.append(0.5 * mass * (v_prev * v_next).sum())
        energies.append(kinetic[-1] + U)
        v_prev = v_next.copy()
    energies = np.array(energies)
    assert energies[0] > 0
    assert np.abs(energies - energies[0]).max() / energies[0] < 1e-4
    # the block really oscillates: strain energy turns largely into kinetic energy
    assert max(kinetic) > 0.5 * energies[0]


def test_energy_series_rows_are_the_bodys_energies(device):
    # output.energy_series: row n holds sum_i W_i V, W from u(n) and the plastic stretch that
    # step n's bond law gives at u(n), and sum_i 1/2 m |v_i(n-1/2)|^2: the same sums the host
    # forms from a copy of the state before step n whose bonds it has updated (float64; on CUDA
    # the device adds in another order, hence rel 1e-12 rather than equality).
    from warp_pd.kernels.bonds import eval_bond_forces
    from warp_pd.kernels.energy import kinetic_energy
    from warp_pd.outputs import EnergySeries
    from warp_pd.series import SeriesLayout
    from warp_pd.solver import Solver

    cfg = make_scenario(body={"points": [8, 5, 4]}, numerics={"precision": "float64"})
    model = build_model(cfg, device)
    output = EnergySeries()
    solver = Solver(model, cfg.numerics, record_every=2, device_columns=[output])
    state = solver.new_state(history_rows=8)
    x = model.x0_host
    state.u.assign(2e-3 * np.sin(3.0 * x))  # beyond yield in places: plastic stretch enters W
    w = wp.zeros(model.n_points, dtype=wp.float64, device=device)
    expected = {}
    dt = 0.5 * stable_steps(model).sharp_s
    for n in range(12):
        if n % 2 == 0:
            copy = state.clone()
            eval_bond_forces(model, copy, solver.plan)  # yield (and breaks) at u(n)
            strain_energy_density(model, copy, w)
            expected[n] = (w.numpy().sum() * model.volume_m3, kinetic_energy(model, state))
        solver.step(state, dt)
    cols = SeriesLayout(model, solver.rows, [output]).columns(state.history.numpy()[:6])
    for k, n in enumerate(range(0, 12, 2)):
        strain, kinetic = expected[n]
        assert cols[f"{model.body_name}/strain_energy"][k] == pytest.approx(strain, rel=1e-12)
        assert cols[f"{model.body_name}/kinetic_energy"][k] == pytest.approx(kinetic, rel=1e-12, abs=1e-30)
    assert cols[f"{model.body_name}/strain_energy"][0] > 0 and cols[f"{model.body_name}/kinetic_energy"][-1] > 0
    solver.close()
