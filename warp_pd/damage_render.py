"""The damage of a run's snapshots rendered in 3-D off-screen with pyvista: the ice points
coloured by damage, the cylinders as they stood, one panel per time, seen obliquely from above
(the paper's Figs 11-12 as ParaView would show them).

Rendering needs an OpenGL context (EGL, OSMesa or an X server); a machine without one can
crash inside VTK rather than raise, so `plots` runs this module in a child process
(`render_in_child`) and goes on without the picture when it fails.

    python -m warp_pd.damage_render OUT.png SNAPSHOTS_DIR BODY step_000004.vtm [step_000008.vtm ...]
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

PANEL_PX = (720, 560)  # one panel's size [pixels]
TIMEOUT_S = 180.0  # the child's limit: a stuck GL context must not hang `warp-pd plot`


def render(out: Path, snapshots_dir: Path, steps: list[str], body: str) -> None:
    """Write OUT (PNG): one panel per multiblock snapshot `steps`, each the body's points coloured
    by damage (0..1) and every other block (the cylinders) in grey; the camera on the body's
    damaged zone (the whole body where nothing broke)."""
    import pyvista

    blocks = [pyvista.read(snapshots_dir / s) for s in steps]
    rows = 1 if len(steps) <= 2 else 2
    cols = -(-len(steps) // rows)
    plotter = pyvista.Plotter(off_screen=True, shape=(rows, cols),
                              window_size=(PANEL_PX[0] * cols, PANEL_PX[1] * rows), border=False)
    focus = _focus(blocks, body)
    for col, (name, mb) in enumerate(zip(steps, blocks)):
        plotter.subplot(col // cols, col % cols)
        ice = mb[body]
        plotter.add_mesh(ice, scalars="damage", cmap="inferno_r", clim=(0.0, 1.0), point_size=6.0,
                         render_points_as_spheres=True, show_scalar_bar=col == len(steps) - 1,
                         scalar_bar_args={"title": "damage", "vertical": True})
        for key in mb.keys():
            if key != body:
                plotter.add_mesh(mb[key], color="lightsteelblue", opacity=0.55, smooth_shading=True)
        t = float(np.asarray(ice.field_data["TimeValue"])[0]) if "TimeValue" in ice.field_data else None
        plotter.add_text(f"t = {t:.4g} s" if t is not None else name, font_size=11, color="black", position="upper_edge")
        plotter.set_background("white")
        _camera(plotter, focus)
    plotter.screenshot(str(out))
    plotter.close()


def _focus(blocks, body: str) -> tuple[np.ndarray, float]:
    """Centre and size [m] of what to look at: the points with damage > 0.05 in any snapshot,
    seen with at least a third of the body around them (the whole body where nothing broke)."""
    whole = np.asarray(blocks[-1][body].points)
    pts = [np.asarray(mb[body].points)[np.asarray(mb[body].point_data["damage"]) > 0.05] for mb in blocks]
    hit = np.concatenate(pts) if any(len(p) for p in pts) else whole
    lo, hi = hit.min(axis=0), hit.max(axis=0)
    size = max(float(np.linalg.norm(hi - lo)), float(np.linalg.norm(np.ptp(whole, axis=0))) / 3.0)
    return 0.5 * (lo + hi), 1.2 * size if size > 0.0 else 1.0


def _camera(plotter, focus) -> None:
    """Looking down at 55 degrees from the -y side, far enough to hold the focus box."""
    centre, size = focus
    direction = np.array([0.0, -np.cos(np.radians(55.0)), np.sin(np.radians(55.0))])
    plotter.camera.focal_point = tuple(centre)
    plotter.camera.position = tuple(centre + 1.6 * size * direction)
    plotter.camera.up = (0.0, 0.0, 1.0)
    plotter.camera.view_angle = 30.0


def render_in_child(out: Path, snapshots_dir: Path, steps: list[str], body: str) -> str | None:
    """Render in a child process; None when OUT was written, else why not (one line)."""
    cmd = [sys.executable, "-m", "warp_pd.damage_render", str(out), str(snapshots_dir), body, *steps]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return f"the 3-D damage render took over {TIMEOUT_S:.0f} s and was stopped"
    if done.returncode == 0 and out.is_file():
        return None
    last = (done.stderr.strip().splitlines() or [f"exit status {done.returncode}"])[-1]
    return f"no 3-D damage render (no OpenGL context for pyvista off-screen?): {last[:200]}"


def main(argv: list[str]) -> int:
    out, snapshots_dir, body, *steps = argv
    render(Path(out), Path(snapshots_dir), steps, body)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
