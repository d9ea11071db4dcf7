"""``flume export``: a finished run as a ParaView time series."""

from __future__ import annotations

from pathlib import Path

from .common import export_paraview


def add_parser(sub) -> None:
    p = sub.add_parser("export", help="a finished run as a ParaView time series "
                       "(stones.pvd, meshes.pvd, pads.pvd, view.py)")
    p.add_argument("run_dir")
    p.add_argument("--out", default=None, help="directory (default RUN_DIR/paraview)")
    p.add_argument("--every", type=int, default=1, help="every Nth particle frame (default 1)")
    p.add_argument("--model", default="baseline", help="the pad model of the pressures")
    p.set_defaults(func=cmd_export, outputs={"out": "dir"}, counts=("every",))


def cmd_export(a) -> int:
    from ..models import load_model
    from ..runstore import read_record

    run_dir = Path(a.run_dir)
    read_record(run_dir)                    # a damaged or unfinished run is never read
    export_paraview(run_dir, a.out, a.every, load_model(a.model))
    return 0
