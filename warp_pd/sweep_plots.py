"""The paper's sweep figures from a sweep's gathered table (sweep.csv): loads and vibration
displacements against structure diameter D and ice thickness T (Figs 16-19), effective
pressure against contact area (Fig. 20), loads and displacements against ice speed
(Figs 22-23), F_max/F_mean against v0/T (Fig. 24) and the velocity coefficient (Table 7);
for a sweep of the paper's scenario its Tables 3-7 beside ours. A figure is drawn only where
the table has its quantity (no displacements without an oscillator)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import WarpPdError
from .iso19906 import DEFAULT_COEFFICIENTS_PA, global_pressure_Pa, ice_geometry, label
from .plots import Figures
from .reference import JIA_JU_WANG_SWEEPS
from .sweep import read_table

AXES = {"D_m": ("structure diameter D [m]", "diameter"), "T_m": ("ice thickness T [m]", "thickness"),
        "v0_m_s": ("ice speed v0 [m/s]", "speed")}
# The same axes for a scene that is not ice against a structure (a bar, a beam swept the same way).
GENERIC_AXES = {"D_m": ("cylinder diameter D [m]", "diameter"), "T_m": ("body thickness T [m]", "thickness"),
                "v0_m_s": ("cylinder speed v0 [m/s]", "speed")}


def _varying(rows: list[dict], key: str) -> bool:
    vals = {r.get(key) for r in rows if r.get(key) is not None}
    return len(vals) > 1


def _lines(ax, rows, x_key, y_key, label, scale, marker):
    """One line per combination of the other swept columns, points sorted by x."""
    others = [k for k in AXES if k != x_key and _varying(rows, k)]
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r.get(k) for k in others), []).append(r)
    for key, group in groups.items():
        group = sorted(group, key=lambda r: r[x_key])
        tag = ", ".join(f"{k.split('_')[0]}={v:g}" for k, v in zip(others, key))
        ax.plot([r[x_key] for r in group], [r[y_key] * scale for r in group], marker=marker,
                label="warp-pd " + label + (f" ({tag})" if tag else ""))


PAPER_T_PER_LAYER_M = 0.26 / 3  # Table 5 is keyed by layers of the base case's spacing


def _paper(ax, x_key, y_key, label, scale, marker) -> None:
    """Tables 3-7's values of `y_key` against the swept x, as black markers."""
    table = JIA_JU_WANG_SWEEPS["layers" if x_key == "T_m" else x_key]
    xs = [x * PAPER_T_PER_LAYER_M if x_key == "T_m" else x for x in table]
    ys = [v.get(y_key) for v in table.values()]
    if all(y is not None for y in ys):
        ax.plot(xs, np.array(ys) * scale, marker=marker, color="k", ls=":", mfc="none", label=f"paper {label}")


def _described(sweep_dir: Path) -> tuple[object | None, list[str]]:
    """(the swept scenario's config, or None where it cannot be read back; the grid's keys)
    from the sweep's own sweep.json."""
    import json

    from .config import load_scenario

    try:
        desc = json.loads((sweep_dir / "sweep.json").read_text())
    except (OSError, ValueError):
        return None, []
    keys = [k for k, _ in desc.get("grid", [])]
    try:
        return load_scenario(desc["scenario"]).config, keys
    except (KeyError, WarpPdError):
        return None, keys


def plot_sweep(sweep_dir: Path, fmt: str = "png", dpi: int = 150) -> list[Path]:
    sweep_dir = Path(sweep_dir)
    rows = [r for r in read_table(sweep_dir) if r.get("status") != "failed" and r.get("F_max_N") is not None]
    if not rows:
        raise WarpPdError(f"no finished cases with ice loads in {sweep_dir}/sweep.csv")
    figs = Figures(sweep_dir / "plots", fmt, dpi)
    written = figs.written
    config, swept = _described(sweep_dir)
    paper = config is not None and config.scenario.reference == "jia_ju_wang_table2"
    has = {k: all(r.get(k) is not None for r in rows) for k in ("u_max_m", "velocity_coefficient")}

    def figure(name, xlabel, ylabel, title, draw):
        fig, ax = figs.new((7.5, 4))
        draw(ax)
        figs.save(fig, ax, name.rsplit(".", 1)[0], xlabel, ylabel, title)

    axes = AXES if paper or (config is not None and ice_geometry(config) is not None) else GENERIC_AXES
    load = "ice force" if axes is AXES else "load on the cylinder"
    for x_key, (xlabel, word) in axes.items():
        if not _varying(rows, x_key):
            continue
        figure(f"forces_vs_{word}.png", xlabel, load + r" [$\mathrm{kN}$]", f"{load} against {word}",
               lambda ax: (_lines(ax, rows, x_key, "F_max_N", "F_max", 1e-3, "o"),
                           _lines(ax, rows, x_key, "F_mean_N", "F_mean", 1e-3, "s"),
                           paper and _paper(ax, x_key, "F_max_N", "F_max", 1e-3, "o"),
                           paper and _paper(ax, x_key, "F_mean_N", "F_mean", 1e-3, "s")))
        if has["u_max_m"]:
            figure(f"displacements_vs_{word}.png", xlabel, r"vibration displacement [$\mathrm{mm}$]",
                   f"structure displacement against {word}",
                   lambda ax: (_lines(ax, rows, x_key, "u_max_m", "u_max", 1e3, "o"),
                               _lines(ax, rows, x_key, "u_mean_m", "u_mean", 1e3, "s"),
                               paper and _paper(ax, x_key, "u_max_m", "u_max", 1e3, "o"),
                               paper and _paper(ax, x_key, "u_mean_m", "u_mean", 1e3, "s")))
    if _varying(rows, "D_m") or _varying(rows, "T_m"):
        area = np.array([r["D_m"] * r["T_m"] for r in rows])
        pressure = np.array([r["F_mean_N"] / (r["D_m"] * r["T_m"]) for r in rows])
        order = np.argsort(area)
        D, T = np.array([r["D_m"] for r in rows])[order], np.array([r["T_m"] for r in rows])[order]

        def pressure_figure(ax):
            ax.plot(area[order], pressure[order] * 1e-6, "o-", label="warp-pd F_mean/(D T)")
            for c_r in DEFAULT_COEFFICIENTS_PA:  # the code's design pressure for each case's D and T
                ax.plot(area[order], global_pressure_Pa(T, D, c_r) * 1e-6, "--", marker="x", label=f"ISO 19906, {label(c_r)}")
            ax.set_yscale("log")

        figure("pressure_vs_area.png", "contact area D T [m^2]", "effective pressure [MPa]",
               "effective pressure against contact area", pressure_figure)
    if _varying(rows, "v0_m_s") or _varying(rows, "T_m"):
        ratio = np.array([r["v0_m_s"] / r["T_m"] for r in rows])
        peak = np.array([r["F_max_N"] / r["F_mean_N"] if r["F_mean_N"] else np.nan for r in rows])
        order = np.argsort(ratio)
        figure("peak_ratio_vs_speed_over_thickness.png", "v0 / T [1/s]", "F_max / F_mean [-]",
               "peak-to-mean load ratio against v0/T",
               lambda ax: ax.plot(ratio[order], peak[order], "o-", label="warp-pd"))
    if _varying(rows, "v0_m_s") and has["velocity_coefficient"]:
        figure("velocity_coefficient_vs_speed.png", axes["v0_m_s"][0], "mean |v| / v0 [-]",
               f"velocity coefficient against {axes['v0_m_s'][0].split(' v0')[0]}",
               lambda ax: (_lines(ax, rows, "v0_m_s", "velocity_coefficient", "velocity coefficient", 1.0, "o"),
                           paper and _paper(ax, "v0_m_s", "velocity_coefficient", "velocity coefficient", 1.0, "o")))
    for key in swept:  # every metric against every other swept field
        xs = [r.get(key) for r in rows]
        if not all(isinstance(x, float) for x in xs) or len(set(xs)) < 2:
            continue
        for metric, what, scale, unit in (("F_max_N", "F_max", 1e-3, "kN"), ("F_mean_N", "F_mean", 1e-3, "kN"),
                                          ("P_fail_N", "P_fail", 1.0, "N"), ("broken_bonds", "broken bonds", 1.0, "-")):
            if all(r.get(metric) is not None for r in rows):
                order = sorted(range(len(rows)), key=lambda i: xs[i])
                figure(f"{metric}_vs_{key.replace('.', '_')}.png", key, f"{what} [{unit}]", f"{what} against {key}",
                       lambda ax, m=metric, sc=scale, lb=what: ax.plot([xs[i] for i in order],
                                                                        [rows[i][m] * sc for i in order], "o-",
                                                                        label=f"warp-pd {lb}"))
    if not written:
        raise WarpPdError(f"{sweep_dir}: nothing numeric was swept to plot against")
    return written
