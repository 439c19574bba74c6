"""VTK snapshots for ParaView: the points with their fields, each cylinder as a surface, and a
`series.pvd` collection that ParaView opens as one time series.

pyvista is optional: where it is missing (e.g. a bare GPU node) snapshots are skipped with a
warning and everything else still runs.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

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
        lo, hi = extent_m
        self.height = float(np.max(hi - lo)) * 1.2 + 1e-3
        self.mid = 0.5 * (np.asarray(lo) + np.asarray(hi))
        self.entries: list[tuple[float, int, str]] = list(entries or [])
        self.index = start_index

    def write(self, time_s: float, x0, u, v, damage, broken, centers) -> None:
        tag = f"{self.index:06d}"
        cloud = pyvista.PolyData(np.asarray(x0 + u, dtype=np.float64))
        cloud.point_data["displacement_m"] = u
        cloud.point_data["velocity_m_s"] = v
        if damage is not None:
            cloud.point_data["damage"] = damage
            cloud.point_data["broken_bonds"] = broken
        name = f"{self.body}_{tag}.vtp"
        cloud.save(self.dir / name)
        self.entries.append((time_s, 0, name))
        for part, ((cname, radius, axis), center) in enumerate(zip(self.cylinders, centers), start=1):
            # Cylinder as a closed surface, centred on the body's extent along its axis.
            center = center + np.dot(self.mid - center, axis) * axis
            surf = pyvista.Cylinder(center=center, direction=axis, radius=radius, height=self.height,
                                    resolution=96)
            cfile = f"{cname}_{tag}.vtp"
            surf.save(self.dir / cfile)
            self.entries.append((time_s, part, cfile))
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
        tmp = self.dir / "series.pvd.tmp"
        tmp.write_text("\n".join(lines))
        os.replace(tmp, self.dir / "series.pvd")
