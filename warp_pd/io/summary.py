"""Load statistics of a run and the summary table (printed and saved as summary.json)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from ..reference import REFERENCES
from .write_errors import reported_as


def load_statistics(time_s, force_N, u_m, v_m_s, a_m_s2, speed_m_s: float) -> dict:
    """Statistics over the window from the first contact to the end of the run.

    The start of the run, before the structure touches the ice, carries no load and would only
    dilute the means; every mean is a plain average over the recorded steps of the window. A
    statistic that does not apply is None: the oscillator's (u, v, a given as None) where the
    structure is rigid, every mean over a window that never began. A run that never touched
    the structure had zero load: its F_max and F_mean are 0.
    """
    force = np.asarray(force_N)
    touching = np.flatnonzero(force != 0.0)
    start = int(touching[0]) if len(touching) else len(force)
    window = slice(start, None)
    has = start < len(force)

    def stat(fn, values):
        return float(fn(np.asarray(values)[window])) if has and values is not None else None

    mean_abs_v = stat(lambda x: np.mean(np.abs(x)), v_m_s)
    loaded = force[window]
    return {
        "F_max_N": stat(np.max, force) if has else 0.0,
        "F_mean_N": stat(np.mean, force) if has else 0.0,
        "u_max_m": stat(np.max, u_m),
        "u_mean_m": stat(np.mean, u_m),
        "a_max_m_s2": stat(lambda x: np.max(np.abs(x)), a_m_s2),
        "v_mean_abs_m_s": mean_abs_v,
        "velocity_coefficient": mean_abs_v / speed_m_s if mean_abs_v is not None and speed_m_s > 0 else None,
        "t_first_contact_s": float(time_s[start]) if has else None,
        "stats_window_s": float(time_s[-1] - time_s[start]) if has else 0.0,
        "unloaded_share": float(np.mean(loaded == 0.0)) if has else None,
        "dominant_load_frequency_Hz": dominant_frequency(np.asarray(time_s)[window], loaded) if has else None,
    }


def dominant_frequency(time_s, values) -> float | None:
    """The frequency of the largest peak of |FFT| above zero of the values less their linear
    trend (a load that grows over the run would otherwise put its peak in the lowest bin)
    [Hz]; None for fewer than 4 rows."""
    if len(values) < 4:
        return None
    t = np.asarray(time_s, dtype=float)
    values = np.asarray(values, dtype=float)
    spectrum = np.abs(np.fft.rfft(values - np.polyval(np.polyfit(t - t[0], values, 1), t - t[0])))
    freq = np.fft.rfftfreq(len(values), float(time_s[1] - time_s[0]))
    return float(freq[1 + np.argmax(spectrum[1:])])


def crushing_energy(work_J: float, kinetic_J: float, strain_J: float, swept_volume_m3: float) -> dict:
    """What the structure put into the ice per volume it swept, and how much of it the ice
    dissipated (work less the kinetic and strain energy left in the body) [J/m^3]. The
    mean-load identity: work per swept volume = F_mean / (w h) for a steady advance."""
    if swept_volume_m3 <= 0:
        return {}
    return {"work_J": work_J, "kinetic_energy_J": kinetic_J, "strain_energy_J": strain_J,
            "swept_volume_m3": swept_volume_m3,
            "work_per_swept_volume_J_m3": work_J / swept_volume_m3,
            "dissipated_per_swept_volume_J_m3": (work_J - kinetic_J - strain_J) / swept_volume_m3}


def json_ready(value):
    """`value` as strict JSON takes it: non-finite floats (an infinite stable step, a NaN) as
    null, numpy scalars as Python numbers (integers stay integers), tuples as lists."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def write_json_atomic(path: Path, data: dict) -> None:
    """Strict JSON (no NaN or Infinity), written to a temporary file and renamed."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    text = json.dumps(json_ready(data), indent=2, sort_keys=False, allow_nan=False) + "\n"
    with reported_as(path, len(text), leftover=tmp):
        tmp.write_text(text)
        os.replace(tmp, path)


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def format_table(summary: dict, reference: str | None) -> str:
    """The summary as aligned text, with the reference columns beside the load statistics."""
    ref = REFERENCES.get(reference) if reference else None
    lines = []
    if ref:
        title, columns, values = ref
        lines.append(f"{'quantity':<22}{'warp-pd':>14}{columns[0]:>14}{columns[1]:>18}{'ours/paper':>12}")
        for key, (paper, other) in values.items():
            ours = summary.get(key)
            ratio = ours / paper if ours is not None and paper else float("nan")
            lines.append(f"{key:<22}{_fmt(ours):>14}{_fmt(paper):>14}{_fmt(other):>18}{ratio:>12.3f}")
        lines.append(f"(reference: {title})")
        lines.append("")
    if summary.get("iso19906_load_N"):
        h, w = summary["iso19906_h_m"], summary["iso19906_w_m"]
        lines.append(f"ISO 19906 global crushing load F_G = p_G w h (h = {h:.4g} m, w = {w:.4g} m), a design extreme:")
        for key, load in summary["iso19906_load_N"].items():
            f_max, f_mean = summary.get("F_max_N") or 0.0, summary.get("F_mean_N") or 0.0
            lines.append(f"  {key:<40}{load / 1e3:>10.1f} kN   F_max/F_G {f_max / load:.3f}, F_mean/F_G {f_mean / load:.3f}")
        lines.append("")
    skip = set(ref[2]) if ref else set()
    for key, value in summary.items():
        if key in skip or isinstance(value, (dict, list)):
            continue
        lines.append(f"{key:<26}{_fmt(value)}")
    return "\n".join(lines)
