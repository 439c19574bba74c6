"""PNG figures of a run (matplotlib, headless): the ice case's force, displacement and
acceleration histories (the paper's Figs 13-15), the beam's load-deflection and
deflection-time curves (Fig. 9)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import WarpPdError
from .failure import beam_deflection, smooth, window_rows
from .io.run_files import read_run


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _history(ax, t, y, label, unit, scale=1.0):
    """A time history with its mean (after first contact) and maximum marked."""
    y = np.asarray(y) * scale
    ax.plot(t, y, lw=0.6, color="tab:blue", label=label)
    ax.axhline(y.mean(), color="tab:orange", ls="--", lw=1, label=f"mean {y.mean():.4g} {unit}")
    k = int(np.argmax(np.abs(y)))
    ax.plot(t[k], y[k], "rv", label=f"max |{label}| {abs(y[k]):.4g} {unit}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"{label} [{unit}]")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)


def plot_run(run_dir: Path) -> list[Path]:
    """Write the figures of one run into RUN_DIR/plots/ and return their paths."""
    run = read_run(run_dir)
    config, data = run.config, run.series
    out = run.run_dir / "plots"
    out.mkdir(exist_ok=True)
    plt = _pyplot()
    written = []
    t = data["time"]
    if config.failure is not None:
        written += _beam_plots(plt, out, config, data, t, run.summary or {})
    name = config.structure_name
    if name is not None and f"{name}/u" in data:
        window = t >= t[np.flatnonzero(data[f"{name}/force"] != 0)[0]] if np.any(data[f"{name}/force"]) else t >= 0
        for key, label, unit, scale, fig in [("force", "ice force", "kN", 1e-3, "ice_force.png"),
                                             ("u", "displacement", "mm", 1e3, "structure_displacement.png"),
                                             ("a", "acceleration", "m/s^2", 1.0, "structure_acceleration.png")]:
            figure, ax = plt.subplots(figsize=(8, 3.2), constrained_layout=True)
            _history(ax, t[window], data[f"{name}/{key}"][window], label, unit, scale)
            ax.set_title(f"{config.scenario.name}: {label} of the structure")
            figure.savefig(out / fig, dpi=120)
            plt.close(figure)
            written.append(out / fig)
    if not written:
        raise WarpPdError(f"nothing to plot in {run_dir}: no oscillator and no failure test")
    return written


def _finish(plt, figure, ax, xlabel, ylabel, title, path) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    figure.savefig(path, dpi=120)
    plt.close(figure)


def _beam_plots(plt, out: Path, config, data, t, summary: dict) -> list[Path]:
    fcfg = config.failure
    dt_row = config.time.dt_s * config.output.series_every_steps
    force = smooth(data[f"{fcfg.cylinder}/force"], window_rows(fcfg, dt_row))
    deflection = beam_deflection(data, config.body.name, fcfg)
    if deflection is None:
        deflection = data[f"{fcfg.cylinder}/displacement"]
    from .accuracy import beam_failure_load_theory, beam_stiffness_theory

    figure, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    ax.plot(deflection * 1e3, force, lw=0.8, label="warp-pd (smoothed load)")
    top = 1.2 * max(float(np.max(force)), 1e-30) if len(force) else 1.0
    far = float(np.max(deflection)) if len(deflection) else 0.0

    def line(slope, *style, **kw):  # load = slope x deflection, up to the plot's top
        end = min(far, top / slope) if slope > 0 else far
        ax.plot([0.0, end * 1e3], [0.0, slope * end], *style, lw=0.8, **kw)

    k = beam_stiffness_theory(config)
    line(k, "k--", label=f"Timoshenko k = {k:.4g} N/m")
    if summary.get("stiffness_N_per_m") is not None:
        fit = summary["stiffness_N_per_m"]
        line(fit, "--", color="tab:green", label=f"fitted k = {fit:.4g} N/m ({fit / k:.2f} of theory)")
    p_theory = beam_failure_load_theory(config)
    if p_theory is not None:
        ax.axhline(p_theory, color="k", ls="-.", lw=0.8, label=f"beam theory P(sigma_t) = {p_theory:.4g} N")
    if summary.get("deflection_at_fail_m") is not None:
        ax.plot(summary["deflection_at_fail_m"] * 1e3, summary["P_fail_N"], "rv",
                label=f"failure: {summary['P_fail_N']:.4g} N")
    _finish(plt, figure, ax, "mid-span deflection [mm]", "load on the pin [N]",
            f"{config.scenario.name}: load against deflection", out / "load_deflection.png")
    figure, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    ax.plot(t, deflection * 1e3, lw=0.8, label="mid-span deflection")
    ax.plot(t, data[f"{fcfg.cylinder}/displacement"] * 1e3, lw=0.8, ls="--", label="pin travel")
    _finish(plt, figure, ax, "time [s]", "deflection [mm]", f"{config.scenario.name}: deflection against time",
            out / "deflection_time.png")
    return [out / "load_deflection.png", out / "deflection_time.png"]
