"""Structural failure from a load history (beam tests): peak load, the drop that marks
failure, the deflection there, and the pre-crack stiffness."""

from __future__ import annotations

import numpy as np

from .config import Failure


def smooth(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving average over `window` rows (the relocation force is spiky step to step)."""
    if window <= 1 or len(values) == 0:
        return np.asarray(values, dtype=float)
    c = np.cumsum(np.concatenate([[0.0], values]))
    out = np.empty(len(values))
    k = np.arange(1, len(values) + 1)
    lo = np.maximum(k - window, 0)
    out[:] = (c[k] - c[lo]) / (k - lo)
    return out


def failure_index(force_s: np.ndarray, broken: np.ndarray, cfg: Failure) -> int | None:
    """Row of the peak smoothed load, once the load has since fallen below (1 - f) x peak
    with bonds broken (a drop without broken bonds is a bounce, not a crack)."""
    if len(force_s) == 0 or broken[-1] <= 0:
        return None
    peak = int(np.argmax(force_s))
    if force_s[peak] <= 0:
        return None
    after = force_s[peak:]
    return peak if after.min() < (1.0 - cfg.load_drop_fraction) * force_s[peak] else None


def window_rows(cfg: Failure, dt_row_s: float) -> int:
    return max(1, int(round(cfg.smoothing_s / dt_row_s)))


def failure_summary(t, force, deflection, broken, cfg: Failure, dt_row_s: float) -> dict:
    """P_fail_N, deflection_at_fail_m, t_fail_s and stiffness_N_per_m (None where undefined).

    The stiffness is the least-squares slope of smoothed load against deflection over the rows
    before the peak where the load lies between 10% and 50% of the peak: past the start-up
    transient, and before cracking bends the curve over.
    """
    fs = smooth(np.asarray(force), window_rows(cfg, dt_row_s))
    i = failure_index(fs, np.asarray(broken), cfg)
    peak = int(np.argmax(fs)) if len(fs) else 0
    out = {"failed": i is not None, "P_fail_N": float(fs[peak]) if len(fs) else 0.0,
           "t_fail_s": float(t[peak]) if i is not None else None,
           "deflection_at_fail_m": None, "stiffness_N_per_m": None}
    if deflection is None or len(fs) == 0:
        return out
    d = smooth(np.asarray(deflection), window_rows(cfg, dt_row_s))
    if i is not None:
        out["deflection_at_fail_m"] = float(d[peak])
    sel = np.flatnonzero((fs[:peak + 1] >= 0.1 * fs[peak]) & (fs[:peak + 1] <= 0.5 * fs[peak]))
    if len(sel) >= 3 and np.ptp(d[sel]) > 0:
        out["stiffness_N_per_m"] = float(np.polyfit(d[sel], fs[sel], 1)[0])
    return out
