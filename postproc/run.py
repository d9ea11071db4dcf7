"""One finished flume run, read from its directory (never from the deck writer).

The run directory holds ``manifest.json``, ``parts.json`` (mesh order, normals, pad cell
layout), the force series, the pad contact snapshots, the body and particle dumps; their names
are ``run_files.RunFiles``'.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import pandas as pd

from liggghts_flume.errors import ReadError

from .readers import (dump_steps, read_ave_time, read_dump_custom, read_dump_local,
                      read_wall_contacts)
from .run_files import RunFiles
from .sensor import BASE_CAPACITY_PA, WALL_CAPACITY_PA, SensedForce, TactileSensor


@dataclass(frozen=True)
class PadInfo:
    name: str
    mesh_index: int
    normal: np.ndarray          # unit normal facing the flow
    n: int                      # cells per side
    cell_area_m2: np.ndarray    # (n*n,)
    triangle_cell: np.ndarray | None   # triangle -> cell, runs whose pads had 2 triangles a cell
    origin: np.ndarray
    axis_u: np.ndarray
    axis_v: np.ndarray
    size_u_m: float
    size_v_m: float

    @property
    def capacity_pa(self) -> float:
        return WALL_CAPACITY_PA if self.name.startswith("wall") else BASE_CAPACITY_PA

    @cached_property
    def layout(self):
        """The pad's cell grid (:class:`liggghts_flume.geometry.pads.PadLayout`)."""
        from liggghts_flume.geometry.pads import PadLayout

        return PadLayout(self.name, self.origin, self.axis_u, self.axis_v, self.normal,
                         self.size_u_m / self.n, self.size_v_m / self.n, self.n)

    def cells_of(self, contacts: pd.DataFrame, where: str) -> np.ndarray:
        """The cell of each of this pad's contacts: by contact point (``px``, ``py``, ``pz``)
        or, for runs whose pads were meshed two triangles a cell, by triangle."""
        if "px" in contacts.columns:
            cells = self.layout.contact_cell(contacts[["px", "py", "pz"]].to_numpy(float))
        elif self.triangle_cell is not None:
            cells = self.triangle_cell[contacts["triangle"].to_numpy(int)]
        else:
            raise ReadError(f"{where}: contacts without contact points on a pad of "
                            f"{self.n * self.n} cells in two triangles")
        if (cells < 0).any():
            bad = contacts[["px", "py", "pz"]].to_numpy()[cells < 0][0]
            raise ReadError(f"{where}: {(cells < 0).sum()} contacts on mesh {self.name!r} "
                            f"lie off its rectangle (first at {bad.tolist()} m)")
        return cells


class FlumeRunResult:
    """Lazy views of one run's outputs."""

    def __init__(self, path: Path | str):
        self.path = Path(path)
        self.files = RunFiles(self.path)
        for f in (self.files.manifest, self.files.parts):
            if not f.exists():
                raise ReadError(f"{self.path}: no {f.name}; not a finished flume run directory")
        self.manifest = self.files.read_manifest()
        self.parts = json.loads(self.files.parts.read_text())
        self.dt_s = float(self.manifest["timestep_s"])
        self._default_sensed: dict = {}
        self._signals: dict = {}

    # --- inputs -------------------------------------------------------------------------
    @property
    def params(self) -> dict:
        return self.manifest["parameters"]

    @cached_property
    def flume(self):
        """The run's flume (a :class:`liggghts_flume.geometry.Flume`: slope angle, wall
        offset, bed, sizes in m and deg), from its manifest."""
        from liggghts_flume.geometry import Flume

        try:
            return Flume(**self.params["flume"])
        except (KeyError, TypeError) as err:
            raise ReadError(f"{self.path}: the manifest's flume parameters do not make a "
                            f"Flume ({err})") from None

    @property
    def cluster_name(self) -> str:
        """Table 1's cluster (C1, C2) or the name of a scenario file's own cluster."""
        c = self.params["cluster"]
        return c if isinstance(c, str) else c["name"]

    @property
    def mesh_names(self) -> list[str]:
        return [m["name"] for m in self.parts["meshes"]]

    @cached_property
    def pads(self) -> dict[str, PadInfo]:
        out = {}
        for i, m in enumerate(self.parts["meshes"]):
            if "pad" in m:
                p = m["pad"]
                out[m["name"]] = PadInfo(
                    m["name"], i, np.asarray(m["normal"], float), int(p["n"]),
                    np.asarray(p["cell_area_m2"], float),
                    np.asarray(p["triangle_cell"], int) if "triangle_cell" in p else None,
                    np.asarray(p["origin"], float), np.asarray(p["axis_u"], float),
                    np.asarray(p["axis_v"], float), float(p["size_u_m"]), float(p["size_v_m"]))
        return out

    # --- series -------------------------------------------------------------------------
    @cached_property
    def forces_all(self) -> pd.DataFrame:
        """Box-car averaged force on each part (N, on the part), columns <part>_1..3, over
        the whole release, the final damped phase (deposit brought to rest) included."""
        df = read_ave_time(self.files.forces)
        # t_release is averaged like the forces: the mean time of each interval's n steps.
        # LIGGGHTS prints it with 6 significant digits, past t = 1 s in steps of 1e-5 s
        # against bins of ~5.4e-5 s: the printed bin widths were 5 or 6e-5 s, their median
        # depended on how much of the record lay past 1 s, and a pad's frame period and
        # window, counted in bins, moved with the run's length (three campaign runs read 3-5 %
        # off their shorter reruns of the same flow).  The step is exact.
        df = df.rename(columns={"t_release": "t_s"})
        if "TimeStep" in df.columns and "release_step" in self.manifest and len(df) > 1:
            steps = df["TimeStep"].to_numpy()
            n = float(np.median(np.diff(steps)))
            df["t_s"] = (steps - self.manifest["release_step"] - (n - 1) / 2) * self.dt_s
        return df

    @cached_property
    def forces(self) -> pd.DataFrame:
        """The force series up to the end of the free flow (what impacts are read from)."""
        df = self.forces_all
        return df[df["t_s"] <= self.manifest["end_time_s"] + 1e-9].reset_index(drop=True)

    def normal_force(self, part: str, *, include_quench: bool = False) -> np.ndarray:
        """Compressive normal force on a flat part (N, >= 0 when pushed by stones)."""
        m = next((m for m in self.parts["meshes"] if m["name"] == part), None)
        if m is None or m.get("normal") is None:
            raise ReadError(f"{self.path}: part {part!r} has no single normal; "
                            f"flat parts: {[p['name'] for p in self.parts['meshes'] if p.get('normal')]}")
        if not m.get("force_recorded", True):
            raise ReadError(f"{self.path}: LIGGGHTS did not total the force on part {part!r} "
                            "(a plain mesh/surface, see experiments.flume.FORCE_NOT_RECORDED); "
                            "its contacts are in contacts.txt")
        n = np.asarray(m["normal"], float)
        df = self.forces_all if include_quench else self.forces
        f = df[[f"{part}_1", f"{part}_2", f"{part}_3"]].to_numpy()
        return -(f @ n)

    @cached_property
    def contacts(self) -> pd.DataFrame:
        """Pad contact snapshots: step, t_s, contact point px py pz (m; runs from 2026-12-21
        on), mesh, triangle, atom, force on the stone fx fy fz (N)."""
        df = read_wall_contacts(self.files.contacts)
        df["t_s"] = (df["step"] - self.manifest["release_step"]) * self.dt_s
        pad_idx = [p.mesh_index for p in self.pads.values()]
        return df[df["mesh"].isin(pad_idx)].reset_index(drop=True)

    @cached_property
    def _contact_steps(self) -> np.ndarray:
        return np.array(sorted(set(dump_steps(self.files.contacts))), int)

    def cell_snapshots(self, pad: str) -> tuple[np.ndarray, np.ndarray]:
        """(snapshot times (s), per-cell normal force (N), shape (n_snapshots, n*n))."""
        info = self.pads[pad]
        steps = self._contact_steps
        c = self.contacts[self.contacts["mesh"] == info.mesh_index]
        cells = info.cells_of(c, str(self.files.contacts))
        # force on the pad = -(force on the stone); compressive normal = -(F_pad . n)
        fn = c[["fx", "fy", "fz"]].to_numpy() @ info.normal
        row = np.searchsorted(steps, c["step"].to_numpy(int))
        out = np.zeros((steps.size, info.n * info.n))
        np.add.at(out, (row, cells), fn)
        return (steps - self.manifest["release_step"]) * self.dt_s, out

    def sense(self, pad: str, sensor: TactileSensor | None = None) -> SensedForce:
        """What the pad's tactile sensor reads (the pad's default sensor unless given)."""
        if sensor is None and pad in self._default_sensed:
            return self._default_sensed[pad]   # a report and its summary both ask
        info = self.pads[pad]
        tactile = sensor or TactileSensor(capacity_pa=info.capacity_pa)
        # the same signal the expected peak reads: the snapshots are binned once a pad
        sensed = tactile.read(self.pad_signal(pad))
        if sensor is None:
            self._default_sensed[pad] = sensed
        return sensed

    def pad_signal(self, pad: str):
        """The pad's force bins and cell snapshots for :mod:`postproc.pad_response`."""
        from .pad_response import PadSignal

        if pad not in self._signals:
            self._signals[pad] = PadSignal.from_run(self, pad)
        return self._signals[pad]

    def expected_peak(self, pad: str, sensor: TactileSensor | None = None) -> float:
        """The pad's sensed peak averaged over the frame phase (N): what one test reads, in
        expectation; the quantity compared with Tables 2-3."""
        info = self.pads[pad]
        tactile = sensor or TactileSensor(capacity_pa=info.capacity_pa)
        return self.pad_signal(pad).expected_peak(tactile.pad_model())

    @cached_property
    def bodies(self) -> pd.DataFrame:
        """Body kinematics: id, type, mass, x, v, omega (and quaternion for clumps)."""
        path = self.files.bodies
        if self.params["shape"] == "clumps":
            df = read_dump_local(path)
            df.columns = ["step", "id", "type", "mass", "x", "y", "z", "vx", "vy", "vz",
                          "wx", "wy", "wz", "q1", "q2", "q3", "q4"]
        else:
            df = read_dump_custom(path).rename(columns={"omegax": "wx", "omegay": "wy",
                                                        "omegaz": "wz"})
        df["t_s"] = (df["step"] - self.manifest["release_step"]) * self.dt_s
        return df

    @cached_property
    def particles(self) -> pd.DataFrame:
        """Every sphere's position (m), velocity (m/s) and radius (m) in every frame."""
        df = read_dump_custom(self.files.particles)
        df["t_s"] = (df["step"] - self.manifest["release_step"]) * self.dt_s
        return df

    def particle_frame(self, t_s: float) -> pd.DataFrame:
        """The particle frame nearest ``t_s`` (s after the release), parsing that frame only
        (the default run's particles.txt is 8 MB; a render needs one of its 90 frames)."""
        steps = np.array(dump_steps(self.files.particles))
        if steps.size == 0:
            raise ReadError(f"{self.files.particles}: no frames")
        times = (steps - self.manifest["release_step"]) * self.dt_s
        step = steps[np.argmin(np.abs(times - t_s))]
        df = read_dump_custom(self.files.particles, steps=[step])
        df["t_s"] = (df["step"] - self.manifest["release_step"]) * self.dt_s
        return df

    def final_pad_mesh(self, pad: str):
        """The pad's last ``dump mesh/vtk`` (deposit at rest) as a pyvista mesh, with cell
        arrays ``normal_stress_average``, ``shear_stress_average``, ``stress`` (the three components of
        force / area, what the ``stresscomponents`` keyword writes), ``meshid`` (the triangle
        id) and ``area``: ``stress`` x ``area`` is each triangle's force."""
        from .readers import read_vtk

        files = sorted(self.path.glob(f"final_{pad}_*.vtk"),
                       key=lambda p: int(re.search(r"_(\d+)\.vtk$", p.name).group(1)))
        if not files:
            raise ReadError(f"{self.path}: no final_{pad}_*.vtk (a run from an older deck?)")
        return read_vtk(files[-1])
