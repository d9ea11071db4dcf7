"""The calibrated-parameters file (inputs/calibrated.toml) read and checked as a whole.

Every problem names the file, the line and the key: an unknown section (``[clump.drop]``
would otherwise be ignored and leave Table 6's values in use), an unknown key, a value of
the wrong type (``no_tension = "no"`` is not false) or out of range.  calibrated.py writes
the file; the keys it writes are listed here, so a new key must be added to ``KEYS``.
"""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

from .constants import SHAPES
from .errors import FlumeInputError, ReadError

PARTS = ("drop", "heap")
FREE_SECTIONS = ("targets", "meta")      # figures of record, not read by any run
# [model]: what the file calibrates (law, rolling model, clump resolution); its keys and
# values are checked by calibration.calibration_model, which every reader of the file calls
FREE_SECTIONS += ("model",)

NUM, INT, BOOL, STR, LIST, TABLE = ("a number", "an integer", "true or false", "a string",
                                   "a list", "a table")
# (type, range) of every key the calibration/ package writes; a range only where a run reads the value
_COMMON = {"liggghts_version": (STR,), "date": (STR,), "note": (STR,), "run_dir": (STR,),
           "timestep_s": (NUM,), "within_tolerance": (BOOL,)}
KEYS = {
    "drop": {**_COMMON,
             "restitution": (NUM, (0.0, 1.0, True, False)),
             "damping_ratio": (NUM, (0.0, 1.0, False, True)),
             "no_tension": (BOOL,),
             "friction": (NUM, (0.0, 10.0, True, False)),
             "rolling_friction": (NUM, (0.0, 1.0, False, False)),
             **{k: (NUM,) for k in (
                 "simulated_cor", "simulated_cor_sd", "simulated_cor_velocity",
                 "simulated_cor_velocity_sd", "tolerance", "damping_ratio_tension_mode",
                 "eq19_damping_ratio", "paper_damping_ratio",
                 "simulated_cor_at_paper_damping_ratio", "drop_height_m")},
             **{k: (INT,) for k in ("simulated_cor_n", "n_orientations", "check_runs")},
             **{k: (STR,) for k in ("contact_from", "ensemble", "cor_definition")},
             "sweep_damping_ratios": (LIST,),
             "stone_shape": (TABLE,)},
    "heap": {**_COMMON,
             "friction": (NUM, (0.0, 10.0, True, False)),
             "rolling_friction": (NUM, (0.0, 1.0, False, False)),
             "restitution": (NUM, (0.0, 1.0, True, False)),
             "timestep_safety": (NUM, (5.0, 1000.0, False, False)),
             "bracketed": (BOOL,), "all_at_rest": (BOOL,),
             **{k: (NUM,) for k in (
                 "simulated_repose_deg", "simulated_repose_sd_deg", "simulated_repose_sem_deg",
                 "tolerance_deg", "simulated_flank_deg", "paper_friction", "max_creep_m",
                 "simulated_cor_at_this_friction", "simulated_cor_at_this_friction_sd",
                 "shape_shortfall_deg")},
             # the clumps' stone shape the heap calibrated (rocks/shapes.StoneShape fields;
             # calibrated.stone_shape_preset reads it, and checks it there)
             "stone_shape": (TABLE,),
             **{k: (INT,) for k in ("simulated_repose_n", "n_stones", "failed_heaps",
                                    "failed_sweep_heaps")},
             **{k: (STR,) for k in ("calibrated", "method")},
             **{k: (LIST,) for k in ("heaps_deg", "seeds", "sweep", "sweep_columns",
                                     "run_dirs", "checks", "checks_columns")}},
}
REQUIRED = {"drop": ("restitution", "damping_ratio", "no_tension"),
            "heap": ("friction", "rolling_friction")}


def _lines(text: str) -> tuple[dict, dict]:
    """Line numbers of each table header and of each ``key =`` inside a table."""
    headers, keys, table = {}, {}, ""
    for n, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        m = re.match(r"^\[\s*([^\[\]]+?)\s*\]", line)
        if m:
            table = ".".join(p.strip().strip('"') for p in m.group(1).split("."))
            headers.setdefault(table, n)
            continue
        m = re.match(r"^([A-Za-z0-9_\-\"']+)\s*=", line)
        if m:
            keys.setdefault((table, m.group(1).strip("\"'")), n)
    return headers, keys


def _type_ok(kind: str, v) -> bool:
    if kind == BOOL:
        return isinstance(v, bool)
    if kind == INT:
        return isinstance(v, int) and not isinstance(v, bool)
    if kind == NUM:
        return isinstance(v, (int, float)) and not isinstance(v, bool)
    return isinstance(v, {STR: str, LIST: list, TABLE: dict}[kind])


def _in_range(v: float, lo: float, hi: float, lo_open: bool, hi_open: bool) -> bool:
    return (math.isfinite(v) and (v > lo if lo_open else v >= lo)
            and (v < hi if hi_open else v <= hi))


def _span(lo, hi, lo_open, hi_open) -> str:
    return f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def validate(data: dict, text: str, path) -> dict:
    """``data`` (parsed from ``text``) if it is a valid calibration file, else ReadError
    naming ``path``, the line and the key."""
    headers, keys = _lines(text)

    def fail(line, what):
        where = f"line {line}: " if line else ""
        raise ReadError(f"{path}: {where}{what}")

    allowed = ", ".join([f"[{s}.{p}]" for s in SHAPES for p in PARTS]
                        + [f"[{s}]" for s in FREE_SECTIONS])
    for top, sec in data.items():
        if top in FREE_SECTIONS:
            if not isinstance(sec, dict):
                fail(keys.get(("", top)), f"{top} must be a table [{top}]")
            continue
        if top not in SHAPES or not isinstance(sec, dict):
            first = min((n for t, n in headers.items() if t.split(".")[0] == top),
                        default=keys.get(("", top)))
            shown = next((t for t in headers if t.split(".")[0] == top), top)
            fail(first, f"unknown section [{shown}]; allowed: {allowed}")
        for part, values in sec.items():
            table = f"{top}.{part}"
            if part not in PARTS or not isinstance(values, dict):
                fail(headers.get(table, keys.get((top, part))),
                     f"unknown section [{table}]; allowed: {allowed}")
            missing = [k for k in REQUIRED[part] if k not in values]
            if missing:
                fail(headers.get(table), f"[{table}] lacks {', '.join(missing)}")
            for key, v in values.items():
                line = keys.get((table, key))
                spec = KEYS[part].get(key)
                if spec is None:
                    fail(line, f"unknown key {key!r} in [{table}]; known keys: "
                         + ", ".join(sorted(KEYS[part])))
                if not _type_ok(spec[0], v):
                    fail(line, f"[{table}] {key} = {v!r} is not allowed: {spec[0]}")
                if len(spec) > 1 and not _in_range(float(v), *spec[1]):
                    fail(line, f"[{table}] {key} = {v!r} is not allowed: a number in "
                         f"{_span(*spec[1])}")
    return data


def load(path) -> dict:
    """Read, parse and validate the file at ``path`` (ReadError naming it)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ReadError(f"{path}: not a text (UTF-8) file") from None
    except OSError as err:
        raise ReadError(f"{path}: cannot be read ({err.strerror})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ReadError(f"{path}: not valid TOML ({err})") from None
    return validate(data, text, path)


def require(data: dict, shape: str, path, parts=PARTS) -> None:
    """A flume run's default contact needs the shape's drop and heap calibration: their
    absence is an error (Table 6 is a choice: ``--contact table6`` / ``ContactModel()``)."""
    missing = [p for p in parts if p not in data.get(shape, {})]
    if missing:
        raise FlumeInputError(
            "contact", "calibrated",
            f"{path}: no calibration of {shape} "
            f"({', '.join(f'[{shape}.{p}]' for p in missing)} absent); run flume calibrate drop "
            "and flume calibrate heap, or choose Table 6 (--contact table6, or "
            "contact=ContactModel() in Python)")
