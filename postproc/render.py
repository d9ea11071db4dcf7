"""Off-screen pyvista render of the flume with the stones coloured by speed."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .plotting import pyvista

# Sphere glyph facets: 8 x 6 rendered 0.69 s against 1.1 s at 16 x 12 (C1 frame, software EGL);
# a stone is 10-20 px across in the 1400 x 900 frame, where the facets do not show.
GLYPH_THETA, GLYPH_PHI = 8, 6


def render_frame(run_dir: Path, frame: pd.DataFrame, out: Path, *, title: str,
                 window_size=(1400, 900), hidden_parts=()) -> Path:
    """Render the flume meshes of ``run_dir/meshes`` and the spheres of one particle frame."""
    # off screen with EGL, set here where rendering starts (VTK otherwise tries X first and
    # logs "bad X server connection" on headless hosts)
    pv = pyvista()
    plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
    plotter.set_background("white")
    colours = {"bed": "#d9cbb8", "sheet": "#4a4a4a", "end_wall": "#bdbdbd", "sidewalls": "#9ecae1", "box": "#9ecae1",
               "door": "#6baed6", "runout_base": "#bdbdbd", "wall": "#737373",
               "wall_pad": "#fdae6b", "base_pad_toe": "#fdd0a2", "base_pad_wall": "#fdd0a2"}
    for stl in sorted((Path(run_dir) / "meshes").glob("*.stl")):
        name = stl.stem
        if name in hidden_parts:
            continue
        mesh = pv.read(stl)
        opacity = (0.2 if name in ("sidewalls", "box", "door", "end_wall")
                   else 0.45 if name in ("wall", "wall_pad") else 1.0)
        plotter.add_mesh(mesh, color=colours.get(name, "#cccccc"), opacity=opacity,
                         smooth_shading=False)
    points = frame[["x", "y", "z"]].to_numpy()
    speed = np.sqrt((frame[["vx", "vy", "vz"]].to_numpy() ** 2).sum(axis=1))
    cloud = pv.PolyData(points)
    cloud["speed (m/s)"] = speed
    cloud["radius"] = frame["radius"].to_numpy()
    glyphs = cloud.glyph(scale="radius", factor=2.0, geom=pv.Sphere(theta_resolution=GLYPH_THETA,
                                                                   phi_resolution=GLYPH_PHI),
                         orient=False)
    plotter.add_mesh(glyphs, scalars="speed (m/s)", cmap="viridis",
                     clim=[0.0, max(float(speed.max()), 0.1)],
                     scalar_bar_args=dict(title="speed (m/s)", color="black"))
    plotter.add_text(title, font_size=11, color="black")
    # From above the run-out, facing the bed; the wall is see-through so the stones behind it show.
    plotter.camera_position = [(1.5, -1.9, 2.3), (-0.45, 0.0, 0.3), (0.0, 0.0, 1.0)]
    plotter.screenshot(str(out))
    plotter.close()
    return Path(out)
