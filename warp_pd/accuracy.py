"""What a run measured, next to the closed form where one exists.

- The bar (a probe `wave_probe`, a cylinder `platen`): the wave speed from the mid-length
  probe, u(t) = v (t - d/c) behind the front, against c = sqrt(E/rho); the static stiffness
  dF/d(delta) over the run against E A / L.
- A beam with a failure test: the pre-crack stiffness against 48 E I / L^3 with the shear
  term; the failure load (no closed form: compared with the ladder's reference rung).
- A scene with a structure: F_max and F_mean (compared with the reference rung).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .beam_layout import contact_line_span_m
from .config import Scenario
from .errors import WarpPdError
from .geometry import lattice_points
from .io.run_files import read_run


def _fit_line(x, y) -> tuple[float, float]:
    """(slope, intercept) of the least-squares line."""
    slope, intercept = np.polyfit(np.asarray(x, float), np.asarray(y, float), 1)
    return float(slope), float(intercept)


def bar_metrics(config: Scenario, data: dict) -> dict:
    mat, body = config.material, config.body
    c_theory = math.sqrt(mat.youngs_modulus_Pa / mat.density_kg_m3)
    platen = config.cylinders["platen"]
    x = lattice_points(body)
    probe = config.probes["wave_probe"]
    xp = x[int(np.argmin(((x - np.asarray(probe.point_m)) ** 2).sum(axis=1)))]
    face = x[:, 0].max()
    held = x[:, 0] < x[:, 0].min() + (config.boundary.fixed_layers - 0.5) * body.dx
    fixed_edge = x[held, 0].max() if held.any() else x[:, 0].min()
    d = face - xp[0]
    t, u = data["time"], data["bar/wave_probe"]
    # Between the front's passage and the return of its reflection from the held end.
    t_arrive = d / c_theory
    tau = 2.0 * (xp[0] - fixed_edge) / c_theory
    win = (t >= t_arrive + 0.25 * tau) & (t <= t_arrive + 0.75 * tau)
    length = face - fixed_edge
    area = body.shape[1] * body.shape[2] * body.dx**2
    late = t >= 2.0 * length / c_theory
    if win.sum() < 3 or late.sum() < 3:
        raise WarpPdError(f"the run ends at {t[-1] if len(t) else 0.0:.4g} s, before the bar's measurement windows "
                          f"(the wave's passage until {t_arrive + 0.75 * tau:.4g} s, the static fit after "
                          f"{2.0 * length / c_theory:.4g} s): give it a longer duration")
    slope, intercept = _fit_line(t[win], u[win])
    t0 = -intercept / slope
    c_measured = d / t0
    # Static stiffness: the force against the platen travel after the first round trip.
    k, _ = _fit_line(data["platen/displacement"][late], data["platen/force"][late])
    return {"wave_speed_m_s": (c_measured, c_theory),
            "stiffness_N_per_m": (k, mat.youngs_modulus_Pa * area / length),
            "probe_velocity_m_s": (slope, platen.speed_m_s)}


def beam_stiffness_theory(config: Scenario) -> float:
    """Timoshenko mid-span stiffness 1 / (L^3/(48 E I) + L/(4 kappa G A)), kappa = 5/6, G = E/2.5
    (nu = 1/4); L is the distance between the supports' contact lines, b and h the beam's width
    and height."""
    body, E = config.body, config.material.youngs_modulus_Pa
    b, h = body.shape[1] * body.dx, body.shape[2] * body.dx
    span = contact_line_span_m(config)
    inertia = b * h**3 / 12.0
    return 1.0 / (span**3 / (48.0 * E * inertia) + span / (4.0 * (5.0 / 6.0) * (E / 2.5) * b * h))


def beam_failure_load_theory(config: Scenario) -> float | None:
    """The load at which the extreme fibre reaches sigma_t in elastic three-point bending,
    P = 2 sigma_t b h^2 / (3 L) [N] (sigma_t from tensile_strength_Pa or, by Eq 21-22, from
    flexural_strength_Pa); None for a material given neither."""
    body, mat = config.body, config.material
    b, h = body.shape[1] * body.dx, body.shape[2] * body.dx
    if mat.tensile_strength_Pa is not None:
        sigma_t = mat.tensile_strength_Pa
    elif mat.flexural_strength_Pa is not None:
        sigma_t = mat.tensile_strength_from_flexural(h)
    else:
        return None
    return 2.0 * sigma_t * b * h**2 / (3.0 * contact_line_span_m(config))


def case_metrics(run_dir: Path) -> dict[str, tuple[float | None, float | None]]:
    """{metric: (measured, closed form or None)} of a finished run."""
    run = read_run(run_dir)
    if run.summary is None:
        raise WarpPdError(f"{run_dir} has not finished (no summary.json)")
    config, data, summary = run.config, run.series, run.summary
    if "platen" in config.cylinders and "wave_probe" in config.probes:
        return bar_metrics(config, data)
    if config.failure is not None:
        return {"stiffness_N_per_m": (summary.get("stiffness_N_per_m"), beam_stiffness_theory(config)),
                "P_fail_N": (summary.get("P_fail_N"), None)}
    return {"F_mean_N": (summary.get("F_mean_N"), None), "F_max_N": (summary.get("F_max_N"), None)}
