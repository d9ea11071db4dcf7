"""Named, versioned models: the calibrated baseline and the extensions a criticism adopted.

A model is what a run is given on top of a Scenario's calibrated contact: at most one
re-calibrated choice (another contact law, clump resolution, rolling model or stone shape, with
the calibration file made for it: ``recalibration_files``), changes to the contact (run causes,
e.g. the run-out floor's friction) and the pad model that reads the run (the sensor causes).
``recalibrated_scenarios.apply_model`` applies one to a Scenario.  ``baseline`` is the
calibrated contact with the assumed pad (integrating 10 ms frames at 100 Hz, no lag, the rated
capacities).  Extensions live in
``inputs/models/<name>.toml``, written by ``flume adopt`` from a criticism's report (never by
hand), with their provenance: which report chose each value, on which data, with what interval.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from postproc.pad_response import (BASE_CAPACITY_PA, BASE_FRAME, BASE_RATE_HZ, BASE_RESPONSE_S,
                                   BASE_WINDOW_S, WALL_CAPACITY_PA)

from .constants import MAX_FORCE_RATE_HZ, MAX_RUN_S
from .contact import SURFACES, ContactModel
from .paths import data_path
from .errors import (FlumeInputError, ReadError, check_choice, check_name, check_positive,
                     check_range)
from .recalibration_files import RECALIBRATED_CAUSES, Recalibration, recalibration

MODEL_DIR = data_path("models")
MIN_RATE_HZ = 1.0 / MAX_RUN_S     # at least one frame in the longest run allowed
# the contact fields a model file may set: the flume surface's and each surface's own
CONTACT_KEYS = ("wall_friction", "wall_restitution", "rolling_friction", "stiffness_mapping",
                *(f"{srf}_{p}" for srf in SURFACES
                  for p in ("friction", "restitution", "modulus_ratio")))
STRING_CONTACT_KEYS = ("stiffness_mapping",)      # a choice, not a number


@dataclass(frozen=True)
class PadSettings:
    """How the tactile pads read a run (postproc.sensor / postproc.pad_response)."""

    frame: str = BASE_FRAME
    rate_hz: float = BASE_RATE_HZ
    window_s: float = BASE_WINDOW_S
    response_time_s: float = BASE_RESPONSE_S
    wall_capacity_pa: float = WALL_CAPACITY_PA
    base_capacity_pa: float = BASE_CAPACITY_PA

    def __post_init__(self):
        # the widest any run allows (RunControl: force series to 1 MHz, runs to 60 s);
        # check_run narrows them to one run's
        check_choice("frame", self.frame, ("integrate", "scan"))
        check_range("rate_hz", self.rate_hz, MIN_RATE_HZ, MAX_FORCE_RATE_HZ, unit="Hz")
        check_range("window_s", self.window_s, 0.0, MAX_RUN_S, lo_open=True, unit="s")
        check_range("response_time_s", self.response_time_s, 0.0, 10.0, unit="s")
        check_positive("wall_capacity_pa", self.wall_capacity_pa, "Pa")
        check_positive("base_capacity_pa", self.base_capacity_pa, "Pa")

    def replace(self, **changes) -> "PadSettings":
        """These pads with ``changes`` (validated again)."""
        return dataclasses.replace(self, **changes)

    def check_run(self, control) -> None:
        """FlumeInputError unless these pads can read a run of ``control`` (a RunControl):
        a frame integrates at least one bin of the force series and less than the run (a
        longer window averages the impact with the silence after it: 100 s read 0.6 N for
        the lab's 244 N), and there is at most one frame a force bin (a faster rate resolves nothing more and its frames fill memory: 1e9 Hz
        asked for 9.7 GiB).  A frame period may exceed a short run (the adopted extended-v2
        scans at 1.438 Hz, the criticism searches 1-3 Hz): the expected peak over the frame
        phase then counts the phases whose frame misses the run, as the lab's pad would; the
        floor is one frame in the longest run (MIN_RATE_HZ).  The criticism's grids read
        PadModels, not these, so their searched ranges (1-2000 Hz, 1 ms-2 s) stay valid."""
        bin_s, run_s = 1.0 / control.force_rate_hz, control.max_time_s
        if self.frame == "integrate" and not bin_s <= self.window_s <= run_s:
            raise FlumeInputError("window_s", self.window_s,
                                  f"a number in [{bin_s:g}, {run_s:g}] s: at least one bin of "
                                  f"the force series (1/force_rate_hz) and shorter than the run "
                                  f"(max_time_s)")
        if not self.rate_hz <= control.force_rate_hz:
            raise FlumeInputError("rate_hz", self.rate_hz,
                                  f"a number in [{MIN_RATE_HZ:g}, {control.force_rate_hz:g}] Hz: "
                                  "at most one frame a force-series bin (force_rate_hz)")

    def sensor(self, location: str):
        """The TactileSensor of the wall pad (``wall``) or of a landing pad (``base``)."""
        from postproc.sensor import TactileSensor

        cap = self.wall_capacity_pa if location == "wall" else self.base_capacity_pa
        return TactileSensor(capacity_pa=cap, sampling_rate_hz=self.rate_hz,
                             window_s=self.window_s, frame=self.frame,
                             response_time_s=self.response_time_s)

    def describe(self) -> str:
        f = (f"integrating {self.window_s * 1e3:.3g} ms frames at {self.rate_hz:g} Hz"
             if self.frame == "integrate" else f"instantaneous scans at {self.rate_hz:g} Hz")
        lag = (f", dielectric lag {self.response_time_s * 1e3:.3g} ms"
               if self.response_time_s > 0 else ", no lag")
        return (f"{f}{lag}, cells capped at {self.wall_capacity_pa / 1e3:.4g} kPa (wall) / "
                f"{self.base_capacity_pa / 1e3:.4g} kPa (landing)")


@dataclass(frozen=True)
class FlumeModel:
    name: str = "baseline"
    version: int = 0
    contact: dict = field(default_factory=dict)      # ContactModel field -> value
    pad: PadSettings = PadSettings()
    shape: str | None = None                         # the shape the criticism preferred
    provenance: dict = field(default_factory=dict)
    source: str = "built-in baseline"
    # the shape whose own selection this model is (None: the main selection, every shape)
    selected_for: str | None = None
    # re-calibrated choices, cause -> value (recalibration_files.RECALIBRATIONS); at most one
    # for each shape, since each brings its own calibration file
    recalibrated: dict = field(default_factory=dict)

    def __post_init__(self):
        check_recalibrated("recalibrated", self.recalibrated)

    @property
    def changes_runs(self) -> bool:
        """The model's runs differ from the baseline's (a contact change or a re-calibrated
        choice), so a campaign under it needs runs of its own; a pad-only model re-reads."""
        return bool(self.contact or self.recalibrated)

    def recalibration_for(self, shape: str) -> Recalibration | None:
        """The re-calibrated choice this model makes for ``shape`` (None: its calibration)."""
        for cause, value in self.recalibrated.items():
            rec = recalibration(cause, value)
            if shape in rec.shapes:
                return rec
        return None

    def label(self) -> str:
        return self.name if not self.version else f"{self.name} (v{self.version})"


def check_recalibrated(where: str, choices: dict) -> None:
    """Each choice a known re-calibrated variant, at most one for each shape: two would need a
    calibration made for the pair, which no file holds."""
    for cause, value in choices.items():
        if cause not in RECALIBRATED_CAUSES:
            raise FlumeInputError(f"{where} key", cause, ", ".join(RECALIBRATED_CAUSES))
        recalibration(cause, value)
    for shape in ("spheres", "clumps"):
        names = [recalibration(c, v).name for c, v in choices.items()
                 if shape in recalibration(c, v).shapes]
        if len(names) > 1:
            raise FlumeInputError(where, ", ".join(names),
                                  f"at most one re-calibrated choice for the {shape} (each has "
                                  "its own calibration file; a pair needs one calibrated for "
                                  "both)")


def load_model(name_or_path: str | Path | None = "baseline") -> FlumeModel:
    """``baseline``, a name in inputs/models, or a TOML file's path; validated as a whole."""
    if name_or_path in (None, "baseline"):
        return FlumeModel()
    path = Path(name_or_path)
    if not path.suffix:              # a name, not a file: it may not leave inputs/models
        known = ", ".join(["baseline"] + sorted(p.stem for p in MODEL_DIR.glob("*.toml")))
        try:
            check_name("model", str(name_or_path))
        except FlumeInputError:
            raise FlumeInputError("model", str(name_or_path),
                                  f"one of {known}, or a .toml file") from None
        path = MODEL_DIR / f"{name_or_path}.toml"
    if not path.exists():
        known = ", ".join(["baseline"] + sorted(p.stem for p in MODEL_DIR.glob("*.toml")))
        raise FlumeInputError("model", str(name_or_path), f"one of {known}, or a .toml file")
    try:
        doc = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ReadError(f"{path}: not a model file ({exc})") from None
    allowed = {"model", "contact", "pad", "provenance", "recalibrated"}
    for key in doc:
        if key not in allowed:
            raise FlumeInputError(f"{path}: section", key, ", ".join(sorted(allowed)))
    meta = doc.get("model", {})
    for key in meta:
        if key not in ("name", "version", "shape", "selected_for", "description"):
            raise FlumeInputError(f"{path}: [model] key", key,
                                  "name, version, shape, selected_for, description")
    contact = dict(doc.get("contact", {}))
    for key, v in contact.items():
        if key not in CONTACT_KEYS:
            raise FlumeInputError(f"{path}: [contact] key", key, ", ".join(CONTACT_KEYS))
        if key in STRING_CONTACT_KEYS:
            if not isinstance(v, str):
                raise FlumeInputError(f"{path}: [contact] {key}", v, "a name")
        elif isinstance(v, bool) or not isinstance(v, (int, float)):
            raise FlumeInputError(f"{path}: [contact] {key}", v, "a number")
    pad_doc = dict(doc.get("pad", {}))
    pad_keys = [f.name for f in dataclasses.fields(PadSettings)]
    for key in pad_doc:
        if key not in pad_keys:
            raise FlumeInputError(f"{path}: [pad] key", key, ", ".join(pad_keys))
    try:
        pad = PadSettings(**pad_doc)
    except FlumeInputError as err:
        raise FlumeInputError(f"{path}: [pad] {err.parameter}", err.value, err.allowed) from None
    try:
        ContactModel(**contact)                # the ranges ContactModel allows
    except FlumeInputError as err:
        raise FlumeInputError(f"{path}: [contact] {err.parameter}", err.value,
                              err.allowed) from None
    recalibrated = dict(doc.get("recalibrated", {}))
    try:
        check_recalibrated(f"{path}: [recalibrated]", recalibrated)
    except FlumeInputError as err:
        if err.parameter.startswith(str(path)):
            raise
        raise FlumeInputError(f"{path}: [recalibrated] {err.parameter}", err.value,
                              err.allowed) from None
    shape = meta.get("shape")
    if shape is not None:
        check_choice(f"{path}: [model] shape", shape, ("spheres", "clumps"))
    selected_for = meta.get("selected_for")
    if selected_for is not None:
        check_choice(f"{path}: [model] selected_for", selected_for, ("spheres", "clumps"))
    try:                                  # the repository's own models by their relative path
        source = str(path.resolve().relative_to(MODEL_DIR.parent.parent))
    except ValueError:
        source = str(path)
    return FlumeModel(name=str(meta.get("name", path.stem)), version=int(meta.get("version", 1)),
                      contact=contact, pad=pad, shape=shape, recalibrated=recalibrated,
                      selected_for=selected_for,
                      provenance=dict(doc.get("provenance", {})), source=source)


# --- adopting a criticism's selection -------------------------------------------------

def model_from_selection(selected: list[dict], entry_of) -> tuple[dict, dict, str | None, dict]:
    """(contact changes, pad fields, shape, re-calibrated choices) of a report's ``selected``
    causes.  ``entry_of(cause, value)`` -> (section, {key: value}) says how a model file
    holds a cause (``diagnosis.causes.model_entry``, the cause catalogue: the run-out friction
    sets the floor's and the landing pads', a re-calibrated choice is held by its name and
    runs at the calibration file made for it, ``recalibration_files``); it raises
    FlumeInputError for a cause a model cannot hold."""
    parts = {"contact": {}, "pad": {}, "model": {}, "recalibrated": {}}
    for s in selected:
        section, entry = entry_of(s["cause"], s["estimate"])
        parts[section].update(entry)
    contact, pad, recalibrated = parts["contact"], parts["pad"], parts["recalibrated"]
    for key in contact:
        if key not in CONTACT_KEYS:
            raise FlumeInputError("selected causes: [contact] key", key, ", ".join(CONTACT_KEYS))
    PadSettings(**pad)                        # the fields and their ranges a pad allows
    check_recalibrated("selected causes", recalibrated)
    return contact, pad, parts["model"].get("shape"), recalibrated


def next_model_name(prefix: str = "extended-v", directory: Path | None = None) -> str:
    """The first ``extended-vN`` with no file in ``directory`` (default inputs/models)."""
    directory = MODEL_DIR if directory is None else Path(directory)
    n = 1
    while (directory / f"{prefix}{n}.toml").exists():
        n += 1
    return f"{prefix}{n}"


def model_toml(name: str, version: int, report: dict, report_path: str, entry_of) -> str:
    """The model file's text: every value from the report's selection (held as
    ``entry_of``, ``model_from_selection``, says), with its provenance (each estimate's
    plausibility as the report judged it)."""
    contact, pad, shape, recalibrated = model_from_selection(report["selected"], entry_of)
    lines = [f"# {name}: written by `flume adopt` from {report_path}; do not edit by hand.",
             "[model]", f'name = "{name}"', f"version = {version}"]
    if shape:
        lines.append(f'shape = "{shape}"')
    own = report.get("selected_for")
    if own:
        lines.append(f'selected_for = "{own}"')
    lines.append('description = "the calibrated contact with the causes the model criticism '
                 'selected (forward selection, held out by cluster' + (f", the {own}' own "
                 "selection" if own else "") + (", physical causes only"
                                               if report.get("physical_only") else "") + ')"')
    if recalibrated:
        lines += ["", "[recalibrated]"] + [f"{k} = {_val(v)}" for k, v in recalibrated.items()]
    lines += ["", "[contact]"] + [f"{k} = {_val(v)}" for k, v in contact.items()]
    lines += ["", "[pad]"] + [f'{k} = "{v}"' if isinstance(v, str) else f"{k} = {_num(v)}"
                              for k, v in pad.items()]
    lines += ["", "[provenance]", f'report = "{report_path}"',
              f'data = "{report.get("measured", "")}"',
              f'held_out = "{report.get("held_out", "")}"']
    if report.get("physical_only"):
        lines.append('selection = "physical causes only"')
    path = report.get("selection_path", [])
    if path:
        lines.append(f"baseline_heldout_log_rmse = {_num(path[0]['heldout_log_rmse'])}")
        lines.append(f"selected_heldout_log_rmse = {_num(path[-1]['heldout_log_rmse'])}")
        by = path[-1].get("heldout_by_scheme") or {}
        if by:
            lines.append("selected_heldout_by_scheme = { "
                         + ", ".join(f"{k} = {_num(v)}" for k, v in by.items()) + " }")
    for s in report["selected"]:
        ci = s.get("ci") or []
        lines.append(f'{s["cause"]} = {{ estimate = {_val(s["estimate"])}, '
                     + (f"ci = [{_num(ci[0])}, {_num(ci[1])}], " if ci else "")
                     + f'search = "{s.get("search", "")}", '
                     + f'plausibility = "{s.get("plausibility", "not judged")}" }}')
    return "\n".join(lines) + "\n"


def _num(v) -> str:
    v = float(v)
    return repr(float(f"{v:.6g}")) if math.isfinite(v) else "nan"


def _val(v) -> str:
    if isinstance(v, int) and not isinstance(v, bool):
        return str(v)                  # a count (spheres a clump) stays an integer
    return f'"{v}"' if isinstance(v, str) else _num(v)


# --- the validated error of a model, and the default model ------------------------------

DEFAULT_MODEL = "default"          # the reference meaning "the best validated model for the shape"
REPO_ROOT = MODEL_DIR.parent.parent.parent
CRITICISM_REPORT = REPO_ROOT / "results" / "diagnosis" / "report.json"
# the criticism's verdicts an adopted estimate may carry and still be a default
# (diagnosis.causes: a physical value inside its cited range, or a categorical choice)
DEFAULT_PLAUSIBILITY = ("plausible", "a choice")


def model_estimates(model: FlumeModel) -> dict:
    """cause -> its provenance entry (estimate, ci, search, plausibility) of an adopted model."""
    return {k: v for k, v in model.provenance.items() if isinstance(v, dict) and "estimate" in v}


def _report(path: Path | str | None) -> dict | None:
    import json

    if not path:
        return None
    p = Path(path)
    p = p if p.is_absolute() else REPO_ROOT / p
    if not p.exists():
        return None
    try:
        return json.loads(p.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ReadError(f"{p}: not a criticism report ({exc})") from None


def _rel(path: Path | str) -> str:
    p = Path(path)
    try:
        return str(p.resolve().relative_to(REPO_ROOT))
    except ValueError:
        return str(p)


def model_heldout(model: FlumeModel, shape: str,
                  report_path: Path | str | None = None) -> dict | None:
    """The held-out error of ``model`` for ``shape`` as the criticism that adopted it measured
    it (parameters fitted on one fold's cells of Tables 2-3, judged on the other's), or None
    where no validation scored this model on this shape.

    Returns {heldout_log_rmse, heldout_log_rmse_by_scheme, baseline_heldout_log_rmse, causes,
    estimate, selection, what, source}.  The one source of a model's error band: the run
    report, the design chart and a campaign's metrics all read it.  A shape's own (or a
    physical-only) selection carries its figures in the model file; the main selection's
    per-shape figures are in its report, valid for a model whose estimates are the report's
    (an older model adopted from an earlier report at the same path has none); the baseline's
    are the report's ``per_shape`` baseline, else those recorded in the model files of the
    shape's own selections."""
    check_choice("shape", shape, ("spheres", "clumps"))
    if model.selected_for not in (None, shape):
        return None
    prov, est = model.provenance, model_estimates(model)
    if model.name == "baseline" and not model.changes_runs and model.pad == PadSettings():
        return _baseline_heldout(shape, report_path)
    if model.selected_for or prov.get("selection"):
        if prov.get("selected_heldout_log_rmse") is None:
            return None
        if model.selected_for is None and model.shape not in (None, shape):
            return None
        return {"heldout_log_rmse": float(prov["selected_heldout_log_rmse"]),
                "heldout_log_rmse_by_scheme": prov.get("selected_heldout_by_scheme"),
                "baseline_heldout_log_rmse": prov.get("baseline_heldout_log_rmse"),
                "causes": list(est), "estimate": {c: e["estimate"] for c, e in est.items()},
                "selection": prov.get("selection", "the criticism's selection"),
                "what": f"{model.label()}, {prov.get('held_out', 'held out')}",
                "source": model.source}
    report = _report(report_path or prov.get("report"))
    block = (report or {}).get("per_shape", {}).get(shape)
    if not block or {c: e["estimate"] for c, e in est.items()} != block.get("estimate"):
        return None
    return {**{k: v for k, v in block.items() if k != "baseline"},
            "heldout_log_rmse": float(block["heldout_log_rmse"]),
            "heldout_log_rmse_by_scheme": None,
            "baseline_heldout_log_rmse": block.get("baseline", {}).get("heldout_log_rmse"),
            "causes": list(block.get("causes", [])), "estimate": dict(block["estimate"]),
            "selection": "the criticism's selection",
            "what": f"{model.label()}, {report.get('held_out', 'held out')}",
            "source": _rel(report_path or REPO_ROOT / prov["report"])}


def _baseline_heldout(shape: str, report_path: Path | str | None) -> dict | None:
    path = report_path or CRITICISM_REPORT
    block = ((_report(path) or {}).get("per_shape", {}).get(shape) or {}).get("baseline")
    if block and block.get("heldout_log_rmse") is not None:
        v, source = float(block["heldout_log_rmse"]), _rel(path)
    else:
        own = [m for m in adopted_models() if m.selected_for == shape
               and m.provenance.get("baseline_heldout_log_rmse") is not None]
        if not own:
            return None
        newest = max(own, key=lambda m: m.version)
        v, source = float(newest.provenance["baseline_heldout_log_rmse"]), newest.source
    return {"heldout_log_rmse": v, "heldout_log_rmse_by_scheme": None,
            "baseline_heldout_log_rmse": v, "causes": [], "estimate": {},
            "selection": "none (the calibrated contact, the assumed pads)",
            "what": "baseline (calibrated contact, integrating 10 ms at 100 Hz)",
            "source": source}


def error_band(model: FlumeModel, shape: str, report_path: Path | str | None = None) -> dict | None:
    """``model_heldout`` as a multiplicative band: a prediction F is within F ×/÷ factor of
    the lab one log-RMSE around (factor = exp(held-out log-RMSE)), or None."""
    h = model_heldout(model, shape, report_path)
    if h is None:
        return None
    return {**h, "model": model.label(), "shape": shape,
            "factor": math.exp(h["heldout_log_rmse"])}


def adopted_models(directory: Path | None = None) -> list[FlumeModel]:
    """Every model file of ``directory`` (default inputs/models), by name."""
    directory = MODEL_DIR if directory is None else Path(directory)
    return [load_model(p) for p in sorted(directory.glob("*.toml"))]


def default_candidates(shape: str, directory: Path | None = None) -> list[dict]:
    """The models that may be ``shape``'s default, best first: baseline and each adopted model
    that holds for the shape, every estimate of which the criticism judged plausible (an
    estimate with no verdict, or an implausible one adopted with --allow-implausible, is
    never a default: issue 27), scored by its held-out log-RMSE."""
    rows = []
    for m in [FlumeModel(), *adopted_models(directory)]:
        est = model_estimates(m)
        if any(e.get("plausibility") not in DEFAULT_PLAUSIBILITY for e in est.values()):
            continue
        h = model_heldout(m, shape)
        if h is None:
            continue
        rows.append({"model": m, "heldout_log_rmse": h["heldout_log_rmse"], "heldout": h})
    return sorted(rows, key=lambda r: (r["heldout_log_rmse"], r["model"].name != "baseline"))


def default_model(shape: str, directory: Path | None = None) -> FlumeModel:
    """The best validated model for ``shape`` (``default_candidates``' first): the default
    of ``flume run``, ``flume demo`` and scenario files (``--model baseline`` for the
    calibrated baseline)."""
    rows = default_candidates(shape, directory)
    return rows[0]["model"] if rows else FlumeModel()
