"""ParaView export of a small real run, read back with pyvista (and opened by pvpython)."""

import json
import math
import os
import shutil
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from .flume_cases import reduced_scenario

pytestmark = [pytest.mark.liggghts,
              pytest.mark.skipif(shutil.which("liggghts") is None,
                                 reason="LIGGGHTS not installed (make system-deps)")]


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    from liggghts_flume.experiments.flume import run_flume
    from liggghts_flume.runstore import RunStore
    from postproc.export import export_run

    import dataclasses

    root = tmp_path_factory.mktemp("export")
    base = reduced_scenario()
    # 60 deg: the six stones reach the wall, so the wall pad has frames to check
    steep = base.replace(flume=dataclasses.replace(base.flume, slope_angle_deg=60.0))
    record = run_flume(steep, store=RunStore(root / "runs"), progress=False)
    info = export_run(record.path, root / "pv")
    return record, info, root / "pv"


def _pvd_files(path):
    return [(float(d.get("timestep")), d.get("file"))
            for d in ET.parse(path).getroot().iter("DataSet")]


def test_stones_frames_hold_every_sphere_with_its_fields(exported):
    import pyvista as pv
    from postproc.run import FlumeRunResult

    record, info, out = exported
    entries = _pvd_files(out / "stones.pvd")
    result = FlumeRunResult(record.path)
    frames = result.particles[result.particles["t_s"] >= -1e-9]["t_s"].unique()
    assert len(entries) == info["frames"] == frames.size
    last = pv.read(out / entries[-1][1])
    assert last.n_points == record.manifest["n_spheres_final"]
    for name in ("radius", "velocity", "speed", "body_id", "stone_id"):
        assert name in last.point_data
    assert np.allclose(last["speed"], np.linalg.norm(last["velocity"], axis=1))


def test_the_door_ends_where_the_deck_turned_it(exported):
    import pyvista as pv

    record, info, out = exported
    parts = json.loads((record.path / "parts.json").read_text())
    door_files = [f for _, f in _pvd_files(out / "meshes.pvd") if "door_" in f]
    final = pv.read(out / door_files[-1])
    # the deck's own record of the door: its reference point after the run
    ref = np.asarray(record.manifest["door_reference_point_final"], float)
    assert info["door_angle_last_deg"] == pytest.approx(90.0)
    closed = np.asarray(parts["door"]["closed_centroid"], float)
    assert np.linalg.norm(final.center - ref) < 0.01
    assert np.linalg.norm(final.center - closed) > 0.05       # it did swing


def test_pad_pressures_add_up_to_the_sensed_force(exported):
    import pyvista as pv
    from postproc.run import FlumeRunResult

    record, info, out = exported
    result = FlumeRunResult(record.path)
    sensed = result.sense("wall_pad")
    entries = _pvd_files(out / "pads.pvd")
    checked = 0
    for (t, f), frame in zip(entries, info["pad_force_frames"]):
        mesh = pv.read(out / f)
        names = list(mesh.field_data["pad_names"])
        wall = mesh.extract_cells(np.flatnonzero(mesh["pad_id"] == names.index("wall_pad")))
        total = float((wall["pressure_Pa"] * wall.compute_cell_sizes()["Area"]).sum())
        k = int(np.searchsorted(sensed.t_s, t, side="right")) - 1
        if k >= 0 and sensed.sensed_N[k] > 1.0:
            assert total == pytest.approx(sensed.sensed_N[k], rel=0.01)
            checked += 1
    assert checked > 0


def _xvfb():
    """An Xvfb screen of our own, waited for by its -displayfd handshake (it writes the display
    number once it accepts connections; xvfb-run and a socket poll raced it under load)."""
    import select

    proc = subprocess.Popen(["Xvfb", "-displayfd", "1", "-screen", "0", "1600x1000x24",
                             "-nolisten", "tcp"], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    ready, _, _ = select.select([proc.stdout], [], [], 30.0)
    line = proc.stdout.readline().strip() if ready else ""
    if not line.isdigit():
        proc.terminate()
        pytest.fail("Xvfb did not start")
    return proc, f":{line}"


@pytest.mark.skipif(shutil.which("pvpython") is None,
                    reason="pvpython not installed (Debian: apt-get install paraview)")
@pytest.mark.skipif(shutil.which("Xvfb") is None and not os.environ.get("DISPLAY"),
                    reason="Debian's ParaView renders through X: no DISPLAY and no Xvfb "
                           "(make system-deps installs xvfb with paraview)")
def test_view_opens_in_pvpython(exported, tmp_path):
    record, info, out = exported
    env = dict(os.environ)
    server = None
    if shutil.which("Xvfb"):
        server, env["DISPLAY"] = _xvfb()
    try:
        # Debian's ParaView 5.11 under Xvfb crashed in about 1 run of 4 here, before drawing:
        # "bad X server connection" or a SIGSEGV inside vtkXOpenGLRenderWindow::Render.  Those
        # two signatures are retried (5 tries: 1 in 1,000 to fail by chance); any other error
        # (view.py itself) fails at once
        for _ in range(5):
            done = subprocess.run(["pvpython", str(out / "view.py"), "--screenshot",
                                   str(tmp_path / "view.png")], timeout=300,
                                  capture_output=True, text=True, env=env)
            errors = [ln for ln in (done.stdout + done.stderr).splitlines() if "ERR" in ln]
            crashed = done.returncode == -11 and "vtkXOpenGLRenderWindow" in done.stderr
            if done.returncode == 0 or not (crashed or any("bad X server connection" in e
                                                           for e in errors)):
                break
        assert done.returncode == 0, errors[:3] or done.stderr[-500:]
    finally:
        if server is not None:
            server.terminate()          # SIGTERM: Xvfb removes its lock and socket
            server.wait()
    assert (tmp_path / "view.png").stat().st_size > 10_000
