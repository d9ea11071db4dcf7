"""``flume mesh``: the STL files of one flume."""

from __future__ import annotations

from pathlib import Path

from .common import scenario_args


def add_parser(sub) -> None:
    p = sub.add_parser("mesh", help="write the STL files of one flume")
    scenario_args(p, ("flume",))
    p.add_argument("--out", default="meshes", help="parent directory (default meshes)")
    p.set_defaults(func=cmd_mesh, outputs={"out": "dir"})


def cmd_mesh(a) -> int:
    from ..geometry import Flume

    flume = Flume(slope_angle_deg=a.angle, wall_offset_m=a.offset, bed=a.bed)
    out = Path(a.out) / flume.case_name
    paths = flume.write_stl(out)
    parts = flume.parts()
    for name, path in paths.items():
        print(f"{name:15s} {len(parts[name].faces):6d} triangles  {path}")
    if a.bed == "perforated":
        print(f"perforated sheet: {flume.n_holes} holes (paper: 202)")
    return 0
