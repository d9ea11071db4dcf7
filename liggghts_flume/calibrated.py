"""The calibrated contact values as data: ``inputs/calibrated.toml`` <-> ContactModel.

This module reads and writes the calibration file and turns a shape's section into the
ContactModel a flume run uses by default; it runs nothing (the sweeps that write the file are
the ``calibration`` package).  It depends only on ``contact``, the file checker ``calfile``
and the package's data location (``paths``).

The file, per shape::

    [clumps.drop]  restitution (LIGGGHTS input COR), damping_ratio (its Eq. 19 ratio),
                   no_tension, simulated_cor (+ _sd, _n), the sweep and the date
    [clumps.heap]  friction, rolling_friction, simulated_repose_deg (+ _sd_deg, _n), ...
    [spheres.drop], [spheres.heap], [targets], [meta], [model]
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

import tomli_w

from .atomic import write_text
from .calfile import load as _load_checked
from .constants import MAX_SPHERES_PER_CLUMP, SHAPES
from .contact import NORMAL_LAWS, ROLLING_MODELS, ContactModel, damping_ratio_from_cor
from .errors import FlumeInputError, ReadError, check_choice, check_int
from .paths import data_path
from .rocks.shapes import StoneShape, stone_shape as _stone_shape

PACKAGE_DIR = Path(__file__).resolve().parent
CALIBRATED_PATH = data_path("calibrated.toml")
# The ``source`` of a calibrated ContactModel starts with this: it is part of every run key,
# so it names the file as the repository does (inputs/...), wherever the package is installed
SOURCE_PREFIX = "inputs/calibrated.toml"

def read_calibrated(path: Path | str | None = None) -> dict:
    """The calibrated-parameters file as a dict ({} if it does not exist)."""
    path = Path(path) if path is not None else CALIBRATED_PATH
    if not path.exists():
        return {}
    st = path.stat()
    return _read_cached(str(path), st.st_mtime_ns, st.st_size)


@lru_cache(maxsize=8)
def _read_cached(path: str, mtime_ns: int, size: int) -> dict:
    return _load_checked(path)          # checked as a whole: file, line and key of a problem


# What a calibration file is a calibration *of*: the contact law, the rolling-resistance model
# and the clump resolution its drop and heap tests ran with ([model]; absent = these defaults).
MODEL_DEFAULTS = {"normal_law": "hooke", "rolling_model": "epsd2", "spheres_per_clump": 12}
# [model] stone_shape (optional): the clumps' stone-shape preset the file calibrates; absent:
# rounded-v1 (every file written before issue 26)
MODEL_OPTIONAL = {"stone_shape": "rounded-v1"}


# The named stone shapes of the clumps and the calibration file of each (its contact, and for a
# calibrated shape its parameters: [clumps.heap] stone_shape).  rounded-v1's file is the original
# inputs/calibrated.toml, so the runs made before issue 26 keep their contact and keys.
STONE_SHAPE_FILES = {"faceted-v1": "calibrated-faceted-v1.toml", "rounded-v1": "calibrated.toml"}
# the clumps' default stays the rounded-v1 stones (results/campaign/ was made with them and is
# not re-run with the faceted-v1 ones yet); faceted-v1 is chosen by name
DEFAULT_STONE_SHAPE = "rounded-v1"


def stone_shape_preset(name: str) -> StoneShape:
    """The named stone shape: "rounded-v1" (fixed), or a calibrated shape as its calibration
    file records it ([clumps.heap] stone_shape, written by the heap calibration)."""
    check_choice("stone_shape", name, tuple(STONE_SHAPE_FILES))
    if name == "rounded-v1":
        return StoneShape.rounded_v1()
    path = data_path(STONE_SHAPE_FILES[name])
    rec = read_calibrated(path).get("clumps", {}).get("heap", {}).get("stone_shape")
    if rec is None:
        raise FlumeInputError("stone_shape", name,
                              f"a calibrated shape: {rel(path)} lacks [clumps.heap] stone_shape "
                              "(flume calibrate heap-shape writes it)")
    return _stone_shape(dict(rec))


def resolve_stone_shape(value) -> StoneShape:
    """A StoneShape from itself, a preset name (``STONE_SHAPE_FILES``) or a table of fields."""
    if isinstance(value, str):
        return stone_shape_preset(value)
    if isinstance(value, dict) and value.get("style") == "rounded-v1" and "vertices" not in value:
        # a smooth stone has no vertex count, and TOML no None: the field is absent in a file
        # (scenario_file.canonical_toml), not the faceted stones' default
        value = {**value, "vertices": None}
    return _stone_shape(value)


def stone_shape_file(value) -> Path | None:
    """The calibration file of the clumps of stone shape ``value`` (None: inputs/calibrated.toml).
    A shape that is no preset has none: FlumeInputError (give the run its contact)."""
    st = resolve_stone_shape(value)
    for name, f in STONE_SHAPE_FILES.items():
        try:
            if stone_shape_preset(name) == st:
                return None if f == "calibrated.toml" else data_path(f)
        except FlumeInputError:      # a preset not calibrated yet
            continue
    raise FlumeInputError("stone_shape", st.name,
                          f"a preset ({', '.join(STONE_SHAPE_FILES)}) for the default contact; "
                          "a shape of its own needs its contact given")


def calibration_model(path: Path | str | None = None) -> dict:
    """The file's ``[model]`` table with the defaults filled in, each value checked."""
    data = read_calibrated(path)
    sec = data.get("model", {})
    unknown = sorted(set(sec) - set(MODEL_DEFAULTS) - set(MODEL_OPTIONAL))
    if unknown:
        raise ReadError(f"{path or CALIBRATED_PATH}: [model] has unknown keys "
                        f"{', '.join(unknown)} (allowed: {', '.join([*MODEL_DEFAULTS, *MODEL_OPTIONAL])})")
    out = {**MODEL_DEFAULTS, **sec}
    if "stone_shape" in out:
        check_choice("stone_shape", out["stone_shape"], tuple(STONE_SHAPE_FILES))
    check_choice("normal_law", out["normal_law"], NORMAL_LAWS)
    check_choice("rolling_model", out["rolling_model"], ROLLING_MODELS)
    check_int("spheres_per_clump", out["spheres_per_clump"], 1, MAX_SPHERES_PER_CLUMP)
    return out


def start_calibration_file(path: Path | str, model: dict) -> Path:
    """Make ``path`` a calibration of ``model`` (``MODEL_DEFAULTS``' keys): write its
    ``[model]`` table if the file is new or has none; a file calibrated for another model
    is an error (a calibration belongs to one law, rolling model and resolution)."""
    unknown = sorted(set(model) - set(MODEL_DEFAULTS) - set(MODEL_OPTIONAL))
    if unknown:
        raise FlumeInputError("model", ",".join(unknown),
                              f"keys among {', '.join([*MODEL_DEFAULTS, *MODEL_OPTIONAL])}")
    want = {**MODEL_DEFAULTS, **model}
    data = dict(read_calibrated(path))
    if "model" in data:
        have = calibration_model(path)
        if have != want:
            diff = {k: (have[k], want[k]) for k in want if have[k] != want[k]}
            raise FlumeInputError("calibration", str(path),
                                  f"a file of this model (it holds {diff}: (file, asked))")
        return Path(path)
    if any(k in data for k in SHAPES) and want != MODEL_DEFAULTS:
        raise FlumeInputError("calibration", str(path),
                              "a new file (this one holds a calibration of the default model)")
    data["model"] = want
    return write_calibrated(data, path)


def model_changes(path) -> dict:
    m = calibration_model(path)
    return {"normal_law": m["normal_law"], "rolling_model": m["rolling_model"]}


def calibrated_contact(shape: str = "clumps", path: Path | str | None = None, *,
                       parts: tuple[str, ...] = ("drop", "heap")) -> ContactModel:
    """Table 6's ContactModel with the calibrated values of ``shape`` from the file.

    ``parts`` selects which calibrations apply (the heap test takes only the drop's damping).
    The ``source`` names the values, not the date, so a run's hash changes only when a
    calibrated value does.  Raises ReadError for a malformed file, FlumeInputError for a
    value outside the ContactModel's range.
    """
    check_choice("shape", shape, SHAPES)
    for p in parts:
        check_choice("parts", p, ("drop", "heap"))
    sec = read_calibrated(path).get(shape, {})
    changes, notes = {}, []
    if "drop" in parts and "drop" in sec:
        d = sec["drop"]
        e = float(d["restitution"])
        changes.update(restitution=e, wall_restitution=None,
                       damping_ratio=damping_ratio_from_cor(e), no_tension=bool(d["no_tension"]))
        notes.append(f"drop-test restitution {e:.6g} (limitForce "
                     f"{'on' if d['no_tension'] else 'off'})")
    if "heap" in parts and "heap" in sec:
        h = sec["heap"]
        changes.update(friction=float(h["friction"]), wall_friction=None,
                       rolling_friction=float(h["rolling_friction"]))
        notes.append(f"heap-test friction {float(h['friction']):.6g}"
                     + (f", rolling friction {float(h['rolling_friction']):.6g}"
                        if float(h["rolling_friction"]) > 0 else ""))
    kept = "" if len(notes) == 2 else "; other values Table 6"
    model = model_changes(path)
    if model != {k: MODEL_DEFAULTS[k] for k in model}:
        notes.insert(0, f"{model['normal_law']} law, {model['rolling_model']} rolling model")
    if not notes:
        return ContactModel()
    return ContactModel(**changes, **model,
                        source=f"{_source_prefix(path)} [{shape}]: " + ", ".join(notes) + kept)


def write_calibrated(data: dict, path: Path | str | None = None) -> Path:
    """Write the file (TOML, with a header saying what it is and how it is made)."""

    path = Path(path) if path is not None else CALIBRATED_PATH
    header = (
        "# Calibrated contact parameters of liggghts-flume, per stone shape.\n"
        "# Written by `flume calibrate drop` (drop tests, Table 4) and `flume calibrate heap`\n"
        "# (heap tests, Table 5) of Meguid et al. (2017); do not edit by hand: re-run them.\n"
        "# Flume runs use these values by default (scenario.default_contact(shape)); a Scenario\n"
        "# given contact=... uses its own.  restitution = the coefficientRestitution given to\n"
        "# LIGGGHTS (hooke); damping_ratio = its Eq. 19 equivalent; simulated_* = what a run at\n"
        "# the calibrated input gave (mean, SD over the ensemble, n).\n\n")
    return write_text(path, header + tomli_w.dumps(_plain(data)))


def _plain(obj):
    """numpy scalars and tuples -> TOML-writable Python values; NaN -> dropped."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()
                if not (isinstance(v, float) and math.isnan(v)) and v is not None}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if hasattr(obj, "item"):
        return obj.item()
    return obj




def rel(p) -> str:
    """A path as the calibration file records it: a package data file as ``inputs/...``
    (as the repository names it), else relative to the working directory, else absolute."""
    p = Path(p).resolve()
    for base in (PACKAGE_DIR, Path.cwd()):
        try:
            return str(p.relative_to(base))
        except ValueError:
            continue
    return str(p)


def _source_prefix(path) -> str:
    return SOURCE_PREFIX if path is None else rel(path)
