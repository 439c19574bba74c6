"""Figures of a run (matplotlib, headless), each with the references that apply beside ours:

- every run: each cylinder's load and each probe against time;
- a structure on an oscillator (the ice case, the paper's Figs 13-15): the ice force, the
  displacement and the acceleration from the first contact, with Table 2's values and
  ISO 19906's global load where the scene has them, and the load's spectrum against the
  structure's natural frequency (what decides lock-in);
- a failure test (the beam, Fig. 9): load against deflection with beam theory's P and k and
  the fitted k, and deflection against time with the failure marked;
- a body that breaks, with snapshots: a top view of the damage at up to four times (the
  paper's Figs 11-12).

Legends sit beside the axes, never on the curves; units are in mathtext.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from .errors import WarpPdError
from .failure import beam_deflection, smooth, window_rows
from .io.run_files import read_run
from .reference import REFERENCES

FORMATS = ("png", "pdf", "svg")
SHORT = {"F_max_N": "F_max", "F_mean_N": "F_mean", "u_max_m": "u_max", "u_mean_m": "u_mean", "a_max_m_s2": "a_max"}
UNITS = {"kN": r"$\mathrm{kN}$", "mm": r"$\mathrm{mm}$", "m/s^2": r"$\mathrm{m/s^2}$", "N": r"$\mathrm{N}$",
         "s": r"$\mathrm{s}$", "Hz": r"$\mathrm{Hz}$", "m": r"$\mathrm{m}$"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


class Figures:
    """Where and how a run's figures are written: RUN_DIR/plots/NAME.FORMAT at `dpi`."""

    def __init__(self, out: Path, fmt: str = "png", dpi: int = 150):
        if fmt not in FORMATS:
            raise WarpPdError(f"--format must be one of {', '.join(FORMATS)}, not {fmt!r}")
        if not 30 <= dpi <= 1200:
            raise WarpPdError(f"--dpi must be between 30 and 1200, not {dpi}")
        self.out, self.fmt, self.dpi = out, fmt, dpi
        self.plt = _pyplot()
        self.written: list[Path] = []
        self.notes: list[str] = []  # what could not be drawn, and why (warnings for the user)

    def new(self, size=(8.5, 3.4), ncols: int = 1):
        return self.plt.subplots(1, ncols, figsize=size, constrained_layout=True)

    def save(self, figure, ax, name: str, xlabel: str, ylabel: str, title: str) -> Path:
        for a in np.atleast_1d(ax):
            a.grid(alpha=0.3)
        ax0 = np.atleast_1d(ax)[0]
        ax0.set_xlabel(xlabel)
        ax0.set_ylabel(ylabel)
        if np.size(ax) > 1:
            figure.suptitle(title, fontsize=10)
        else:
            ax0.set_title(title, fontsize=10)
        if ax0.get_legend_handles_labels()[0]:
            ax0.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
        self.out.mkdir(exist_ok=True)
        path = self.out / f"{name}.{self.fmt}"
        figure.savefig(path, dpi=self.dpi)
        self.plt.close(figure)
        self.written.append(path)
        return path


def plot_run(run_dir: Path, fmt: str = "png", dpi: int = 150, damage_times_s: list[float] | None = None,
             warn=None) -> list[Path]:
    """Write the figures of one run into RUN_DIR/plots/ and return their paths; the damage map
    at the snapshots nearest `damage_times_s` (default: up to four spread over the run). What
    could not be drawn goes to `warn(text)` (default: warnings.warn)."""
    run = read_run(run_dir)
    config, data, summary = run.config, run.series, run.summary or {}
    figs = Figures(run.run_dir / "plots", fmt, dpi)
    t = data["time"]
    if len(t) < 2:
        raise WarpPdError(f"nothing to plot in {run_dir}: fewer than two rows in results.h5")
    _generic(figs, config, data, t)
    if config.failure is not None:
        _beam(figs, config, data, t, summary)
    name = config.structure_name
    if name is not None and f"{name}/u" in data:
        _structure(figs, config, data, t, summary, name)
    _damage_maps(figs, run.run_dir, config, damage_times_s)
    for text in figs.notes:
        (warn or warnings.warn)(text)
    return figs.written


def _generic(figs: Figures, config, data, t) -> None:
    title = config.scenario.name
    if config.cylinders:
        figure, ax = figs.new()
        for n in config.cylinders:
            ax.plot(t, data[f"{n}/force"] * 1e-3, lw=0.6, label=n)
        figs.save(figure, ax, "cylinder_forces", f"time [{UNITS['s']}]", f"load [{UNITS['kN']}]",
                  f"{title}: the load on each cylinder against its motion")
    if config.probes:
        figure, ax = figs.new()
        for p in config.probes:
            ax.plot(t, data[f"{config.body.name}/{p}"] * 1e3, lw=0.8, label=p)
        figs.save(figure, ax, "probes", f"time [{UNITS['s']}]", f"displacement [{UNITS['mm']}]",
                  f"{title}: the probes along their directions")


def _structure(figs: Figures, config, data, t, summary: dict, name: str) -> None:
    force = data[f"{name}/force"]
    touched = np.flatnonzero(force != 0)
    window = t >= t[touched[0]] if len(touched) else t >= 0
    ref = REFERENCES.get(config.scenario.reference) if config.scenario.reference else None
    table = ref[2] if ref else {}
    paper = ref[1][0] if ref else ""
    rows = [("force", "ice force", "kN", 1e-3, "ice_force", (("F_max_N", ":"), ("F_mean_N", "--"))),
            ("u", "displacement", "mm", 1e3, "structure_displacement", (("u_max_m", ":"), ("u_mean_m", "--"))),
            ("a", "acceleration", "m/s^2", 1.0, "structure_acceleration", (("a_max_m_s2", ":"),))]
    for key, label, unit, scale, fig, refs in rows:
        figure, ax = figs.new()
        y = data[f"{name}/{key}"][window] * scale
        ax.plot(t[window], y, lw=0.5, color="tab:blue", label=f"warp-pd {label}")
        ax.axhline(y.mean(), color="tab:blue", ls="--", lw=1, label=f"warp-pd mean {y.mean():.4g} {unit}")
        k = int(np.argmax(np.abs(y))) if len(y) else 0
        if len(y):
            ax.plot(t[window][k], y[k], "v", color="tab:red", label=f"warp-pd max |{label}| {abs(y[k]):.4g} {unit}")
        for ref_key, style in refs:
            if ref_key in table:
                value = table[ref_key][0] * scale
                ax.axhline(value, color="k", ls=style, lw=1, label=f"{paper} {SHORT[ref_key]} {value:.4g} {unit}")
        if key == "force":
            # ISO 19906's design loads are ~20x the paper's: drawn where they fit the scale of
            # the curves, named in the legend either way.
            scale_top = 3.0 * max([float(np.abs(y).max()) if len(y) else 0.0]
                                  + [table[k][0] * scale for k, _ in refs if k in table])
            for c_label, load in (summary.get("iso19906_load_N") or {}).items():
                text = f"ISO 19906 F_G ({c_label}) {load * scale:.4g} kN"
                if load * scale <= scale_top:
                    ax.axhline(load * scale, color="tab:gray", ls="-.", lw=1, label=text)
                else:
                    ax.plot([], [], " ", label=text + " (off the scale)")
        figs.save(figure, ax, fig, f"time [{UNITS['s']}]", f"{label} [{UNITS[unit]}]",
                  f"{config.scenario.name}: {label} of the structure, from the first contact")
    _spectrum(figs, config, t[window], force[window], name)


def _spectrum(figs: Figures, config, t, force, name: str) -> None:
    """|FFT| of the load less its trend, with the oscillator's natural frequency
    f_n = sqrt(K/M) / (2 pi) marked: a dominant load frequency near f_n means lock-in."""
    if len(t) < 8:
        return
    sdof = config.cylinders[name].sdof
    detrended = force - np.polyval(np.polyfit(t - t[0], force, 1), t - t[0])
    amplitude = np.abs(np.fft.rfft(detrended)) * 2.0 / len(t)
    freq = np.fft.rfftfreq(len(t), float(t[1] - t[0]))
    figure, ax = figs.new()
    ax.semilogy(freq[1:], np.maximum(amplitude[1:] * 1e-3, 1e-12), lw=0.6, label="ice load spectrum")
    top = 1 + int(np.argmax(amplitude[1:]))
    ax.axvline(freq[top], color="tab:red", ls="--", lw=1, label=f"dominant {freq[top]:.4g} Hz")
    if sdof is not None:
        f_n = np.sqrt(sdof.stiffness_N_m / sdof.mass_kg) / (2 * np.pi)
        ax.axvline(f_n, color="k", ls=":", lw=1, label=f"structure f_n {f_n:.4g} Hz")
        ax.set_xlim(0, min(freq[-1], max(5 * f_n, 2 * freq[top])))
    figs.save(figure, ax, "ice_force_spectrum", f"frequency [{UNITS['Hz']}]", f"amplitude [{UNITS['kN']}]",
              f"{config.scenario.name}: the ice load's spectrum against the structure's natural frequency")


def _beam(figs: Figures, config, data, t, summary: dict) -> None:
    from .accuracy import beam_failure_load_theory, beam_stiffness_theory

    fcfg = config.failure
    dt_row = config.time.dt_s * config.output.series_every_steps
    force = smooth(data[f"{fcfg.cylinder}/force"], window_rows(fcfg, dt_row))
    deflection = beam_deflection(data, config.body.name, fcfg)
    if deflection is None:
        deflection = data[f"{fcfg.cylinder}/displacement"]
    t_fail = summary.get("t_fail_s")
    before = t <= t_fail if t_fail is not None else t >= 0  # the run-on after the crack is not the test
    figure, ax = figs.new((8.5, 4))
    ax.plot(deflection[before] * 1e3, force[before], lw=0.8, label="warp-pd (smoothed load)")
    p_theory = beam_failure_load_theory(config)
    # up to the first break, and the theory's load in view: the run-on's crack is not the test
    top = 1.2 * max(float(np.max(force[before])), p_theory or 0.0, 1e-30)
    far = float(np.max(deflection[before]))

    def line(slope, *style, **kw):  # load = slope x deflection, up to the plot's top
        end = min(far, top / slope) if slope > 0 else far
        ax.plot([0.0, end * 1e3], [0.0, slope * end], *style, lw=0.8, **kw)

    k = beam_stiffness_theory(config)
    line(k, "k--", label=f"Timoshenko k = {k:.4g} N/m")
    if summary.get("stiffness_N_per_m") is not None:
        fit = summary["stiffness_N_per_m"]
        line(fit, "--", color="tab:green", label=f"fitted k = {fit:.4g} N/m ({fit / k:.2f} of theory)")
    if p_theory is not None:
        ax.axhline(p_theory, color="k", ls="-.", lw=0.8, label=f"beam theory P(sigma_t) = {p_theory:.4g} N")
    if summary.get("deflection_at_fail_m") is not None:
        ax.plot(summary["deflection_at_fail_m"] * 1e3, summary["P_fail_N"], "v", color="tab:red",
                label=f"first break: {summary['P_fail_N']:.4g} N")
    ax.set_ylim(0, top)
    figs.save(figure, ax, "load_deflection", f"mid-span deflection [{UNITS['mm']}]", f"load on the pin [{UNITS['N']}]",
              f"{config.scenario.name}: load against deflection, up to the first break")
    figure, ax = figs.new((8.5, 4))
    ax.plot(t, deflection * 1e3, lw=0.8, label="mid-span deflection")
    ax.plot(t, data[f"{fcfg.cylinder}/displacement"] * 1e3, lw=0.8, ls="--", label="pin travel")
    if t_fail is not None:
        ax.axvline(t_fail, color="tab:red", lw=0.8, label=f"first break t = {t_fail:.4g} s")
        ax.set_xlim(0, min(float(t[-1]), 1.1 * t_fail))
    figs.save(figure, ax, "deflection_time", f"time [{UNITS['s']}]", f"deflection [{UNITS['mm']}]",
              f"{config.scenario.name}: deflection against time")


def _damage_maps(figs: Figures, run_dir: Path, config, wanted_s: list[float] | None = None) -> None:
    """The damage seen from above (+z) at up to four snapshot times (or those nearest the times
    wanted): the most damaged point of each lattice column drawn on top."""
    from .io import vtk_writer

    snaps = sorted((run_dir / "snapshots").glob(f"{config.body.name}_*.vtp"))
    if not snaps or not vtk_writer.available() or not config.material.damage:
        return
    import pyvista

    times = {name: t for t, _, name in vtk_writer.SnapshotWriter.read_entries(run_dir / "snapshots", 10**9)}
    at = [times.get(f"step_{p.stem.rsplit('_', 1)[1]}.vtm", np.nan) for p in snaps]
    if wanted_s:
        picks = [snaps[int(np.nanargmin(np.abs(np.asarray(at) - w)))] for w in wanted_s[:6]]
    else:
        picks = [snaps[int(round(i))] for i in np.linspace(0, len(snaps) - 1, min(4, len(snaps)))]
    picks = list(dict.fromkeys(picks))
    figure, axes = figs.new((3.2 * len(picks) + 1.2, 3.4), ncols=len(picks))
    axes = np.atleast_1d(axes)
    clouds = [pyvista.read(path) for path in picks]
    x0 = np.asarray(clouds[0].point_data["reference_position_m"])
    hit = np.concatenate([np.asarray(c.points)[np.asarray(c.point_data["damage"]) > 0.05, :2] for c in clouds])
    lo, hi = x0[:, :2].min(axis=0), x0[:, :2].max(axis=0)
    if len(hit):  # every panel on the crushed zone, with a margin of 10 spacings, within the body
        pad = 10 * config.body.dx
        lo, hi = np.maximum(hit.min(axis=0) - pad, lo), np.minimum(hit.max(axis=0) + pad, hi)
    mappable = None
    for ax, path, cloud in zip(axes, picks, clouds):
        damage = np.asarray(cloud.point_data["damage"])
        xy = np.asarray(cloud.points)[:, :2]
        order = np.argsort(damage)  # the most damaged of a column drawn last, on top
        mappable = ax.scatter(xy[order, 0], xy[order, 1], c=damage[order], s=6, cmap="inferno_r", vmin=0, vmax=1,
                              linewidths=0)
        t = times.get(f"step_{path.stem.rsplit('_', 1)[1]}.vtm")
        ax.set_title(f"t = {t:.4g} s" if t is not None else path.stem, fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
    figure.colorbar(mappable, ax=list(axes), label="damage", shrink=0.8)
    figs.save(figure, axes, "damage_top_view", f"x [{UNITS['m']}]", f"y [{UNITS['m']}]",
              f"{config.scenario.name}: damage from above")
    _damage_render(figs, run_dir / "snapshots", config.body.name, [f"step_{p.stem.rsplit('_', 1)[1]}.vtm" for p in picks])


def _damage_render(figs: Figures, snapshots_dir: Path, body: str, steps: list[str]) -> None:
    """The same snapshots rendered in 3-D off-screen by pyvista (always PNG: a render is raster)."""
    from .damage_render import render_in_child

    path = figs.out / "damage_render.png"  # beside the top view, already saved there
    why = render_in_child(path, snapshots_dir, steps, body)
    if why is None:
        figs.written.append(path)
    else:
        figs.notes.append(why)
