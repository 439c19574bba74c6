"""VTK snapshots for ParaView: the points with their fields, each cylinder as a surface, and a
`series.pvd` collection that ParaView opens as one time series.

Each snapshot is a multiblock file, step_NNNNNN.vtm, whose blocks are named after the body and
the cylinders (one .vtp each); the collection lists one per time. Each point file has
`damage` as its active scalar (what ParaView colours by on opening) where the material can
break, and every file its time as the `TimeValue` field. A cylinder is drawn as long as the
body is along its axis, centred on it.

pyvista is optional: where it is missing (e.g. a bare GPU node) snapshots are skipped with a
warning and everything else still runs.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .write_errors import reported_as

try:  # pragma: no cover - depends on the environment
    import pyvista
except ImportError:  # pragma: no cover
    pyvista = None


def available() -> bool:
    return pyvista is not None


class SnapshotWriter:
    def __init__(self, directory: Path, body_name: str, cylinders: list[tuple[str, float, np.ndarray]],
                 extent_m: tuple[np.ndarray, np.ndarray], start_index: int = 0,
                 entries: list[tuple[float, int, str]] | None = None):
        self.dir = Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.body = body_name
        self.cylinders = cylinders  # (name, radius, unit axis)
        lo, hi = (np.asarray(e, dtype=np.float64) for e in extent_m)
        self.corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        self.entries: list[tuple[float, int, str]] = list(entries or [])
        self.index = start_index

    def span_along(self, axis: np.ndarray) -> tuple[float, float]:
        """(lowest, highest) coordinate of the body's bounding box along a unit axis [m]."""
        along = self.corners @ axis
        return float(along.min()), float(along.max())

    def write(self, time_s: float, x0, u, v, damage, broken, centers, fields: dict | None = None) -> None:
        """One snapshot: the points at x0 + u with u, v, damage and broken bonds (None where the
        material cannot break), and `fields` (name -> per-point array) where the scene has them."""
        with reported_as(self.dir / f"step_{self.index:06d}.vtm"):
            self._write(time_s, x0, u, v, damage, broken, centers, fields)

    def _write(self, time_s, x0, u, v, damage, broken, centers, fields) -> None:
        tag = f"{self.index:06d}"
        cloud = pyvista.PolyData(np.asarray(x0 + u, dtype=np.float64))
        cloud.point_data["displacement_m"] = u
        cloud.point_data["velocity_m_s"] = v
        for key, values in (fields or {}).items():
            cloud.point_data[key] = values
        if damage is not None:
            cloud.point_data["broken_bonds"] = broken
            cloud.point_data["damage"] = damage
            cloud.set_active_scalars("damage")
        cloud.field_data["TimeValue"] = np.array([time_s], dtype=np.float64)
        name = f"{self.body}_{tag}.vtp"
        cloud.save(self.dir / name)
        blocks = [(self.body, name)]
        for (cname, radius, axis), center in zip(self.cylinders, centers):
            # A closed surface as long as the body along the cylinder's axis, centred on it.
            axis = np.asarray(axis, dtype=np.float64)
            low, high = self.span_along(axis)
            center = center + (0.5 * (low + high) - np.dot(center, axis)) * axis
            surf = pyvista.Cylinder(center=center, direction=axis, radius=radius, height=max(high - low, 1e-6),
                                    resolution=96)
            surf.field_data["TimeValue"] = np.array([time_s], dtype=np.float64)
            cfile = f"{cname}_{tag}.vtp"
            surf.save(self.dir / cfile)
            blocks.append((cname, cfile))
        step = f"step_{tag}.vtm"
        lines = ['<?xml version="1.0"?>',
                 '<VTKFile type="vtkMultiBlockDataSet" version="1.0" byte_order="LittleEndian">',
                 "  <vtkMultiBlockDataSet>"]
        lines += [f'    <DataSet index="{k}" name="{bname}" file="{bfile}"/>' for k, (bname, bfile) in enumerate(blocks)]
        lines += ["  </vtkMultiBlockDataSet>", "</VTKFile>", ""]
        _write_atomic(self.dir / step, "\n".join(lines))
        self.entries.append((time_s, 0, step))
        self.index += 1
        self._write_collection()

    @staticmethod
    def read_entries(directory: Path, before_index: int) -> list[tuple[float, int, str]]:
        """The collection's entries for snapshots numbered below `before_index` (for a resume)."""
        import re

        path = Path(directory) / "series.pvd"
        if not path.is_file():
            return []
        entries = []
        for t, part, name in re.findall(r'timestep="([^"]+)" group="" part="(\d+)" file="([^"]+)"', path.read_text()):
            if int(name.rsplit("_", 1)[1].split(".")[0]) < before_index:
                entries.append((float(t), int(part), name))
        return entries

    def _write_collection(self) -> None:
        lines = ['<?xml version="1.0"?>',
                 '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "  <Collection>"]
        for t, part, name in self.entries:
            lines.append(f'    <DataSet timestep="{t:.9g}" group="" part="{part}" file="{name}"/>')
        lines += ["  </Collection>", "</VTKFile>", ""]
        _write_atomic(self.dir / "series.pvd", "\n".join(lines))


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
