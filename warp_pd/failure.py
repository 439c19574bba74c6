"""Structural failure from a load history (beam tests): the crack-initiation load, the
deflection there, the drop that confirms failure, and the pre-crack stiffness."""

from __future__ import annotations

import numpy as np

from .config import Failure


def smooth(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving average over `window` rows (the relocation force is spiky step to step)."""
    values = np.asarray(values, dtype=float)
    if window <= 1 or len(values) == 0:
        return values
    c = np.cumsum(np.concatenate([[0.0], values]))
    k = np.arange(1, len(values) + 1)
    lo = np.maximum(k - window, 0)
    return (c[k] - c[lo]) / (k - lo)


def window_rows(cfg: Failure, dt_row_s: float) -> int:
    return max(1, int(round(cfg.smoothing_s / dt_row_s)))


def failed(force_s: np.ndarray, broken: np.ndarray, cfg: Failure) -> bool:
    """Bonds have broken and the smoothed load has since fallen below (1 - f) x its peak.
    (A drop without broken bonds is a bounce, not a crack.)"""
    if len(force_s) == 0 or broken[-1] <= 0:
        return False
    peak = int(np.argmax(force_s))
    return force_s[peak] > 0 and force_s[peak:].min() < (1.0 - cfg.load_drop_fraction) * force_s[peak]


def beam_deflection(columns: dict, body: str, cfg: Failure):
    """The deflection probe's record [m], or None."""
    return columns[f"{body}/{cfg.deflection_probe}"] if cfg.deflection_probe else None


def value_at_break(t: np.ndarray, values, end: int) -> float:
    """The least-squares quadratic in time of `values` over [t_fail / 4, t_fail], evaluated at
    the break: the load the beam carried as it cracked. A smooth trend (elastic rise bending
    over at yield) is followed to its curvature; ringing of contact and beam of amplitude A with
    3.7 or more periods in the window leaves under 0.42 A at the window's end (the test's
    worst case), where a maximum picks up its peaks, +A."""
    window = slice(end // 4, end + 1)
    if window.stop - window.start < 4:
        return float(np.asarray(values)[end])
    tw = t[window] - t[end]
    return float(np.polyval(np.polyfit(tw, np.asarray(values, dtype=np.float64)[window], 2), 0.0))


def failure_summary(t, force, deflection, broken, cfg: Failure, dt_row_s: float) -> dict:
    """P_fail_N, deflection_at_fail_m, t_fail_s, stiffness_N_per_m (None where undefined).

    Failure starts at the first broken bond (t_fail); P_fail is the load then, read off a fit
    (`value_at_break`) so that it measures the beam and not the ringing; P_peak_before_break_N
    is the largest smoothed load up to then. The stiffness is (dF/dt) / (d delta/dt), each
    slope a least-squares line against time over [0.1, 0.5] t_fail: past the start-up
    transient, before yield and cracking bend the curve over. Load and deflection both ring
    about straight lines at the loading rate (the pin starts at full speed), and fitting each
    against time averages the ringing out, where fitting load against deflection would pair
    the two oscillations.
    """
    t = np.asarray(t)
    fs = smooth(force, window_rows(cfg, dt_row_s))
    broken = np.asarray(broken)
    cracked = np.flatnonzero(broken > 0)
    is_failed = failed(fs, broken, cfg)
    end = int(cracked[0]) if len(cracked) else len(fs) - 1
    out = {"failed": bool(is_failed), "P_fail_N": None, "P_peak_before_break_N": None, "t_fail_s": None,
           "deflection_at_fail_m": None, "P_peak_N": float(fs.max()) if len(fs) else None,
           "stiffness_N_per_m": None}
    if len(fs) == 0:
        return out
    if is_failed:
        out["P_fail_N"] = value_at_break(t, force, end)
        out["P_peak_before_break_N"] = float(fs[:end + 1].max())
        out["t_fail_s"] = float(t[end])
    if deflection is None:
        return out
    if is_failed:
        out["deflection_at_fail_m"] = value_at_break(t, deflection, end)
    window = slice(int(0.1 * end), int(0.5 * end) + 1)
    if window.stop - window.start >= 3:
        rate_d = np.polyfit(t[window], np.asarray(deflection)[window], 1)[0]
        rate_f = np.polyfit(t[window], np.asarray(force)[window], 1)[0]
        if rate_d > 0:
            out["stiffness_N_per_m"] = float(rate_f / rate_d)
    return out
