"""Host-side geometry: the lattice, boundary sets and the cylinders' starting positions."""

from __future__ import annotations

import numpy as np

from .config import Body, Boundary, Cylinder
from .errors import ConfigError


def lattice_axes_order(shape) -> tuple[int, ...]:
    """Axes from fastest- to slowest-varying point index: the fewest points first (ties keep
    x, y, z), so a bond's two ends are as close in index as the box allows (a 90 x 90 x 3
    sheet: ~800 points, not ~16,000), which the CPU's bands of points rely on."""
    return tuple(sorted(range(3), key=lambda a: (shape[a], a)))


def lattice_points(body: Body) -> np.ndarray:
    """Cell-centred simple cubic lattice filling the box: (N, 3) float64 [m], ordered by
    lattice_axes_order (x fastest for a cube)."""
    shape = body.shape
    order = lattice_axes_order(shape)
    grids = np.meshgrid(*(np.arange(shape[a]) for a in order), indexing="ij")
    idx = np.empty((grids[0].size, 3), dtype=np.int64)
    for position, axis in enumerate(order):
        idx[:, axis] = grids[position].ravel(order="F")
    return np.asarray(body.origin_m) + (idx + 0.5) * body.dx


def lattice_bond_vectors(steps, dx_m: float) -> np.ndarray:
    """(k, 4) float64: each lattice step's bond vector steps dx [m] (steps (k, 3) in lattice
    units along the physical axes) and its length, exact in float64, rounded once by the caller
    to the working precision: the reference vector of every bond with that step."""
    xi = np.asarray(steps, dtype=np.float64) * dx_m
    return np.column_stack([xi, np.linalg.norm(xi, axis=1)])


def fixed_mask(points: np.ndarray, body: Body, boundary: Boundary) -> np.ndarray:
    """True for points within `fixed_layers` lattice layers of a fixed face."""
    lo = np.asarray(body.origin_m)
    hi = lo + np.asarray(body.shape) * body.dx
    depth = boundary.fixed_layers * body.dx
    mask = np.zeros(len(points), dtype=bool)
    for face in boundary.fixed_faces:
        axis = "xyz".index(face[0])
        if face[1] == "-":
            mask |= points[:, axis] < lo[axis] + depth
        else:
            mask |= points[:, axis] > hi[axis] - depth
    return mask


def boundary_sets(points: np.ndarray, body: Body, boundary: Boundary):
    """(set index per point, -1 free; velocity per set [m/s]; prescribed-component mask per set).

    Set 0 holds the fixed faces; the regions follow in order. A point in several sets takes
    the last one's.
    """
    index = np.full(len(points), -1, dtype=np.int32)
    velocity, mask = [], []
    faces = fixed_mask(points, body, boundary)
    if faces.any():
        index[faces] = 0
        velocity.append((0.0, 0.0, 0.0))
        mask.append((1.0, 1.0, 1.0))
    for region in boundary.regions.values():
        inside = np.all((points >= np.asarray(region.box_min_m)) & (points <= np.asarray(region.box_max_m)), axis=1)
        index[inside] = len(velocity)
        velocity.append(region.velocity_m_s)
        mask.append(tuple(1.0 if c in region.components else 0.0 for c in "xyz"))
    return index, np.asarray(velocity, dtype=float).reshape(-1, 3), np.asarray(mask, dtype=float).reshape(-1, 3)


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def clearance(points: np.ndarray, center, axis, radius: float) -> float:
    """Smallest distance from a point to the cylinder's surface [m] (negative: inside)."""
    a = unit(axis)
    rel = points - np.asarray(center)
    radial = rel - np.outer(rel @ a, a)
    return float(np.sqrt((radial**2).sum(axis=1)).min() - radius)


def start_center(points: np.ndarray, name: str, cyl: Cylinder) -> np.ndarray:
    """The cylinder's axis point at t = 0, after applying `standoff_m` [m].

    With a standoff, the cylinder slides along its motion direction d to where its surface
    first comes within `standoff_m` of a point: for each point, the smallest s with
    |r - s d_perp| = R + standoff (r, d_perp: the point's offset and d, perpendicular to the
    axis) is a quadratic's smaller root; the first point met sets s. Raises if the cylinder
    starts inside the body.
    """
    center = np.asarray(cyl.center_m, dtype=float)
    path = f"cylinders.{name}"
    a = unit(cyl.axis)
    if cyl.standoff_m is not None:
        d = unit(cyl.direction)
        rel = points - center
        r = rel - np.outer(rel @ a, a)
        dp = d - (d @ a) * a
        dd = float(dp @ dp)
        if dd < 1e-12:
            raise ConfigError(f"{path}.direction", "moves the cylinder along its own axis: no standoff can be set")
        rho = cyl.radius_m + cyl.standoff_m
        b = r @ dp
        disc = b * b - dd * ((r * r).sum(axis=1) - rho * rho)
        hit = disc >= 0
        if not hit.any():
            raise ConfigError(f"{path}.standoff_m", "the cylinder's path along its direction misses the body")
        s_enter = (b[hit] - np.sqrt(disc[hit])) / dd
        center = center + float(s_enter.min()) * d
    gap0 = clearance(points, center, a, cyl.radius_m)
    if gap0 < -1e-12 * max(1.0, cyl.radius_m):
        raise ConfigError(f"{path}.center_m",
                          f"the cylinder starts inside the body (the nearest point is {-gap0:.4g} m inside "
                          "its surface); move it out or set standoff_m")
    return center
