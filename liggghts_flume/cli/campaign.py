"""``flume campaign``: the paper's grid of runs (resumable), or the tables of a campaign's
finished runs read by another model's pads (``--from-runs``)."""

from __future__ import annotations

import sys
from pathlib import Path

from ..errors import FlumeInputError, ReadError
from .common import contact_args, contact_for, export_paraview


def add_parser(sub) -> None:
    p = sub.add_parser("campaign", help="the paper's grid of runs (resumable), tables and figures")
    p.add_argument("--small", action="store_true",
                   help="8 runs (C1, 45 deg, x = 0 and 0.40 m, both shapes, 2 seeds) instead of 144")
    p.add_argument("--seeds", type=int, default=None,
                   help="seeds per configuration (default 3; 2 with --small)")
    p.add_argument("--workers", type=int, default=None,
                   help="local processes, one LIGGGHTS each (default: one per core)")
    p.add_argument("--scheduler", default=None,
                   help="a Dask distributed scheduler address (tcp://host:8786) instead of local")
    p.add_argument("--base", default=None, metavar="FILE",
                   help="a scenario file as the grid's base: its flume, stones (reduced_to) and "
                        "run control; the grid sets cluster, angle, offset, shape and seed "
                        "(e.g. a short, reduced campaign to try a cluster of machines)")
    p.add_argument("--out", default="results/campaign", help="results directory")
    p.add_argument("--store", default="runs", help="run store (shared with the Dask workers)")
    p.add_argument("--no-figures", action="store_true", help="tables only")
    p.add_argument("--model", action="append", default=None,
                   help="baseline or an adopted model (inputs/models/NAME.toml or a file); "
                        "a shape's own selection (flume adopt --shape) runs that shape's half "
                        "of the grid; twice for one model a shape: --model extended-v3-spheres "
                        "--model extended-v3-clumps")
    p.add_argument("--export", action="store_true",
                   help="write each finished run's ParaView time series (RUN_DIR/paraview)")
    p.add_argument("--from-runs", default=None,
                   help="a campaign's runs.csv: read those finished runs with --model's pads "
                        "instead of running (only for a model without contact changes)")
    p.add_argument("--stone-shape", default=None, choices=("faceted-v1", "rounded-v1"),
                   help="the clumps' stones, each with its calibration (default rounded-v1, "
                        "the stones of results/campaign; faceted-v1: issue 26's faceted stones)")
    contact_args(p)
    p.set_defaults(func=cmd_campaign, outputs={"store": "dir", "out": "dir"},
                   counts=("seeds", "workers"))


def cmd_campaign(a) -> int:
    from ..campaign import (CampaignFailed, DaskExecutor, LocalPool, paper_grid, run_campaign,
                            small_grid)
    from ..campaign.execute import check_scheduler
    from ..contact import ContactModel
    from ..runstore import RunStore

    if a.scheduler and a.workers is not None:
        raise FlumeInputError("--workers", a.workers, "not with --scheduler (the cluster has its own)")
    if a.scheduler:
        check_scheduler(a.scheduler, name="--scheduler")
    from ..recalibrated_scenarios import apply_model

    by_shape = models_by_shape(a.model or ["baseline"])
    distinct = _distinct(by_shape)
    model = distinct[0] if len(distinct) == 1 and len(by_shape) == 2 else None
    if a.from_runs:
        if model is None:
            raise FlumeInputError("--model", ", ".join(a.model), "one model for both shapes "
                                  "with --from-runs (its pads read every run)")
        # the runs exist: options that choose or make runs do nothing here
        for flag, used in (("--contact", a.contact != "calibrated"),
                           ("--calibration", a.calibration is not None),
                           ("--seeds", a.seeds is not None), ("--small", a.small),
                           ("--workers", a.workers is not None), ("--scheduler", a.scheduler),
                           ("--base", a.base), ("--stone-shape", a.stone_shape)):
            if used:
                raise FlumeInputError(flag, getattr(a, flag[2:]), "not with --from-runs (the "
                                      "runs of runs.csv are read, none is made)")
        return _campaign_from_runs(a, model)
    seeds = a.seeds if a.seeds is not None else (2 if a.small else 3)
    if a.contact == "calibrated" and a.calibration is None:
        base = None                          # each shape's default calibration
    else:
        from ..scenario import Scenario

        base = Scenario(contact=ContactModel())
    if a.base is not None:
        base = _campaign_base(a.base, table6=base is not None)
    if a.stone_shape is not None:        # the clumps' stones (and their calibration)
        from ..scenario import Scenario

        base = (base or Scenario()).replace(stone_shape=a.stone_shape)
    scenarios = small_grid(seeds=seeds, base=base) if a.small else paper_grid(seeds=seeds,
                                                                             base=base)
    if a.calibration is not None:
        scenarios = [s.replace(contact=contact_for(a, s.shape)) for s in scenarios]
    # a model of one shape's own selection runs that shape's half of the grid
    scenarios = [apply_model(by_shape[s.shape], s) for s in scenarios if s.shape in by_shape]
    model = _distinct(by_shape)[0]               # the pads (one for both shapes) and report
    executor = DaskExecutor(a.scheduler) if a.scheduler else LocalPool(a.workers)
    name = "small" if a.small else "paper"
    print(f"campaign ({name} grid): {len(scenarios)} runs on {executor!r}; contact: "
          f"{sorted({s.contact_model.source for s in scenarios})}; store {a.store}, results {a.out}")
    failed = None
    try:
        extra = _model_metrics(by_shape)
        result = run_campaign(scenarios, out=a.out, store=RunStore(a.store, verify=a.verify),
                              executor=executor,
                              grid_name=name, pad=model.pad, extra_metrics=extra)
        print(f"{result.n_computed} run(s) computed, {result.n_reused} reused, "
              f"{result.wallclock_s:.0f} s; tables: "
              f"{', '.join(str(p) for p in result.paths.values())}")
    except CampaignFailed as err:
        failed = err
    if a.export and failed is None:
        for run_dir in result.runs["run_dir"]:
            if not (Path(run_dir) / "paraview" / "export.json").exists():
                export_paraview(Path(run_dir), None, 1, model)
    # figures of what finished, also when some runs failed (their cells have fewer seeds)
    if not a.no_figures and (failed is None or len(failed.failures) < len(scenarios)):
        from postproc.campaign_figures import campaign_figures

        for path in campaign_figures(Path(a.out)):
            print(f"figure: {path}")
    if failed is not None:
        print(f"flume: campaign incomplete: {failed}", file=sys.stderr)
        return 4
    return 0


def _campaign_from_runs(a, model) -> int:
    """The tables of a campaign's finished runs read by ``model``'s pads (no LIGGGHTS)."""
    import pandas as pd

    from ..campaign.results import run_row, runs_table, write_results

    if model.changes_runs:
        changed = [*model.recalibrated, *model.contact]
        raise FlumeInputError("--from-runs", a.from_runs,
                              f"a model without contact changes ({model.label()} changes "
                              f"{', '.join(changed)}: its runs differ; run the campaign)")
    path = Path(a.from_runs)
    if not path.is_file():
        raise ReadError(f"{path}: no runs.csv")
    from ..runstore import inspect_run

    try:
        table = pd.read_csv(path, encoding="utf-8")
    except pd.errors.EmptyDataError:
        raise ReadError(f"{path}: empty (a campaign's runs.csv has a row per run)") from None
    except (UnicodeDecodeError, pd.errors.ParserError) as exc:
        raise ReadError(f"{path}: not a CSV table ({str(exc).splitlines()[0]})") from None
    if "run_dir" not in table.columns or table.empty:
        raise ReadError(f"{path}: not a campaign's runs.csv (a column run_dir and a row per "
                        f"run; found {', '.join(map(str, table.columns)) or 'no columns'}, "
                        f"{len(table)} rows)")
    dirs = table["run_dir"].astype(str).tolist()
    broken = [(d, problem) for d in dirs if (problem := inspect_run(Path(d))[0]) is not None]
    if broken:
        raise ReadError(f"{len(broken)} runs of {path} are missing, unfinished or damaged, e.g. "
                        f"{broken[0][0]}: {broken[0][1]}")
    rows = [dict(run_row(d, model.pad), run_dir=d) for d in dirs]
    extra = {"model": model.label(), "model_source": model.source,
             "pad_model": model.pad.describe(), "model_contact": model.contact,
             "runs_from": str(path)}
    extra.update(_heldout_metrics(model))
    paths = write_results(runs_table(rows), Path(a.out), grid_name="paper", extra=extra)
    print(f"{len(rows)} runs read with {model.label()}'s pads; tables: "
          f"{', '.join(str(p) for p in paths.values())}")
    if not a.no_figures:
        from postproc.campaign_figures import campaign_figures

        for fig in campaign_figures(Path(a.out)):
            print(f"figure: {fig}")
    return 0


def _campaign_base(path: str, table6: bool):
    """The Scenario of a scenario file as the grid's base (``flume campaign --base``): its
    flume, stones and run control; the grid sets cluster, angle, offset, shape and seed, and
    the contact follows each shape (``--contact``/``--calibration``), so the file may not
    change the contact."""
    from ..contact import ContactModel
    from ..scenario import default_contact
    from ..scenario_file import load_scenario_file

    if not Path(path).is_file():
        raise FlumeInputError("--base", path, "an existing scenario file (flume init writes one)")
    s = load_scenario_file(path, model_default="baseline").scenario
    if s.contact not in (None, default_contact(s.shape), ContactModel()):
        raise FlumeInputError("--base", path, "a scenario file without [contact] changes (the "
                              "campaign's contact follows each shape: choose it with --contact, "
                              "--calibration or --model)")
    # None: each shape of the grid takes its own default (scenario.default_contact)
    return s.replace(contact=ContactModel() if table6 else None)


def models_by_shape(names: list[str]) -> dict:
    """shape -> FlumeModel from ``--model`` values: one model for both shapes, or one a shape
    where each is that shape's own selection (``selected_for``); both read with one pad."""
    from ..models import load_model

    models = [load_model(n) for n in names]
    if len(models) == 1:
        m = models[0]
        return {m.selected_for: m} if m.selected_for else {"spheres": m, "clumps": m}
    out = {}
    for name, m in zip(names, models):
        shape = m.selected_for
        if len(models) > 2 or shape is None or shape in out:
            raise FlumeInputError("--model", ", ".join(names),
                                  "one model, or two that are each a shape's own selection "
                                  "(one for the spheres, one for the clumps: flume adopt "
                                  "--shape)")
        out[shape] = m
    if len(out) != 2:
        raise FlumeInputError("--model", ", ".join(names), "two models for two shapes (one "
                              "for the spheres, one for the clumps)")
    if out["spheres"].pad != out["clumps"].pad:
        raise FlumeInputError("--model", ", ".join(names),
                              "two models with the same pad (a campaign's tables read every "
                              f"run with one): {out['spheres'].pad.describe()} against "
                              f"{out['clumps'].pad.describe()}")
    return out


def _distinct(by_shape: dict) -> list:
    """The models of ``by_shape``, each once (a model for both shapes is one)."""
    out = []
    for m in by_shape.values():
        if not any(m is o for o in out):
            out.append(m)
    return out


def _model_metrics(by_shape: dict) -> dict:
    """The metrics.json entries naming the model(s) a campaign ran under."""
    models = _distinct(by_shape)
    first = models[0]
    extra = {"model": " + ".join(m.label() for m in models),
             "model_source": " + ".join(m.source for m in models),
             "pad_model": first.pad.describe()}
    if len(models) == 1:
        extra["model_contact"] = first.contact
        if first.recalibrated:
            extra["model_recalibrated"] = first.recalibrated
        if len(by_shape) == 1:
            extra["shapes"] = list(by_shape)
    else:
        extra["model_by_shape"] = {s: {"model": m.label(), "source": m.source,
                                       "contact": m.contact, "recalibrated": m.recalibrated}
                                   for s, m in by_shape.items()}
    heldout: dict = {}
    for shape, m in by_shape.items():
        h = _heldout_metrics(m).get("heldout", {})
        if shape in h:
            heldout[shape] = h[shape]
    if heldout:
        extra["heldout"] = heldout
    return extra


def _heldout_metrics(model) -> dict:
    """An adopted model's held-out figures for each shape it holds for, as the criticism that
    chose it measured them (models.model_heldout, the one source the run report and the
    design chart read too)."""
    from ..models import model_heldout

    shapes = [model.selected_for] if model.selected_for else ["spheres", "clumps"]
    out = {s: h for s in shapes if (h := model_heldout(model, s)) is not None}
    return {"heldout": out} if out else {}
