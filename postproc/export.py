"""A finished run as a ParaView time series: stones, meshes and pad pressures, and a view.

``export_run(run_dir, out)`` writes (binary, zlib-compressed VTK XML, pyvista's writers):

* ``stones.pvd``: one ``stones/stones_NNNN.vtp`` per particle frame, every sphere a point with
  ``radius`` (m), ``velocity`` (m/s), ``speed`` (m/s), ``body_id`` and ``stone_id`` (a clump's
  spheres share their body's id), for a Glyph filter;
* ``meshes.pvd``: the static parts once (``meshes/static.vtp``, cell array ``part_id``, field
  ``part_names``) and the door per frame (``meshes/door_NNNN.vtp``), turned about its hinge as
  the deck turned it (90 deg over the first 0.1 s);
* ``pads.pvd``: each pad's 16 x 16 cells per frame (``pads/pads_NNNN.vtp``): ``pressure_Pa``
  as the pad model reads it (the frame at or before the export time; cells as the sensor splits
  and caps them, so pressure x area sums to the sensed force) and ``raw_force_N``, the contact
  force of the nearest snapshot;
* ``view.py``: ``pvpython view.py`` opens the three with a camera, colour maps (speed,
  pressure) and the time; ``pvpython view.py --screenshot FILE`` saves the last frame.

Times are seconds after the door opens, the clock of the force series.
"""

from __future__ import annotations

import json
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from liggghts_flume.errors import FlumeInputError, ReadError, check_int

from .pad_response import WALL_CAPACITY_PA
from .run import FlumeRunResult
from .sensor import TactileSensor

DOOR_OPEN_TIME_S = 0.1          # as the deck (experiments.flume.DOOR_OPEN_TIME_S)
DOOR_OPEN_ANGLE_DEG = 90.0


def _save(mesh, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    mesh.save(str(path), binary=True, compression="zlib")


def _pvd(path: Path, entries: list[tuple[float, int, str]]) -> Path:
    """A ParaView collection: (time, part, file) entries."""
    rows = "\n".join(f'    <DataSet timestep="{t:.6g}" part="{p}" file={quoteattr(f)}/>'
                     for t, p, f in entries)
    path.write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" '
                    'byte_order="LittleEndian">\n  <Collection>\n' + rows +
                    "\n  </Collection>\n</VTKFile>\n")
    return path


def door_angle_deg(t_s: float) -> float:
    """The door's opening angle at ``t_s`` after the release (deg)."""
    return DOOR_OPEN_ANGLE_DEG * min(max(t_s, 0.0), DOOR_OPEN_TIME_S) / DOOR_OPEN_TIME_S


def _pad_frame(result, pad: str, sensor: TactileSensor, sensed, t: float, snaps) -> tuple:
    """(pressure_Pa per cell, raw_force_N per cell) of ``pad`` at export time ``t``."""
    info = result.pads[pad]
    snap_t, snap = snaps
    load = np.clip(snap, 0.0, None)
    raw = load[int(np.argmin(np.abs(snap_t - t)))] if snap_t.size else np.zeros(info.n ** 2)
    pressure = np.zeros(info.n ** 2)
    k = int(np.searchsorted(sensed.t_s, t, side="right")) - 1
    if k >= 0 and sensed.unsaturated_N[k] > 0 and snap_t.size:
        tk = sensed.t_s[k]
        if sensor.frame == "scan":
            j = np.searchsorted(snap_t, tk, side="right") - 1
            share = load[j] if j >= 0 else np.zeros(info.n ** 2)
        else:
            share = load[(snap_t > tk - sensor.window) & (snap_t <= tk)].sum(axis=0)
        total = sensed.unsaturated_N[k]
        if share.sum() > 0:
            cap = sensor.capacity_pa * info.cell_area_m2
            cells = np.minimum(total * share / share.sum(), cap)
        else:
            # no snapshot inside the frame (the sensor then reports the total uncapped): put
            # it where the nearest snapshot with load had it, or spread it evenly
            loaded = np.flatnonzero(load.sum(axis=1) > 0)
            if loaded.size:
                near = load[loaded[np.argmin(np.abs(snap_t[loaded] - tk))]]
                cells = total * near / near.sum()
            else:
                cells = np.full(info.n ** 2, total / info.n ** 2)
        pressure = cells / info.cell_area_m2
    return pressure, raw


def _pad_mesh(info):
    import pyvista as pv

    n = info.n
    du, dv = info.size_u_m / n, info.size_v_m / n
    pts, faces = [], []
    for j in range(n):
        for i in range(n):
            o = info.origin + i * du * info.axis_u + j * dv * info.axis_v
            base = len(pts)
            pts += [o, o + du * info.axis_u, o + du * info.axis_u + dv * info.axis_v,
                    o + dv * info.axis_v]
            faces += [4, base, base + 1, base + 2, base + 3]
    return pv.PolyData(np.asarray(pts, float), np.asarray(faces))


def export_run(run_dir: Path | str, out: Path | str | None = None, *, every: int = 1,
               pad=None) -> dict:
    """Write the time series of a finished run; return the paths, frame count and bytes.
    ``pad``: models.PadSettings of the pad model (default the baseline pads)."""
    import pyvista as pv

    every = check_int("every", every, 1, 10_000)
    result = FlumeRunResult(run_dir)
    out = Path(out) if out is not None else result.path / "paraview"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FlumeInputError("--out", str(out), f"a directory that can be written ({exc})") \
            from None
    particles = result.particles
    if particles.empty:
        raise ReadError(f"{result.path / 'particles.txt'}: no frames")
    times = np.sort(particles["t_s"].unique())
    times = times[times >= -1e-9][::every]
    flume = result.flume

    # meshes: the static parts once, the door per frame
    names = [m["name"] for m in result.parts["meshes"]]
    static = []
    for k, name in enumerate(names):
        if name == "door":
            continue
        m = pv.read(result.path / "meshes" / f"{name}.stl")
        m.cell_data["part_id"] = np.full(m.n_cells, k, dtype=np.int32)
        static.append(m)
    merged = pv.merge(static) if len(static) > 1 else static[0]
    merged.field_data["part_names"] = np.array(names)
    _save(merged, out / "meshes" / "static.vtp")
    door = pv.read(result.path / "meshes" / "door.stl")
    door.cell_data["part_id"] = np.full(door.n_cells, names.index("door"), dtype=np.int32)

    # pads: the sensor model's frames, once per pad
    pads = [p for p in result.pads]
    sensors, sensed, snaps, pad_meshes = {}, {}, {}, {}
    for p in pads:
        cap_sensor = (pad.sensor("wall" if p == "wall_pad" else "base") if pad is not None
                      else TactileSensor(capacity_pa=result.pads[p].capacity_pa))
        sensors[p] = cap_sensor
        sensed[p] = result.sense(p, cap_sensor)
        snaps[p] = result.cell_snapshots(p)
        pad_meshes[p] = _pad_mesh(result.pads[p])

    stones, meshes, pad_entries, summary_frames = [], [], [], []
    for i, t in enumerate(times):
        f = particles[np.isclose(particles["t_s"], t)]
        pts = f[["x", "y", "z"]].to_numpy(float)
        cloud = pv.PolyData(pts)
        v = f[["vx", "vy", "vz"]].to_numpy(float)
        cloud.point_data["radius"] = f["radius"].to_numpy(float)
        cloud.point_data["velocity"] = v
        cloud.point_data["speed"] = np.linalg.norm(v, axis=1)
        body = (f["mol"] if "mol" in f else f["id"]).to_numpy(int)
        cloud.point_data["body_id"] = body
        cloud.point_data["stone_id"] = f["id"].to_numpy(int)
        name = f"stones/stones_{i:04d}.vtp"
        _save(cloud, out / name)
        stones.append((float(t), 0, name))

        d = door.copy()
        d.transform(flume.door_rotation(door_angle_deg(float(t))), inplace=True)
        dname = f"meshes/door_{i:04d}.vtp"
        _save(d, out / dname)
        meshes += [(float(t), 0, "meshes/static.vtp"), (float(t), 1, dname)]

        blocks, frame_sum = [], {}
        for p in pads:
            pressure, raw = _pad_frame(result, p, sensors[p], sensed[p], float(t), snaps[p])
            m = pad_meshes[p].copy()
            m.cell_data["pressure_Pa"] = pressure
            m.cell_data["raw_force_N"] = raw
            m.cell_data["pad_id"] = np.full(m.n_cells, pads.index(p), dtype=np.int32)
            blocks.append(m)
            frame_sum[p] = float((pressure * result.pads[p].cell_area_m2).sum())
        merged_pads = pv.merge(blocks) if len(blocks) > 1 else blocks[0]
        merged_pads.field_data["pad_names"] = np.array(pads)
        pname = f"pads/pads_{i:04d}.vtp"
        _save(merged_pads, out / pname)
        pad_entries.append((float(t), 0, pname))
        summary_frames.append({"t_s": float(t), "pad_force_N": frame_sum})

    paths = {"stones": _pvd(out / "stones.pvd", stones),
             "meshes": _pvd(out / "meshes.pvd", meshes),
             "pads": _pvd(out / "pads.pvd", pad_entries)}
    (out / "view.py").write_text(VIEW_PY.replace("WALL_CAPACITY_PA", f"{WALL_CAPACITY_PA:g}"))
    size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    info = {"frames": int(times.size), "t_first_s": float(times[0]), "t_last_s": float(times[-1]),
            "door_angle_last_deg": door_angle_deg(float(times[-1])), "bytes": int(size),
            "files": {k: str(v) for k, v in paths.items()}, "pads": pads,
            "sensor": {p: {"frame": s.frame, "rate_hz": s.sampling_rate_hz,
                           "window_s": s.window, "response_time_s": s.response_time_s,
                           "capacity_pa": s.capacity_pa} for p, s in sensors.items()},
            "pad_force_frames": summary_frames}
    (out / "export.json").write_text(json.dumps(info, indent=1))
    paths["view"] = out / "view.py"
    return info


# the colour scale of the pads' pressure ends at the wall pads' rated capacity
VIEW_PY = '''"""Open this run in ParaView: pvpython view.py [--time T] [--screenshot FILE.png]
(or paraview --script=view.py).  Stones as spheres coloured by speed, the flume's meshes with
the door turning, the tactile pads coloured by sensed pressure; time in s after the door opens."""
import os
import sys

from paraview.simple import (ColorBy, GetActiveViewOrCreate, GetAnimationScene, GetColorTransferFunction,
                             GetScalarBar, Glyph, OpenDataFile, Render, SaveScreenshot, Show)

here = os.path.dirname(os.path.abspath(__file__))
view = GetActiveViewOrCreate("RenderView")
view.ViewSize = [1400, 900]
try:
    view.UseColorPaletteForBackground = 0      # ParaView >= 5.10: our own background
except AttributeError:
    pass
view.Background = [1, 1, 1]

stones = OpenDataFile(os.path.join(here, "stones.pvd"))
glyph = Glyph(Input=stones, GlyphType="Sphere")
glyph.ScaleArray = ["POINTS", "radius"]
glyph.ScaleFactor = 2.0
glyph.GlyphMode = "All Points"
gd = Show(glyph, view)
ColorBy(gd, ("POINTS", "speed"))
speed = GetColorTransferFunction("speed")
speed.RescaleTransferFunction(0.0, 4.0)
gd.SetScalarBarVisibility(view, True)

meshes = OpenDataFile(os.path.join(here, "meshes.pvd"))
md = Show(meshes, view)
ColorBy(md, None)
md.DiffuseColor = [0.75, 0.75, 0.75]
md.Opacity = 0.35

pads = OpenDataFile(os.path.join(here, "pads.pvd"))
pd_ = Show(pads, view)
ColorBy(pd_, ("CELLS", "pressure_Pa"))
pressure = GetColorTransferFunction("pressure_Pa")
pressure.RescaleTransferFunction(0.0, WALL_CAPACITY_PA)
pd_.SetScalarBarVisibility(view, True)

for lut, title in ((speed, "stone speed (m/s)"), (pressure, "pad pressure (Pa)")):
    bar = GetScalarBar(lut, view)
    bar.Title, bar.ComponentTitle = title, ""
    bar.TitleColor = bar.LabelColor = [0.0, 0.0, 0.0]
view.OrientationAxesVisibility = 0
view.CameraPosition = [1.5, -1.9, 2.3]
view.CameraFocalPoint = [-0.45, 0.0, 0.3]
view.CameraViewUp = [0.0, 0.0, 1.0]
scene = GetAnimationScene()
scene.UpdateAnimationUsingDataTimeSteps()
if "--time" in sys.argv:
    scene.AnimationTime = float(sys.argv[sys.argv.index("--time") + 1])
if "--screenshot" in sys.argv:
    if "--time" not in sys.argv:
        scene.AnimationTime = scene.EndTime
    Render(view)
    SaveScreenshot(sys.argv[sys.argv.index("--screenshot") + 1], view, ImageResolution=[1400, 900])
else:
    Render(view)
'''
