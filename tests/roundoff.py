"""Bounds on what a bond's reference vector d dx, rounded once, moves against x0_j - x0_i, the
difference of two rounded positions: the tolerances where kernels take one or the other."""

import numpy as np
import warp as wp


def unit_roundoff(model) -> float:
    return 2.0**-24 if model.scalar is wp.float32 else 2.0**-53


def reference_eps(model) -> float:
    """Relative error of x0_j - x0_i against d dx: half an ulp of each position, over dx."""
    return 2 * float(np.spacing(np.abs(model.x0_host).max().astype(np.float32 if model.scalar is wp.float32
                                                                    else np.float64))) / model.dx_m


def stretch_bound(model, s):
    """|ds| between the two: s = |y| / |xi| - 1 moves by eps |s| through xi (r and r0 share it,
    x 2 for the direction of y). From positions, s = (r - r0) / r0: r - r0 is exact (Sterbenz),
    and the roundings of r, r0 and the quotient add u (1 + |s|) each; from a table, s = eta .
    (xi + y) / (r0 (r + r0)): the dot product's and the quotient's roundings add a few u |s|,
    and r's u (1 + |s|) (u the unit round-off; 4 u taken for either)."""
    s = np.abs(s)
    return 2 * reference_eps(model) * s + 4 * unit_roundoff(model) * (1 + s)


def force_bound(model):
    """Per point, what the stretches' |ds| can move its acceleration: a bond's force c (s - s_p) V
    y / |y| moves by c V |ds| at most, c <= c0 x the surface correction's largest factor, with
    |s| of a bond that still pulls or pushes at most max(s0, |sc|, s_Y, s_cap)."""
    s_lim = max(abs(v) for v in (model.s0, model.sc, model.s_yield, model.s_cap) if np.isfinite(v) and abs(v) < 1e29)
    factor = model.bond_factor.numpy().max() if model.bond_factor is not None else 1.0
    return model.bond_count.numpy() * factor * model.c0 * model.volume_m3 * stretch_bound(model, s_lim) / model.density_kg_m3
