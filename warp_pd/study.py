"""`warp-pd study`: a scenario over a ladder of settings, each rung's cost against its error.

The rungs are the cases of a sweep (so a study resumes like one). Each rung's metrics come
from `accuracy.case_metrics`; a metric's error is measured against its closed form where the
scenario has one, else against the reference rung: the last one of the ladder, so list the
values coarse to fine (for fp32 vs fp64, give float64 last).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

from .accuracy import case_metrics
from .errors import WarpPdError
from .sweep import Sweep, columns_of, parse_grid, write_csv


def study_rows(records: list[dict], out: Path) -> list[dict]:
    done = [r for r in records if r["status"] != "failed"]
    if not done:
        raise WarpPdError("no rung of the study finished")
    metrics = {r["case"]: case_metrics(out / r["case"]) for r in done}
    reference = done[-1]["case"]
    rows = []
    for r in records:
        row = {"case": r["case"], **{k: r[k] for k in r if "." in k}, "status": r["status"],
               "particles": r.get("particles"), "steps": r.get("steps"), "wall_s": r.get("wall_s"),
               "device": r.get("device_name")}
        for name, (value, closed) in metrics.get(r["case"], {}).items():
            ref_value, ref_label = (closed, "closed form") if closed is not None else (
                metrics[reference][name][0], f"rung {reference}")
            row[name] = value
            row[f"{name}_reference"] = ref_value
            row[f"{name}_reference_is"] = ref_label
            row[f"{name}_error"] = (abs(value - ref_value) / abs(ref_value)
                                    if value is not None and ref_value not in (None, 0) else None)
        if r["status"] == "failed":
            row["error_message"] = r["error"]
        rows.append(row)
    return rows


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def write_study(out: Path, rows: list[dict]) -> list[Path]:
    cols = columns_of(rows)
    write_csv(out / "study.csv", rows, cols)
    shown = [c for c in cols if not c.endswith("_reference_is") and c != "error_message"]
    lines = ["| " + " | ".join(shown) + " |", "|" + "---|" * len(shown)]
    lines += ["| " + " | ".join(_fmt(r.get(c)) for c in shown) + " |" for r in rows]
    refs = sorted({f"{c[:-len('_reference_is')]}: {r[c]}" for r in rows for c in r if c.endswith("_reference_is")})
    lines += ["", "References: " + "; ".join(refs)]
    (out / "study.md").write_text("\n".join(lines) + "\n")
    return [out / "study.csv", out / "study.md", pareto_plot(out, rows)]


METRIC_NAMES = {"wave_speed_m_s": "bar wave speed", "stiffness_N_per_m": "stiffness", "probe_velocity_m_s": "probe velocity",
                "P_fail_N": "failure load P_fail", "F_mean_N": "mean ice load F_mean", "F_max_N": "peak ice load F_max"}


SHORT_NAMES = {"wave_speed_m_s": "wave speed", "stiffness_N_per_m": "stiffness", "probe_velocity_m_s": "probe vel.",
               "P_fail_N": "P_fail", "F_mean_N": "F_mean", "F_max_N": "F_max"}


def terminal_table(rows: list[dict], width: int = 80) -> str:
    """The study for a terminal: rung number and settings, wall time and each metric's error in
    percent, within `width` columns (study.md has every column)."""
    metrics = [k[:-len("_error")] for k in rows[0] if k.endswith("_error")] if rows else []
    heads = ["#", "wall s"] + [SHORT_NAMES.get(m, m)[:12] for m in metrics]
    lines = ["  ".join(f"{h:>12}" if k > 1 else f"{h:>6}" for k, h in enumerate(heads))]
    for k, r in enumerate(rows, start=1):
        cells = [f"{k:>6}", f"{_fmt(r.get('wall_s')):>6}"]
        cells += [f"{'-' if r.get(m + '_error') is None else format(100 * r[m + '_error'], '.3g') + ' %':>12}"
                  for m in metrics]
        lines.append("  ".join(cells))
    lines.append("rungs:")
    lines += [f"{k:>6}  {r['case'].split('-', 1)[-1]}" for k, r in enumerate(rows, start=1)]
    return "\n".join(textwrap.fill(line, width, subsequent_indent=" " * 8) if len(line) > width else line
                     for line in lines)


def pareto_front(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats on both cost and error, cheapest first."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], float("inf")
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def pareto_plot(out: Path, rows: list[dict]) -> Path:
    """Wall time against error, one colour per metric, the Pareto front of each drawn as a
    line; the rungs are numbered on the plot and their settings listed beside it."""
    from .plots import Figures

    figs = Figures(out, "png", 150)
    fig, ax = figs.new((9.5, 4.5))
    metrics = [k[:-len("_error")] for k in rows[0] if k.endswith("_error")] if rows else []
    number = {r["case"]: k + 1 for k, r in enumerate(rows)}
    for name in metrics:
        pts = [(r["wall_s"], r[f"{name}_error"], r["case"]) for r in rows
               if r.get(f"{name}_error") is not None and r.get("wall_s")]
        pts = [p for p in pts if p[1] > 0]  # the reference rung itself has no error to plot
        if not pts:
            continue
        label = METRIC_NAMES.get(name, name.replace("_", " "))
        dots = ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o", ms=5, label=label)[0]
        front = [pts[i] for i in pareto_front([(p[0], p[1]) for p in pts])]
        ax.loglog([p[0] for p in front], [p[1] for p in front], "-", color=dots.get_color(), lw=1,
                  label=f"{label}: Pareto front")
        for w, e, case in pts:
            ax.annotate(str(number[case]), (w, e), xytext=(3, 3), textcoords="offset points", fontsize=7)
    key = "\n".join(f"{number[r['case']]}: {r['case'].split('-', 1)[-1]}" for r in rows)
    ax.text(1.02, 0.0, "rungs\n" + key, transform=ax.transAxes, fontsize=7, va="bottom", family="monospace")
    return figs.save(fig, ax, "pareto", r"wall time of the run [$\mathrm{s}$]", "relative error [-]",
                     "cost against error (lower left is better)")


def run_study(scenario: str, vary: list[str], out: Path, sets: list[str] | None = None, device: str = "cpu",
              duration_s: float | None = None, say=print) -> tuple[list[dict], list[Path]]:
    sweep = Sweep(scenario, parse_grid(vary), Path(out), list(sets or []), device, duration_s)
    records = sweep.run(say=say)
    rows = study_rows(records, Path(out))
    return rows, write_study(Path(out), rows)
