"""The share of the base case's directed bonds at rest in a checkpoint (CPU): y = xi + eta rounds to
xi in float32, and also with no plastic stretch (the bonds the bond kernel now skips after their
square roots), and eta = 0 exactly.
    python rest_fraction.py RUN/checkpoint.h5"""
import sys

import h5py
import numpy as np
import warp as wp

from warp_pd.warp_start import quiet_warp

quiet_warp()
wp.init()
import warp_pd  # noqa: E402
from warp_pd.model import build_model  # noqa: E402

m = build_model(warp_pd.load("ice_column").config, "cpu")
partner = m.bond_partner.numpy()  # (max_bonds, n)
counts = m.bond_count.numpy()
x0 = m.x0.numpy().astype(np.float32)
with h5py.File(sys.argv[1], "r") as f:
    u, sp, step = f["state/u"][:], f["state/plastic_stretch"][:], int(f["state/step"][0])
n = u.shape[0]
p = partner.T  # (n, max_bonds)
sp = sp.reshape(n, -1)[:, :p.shape[1]]
valid = np.arange(p.shape[1])[None, :] < counts[:, None]
j = np.where(valid, p, 0)
xi = x0[j] - x0[:, None, :]
eta = u[j] - u[:, None, :]
same = np.all(xi + eta == xi, axis=2) & valid
total = valid.sum()
print(f"step {step} (t = {step * 1e-4:.1f} s): {total} directed bonds; y rounds to xi: {same.sum() / total:.3f}; "
      f"and s_p = 0: {(same & (sp == 0)).sum() / total:.3f}; eta = 0: {(np.all(eta == 0, axis=2) & valid).sum() / total:.3f}")
