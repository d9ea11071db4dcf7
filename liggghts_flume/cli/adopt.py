"""``flume adopt``: a criticism's selected causes written as a named model
(inputs/models/NAME.toml)."""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import FlumeInputError, ReadError, check_name


def add_parser(sub) -> None:
    p = sub.add_parser("adopt", help="write a criticism's selected causes as a named model "
                       "(inputs/models/NAME.toml) with their provenance")
    p.add_argument("--report", default="results/diagnosis/report.json")
    p.add_argument("--name", default=None,
                   help="default: the next free extended-vN in inputs/models")
    p.add_argument("--version", type=int, default=None,
                   help="default: N of the name's -vN, else 1")
    p.add_argument("--out", default=None, help="file (default inputs/models/NAME.toml)")
    p.add_argument("--shape", choices=("spheres", "clumps"), default=None,
                   help="adopt this shape's own selection (report selection_by_shape) as a "
                        "model for that shape only (default: the report's main selection, "
                        "for every shape)")
    p.add_argument("--physical", action="store_true",
                   help="adopt the selection among physical causes only (report "
                        "physical_selection: contact, surfaces, shape; the pad at its baseline), "
                        "the path to take where the full selection's pad is implausible")
    p.add_argument("--allow-implausible", action="store_true",
                   help="adopt even where an estimate lies outside its cause's plausible range "
                        "(declared with the cause, diagnosis/causes/): the fit absorbing another error")
    p.set_defaults(func=cmd_adopt, outputs={"out": "file"})

    p = sub.add_parser("models", help="the adopted models, their held-out error for each shape, "
                       "and the default of each shape (the best validated)")
    p.set_defaults(func=cmd_models)


def cmd_models(a) -> int:
    """One line a model and shape: its held-out log-RMSE (models.model_heldout), its
    estimates' plausibility, and which model each shape runs by default."""
    from ..models import FlumeModel, adopted_models, default_model, model_estimates, model_heldout

    defaults = {s: default_model(s).name for s in ("spheres", "clumps")}
    print(f"{'model':22s} {'shape':8s} {'held out':>8s}  estimates (plausibility)")
    for m in [FlumeModel(), *adopted_models()]:
        est = model_estimates(m)
        what = ", ".join(f"{c} {e['estimate']} ({e.get('plausibility', 'not judged')})"
                         for c, e in est.items()) or "none"
        for shape in ("spheres", "clumps"):
            h = model_heldout(m, shape)
            if h is None and m.selected_for not in (None, shape):
                continue
            mark = "  <- default" if defaults[shape] == m.name else ""
            err = f"{h['heldout_log_rmse']:8.3f}" if h else f"{'-':>8s}"
            print(f"{m.name:22s} {shape:8s} {err}  {what}{mark}")
    print("default: the lowest held-out log-RMSE of the models whose every estimate is "
          "plausible (flume run --model baseline for the calibrated baseline)")
    return 0


def cmd_adopt(a) -> int:
    from ..models import MODEL_DIR, load_model, model_toml, next_model_name

    path = Path(a.report)
    if not path.exists():
        raise ReadError(f"{path}: no criticism report (flume criticize writes it)")
    try:
        report = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ReadError(f"{path}: not JSON ({exc})") from None
    if a.shape is not None:
        report = _shape_selection(report, a.shape, path)
    if a.physical:
        report = _physical_selection(report, path)
    if not report.get("selected"):
        raise FlumeInputError("report", str(path), "a report that selected at least one cause")
    from ..diagnosis.causes import model_entry
    from ..diagnosis.plausible import judge, plausible

    for sel in report["selected"]:                 # judged now, whatever the report says
        sel["plausibility"] = judge(sel["cause"], sel["estimate"])
    bad = [(sel["cause"], sel["estimate"]) for sel in report["selected"]
           if sel["plausibility"] == "implausible"]
    if bad and not a.allow_implausible:
        c, v = bad[0]
        p = plausible(c)
        raise FlumeInputError(f"{path}: selected {c}", v,
                              f"an estimate in its plausible range [{p.lo:g}, {p.hi:g}] "
                              f"({p.basis}); outside it the fit absorbs another error "
                              "(--allow-implausible adopts it anyway)")
    if a.name is not None:           # the name becomes inputs/models/NAME.toml
        check_name("--name", a.name)
    name = a.name or next_model_name()
    version = a.version if a.version is not None else _version_of(name)
    out = Path(a.out) if a.out else MODEL_DIR / f"{name}.toml"
    text = model_toml(name, version, report, str(path), entry_of=model_entry)
    if out.exists() and out.read_text() != text:
        # an adopted model is a record other runs, charts and scenario files refer to
        raise FlumeInputError("name", name, f"a name no adopted model has: {out} exists and "
                              f"differs (the next free name is {next_model_name()})")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    model = load_model(out)                       # what was written reads back valid
    recal = ", ".join(f"{c}={v}" for c, v in model.recalibrated.items())
    print(f"model {model.label()} -> {out}: " + (f"re-calibrated {recal}; " if recal else "")
          + f"contact {model.contact or '-'}; pads: "
          f"{model.pad.describe()}" + (f"; shape {model.shape}" if model.shape else ""))
    return 0


def _shape_selection(report: dict, shape: str, path: Path) -> dict:
    """The report with ``shape``'s own selection as its selection, for that shape only."""
    if report.get("selection_shape") == shape:
        return dict(report, selected_for=shape)
    by_shape = report.get("selection_by_shape", {})
    if shape not in by_shape:
        have = sorted({report.get("selection_shape", "?"), *by_shape})
        raise FlumeInputError("--shape", shape, f"a shape the report selected for "
                              f"({', '.join(have)}; {path})")
    own = by_shape[shape]
    return dict(report, selected=own.get("selected") or [],
                selection_path=own.get("path") or [], selected_for=shape,
                physical_selection=own.get("physical_selection"))


def _physical_selection(report: dict, path: Path) -> dict:
    """The report with its selection among physical causes only as its selection (of the
    shape ``_shape_selection`` chose, if any)."""
    phys = report.get("physical_selection")
    if not phys:
        raise FlumeInputError("--physical", str(path), "a report with a selection among "
                              "physical causes (flume criticize writes physical_selection)")
    return dict(report, selected=phys.get("selected") or [], selection_path=phys.get("path") or [],
                physical_only=True)


def _version_of(name: str) -> int:
    import re

    m = re.search(r"-v(\d+)$", name)
    return int(m.group(1)) if m else 1
