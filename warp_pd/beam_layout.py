"""The validation beam laid out on the lattice the same way at every resolution.

A rigid support touching a lattice point directly below its axis pushes straight up; one
whose axis falls between two columns touches the nearer column off-axis, with a tilted
normal (at 5 points through the height, 37 degrees: an arch that stiffens the beam), and
the contact line is no longer the axis. So the pin and both supports sit on lattice
columns: the mid-span column (an odd number of points along x) and the columns k dx either
side of it, k the whole number of spacings nearest half the test's 0.6 m span. The span
therefore moves with dx (0.588 m at 5 points, 0.602 m at 10 and 20), and beam theory uses
the span of the contact lines (`contact_line_span_m`), which here is the axes' span.
"""

from __future__ import annotations

import numpy as np

TEST_SPEED_M_S = 0.763e-3  # the test's pin speed
HEIGHT_M = WIDTH_M = 0.07
LENGTH_M = 0.65  # the test beam
TEST_SPAN_M = 0.6
CYLINDER_RADIUS_M = 0.01
SHIPPED_DX_M = 0.007  # the built-in scenario: 10 points through the height
SHIPPED_DT_S = 2.5e-6  # at SHIPPED_DX_M; dt scales with dx (same fraction of the stable limit)


def beam_lattice(height_points: int) -> tuple[float, int, int]:
    """(dx [m], points along x (odd, length nearest 0.65 m), k: support columns at mid +- k dx)."""
    if height_points < 2:
        raise ValueError(f"a beam needs at least 2 points through its height, not {height_points}")
    dx = HEIGHT_M / height_points
    nx = int(round(LENGTH_M / dx))
    if nx % 2 == 0:
        nx += -1 if abs((nx - 1) * dx - LENGTH_M) <= abs((nx + 1) * dx - LENGTH_M) else 1
    k = int(round(0.5 * TEST_SPAN_M / dx))
    return dx, nx, k


def beam_overrides(height_points: int, speed_factor: float | None = None) -> list[str]:
    """`--set` overrides of `three_point_bending` for a beam `height_points` through the height,
    supports and pin over lattice columns; `speed_factor` times the test's pin speed if given."""
    dx, nx, k = beam_lattice(height_points)
    mid = (0.5 * (nx - 1) + 0.5) * dx  # the mid-span column, lattice points at (i + 1/2) dx
    left, right = mid - k * dx, mid + k * dx
    r, y = CYLINDER_RADIUS_M, 0.5 * WIDTH_M
    sets = [f"body.spacing_m={dx!r}", f"body.points=[{nx}, {height_points}, {height_points}]",
            f"cylinders.pin.center_m=[{mid!r}, {y!r}, {height_points * dx + 2 * r!r}]",
            f"cylinders.support_left.center_m=[{left!r}, {y!r}, {-r!r}]",
            f"cylinders.support_right.center_m=[{right!r}, {y!r}, {-r!r}]",
            f"probes.midspan_deflection.point_m=[{mid!r}, {y!r}, 0.0]",
            f"probes.over_left_support.point_m=[{left!r}, {y!r}, 0.0]",
            f"probes.over_right_support.point_m=[{right!r}, {y!r}, 0.0]",
            f"boundary.regions.symmetry.box_min_m=[{mid - 0.1 * dx!r}, -1.0, -1.0]",
            f"boundary.regions.symmetry.box_max_m=[{mid + 0.1 * dx!r}, 1.0, 1.0]",
            f"time.dt_s={SHIPPED_DT_S * dx / SHIPPED_DX_M!r}"]
    if speed_factor is not None:
        sets.append(f"cylinders.pin.speed_m_s={speed_factor * TEST_SPEED_M_S!r}")
    return sets


def contact_line_x(body, center_x_m: float) -> float:
    """Where along x a cylinder across the beam (axis y) first touches its face: the lattice
    column nearest its axis, or the middle of the two when the axis lies halfway between."""
    columns = body.origin_m[0] + (np.arange(body.shape[0]) + 0.5) * body.dx
    gap = np.abs(columns - center_x_m)
    return float(columns[gap <= gap.min() + 1e-9 * body.dx].mean())


def contact_line_span_m(config) -> float:
    """Distance between the supports' contact lines [m] (every cylinder but the loading one)."""
    xs = sorted(contact_line_x(config.body, c.center_m[0])
                for name, c in config.cylinders.items() if name != config.failure.cylinder)
    return xs[-1] - xs[0]
