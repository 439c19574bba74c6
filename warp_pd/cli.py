"""The `warp-pd` command line."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import List, Optional

import typer

from .errors import WarpPdError

app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None,  # keeps "[s]" in help
                  help="Bond-based peridynamics of sea ice against offshore structures (NVIDIA Warp).")


def _fail(err: Exception) -> None:
    typer.echo(f"error: {err}", err=True)
    raise typer.Exit(code=getattr(err, "exit_code", 2))


def _check_option(name: str, value, low: float = 0.0, strict: bool = True) -> None:
    """Refuse an option value that is not a finite number above `low` (or at least it)."""
    import math

    values = value if isinstance(value, (list, tuple)) else [value]
    for v in values:
        if v is None:
            continue
        if not math.isfinite(v) or (v <= low if strict else v < low):
            bound = f"> {low:g}" if strict else f">= {low:g}"
            _fail(WarpPdError(f"{name} must be a finite number {bound}, got {v!r}"))


def _version(value: bool) -> None:
    if value:
        from . import __version__

        typer.echo(f"warp-pd {__version__}")
        raise typer.Exit()


@app.callback()
def _main(version: bool = typer.Option(False, "--version", "-V", callback=_version, is_eager=True,
                                       help="print the version and exit")):
    """Bond-based peridynamics of sea ice against offshore structures (NVIDIA Warp)."""


@app.command()
def scenario(
    name: str = typer.Argument(..., help="built-in scenario name or path to a TOML file"),
    device: str = typer.Option("cpu", "--device", "-d", help="cpu, cuda or cuda:N"),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="output directory (default runs/<scenario>-<timestamp>)"),
    duration: Optional[float] = typer.Option(None, help="simulated duration [s], overrides time.duration_s"),
    set_: List[str] = typer.Option([], "--set", "-s", help="override a field: section.key=value (TOML value)"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress bar or report"),
    dry_run: bool = typer.Option(False, help="build, check and estimate the cost, then stop"),
    plot_: bool = typer.Option(False, "--plot", help="write the run's figures into RUN_DIR/plots/ at the end"),
    checkpoint_every: Optional[float] = typer.Option(
        None, help="wall-clock seconds between checkpoints (overrides output.checkpoint_every_s)"),
):
    """Run a scenario and write results.h5, VTK snapshots and summary.json."""
    from .config import load_scenario
    from .runner import RunOptions, run_scenario, with_duration

    try:
        loaded = with_duration(load_scenario(name, list(set_)), duration)
        _check_option("--checkpoint-every", checkpoint_every, strict=False)
        summary = run_scenario(loaded, RunOptions(device=device, out_dir=out, quiet=quiet, dry_run=dry_run,
                                                  checkpoint_every_s=checkpoint_every))
        if plot_ and summary is not None:
            from .plots import plot_run

            for path in plot_run(Path(summary["run_dir"])):
                if not quiet:
                    typer.echo(f"figure: {path}")
    except WarpPdError as err:
        _fail(err)
    except KeyboardInterrupt:
        typer.echo("interrupted: results.h5 holds the steps up to the last flush; no summary was written",
                   err=True)
        raise typer.Exit(code=130)


@app.command()
def resume(
    run_dir: Path = typer.Argument(..., help="the directory of an interrupted run"),
    device: str = typer.Option("cpu", "--device", "-d", help="cpu, cuda or cuda:N"),
    force: bool = typer.Option(False, help="resume even if the scenario or warp-pd version changed"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress bar or report"),
    checkpoint_every: Optional[float] = typer.Option(None, help="wall-clock seconds between checkpoints"),
):
    """Continue an interrupted run from its last checkpoint to its planned end."""
    from .resume import resume_run
    from .runner import RunOptions

    try:
        _check_option("--checkpoint-every", checkpoint_every, strict=False)
        resume_run(run_dir, RunOptions(device=device, quiet=quiet, checkpoint_every_s=checkpoint_every), force)
    except WarpPdError as err:
        _fail(err)
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        raise typer.Exit(code=130)


@app.command()
def scenarios():
    """List the built-in scenarios."""
    import tomllib

    from .config import builtin_names, builtin_text

    for name in builtin_names():
        desc = tomllib.loads(builtin_text(name)).get("scenario", {}).get("description", "")
        typer.echo(f"{name:<24}{desc}")


@app.command()
def check(path: str = typer.Argument(..., help="built-in scenario name or path to a TOML file"),
          set_: List[str] = typer.Option([], "--set", "-s", help="override a field: section.key=value"),
          device: str = typer.Option("cpu", "--device", "-d", help="the device whose limits to check against (cpu, cuda or cuda:N)")):
    """Validate a scenario without running it: its fields, and every refusal a run would make
    before its first step (the lattice and its boundary, the cylinders, the stable time step)."""
    from .config import load_scenario
    from .runner import Run, RunOptions

    try:
        loaded = load_scenario(path, list(set_))
        with Run(loaded, RunOptions(device=device, quiet=True, dry_run=True)) as run:
            steps, model = run.steps, run.model
    except WarpPdError as err:
        _fail(err)
    c = loaded.config
    typer.echo(f"{loaded.source}: valid ({c.scenario.name}: {c.body.shape[0]}x{c.body.shape[1]}x{c.body.shape[2]} "
               f"= {model.n_points:,} points, {model.n_bonds // 2:,} bonds, dx = {c.body.dx:.4g} m, "
               f"{c.time.duration_s:g} s at dt = {c.time.dt_s:g} s, {c.time.dt_s / steps.sharp_s:.2f} x the sharp "
               f"stable limit {steps.sharp_s:.4g} s)")
    for text in run.warnings:
        typer.echo(f"warning: {text}", err=True)


@app.command()
def stats(run_dir: Path = typer.Argument(..., help="a run directory (holding results.h5)"),
          until: List[float] = typer.Option([], help="also give the statistics of [first contact, T] for each T [s]")):
    """Load statistics of a run from its results.h5, over the whole run or up to given times."""
    import numpy as np

    from .io.run_files import read_run
    from .io.summary import dominant_frequency, load_statistics

    _check_option("--until", list(until))
    try:
        run = read_run(run_dir)
    except WarpPdError as err:
        _fail(err)
    config, data, t = run.config, run.series, run.time_s
    name = config.structure_name
    if name is None:
        _fail(WarpPdError(f"{run_dir}: the scenario has no cylinder, so no load to give statistics of"))
    zeros = np.zeros(len(t))
    force = data[f"{name}/force"]
    u, v, a = (data.get(f"{name}/{k}", zeros) for k in "uva")  # only a cylinder on an oscillator moves
    speed = config.cylinders[name].speed_m_s
    keys = ["F_max_N", "F_mean_N"] + (["u_max_m", "u_mean_m", "a_max_m_s2", "velocity_coefficient"]
                                      if f"{name}/u" in data else [])
    typer.echo(f"cylinder {name}")
    typer.echo("| until [s] | " + " | ".join(keys) + " |")
    typer.echo("|---" * (len(keys) + 1) + "|")
    for end in sorted(until) + [float(t[-1])] if len(t) else []:
        m = t <= end + 1e-12
        st = load_statistics(t[m], force[m], u[m], v[m], a[m], speed)
        typer.echo(f"| {end:g} | " + " | ".join(f"{st[k]:.4g}" for k in keys) + " |")
    if len(t) > 2:
        loaded = force != 0
        window = slice(int(np.argmax(loaded)), None) if loaded.any() else slice(len(t), None)
        contacts = data[f"{name}/contacts"]
        freq = dominant_frequency(t[window], (u if f"{name}/u" in data else force)[window])
        what = "u" if f"{name}/u" in data else "the load"
        typer.echo(f"after first contact: {1 - loaded[window].mean():.0%} of the rows carry no load, "
                   f"{contacts[window].mean() if loaded.any() else 0.0:.3g} points relocated per row on average; "
                   f"dominant frequency of {what}: " + (f"{freq:.3g} Hz" if freq is not None else "none"))


@app.command()
def sweep(
    name: str = typer.Argument(..., help="built-in scenario name or path to a TOML file"),
    grid: List[str] = typer.Option(..., help="a swept field: section.key=V1,V2,... (TOML values); "
                                   "body.layers=3,4 or body.thickness_m=0.26,0.35 set the ice thickness"),
    out: Path = typer.Option(..., "--out", "-o", help="sweep directory: one run directory per case, sweep.csv, sweep.h5"),
    set_: List[str] = typer.Option([], "--set", "-s", help="override a field in every case: section.key=value"),
    device: str = typer.Option("cpu", "--device", "-d", help="cpu, cuda or cuda:N (on a cluster: each worker's own device)"),
    duration: Optional[float] = typer.Option(None, help="simulated duration of every case [s]"),
    workers: int = typer.Option(0, help="run this many cases at once on a local Dask cluster"),
    scheduler: Optional[str] = typer.Option(None, help="address of a running Dask scheduler, tcp://host:port"),
    plot_: bool = typer.Option(False, "--plot", help="write the sweep's figures into OUT/plots/ at the end"),
):
    """Run every combination of a grid of values; rerunning skips the finished cases."""
    from .sweep import Sweep, parse_grid, report_failures

    _check_option("--workers", workers, strict=False)

    try:
        sw = Sweep(name, parse_grid(list(grid)), out, list(set_), device, duration, workers, scheduler)
        records = sw.run(say=lambda text: typer.echo(text, err=True))
        typer.echo(f"sweep table: {out / 'sweep.csv'} ({len(records)} cases)")
        if plot_ and any(r["status"] != "failed" for r in records):
            from .sweep_plots import plot_sweep

            for path in plot_sweep(out):
                typer.echo(f"figure: {path}")
    except WarpPdError as err:
        _fail(err)
    if report_failures(records):
        raise typer.Exit(code=1)


@app.command()
def study(
    name: str = typer.Argument(..., help="built-in scenario name or path to a TOML file"),
    vary: List[str] = typer.Option(..., help="a ladder: section.key=V1,V2,... coarse to fine (the last rung is the "
                                   "reference where no closed form exists); also body.spacing_m and "
                                   "time.dt_fraction (of the sharp stable limit)"),
    out: Path = typer.Option(..., "--out", "-o", help="study directory: one run per rung, study.csv, study.md, pareto.png"),
    set_: List[str] = typer.Option([], "--set", "-s", help="override a field in every rung: section.key=value"),
    device: str = typer.Option("cpu", "--device", "-d", help="cpu, cuda or cuda:N"),
    duration: Optional[float] = typer.Option(None, help="simulated duration of every rung [s]"),
):
    """Cost against accuracy over a ladder of settings, against closed forms or the finest rung."""
    from .study import run_study

    try:
        rows, paths = run_study(name, list(vary), out, list(set_), device, duration,
                                say=lambda text: typer.echo(text, err=True))
    except WarpPdError as err:
        _fail(err)
    from .study import terminal_table

    typer.echo(terminal_table(rows))
    for p in paths:
        typer.echo(f"written: {p}")
    if any(r["status"] == "failed" for r in rows):
        raise typer.Exit(code=1)


@app.command()
def plot(run_dir: Path = typer.Argument(..., help="a run directory (results.h5) or a sweep directory (sweep.csv)"),
         format_: str = typer.Option("png", "--format", "-f", help="png, pdf or svg"),
         dpi: int = typer.Option(150, help="resolution of raster figures [dots per inch]"),
         damage_at: List[float] = typer.Option([], "--damage-at", help="times of the damage maps [s] (the "
                                               "snapshots nearest them; default: four spread over the run)")):
    """Write the figures of a run or a sweep into DIR/plots/, the references beside ours."""
    from .plots import plot_run
    from .sweep_plots import plot_sweep

    try:
        is_sweep = (run_dir / "sweep.csv").is_file()
        for path in (plot_sweep(run_dir, format_, dpi) if is_sweep
                     else plot_run(run_dir, format_, dpi, list(damage_at) or None,
                                   warn=lambda text: typer.echo(f"warning: {text}", err=True))):
            typer.echo(str(path))
    except WarpPdError as err:
        _fail(err)


@app.command()
def bench(
    device: str = typer.Option("cpu", "--device", "-d", help="cpu, cuda or cuda:N"),
    sizes: List[int] = typer.Option([], help="lattice block sizes in points (default 1e4, 1e5; up to 1e7 on CUDA)"),
    precision: List[str] = typer.Option(["float32", "float64"], help="float32 and/or float64"),
    json_: Optional[Path] = typer.Option(None, "--json", help="write the records to this JSON file"),
    ice: bool = typer.Option(True, help="also time the paper's ice_column model (contact and SDOF included)"),
    ice_layers: List[int] = typer.Option([3], help="points through the ice's thickness for the ice case: 3 is the "
                                                   "paper's; more, the same sheet finer (from 10, at rest while timed); "
                                                   "several to compare"),
    settle: float = typer.Option(0.0, help="simulated seconds the ice cases step before they are timed (past "
                                           "contact, e.g. 0.03: the sheet in motion) [s]"),
    numpy_max: int = typer.Option(100_000, help="largest block also timed with the numpy baseline [points]"),
    lammps_max: int = typer.Option(100_000, help="largest block also timed with LAMMPS peri/pmb, if installed"),
    min_time: float = typer.Option(1.0, help="least wall time of each timing [s]"),
    peak_bandwidth: Optional[float] = typer.Option(None, help="the card's DRAM bandwidth [GB/s], if not known"),
    lanes: List[int] = typer.Option([0], help="threads per point for the bond forces (numerics.bond_lanes); "
                                              "0 for the automatic choice; several to compare"),
    layout: List[str] = typer.Option(["auto"], help="bond layout (numerics.bond_layout): auto, stencil or "
                                                    "explicit; several to compare"),
    to_capacity: bool = typer.Option(False, help="sizes in decades up to the largest block the device holds "
                                                 "(in place of --sizes)"),
    evaluation: List[str] = typer.Option(["auto"], help="bond evaluation (numerics.bond_evaluation): auto, pairs, "
                                                        "packets or directed; several to compare, each against "
                                                        "the baselines timed beside the first"),
    math: List[str] = typer.Option(["exact"], help="exact or fast (numerics.fast_math: approximate square roots "
                                                   "and divisions in the CUDA bond forces); several to compare"),
):
    """Time the step: bond updates per second, memory, bandwidth, against numpy and LAMMPS."""
    import json as _json

    from .bench import HEADER, default_sizes, run_bench
    from .runner import resolve_device

    _check_option("--sizes", list(sizes), 1, strict=False)
    _check_option("--min-time", min_time)
    _check_option("--numpy-max", numpy_max, strict=False)
    _check_option("--lammps-max", lammps_max, strict=False)
    _check_option("--lanes", list(lanes), strict=False)
    _check_option("--ice-layers", list(ice_layers), 1, strict=False)
    _check_option("--settle", settle, strict=False)
    _check_option("--peak-bandwidth", peak_bandwidth)
    try:
        dev = resolve_device(device)
        for p in precision:
            if p not in ("float32", "float64"):
                raise WarpPdError(f"--precision must be float32 or float64, got {p!r}")
        for y in layout:
            if y not in ("auto", "stencil", "explicit"):
                raise WarpPdError(f"--layout must be auto, stencil or explicit, got {y!r}")
        for e in evaluation:
            if e not in ("auto", "pairs", "packets", "directed"):
                raise WarpPdError(f"--evaluation must be auto, pairs, packets or directed, got {e!r}")
        for f in math:
            if f not in ("exact", "fast"):
                raise WarpPdError(f"--math must be exact or fast, got {f!r}")
        typer.echo(HEADER)
        records = run_bench(dev, list(sizes) or default_sizes(dev), list(precision), ice, numpy_max, lammps_max,
                            min_time, peak_bandwidth * 1e9 if peak_bandwidth else None, say=typer.echo,
                            lanes=tuple(lanes), layouts=tuple(layout), to_capacity=to_capacity,
                            evaluations=tuple(evaluation), maths=tuple(math), ice_layers=tuple(ice_layers),
                            settle_s=settle)
    except WarpPdError as err:
        _fail(err)
    if json_ is not None:
        json_.write_text(_json.dumps(records, indent=2) + "\n")
        typer.echo(f"records: {json_}")


@app.command()
def fields():
    """List every scenario field: its type, its default ("required" where it has none; a
    section that is itself optional needs its required fields only when present) and its
    meaning with the unit."""
    from .config import Scenario
    from .schema import describe, describe_defaults

    defaults = describe_defaults(Scenario)
    typer.echo(f"{'field':<40}{'type':<14}{'default':<14}meaning [unit]")
    for key, tp, doc in describe(Scenario):
        typer.echo(f"{key:<40}{tp:<14}{defaults.get(key, ''):<14}{doc}")


def main():
    from .warp_start import quiet_warp

    quiet_warp()  # before any command touches Warp: no banner, no no-driver notice
    try:
        app()
    except WarpPdError as err:  # pragma: no cover - commands catch their own
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)

if __name__ == "__main__":
    main()
