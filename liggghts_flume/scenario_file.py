"""Scenario files: one flume case as a TOML file, and back.

A scenario file has the sections below (every key optional; a missing key keeps the paper's
default, so an empty file is the default case).  Lengths in m, masses in kg, angles in deg,
times in s, rates in Hz, pressures in Pa.

    [flume]    slope_angle_deg, slope_length_m, width_m, sidewall_height_m, runout_length_m
    [bed]      kind ("perforated" | "smooth"), sheet_thickness_m, hole_diameter_m,
               hole_pitch_m, hole_segments
    [release]  box_length_m, box_height_m                  (the door: fixed, see DOOR_NOTE)
    [wall]     offset_m, height_m, thickness_m, width_m     (width_m must be the flume's)
    [pads]     cells, base_pad_length_m
    [cluster]  table1 ("C1" | "C2"), name, n_stones, mass_kg, cu, cc, density_kg_m3,
               d_min_m, d_max_m, mean_diameter_m, sizes_csv | sizes_m, reduced_to, seed
    [stones]   shape ("spheres" | "clumps"), spheres_per_clump
    [contact]  base ("calibrated" | "table6"), file, model ("default" | "baseline" | a name in
               inputs/models | a .toml file), and any ContactModel field
    [sensor]   any models.PadSettings field (overrides the model's pads)
    [control]  any RunControl field

:func:`load_scenario_file` validates every key (errors name the file, the key, the value and
what is allowed) and returns a :class:`ScenarioFile`; :func:`canonical_toml` writes a file that
gives back the same Scenario and sensor (every value explicit, no paths), which is what a run
directory stores as ``scenario.toml``; :func:`default_file_text` is what ``flume init`` writes.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import tomli_w

from .contact import ContactModel
from .errors import FlumeInputError, ReadError
from .geometry import Flume
from .models import DEFAULT_MODEL, MODEL_DIR, FlumeModel, PadSettings, load_model
from .recalibrated_scenarios import resolve_model, with_recalibration
from .rocks.gradation import gradation_coefficients
from .rocks.shapes import shape_dict
from .rocks.spec import CLUSTERS, ClusterSpec
from .scenario import RunControl, Scenario

DOOR_NOTE = ("side-hinged door swung 90 deg in 0.1 s (experiments/flume.py DOOR_OPEN_TIME_S; "
             "not a scenario key)")
CUSTOM_SOURCE = "scenario file"   # ClusterSpec.source of a cluster defined in a file: no path
                                  # in it, so a copy of the file elsewhere gives the same run

# file (section, key) -> Flume field
FLUME_KEYS = {
    ("flume", "slope_angle_deg"): "slope_angle_deg", ("flume", "slope_length_m"): "slope_length_m",
    ("flume", "width_m"): "width_m", ("flume", "sidewall_height_m"): "sidewall_height_m",
    ("flume", "runout_length_m"): "runout_length_m",
    ("bed", "kind"): "bed", ("bed", "sheet_thickness_m"): "sheet_thickness_m",
    ("bed", "hole_diameter_m"): "hole_diameter_m", ("bed", "hole_pitch_m"): "hole_pitch_m",
    ("bed", "hole_segments"): "hole_segments",
    ("release", "box_length_m"): "box_length_m", ("release", "box_height_m"): "box_height_m",
    ("wall", "offset_m"): "wall_offset_m", ("wall", "height_m"): "wall_height_m",
    ("wall", "thickness_m"): "wall_thickness_m",
    ("pads", "cells"): "pad_cells", ("pads", "base_pad_length_m"): "base_pad_length_m",
}
SPEC_KEYS = ("n_stones", "mass_kg", "cu", "cc", "density_kg_m3", "d_min_m", "d_max_m",
             "mean_diameter_m")
SECTIONS = {
    "flume": ["slope_angle_deg", "slope_length_m", "width_m", "sidewall_height_m",
              "runout_length_m"],
    "bed": ["kind", "sheet_thickness_m", "hole_diameter_m", "hole_pitch_m", "hole_segments"],
    "release": ["box_length_m", "box_height_m"],
    "wall": ["offset_m", "height_m", "thickness_m", "width_m"],
    "pads": ["cells", "base_pad_length_m"],
    "cluster": ["table1", "name", *SPEC_KEYS, "sizes_csv", "sizes_m", "reduced_to", "seed"],
    "stones": ["shape", "spheres_per_clump", "stone_shape"],
    "contact": ["base", "file", "model",
                *[f.name for f in dataclasses.fields(ContactModel)]],
    "sensor": [f.name for f in dataclasses.fields(PadSettings)],
    "control": [f.name for f in dataclasses.fields(RunControl)],
}
CONTACT_BASES = ("calibrated", "table6")


@dataclass(frozen=True)
class ScenarioFile:
    """What a scenario file describes: the run (``scenario``) and how its pads are read."""

    scenario: Scenario
    pad: PadSettings = field(default_factory=PadSettings)
    model: FlumeModel = field(default_factory=FlumeModel)
    path: Path | None = None
    text: str = ""


# --- reading ---------------------------------------------------------------------------

def read_toml(path: Path | str, kind: str) -> tuple[Path, str, dict]:
    """(path, text, parsed) of a user's TOML file; a missing file or bad TOML is one error
    naming it (``kind``: "scenario file", "sweep file")."""
    path = Path(path)
    if not path.is_file():
        raise FlumeInputError(kind, str(path), "an existing .toml file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ReadError(f"{path}: not a TOML file (not UTF-8 text: byte {exc.start})") from None
    try:
        return path, text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ReadError(f"{path}: not a TOML file ({exc})") from None


def load_scenario_file(path: Path | str, *, model_default: str = DEFAULT_MODEL) -> ScenarioFile:
    """Read and validate a scenario file; errors name the file, key, value and what is allowed.
    ``model_default``: the model of a file that names none (``default``: the shape's best
    validated one; a campaign's base reads ``baseline``, its models are the campaign's)."""
    path, text, doc = read_toml(path, "scenario file")
    return scenario_from_dict(doc, where=str(path), base_dir=path.parent, path=path, text=text,
                              model_default=model_default)


def scenario_from_dict(doc: dict, *, where: str = "<scenario>", base_dir: Path | None = None,
                       path: Path | None = None, text: str = "",
                       model_default: str = DEFAULT_MODEL) -> ScenarioFile:
    """The ScenarioFile of an already parsed document (a sweep's cases come through here)."""
    base_dir = Path(base_dir) if base_dir is not None else Path.cwd()
    _check_layout(doc, where)

    def err(section, key, value, allowed):
        return FlumeInputError(f"{where}: [{section}] {key}", value, allowed)

    # the flume: every geometry key, validated by Flume itself (the first bad one is named)
    flume_kw = {}
    for (sec, key), fname in FLUME_KEYS.items():
        if key in doc.get(sec, {}):
            flume_kw[fname] = _number_like(doc[sec][key], Flume, fname)
    flume = _build(Flume, flume_kw, where, {v: k for k, v in FLUME_KEYS.items()})
    wall = doc.get("wall", {})
    if "width_m" in wall:
        w = wall["width_m"]
        if isinstance(w, bool) or not isinstance(w, (int, float)) or not math.isclose(
                float(w), flume.width_m, rel_tol=0, abs_tol=1e-12):
            raise err("wall", "width_m", w, f"the flume's width ({flume.width_m:g} m): the wall "
                      "spans the flume (a narrower wall is not modelled)")

    cl = doc.get("cluster", {})
    stones = doc.get("stones", {})
    cluster = _cluster(cl, where, base_dir)
    scen_kw = {"flume": flume, "cluster": cluster}
    if "seed" in cl:
        scen_kw["seed"] = cl["seed"]
    if "reduced_to" in cl:
        if "sizes_csv" in cl or "sizes_m" in cl:
            raise err("cluster", "reduced_to", cl["reduced_to"],
                      "not with sizes_csv / sizes_m (give the stones you want instead)")
        scen_kw["n_stones"] = cl["reduced_to"]
    if "shape" in stones:
        scen_kw["shape"] = stones["shape"]
    if "spheres_per_clump" in stones:
        scen_kw["spheres_per_clump"] = stones["spheres_per_clump"]
    if "stone_shape" in stones:
        scen_kw["stone_shape"] = stones["stone_shape"]
    ctl = {k: _number_like(v, RunControl, k) for k, v in doc.get("control", {}).items()}
    scen_kw["control"] = _build(RunControl, ctl, where, {k: ("control", k) for k in ctl})
    names = {"seed": ("cluster", "seed"), "n_stones": ("cluster", "reduced_to"),
             "box_length_m": ("release", "box_length_m"),
             "shape": ("stones", "shape"), "spheres_per_clump": ("stones", "spheres_per_clump"),
             "stone_shape": ("stones", "stone_shape")}
    scenario = _build(Scenario, scen_kw, where, names)

    contact_doc = dict(doc.get("contact", {}))
    ref = contact_doc.pop("model", model_default)
    if ref == DEFAULT_MODEL:
        # the shape's best validated model, unless the file brings a contact of its own
        own = contact_doc.get("base", "calibrated") != "calibrated" or any(
            k != "base" for k in contact_doc)
        model, _ = resolve_model(DEFAULT_MODEL, scenario.shape, own_contact=own,
                                 scenario=scenario)
    else:
        model = _model(ref, where, base_dir)
    try:            # the model's re-calibrated choice first: it sets the calibrated base
        scenario = with_recalibration(model, scenario)
    except FlumeInputError as e:
        raise FlumeInputError(f"{where}: [contact] model", e.value, e.allowed) from None
    contact = _contact(contact_doc, scenario, where, base_dir)
    if model.contact:
        contact = dataclasses.replace(contact, **model.contact)
    scenario = scenario.replace(contact=contact)

    pad_kw = dataclasses.asdict(model.pad)
    for k, v in doc.get("sensor", {}).items():
        pad_kw[k] = v if isinstance(v, str) else _number_like(v, PadSettings, k)
    pad = _build(PadSettings, pad_kw, where, {k: ("sensor", k) for k in pad_kw})
    try:                         # the pads against this run: its length and force series
        pad.check_run(scenario.control)
    except FlumeInputError as e:
        raise FlumeInputError(f"{where}: [sensor] {e.parameter}", e.value, e.allowed) from None
    return ScenarioFile(scenario, pad, model, path, text)


def _check_layout(doc: dict, where: str) -> None:
    for sec, body in doc.items():
        if sec not in SECTIONS:
            raise FlumeInputError(f"{where}: section", sec, ", ".join(f"[{s}]" for s in SECTIONS))
        if not isinstance(body, dict):
            raise FlumeInputError(f"{where}: [{sec}]", body, "a table of keys")
        for key in body:
            if key not in SECTIONS[sec]:
                raise FlumeInputError(f"{where}: [{sec}] key", key, ", ".join(SECTIONS[sec]))


def _number_like(value, cls, fname):
    """An int given for a float field becomes a float: 45 and 45.0 must name the same run."""
    f = {x.name: x for x in dataclasses.fields(cls)}.get(fname)
    if (f is not None and "float" in str(f.type) and isinstance(value, int)
            and not isinstance(value, bool)):
        return float(value)
    return value


def _build(cls, kwargs: dict, where: str, names: dict):
    """``cls(**kwargs)`` with a FlumeInputError renamed to the file's section and key."""
    try:
        return cls(**kwargs)
    except FlumeInputError as e:
        sec, key = names.get(e.parameter, (None, e.parameter))
        if sec is None:
            raise FlumeInputError(f"{where}: {e.parameter}", e.value, e.allowed) from None
        raise FlumeInputError(f"{where}: [{sec}] {key}", e.value, e.allowed) from None
    except TypeError as e:      # a wrong type where a dataclass compares or converts
        raise FlumeInputError(f"{where}: {cls.__name__}", str(kwargs), str(e)) from None


def _cluster(cl: dict, where: str, base_dir: Path):
    """"C1"/"C2" (a Table 1 cluster, unchanged), or a ClusterSpec of the file's values."""
    table1 = cl.get("table1", "C1")
    if table1 not in CLUSTERS:
        raise FlumeInputError(f"{where}: [cluster] table1", table1, "one of 'C1', 'C2'")
    preset = CLUSTERS[table1]
    kw = {k: _number_like(cl[k], ClusterSpec, k) for k in SPEC_KEYS if k in cl}
    sizes = _sizes(cl, where, base_dir)
    if sizes is not None:
        for k in ("n_stones", "mass_kg", "cu", "cc"):
            if k in cl:
                raise FlumeInputError(f"{where}: [cluster] {k}", cl[k],
                                      "absent when the stones' sizes are given (they set it)")
        density = float(kw.get("density_kg_m3", preset.density_kg_m3))
        cu, cc = gradation_coefficients(sizes)
        kw.update(n_stones=len(sizes), mass_kg=float(density * math.pi / 6 * np.sum(sizes ** 3)),
                  cu=cu, cc=cc, d_min_m=float(sizes.min()), d_max_m=float(sizes.max()),
                  stone_diameters_m=tuple(float(d) for d in sizes))
    name = cl.get("name")
    same = all(getattr(preset, k) == v for k, v in kw.items()) and sizes is None
    if same:
        if name not in (None, table1):
            raise FlumeInputError(f"{where}: [cluster] name", name,
                                  f"absent or {table1!r} for Table 1's {table1} unchanged")
        return table1
    if name is None:
        name = "custom"
    if not isinstance(name, str) or not name or name in CLUSTERS:
        raise FlumeInputError(f"{where}: [cluster] name", name,
                              "a name of your own (not C1/C2) for a cluster that differs from "
                              "Table 1")
    kw = {"name": name, **{k: getattr(preset, k) for k in SPEC_KEYS}, **kw,
          "table_volume_m3": None, "source": CUSTOM_SOURCE}
    field_names = {k: ("cluster", k) for k in SPEC_KEYS}
    if sizes is not None:
        field_names.update({k: ("cluster", "sizes_csv" if "sizes_csv" in cl else "sizes_m")
                            for k in ("n_stones", "mass_kg", "cu", "cc", "d_min_m", "d_max_m",
                                      "stone_diameters_m")})
    return _build(ClusterSpec, kw, where, field_names)


def _sizes(cl: dict, where: str, base_dir: Path) -> np.ndarray | None:
    """Volume-equivalent diameters (m) from ``sizes_m`` or ``sizes_csv`` (a column d_eq_m)."""
    if "sizes_csv" in cl and "sizes_m" in cl:
        raise FlumeInputError(f"{where}: [cluster] sizes_m", "...", "not with sizes_csv (one of them)")
    if "sizes_m" in cl:
        key, raw = "sizes_m", cl["sizes_m"]
        if not isinstance(raw, list):
            raise FlumeInputError(f"{where}: [cluster] sizes_m", raw, "a list of diameters (m)")
    elif "sizes_csv" in cl:
        key = "sizes_csv"
        p = Path(cl["sizes_csv"])
        p = p if p.is_absolute() else base_dir / p
        if not p.is_file():
            raise FlumeInputError(f"{where}: [cluster] sizes_csv", cl["sizes_csv"],
                                  f"a CSV file (looked for {p})")
        try:
            df = pd.read_csv(p, encoding="utf-8")
        except pd.errors.EmptyDataError:
            raise FlumeInputError(f"{where}: [cluster] sizes_csv", cl["sizes_csv"],
                                  f"a CSV with a column d_eq_m ({p} is empty)") from None
        except (UnicodeDecodeError, pd.errors.ParserError) as exc:
            raise FlumeInputError(f"{where}: [cluster] sizes_csv", cl["sizes_csv"],
                                  f"a CSV with a column d_eq_m ({p} is not CSV text: "
                                  f"{str(exc).splitlines()[0]})") from None
        if "d_eq_m" not in df.columns:
            raise FlumeInputError(f"{where}: [cluster] sizes_csv", cl["sizes_csv"],
                                  "a CSV with a column d_eq_m (volume-equivalent diameter, m; "
                                  f"found {', '.join(df.columns)})")
        raw = df["d_eq_m"].tolist()
    else:
        return None
    if len(raw) < 3 or any(isinstance(d, bool) or not isinstance(d, (int, float))
                           or not math.isfinite(d) or not 0.001 <= d <= 2.0 for d in raw):
        raise FlumeInputError(f"{where}: [cluster] {key}", cl[key],
                              "at least 3 diameters, each a number in [0.001, 2] m")
    d = np.sort(np.asarray(raw, float))
    if d[0] == d[-1]:
        raise FlumeInputError(f"{where}: [cluster] {key}", cl[key],
                              "stones of more than one size (Cu > 1)")
    return d


def _model(name, where: str, base_dir: Path) -> FlumeModel:
    if not isinstance(name, str) or not name:
        raise FlumeInputError(f"{where}: [contact] model", name, "a model name or a .toml file")
    p = Path(name)
    if p.suffix and not p.is_absolute():
        name = str(base_dir / p)
    try:
        return load_model(name)
    except FlumeInputError as e:
        if e.parameter == "model":
            raise FlumeInputError(f"{where}: [contact] model", e.value, e.allowed) from None
        raise


def _contact(doc: dict, scenario, where: str, base_dir: Path) -> ContactModel:
    """The base contact (calibrated for the scenario's shape - the clumps' stone shape's file -,
    or Table 6), a file of ContactModel fields, then the section's own field values."""
    base = doc.pop("base", "calibrated")
    if base not in CONTACT_BASES:
        raise FlumeInputError(f"{where}: [contact] base", base, "one of 'calibrated', 'table6'")
    # calibrated: the shape's file, or the model's re-calibrated choice's (already applied)
    contact = scenario.contact_model if base == "calibrated" else ContactModel()
    changes = {}
    if "file" in doc:
        p = Path(doc.pop("file"))
        p = p if p.is_absolute() else base_dir / p
        if not p.is_file():
            raise FlumeInputError(f"{where}: [contact] file", str(p),
                                  "a TOML file of ContactModel fields")
        fdoc = read_toml(p, f"{where}: [contact] file")[2]
        allowed = [f.name for f in dataclasses.fields(ContactModel)]
        for k, v in fdoc.items():
            if k not in allowed:
                raise FlumeInputError(f"{p}: key", k, ", ".join(allowed))
            changes[k] = _number_like(v, ContactModel, k)
        changes.setdefault("source", f"contact file {p.name}")
    for k, v in doc.items():
        changes[k] = _number_like(v, ContactModel, k)
    if not changes:
        return contact
    if "source" not in changes:
        changes["source"] = f"{contact.source}; scenario file values for {', '.join(sorted(changes))}"
    where_of = {k: ("contact", k) for k in changes}
    try:
        return dataclasses.replace(contact, **changes)
    except FlumeInputError as e:
        sec, key = where_of.get(e.parameter, ("contact", e.parameter))
        raise FlumeInputError(f"{where}: [{sec}] {key}", e.value, e.allowed) from None
    except TypeError as e:
        raise FlumeInputError(f"{where}: [contact]", str(changes), str(e)) from None


# --- writing ---------------------------------------------------------------------------

def scenario_to_dict(sf: ScenarioFile | Scenario, pad: PadSettings | None = None,
                     model: FlumeModel | None = None) -> dict:
    """Every value of the case, explicit: the document :func:`canonical_toml` writes."""
    if isinstance(sf, Scenario):
        sf = ScenarioFile(sf, pad or PadSettings(), model or FlumeModel())
    s, f = sf.scenario, sf.scenario.flume
    doc: dict = {sec: {} for sec in SECTIONS}
    for (sec, key), fname in FLUME_KEYS.items():
        doc[sec][key] = getattr(f, fname)
    doc["wall"]["width_m"] = f.wall_width_m
    cl = doc["cluster"]
    if isinstance(s.cluster, str):
        cl["table1"] = s.cluster
    else:
        spec = s.cluster
        cl["name"] = spec.name
        if spec.stone_diameters_m is not None:
            cl["density_kg_m3"] = spec.density_kg_m3
            cl["mean_diameter_m"] = spec.mean_diameter_m
            cl["sizes_m"] = list(spec.stone_diameters_m)
        else:
            cl.update({k: getattr(spec, k) for k in SPEC_KEYS})
    if s.n_stones is not None:
        cl["reduced_to"] = s.n_stones
    cl["seed"] = s.seed
    doc["stones"] = {"shape": s.shape, "spheres_per_clump": s.clump_spheres}
    if s.shape == "clumps":       # the shape's parameters, explicit (as the contact's)
        doc["stones"]["stone_shape"] = shape_dict(s.stone_shape_spec)
    # every contact value explicit (a later recalibration must not change a repeated run);
    # None means "the flume surface's value" and is left out (TOML has no null)
    doc["contact"] = {"base": "table6", "model": _model_ref(sf.model),
                      **{k: v for k, v in dataclasses.asdict(s.contact_model).items() if v is not None}}
    doc["sensor"] = dataclasses.asdict(sf.pad)
    doc["control"] = dataclasses.asdict(s.control)
    return doc


def _model_ref(model: FlumeModel) -> str:
    if model.name == "baseline" and not model.changes_runs:
        return "baseline"
    if (MODEL_DIR / f"{model.name}.toml").exists():
        return model.name
    return str(Path(model.source).resolve())


def canonical_toml(sf: ScenarioFile | Scenario, pad: PadSettings | None = None,
                   model: FlumeModel | None = None) -> str:
    head = ("# liggghts-flume scenario, every value explicit (written with the run; "
            "`flume run` on this file repeats it)\n")
    return head + tomli_w.dumps(scenario_to_dict(sf, pad, model))


def default_file_text() -> str:
    """The commented scenario file of the paper's default case (``flume init``)."""
    f, c = Flume(), RunControl()
    g = lambda v: repr(v) if not isinstance(v, str) else f'"{v}"'  # noqa: E731
    ctl = "\n".join(f"{k} = {g(v)}" for k, v in dataclasses.asdict(c).items())
    return f'''\
# liggghts-flume scenario file: one case.  SI units: m, kg, s; angles in deg, rates in Hz.
# Every key is optional; a missing key keeps the paper's default (Meguid et al. 2017, the
# source of each default is given in liggghts_flume/geometry/flume.py, rocks/spec.py,
# contact.py, scenario.py).  This file, as written, is the paper's default case:
# C1 (53 stones, 8 kg), clumps, 45 deg, the wall at the toe.  Run it: flume run THIS_FILE

[flume]
slope_angle_deg = {f.slope_angle_deg!r}      # 10-75; paper: 30, 45, 60
slope_length_m = {f.slope_length_m!r}        # 0.5-5; paper: 1.82
width_m = {f.width_m!r}                # 0.1-2; paper: 0.6
sidewall_height_m = {f.sidewall_height_m!r}      # 0.05-1; paper: 0.3 (normal to the bed)
runout_length_m = {f.runout_length_m!r}        # 0.3-5; must hold the wall + 0.10 m behind it

[bed]
kind = "{f.bed}"          # "perforated" (the paper's ebonite sheet) or "smooth"
sheet_thickness_m = {f.sheet_thickness_m!r}   # paper: 1.5 mm
hole_diameter_m = {f.hole_diameter_m!r}      # paper: 5.0 cm openings ...
hole_pitch_m = {f.hole_pitch_m!r}         # ... staggered at 8.0 cm
hole_segments = {f.hole_segments!r}          # polygon sides per hole (6-12)

[release]
box_length_m = {f.box_length_m!r}        # along the slope, up to half the slope (assumption)
box_height_m = {f.box_height_m!r}         # normal to the bed, up to the sidewall height
# the door: {DOOR_NOTE}

[wall]
offset_m = {f.wall_offset_m!r}             # from the toe; paper: 0, 0.25, 0.40, 0.60
height_m = {f.wall_height_m!r}             # 0.05-1; paper: 0.3
thickness_m = {f.wall_thickness_m!r}         # a rigid plate; only its front face is sensed
width_m = {f.width_m!r}              # the wall spans the flume: must equal [flume] width_m

[pads]
cells = {f.pad_cells!r}                  # cells per side of each pad; paper: 16 x 16
base_pad_length_m = {f.base_pad_length_m!r}    # landing pads along the flow (assumption)

[cluster]
table1 = "C1"            # start from Table 1's C1 or C2.  Change any key below (and give a
                         # name of your own) for another cluster:
# name = "my-rocks"
# n_stones = 53          # count ...
# mass_kg = 8.0          # ... and total mass (exact) ...
# cu = 1.6               # ... with the mass-passing curve's Cu = D60/D10 ...
# cc = 1.0               # ... and Cc = D30^2/(D10 D60) (exact)
# density_kg_m3 = 2600.0
# d_min_m = 0.03         # every stone's volume-equivalent diameter in [d_min_m, d_max_m]
# d_max_m = 0.09
# sizes_csv = "stones.csv"   # or: the stones themselves, a column d_eq_m (m), one row each
# reduced_to = 6         # only the first n stones (quick looks, tests)
seed = 1                 # sizes, shapes, packing and orientations in the box

[stones]
shape = "clumps"         # "clumps" (multisphere) or "spheres" (one sphere per stone)
# spheres_per_clump = 12 # clump resolution (default: the stone shape's calibrated one)
stone_shape = "rounded-v1"  # the clumps' shapes: "rounded-v1" (the smooth stones, default) or
                         # "faceted-v1" (issue 26's heap-calibrated faceted stones), or a table
                         # of rocks/shapes.StoneShape fields

[contact]
base = "calibrated"      # "calibrated" (inputs/calibrated.toml, for the shape) or "table6"
model = "default"        # "default": the shape's best validated adopted model (the lowest
                         # held-out error of those with plausible values; the baseline if
                         # this section sets a contact of its own), "baseline", an adopted
                         # model ("extended-v3-clumps": inputs/models/), or a model .toml
# file = "contact.toml"  # a TOML of ContactModel fields applied on top of base
# friction = 0.38        # ... and any ContactModel field (liggghts_flume/contact.py) here

[sensor]                 # the tactile pads that read the wall (post-processing only)
# frame = "integrate"    # "integrate" (a window at a rate) or "scan" (instant samples)
# rate_hz = 100.0
# window_s = 0.01
# response_time_s = 0.0
# wall_capacity_pa = 345000.0
# base_capacity_pa = 138000.0

[control]
{ctl}
'''
