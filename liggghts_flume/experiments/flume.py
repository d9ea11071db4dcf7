"""The flume run: a Scenario -> meshes, stone templates and deck -> LIGGGHTS -> checked run.

``run_flume(scenario)`` returns the finished run directory (a :class:`RunRecord`),
computing it only if no finished run with the same parameters exists.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path

import numpy as np

from ..contact import SURFACES as CONTACT_SURFACES
from ..deck import contact_context, fmt, prime_seed, render, templates_digest
from ..errors import FlumeInputError, SolverFailed, StonesLost
from ..rocks import build_cluster, cluster_spec
from ..runner import Profile, execute
from ..runstore import RunRecord, RunStore
from ..scenario import Scenario
from . import settle as _settle
from .template import run_experiment

DOOR_OPEN_ANGLE_RAD = math.pi / 2    # swung flat against the (outside of the) sidewall
DOOR_OPEN_TIME_S = 0.1               # a latch-released hinged door: assumption, see README
FILES = {"forces": "forces.txt", "contacts": "contacts.txt", "bodies": "bodies.txt",
         "particles": "particles.txt",
         "final_walls": "final_walls.txt", "final_pairs": "final_pairs.txt",
         "final_particles": "final_particles.txt"}
# Parts whose force LIGGGHTS does not total: 'mesh/surface' instead of 'mesh/surface/stress'.
# The stress mesh updates every triangle every step; for the sheet (then 2,906 triangles) that was
# 1.8 s of a 19.9 s run (benchmarks, bed case), with particles, bodies and contacts
# bit-identical without it.  No analysis reads the sheet's force (statics and impacts use
# the pads); stone-sheet contacts are still in contacts.txt.
FORCE_NOT_RECORDED = frozenset({"sheet"})

# Mesh materials: atom types 2, 3, ... in contact.SURFACES order, one per surface (with
# ContactModel's defaults all have the flume's values, as in the paper).
SURFACES = CONTACT_SURFACES
_PART_SURFACE = {"sheet": "sheet", "bed": "bed", "sidewalls": "sidewalls", "box": "box",
                 "door": "box", "runout_base": "runout", "wall_pad": "wall_pad",
                 "wall": "frame", "end_wall": "frame"}
# The parts a settling stone can touch: the settle deck declares only these, so its settled
# state is the same at every wall offset (experiments/settle.py).
RELEASE_BOX_PARTS = ("bed", "sheet", "sidewalls", "box", "door")


def surface_of(part: str) -> str:
    """The material (a name in contact.SURFACES) of a flume part."""
    if part.startswith("base_pad"):
        return "landing_pads"
    if part not in _PART_SURFACE:
        raise FlumeInputError("part", part, f"one of {', '.join(_PART_SURFACE)} or base_pad_*")
    return _PART_SURFACE[part]


def _steps(interval_s: float, dt: float) -> int:
    return max(1, int(round(interval_s / dt)))


def stones_for(scenario: Scenario):
    """The cluster's templates for this scenario (largest first, as inserted)."""
    spec, extra = cluster_spec(scenario.cluster), {}
    if scenario.n_stones is not None:
        # A reduced cluster (tests, quick looks): n stones of the cluster's mean mass and
        # gradation, with fewer templates so every template keeps a count >= 1.
        n = scenario.n_stones
        spec = dataclasses.replace(spec, name=f"{spec.name}-{n}", n_stones=n,
                                   mass_kg=spec.mass_kg * n / spec.n_stones)
        extra = {"n_shapes": min(4, max(1, n // 2)), "size_classes": 1 if n < 8 else 2}
    elif spec.n_stones < 12:
        # a small cluster of a scenario file's own: as few templates as a reduced one (the
        # default 4 shapes x 3 size classes need 12 stones)
        n = spec.n_stones
        extra = {"n_shapes": min(4, max(1, n // 2)), "size_classes": 1 if n < 8 else 2}
    cluster = build_cluster(spec, scenario.shape, seed=scenario.seed,
                            spheres_per_clump=scenario.clump_spheres,
                            stone_shape=scenario.stone_shape_spec if scenario.shape == "clumps"
                            else None, **extra)
    return cluster, sorted(cluster.templates, key=lambda t: -t.mass_kg)


def settle_gamma(templates, tau_s: float) -> float:
    """Per-sphere drag (kg/s) of ``fix viscous`` giving the mean stone a time constant tau."""
    n = sum(t.count for t in templates)
    mean_mass = sum(t.count * t.mass_kg for t in templates) / n
    mean_spheres = sum(t.count * t.n_spheres for t in templates) / n
    return mean_mass / (mean_spheres * tau_s)


def write_flume_inputs(scenario: Scenario, run_dir: Path) -> dict:
    """Write meshes, templates, parts.json and the deck into ``run_dir``; return run facts."""
    run_dir = Path(run_dir)
    flume, contact, control = scenario.flume, scenario.contact_model, scenario.control
    stl = flume.write_stl(run_dir / "meshes")
    names = list(stl)
    pads = list(flume.pad_names)

    cluster, templates = stones_for(scenario)
    spheres_dir = run_dir / "templates"
    spheres_dir.mkdir(parents=True, exist_ok=True)
    t_ctx, cumulative = [], 0
    min_radius = min(float(t.spheres[:, 3].min()) for t in templates)
    min_mass = min(t.mass_kg for t in templates)
    for k, t in enumerate(templates, start=1):
        cumulative += t.count
        entry = {"seed": prime_seed(scenario.seed, 1, k), "seed2": prime_seed(scenario.seed, 2, k),
                 "insert_seed": prime_seed(scenario.seed, 3, k), "cumulative": cumulative,
                 "count": t.count, "name": t.name}
        if scenario.shape == "clumps":
            path = spheres_dir / f"{t.name}.txt"
            np.savetxt(path, t.spheres, fmt="%.9g", header=f"{t.name}: x y z r (m), body frame")
            inertia = t.inertia_kg_m2
            entry.update(file=f"templates/{path.name}", nspheres=t.n_spheres, mass=fmt(t.mass_kg),
                         inertia=[fmt(inertia[0, 0]), fmt(inertia[0, 1]), fmt(inertia[0, 2]),
                                  fmt(inertia[1, 1]), fmt(inertia[1, 2]), fmt(inertia[2, 2])])
        else:
            entry.update(radius=fmt(t.spheres[0, 3]))
        t_ctx.append(entry)

    dt = contact.timestep_s(min_radius, min_mass)
    origin, axis = flume.door_hinge()
    release_volume = flume.write_release_region(run_dir / "meshes" / "release_region.vtk",
                                                margin_m=0.002)
    meshes = []
    for name in names:
        # Keep LIGGGHTS' default 'stress on' where a total is wanted: with 'stress off' the
        # mesh's total force f_ID[1..3] is not computed either (measured: all zero).
        extra = ""
        if name == "door":
            ref = flume.parts()["door"].centroid
            extra = "reference_point " + " ".join(fmt(v) for v in ref)
        meshes.append({"id": name, "file": f"meshes/{stl[name].name}", "extra": extra,
                       "stress": name not in FORCE_NOT_RECORDED,
                       "type": 2 + SURFACES.index(surface_of(name))})

    context = dict(
        title=scenario.label,
        restart=_settle.RESTART,
        domain=[fmt(v) for v in flume.domain_bounds(margin_m=0.15)],
        # neighbour skin 0.25 r_min, at least 2 mm.  4 mm (r_min 7.3 mm in C2) took 0.86 of the
        # time on the bed benchmark and 0.97 on the default run (farm-bench, 3 pairs, 2026-12-15)
        # and is exact too (lists rebuilt when a sphere moved skin/2), but its bit-level change of
        # the trajectories flipped the diagnosis' hidden rolling-friction test to "shape"
        # (held-out log-RMSE 0.774 vs 0.815): the two causes are near-degenerate on its small
        # scenario.  Kept at 2 mm until the diagnosis separates them robustly.  (The unsettled
        # deposit once blamed on a larger skin was the statics check counting rolling stones.)
        skin_m=fmt(max(0.25 * min_radius, 0.002)),
        contact=contact_context(contact, dt, SURFACES),
        meshes=meshes,
        stones=dict(multisphere=scenario.shape == "clumps", density=fmt(contact.density_kg_m3),
                    templates=t_ctx),
        release_region="meshes/release_region.vtk",
        wall_pad="wall_pad",
        # rest is judged upstream of the wall's back (see common.j2 body_speed)
        wall_back_x=fmt(flume.wall_offset_m + flume.wall_thickness_m),
        settle=dict(gamma=fmt(settle_gamma(templates, control.settle_tau_s)),
                    tau_s=fmt(control.settle_tau_s),
                    chunk_steps=_steps(control.check_interval_s, dt),
                    max_chunks=int(math.ceil(control.settle_time_s / control.check_interval_s)),
                    min_time_s=fmt(min(0.2, control.settle_time_s)),
                    rest_speed_m_s=fmt(control.rest_speed_m_s)),
        thermo_every=_steps(1.0 / control.thermo_rate_hz, dt),
        door=dict(origin=[fmt(v) for v in origin], axis=[fmt(v) for v in axis],
                  open_time_s=fmt(DOOR_OPEN_TIME_S),
                  omega_rad_s=fmt(DOOR_OPEN_ANGLE_RAD / DOOR_OPEN_TIME_S)),
        force_every=_steps(1.0 / control.force_rate_hz, dt),
        pads=[{"id": p} for p in pads],
        contacts_fast=_steps(1.0 / control.contacts_fast_hz, dt),
        contacts_slow=_steps(1.0 / control.contacts_slow_hz, dt),
        body_every=_steps(1.0 / control.body_rate_hz, dt),
        particle_every=_steps(1.0 / control.particle_rate_hz, dt),
        quench_steps=_steps(control.quench_time_s, dt),
        chunk_steps=_steps(control.check_interval_s, dt),
        max_chunks=int(math.ceil(control.max_time_s / control.check_interval_s)),
        min_time_s=fmt(control.min_time_s),
        rest_speed_m_s=fmt(control.rest_speed_m_s),
        files=FILES,
    )
    (run_dir / "in.liggghts").write_text(render("flume.in.j2", **context))
    # the settling: the release box's parts only, and a title without the wall offset
    box = [m for m in meshes if m["id"] in RELEASE_BOX_PARTS]
    f = scenario.flume
    settle_title = (f"{scenario.cluster} {scenario.shape} {f.slope_angle_deg:g} deg "
                    f"seed {scenario.seed}")
    (run_dir / _settle.SETTLE_DECK).write_text(
        render("flume-settle.in.j2", **{**context, "title": settle_title, "meshes": box}))
    reads = [m["file"] for m in box] + [context["release_region"]]
    reads += [t["file"] for t in t_ctx if "file" in t]

    parts = {"meshes": []}
    meshes_by_name = flume.parts()
    normals = flume.part_normals()
    for name in names:
        entry = {"name": name, "file": f"meshes/{stl[name].name}",
                 "triangles": int(len(meshes_by_name[name].faces)), "normal": normals[name],
                 "force_recorded": name not in FORCE_NOT_RECORDED}
        if name in pads:
            entry["pad"] = flume.pad_layout(name).to_dict()
        parts["meshes"].append(entry)
    parts["release_region_volume_m3"] = release_volume
    parts["door"] = {"origin": np.asarray(origin).tolist(), "axis": np.asarray(axis).tolist(),
                     "closed_centroid": meshes_by_name["door"].centroid.tolist(),
                     "open_angle_rad": DOOR_OPEN_ANGLE_RAD, "open_time_s": DOOR_OPEN_TIME_S}
    (run_dir / "parts.json").write_text(json.dumps(parts, indent=1))
    (run_dir / "stones.csv").write_text(cluster.templates_table().to_csv(index=False))

    n_spheres = sum(t.count * t.n_spheres for t in templates)
    (run_dir / _settle.SETTLE_FACTS).write_text(json.dumps(
        {"reads": reads, "n_spheres_expected": int(n_spheres),
         "n_stones_expected": int(sum(t.count for t in templates))}, indent=1))
    return {"timestep_s": dt, "timestep_safety": contact.timestep_safety,
            "n_stones_expected": int(sum(t.count for t in templates)),
            "n_spheres_expected": int(n_spheres),
            "contact_derived": contact.describe(),
            "mesh_triangles": {e["name"]: e["triangles"] for e in parts["meshes"]}}


_MARK = re.compile(r"^(FLUME_\w+) (.*)$", re.MULTILINE)


def _markers(screen: str) -> dict[str, str]:
    return {m.group(1): m.group(2) for m in _MARK.finditer(screen)}


def check_flume_outputs(run_dir: Path, facts: dict, screen: str) -> dict:
    """Every stone inserted, none lost, the door opened; returns what the manifest records."""
    marks = _markers(screen)
    for key in ("FLUME_INSERTED", "FLUME_END", "FLUME_FINAL", "FLUME_DOOR"):
        if key not in marks:
            raise SolverFailed(f"LIGGGHTS output lacks its {key} line: the deck did not finish",
                               run_dir)
    inserted = int(re.search(r"atoms=(\d+)", marks["FLUME_INSERTED"]).group(1))
    final = int(re.search(r"atoms=(\d+)", marks["FLUME_FINAL"]).group(1))
    expected = facts["n_spheres_expected"]
    if inserted != expected:
        raise StonesLost(f"inserted {inserted} of {expected} spheres "
                         f"({facts['n_stones_expected']} stones): the release box is too small "
                         "for this cluster", run_dir)
    if final != inserted:
        raise StonesLost(f"{inserted - final} spheres left the domain", run_dir)
    door = [float(v) for v in marks["FLUME_DOOR"].split("=")[1].split()]
    end_t = float(re.search(r"t_s=([-\d.eE+]+)", marks["FLUME_END"]).group(1))
    release_step = int(re.search(r"release_step=(\d+)", marks["FLUME_END"]).group(1))
    settled = _settle.read_settled_from(run_dir)
    return {"n_spheres_inserted": inserted, "n_spheres_final": final,
            "n_stones_inserted": facts["n_stones_expected"], "n_stones_lost": 0,
            "door_reference_point_final": door, "end_time_s": end_t,
            "release_step": release_step, **settled}


def run_flume(scenario: Scenario, *, store: RunStore | None = None,
              profile: Profile | None = None, progress: bool = True,
              extra_files: dict[str, str] | None = None,
              extra_manifest: dict | None = None) -> RunRecord:
    """The finished run of ``scenario`` (from the store, or run now).

    ``extra_files`` (name -> text) are written into a new run's directory and
    ``extra_manifest`` is added to its manifest (a scenario file's text: see
    scenario_file.py); neither is part of the run key, and a reused run keeps its own."""
    return run_experiment(FLUME, scenario, store=store, profile=profile, progress=progress,
                          extra_files=extra_files, extra_manifest=extra_manifest)


def run_key(scenario: Scenario) -> dict:
    """What a flume run's directory is named by: the Scenario and the digest of the deck
    templates and input-writing code (deck.templates_digest("flume"))."""
    return {"experiment": "flume", "deck_templates": templates_digest("flume"),
            "release": _settle.RELEASE_MODE, **scenario.to_params()}


class FlumeTemplate:
    """The flume run as an experiment template (experiments/template.py)."""

    kind = "flume"

    def key(self, scenario: Scenario) -> dict:
        return run_key(scenario)

    def write_inputs(self, scenario: Scenario, directory: Path) -> dict:
        return write_flume_inputs(scenario, directory)

    def execute(self, scenario: Scenario, directory: Path, profile: Profile,
                progress: bool) -> str:
        # settle (or find the settled state in the store), then release from it.  The run is
        # made in a temporary directory inside its store (RunStore.run), so the settled state
        # is the store's entry beside it.
        c = scenario.control
        settled, spent_s = _settle.ensure_settled(
            directory, RunStore(directory.parent), profile, timeout_s=c.timeout_s,
            progress_s=c.settle_time_s if progress else None,
            description=scenario.label + " (settling)")
        _settle.record_settled_from(directory, settled, spent_s)
        return execute(directory, "in.liggghts", profile=profile, timeout_s=c.timeout_s,
                       progress_total_s=c.max_time_s if progress else None,
                       time_columns={"v_t_release": 0.0},
                       variables=_settle.release_variables(settled, directory),
                       description=scenario.label + " (release)")

    def read_results(self, scenario: Scenario, directory: Path, facts: dict,
                     screen: str) -> dict:
        checked = check_flume_outputs(directory, facts, screen)
        return {"seed": scenario.seed, **facts, **checked}


FLUME = FlumeTemplate()
