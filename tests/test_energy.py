"""An elastic block without damage conserves energy.

For a linear system, leapfrog conserves H = sum 1/2 m v(n-1/2).v(n+1/2) + U(u(n)) exactly; the
bond law is linear up to the geometric nonlinearity, whose relative size is the strain
amplitude (1e-5 here). So in float64 H may drift by no more than ~1e-5 relative; we allow 1e-4.
"""

import numpy as np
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
