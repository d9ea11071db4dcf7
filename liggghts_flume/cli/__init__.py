"""``flume``: the command-line tool.  The Makefile calls only this.

    flume mesh   [scenario options] [--out meshes]     STL files of one flume
    flume stones [--cluster C1] [--shape clumps]       the cluster's templates and gradation
    flume run    [scenario options] [--out DIR]        one flume run, summary and figures
    flume init   FILE                                  a commented scenario file (the paper's case)
    flume run    FILE                                  the case of a scenario file
    flume sweep  SWEEP.toml [--out DIR]                a base scenario, values to vary, seeds
    flume chart  SWEEP_DIR [--force load-20ms|sensed|raw]  the design chart of a sweep
    flume deck   [scenario options] --out DIR          one case's inputs, without running it
    flume plot   RUN_DIR [--out DIR]                   figures of a finished run
    flume demo   [--out results/demo]                  the default case end to end
    flume campaign [--small] [--workers N] [--scheduler ADDRESS] [--seeds 3] [--out DIR]
                   [--base FILE]                       the paper's grid (Tables 2-3), resumable
    flume calibrate drop|heap [--quick] [--workers N]  drop/heap-test calibration (Tables 4-5)
                                                       -> inputs/calibrated.toml, results/calibration
    flume synthesize [--effect NAME=VALUE ...] --scenario small|paper --seed N --out FILE.csv
                     [--truth FILE.json]               measured-like data with effects planted
    flume diagnose --measured FILE.csv --scenario small|paper --out DIR [--causes a,b]
                                                       what is wrong, its cause, the gain
    flume store check|clean [--store runs] [--verify]  broken runs and stale .tmp-* entries
    flume criticize [--features FILE] [--out DIR] [--rerun [--variant CAUSE=V1,V2 ...]]
                                                       round 2: pad-model and run causes,
                                                       joint fits, forward selection (from the
                                                       committed features: seconds)
"""

from __future__ import annotations

import argparse
import dataclasses
import errno
import json
import logging
import shlex
import sys
from pathlib import Path

from ..constants import MAX_SPHERES_PER_CLUMP
from ..errors import (FlumeError, FlumeInputError, Interrupted, ReadError, RunsFailed,
                     SolverFailed, SolverNotFound, check_int, check_name, check_nonempty,
                     check_writable)


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line (the usage itself is one --help away)."""

    def error(self, message):
        self.exit(2, f"flume: error: {message} (see {self.prog} --help)\n")


def _scenario_args(p: argparse.ArgumentParser, parts=("flume", "stones", "run")) -> None:
    """The scenario options; a verb gets only the ``parts`` it uses (mesh: the flume's,
    stones: the cluster's, run: all)."""
    g = p.add_argument_group("scenario (defaults: the paper's C1, 45 deg, wall at the toe)")
    if "stones" in parts:
        g.add_argument("--cluster", default="C1", help="Table 1 cluster: C1 or C2 (default C1)")
        g.add_argument("--shape", default="clumps", help="clumps or spheres (default clumps)")
    if "flume" in parts:
        g.add_argument("--angle", type=float, default=45.0,
                       help="slope angle, deg (10-75; default 45)")
        g.add_argument("--offset", type=float, default=0.0,
                       help="wall offset from the toe, m (paper: 0, 0.25, 0.40, 0.60; default 0)")
        g.add_argument("--bed", default="perforated",
                       help="perforated or smooth (default perforated)")
    if "stones" in parts:
        g.add_argument("--seed", type=int, default=1, help="random seed of the cluster (default 1)")
        g.add_argument("--spheres-per-clump", type=int, default=None,
                       help="clump resolution (default: the stone shape's calibrated one, 12 "
                            "for rounded-v1, 24 for faceted-v1)")
        g.add_argument("--stone-shape", default="rounded-v1",
                       help="the clumps' stone shape: rounded-v1 (the smooth stones of "
                            "results/campaign, default) or faceted-v1 (the heap-calibrated "
                            "faceted stones of issue 26)")
    if "run" not in parts:
        return
    _contact_args(g)
    g.add_argument("--max-time", type=float, default=4.0,
                   help="end time after the door opens, s, unless at rest before (default 4)")
    g.add_argument("--store", default="runs", help="directory of run directories (default runs)")
    g.add_argument("--model", default="baseline",
                   help="baseline (calibrated contact, assumed pads) or an adopted model: a name "
                        "in inputs/models (e.g. extended-v2) or a .toml file")
    g.add_argument("--export", action="store_true",
                   help="also write the ParaView time series (RUN_DIR/paraview)")


def _contact_args(g) -> None:
    g.add_argument("--contact", choices=("calibrated", "table6"), default="calibrated",
                   help="calibrated: the drop/heap calibration of the shape (an error if there is "
                        "none); table6: the paper's Table 6 values, uncalibrated")
    g.add_argument("--calibration", default=None, metavar="FILE",
                   help="the calibration file (default inputs/calibrated.toml)")
    g.add_argument("--verify", action="store_true",
                   help="re-hash every file of a finished run before reusing it (default: the "
                        "hash only where a file's size or mtime changed)")


def _contact_for(a, shape: str):
    """The ContactModel the options ask for, or None for the default (inputs/calibrated.toml,
    which the Scenario checks itself)."""
    from ..contact import ContactModel

    choice, path = getattr(a, "contact", "calibrated"), getattr(a, "calibration", None)
    if choice == "table6":
        if path is not None:
            raise FlumeInputError("--calibration", path, "not with --contact table6")
        return ContactModel()
    if path is None:
        return None
    from ..calfile import require
    from ..calibrated import calibrated_contact, read_calibrated

    if not Path(path).is_file():
        raise FlumeInputError("--calibration", path, "an existing calibration file (TOML, as "
                              "inputs/calibrated.toml)")
    require(read_calibrated(path), shape, path)
    return calibrated_contact(shape, path)


def _scenario(a):
    from ..geometry import Flume
    from ..scenario import RunControl, Scenario

    flume = Flume(slope_angle_deg=a.angle, wall_offset_m=a.offset, bed=a.bed)
    # min_time_s (1 s) may not exceed the end time: --max-time 0.5 lowers it too
    control = RunControl(max_time_s=a.max_time,
                         min_time_s=min(RunControl.min_time_s, a.max_time))
    return Scenario(flume=flume, cluster=a.cluster, shape=a.shape, seed=a.seed,
                    spheres_per_clump=a.spheres_per_clump, control=control,
                    stone_shape=a.stone_shape, contact=_contact_for(a, a.shape))


def cmd_mesh(a) -> int:
    from ..geometry import Flume

    flume = Flume(slope_angle_deg=a.angle, wall_offset_m=a.offset, bed=a.bed)
    out = Path(a.out) / flume.case_name
    paths = flume.write_stl(out)
    parts = flume.parts()
    for name, path in paths.items():
        print(f"{name:15s} {len(parts[name].faces):6d} triangles  {path}")
    if a.bed == "perforated":
        print(f"perforated sheet: {flume.n_holes} holes (paper: 202)")
    return 0


def cmd_stones(a) -> int:
    from ..errors import check_choice
    from ..rocks import build_cluster, gradation_report
    from ..scenario import SHAPES

    from ..calibrated import resolve_stone_shape

    check_choice("shape", a.shape, SHAPES)
    # the run's bound, whatever the shape (build_cluster reads it for clumps only); None:
    # the stone shape's calibrated resolution (Scenario.clump_spheres)
    if a.spheres_per_clump is not None:
        check_int("spheres_per_clump", a.spheres_per_clump, 1, MAX_SPHERES_PER_CLUMP)
    shape = resolve_stone_shape(a.stone_shape)
    from ..scenario import Scenario

    n = Scenario(shape=a.shape, stone_shape=a.stone_shape,
                 spheres_per_clump=a.spheres_per_clump).clump_spheres
    cluster = build_cluster(a.cluster, a.shape, seed=a.seed, spheres_per_clump=n,
                            stone_shape=shape if a.shape == "clumps" else None)
    print(cluster.templates_table().to_string(index=False))
    if a.shape == "clumps":
        from ..rocks.descriptors import descriptors_table

        print()
        print(f"stone shape {a.stone_shape}: {shape.name}")
        print(descriptors_table(cluster).to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    print()
    print(gradation_report(cluster).to_string())
    return 0


def cmd_run(a) -> int:
    from ..experiments.flume import run_flume
    from ..models import load_model
    from ..runstore import RunStore

    if getattr(a, "file", None):
        from ..sweep.verbs import run_file

        rc = run_file(a, _report)
        if a.export:
            from ..runstore import read_record
            from ..scenario_file import load_scenario_file
            from ..sweep.run_file import run_scenario

            sf = load_scenario_file(a.file)
            store = RunStore(a.store, verify=a.verify)
            _export(read_record(run_scenario(sf, store), verify=a.verify).path, None, 1,
                    sf.model)
        return rc
    model = load_model(a.model)
    scenario = model.apply(_scenario(a))
    model.pad.check_run(scenario.control)      # the model's pads can read this run
    record = run_flume(scenario, store=RunStore(a.store, verify=getattr(a, "verify", False)))
    print(f"run directory: {record.path} (model: {model.label()})")
    rc = _report(record.path, Path(a.out) if a.out else record.path / "report", model,
                 response_times_s=_response_times(a))
    if getattr(a, "export", False):
        _export(record.path, None, 1, model)
    return rc


def cmd_deck(a) -> int:
    """The inputs of one flume run (deck, meshes, stone templates) without running LIGGGHTS:
    what ``flume run`` would give the solver, to read or to run by hand."""
    from ..experiments.flume import write_flume_inputs
    from ..models import load_model

    scenario = load_model(a.model).apply(_scenario(a))
    out = Path(a.out)
    if out.exists() and any(out.iterdir()):
        raise FlumeInputError("--out", a.out, "a new or empty directory")
    write_flume_inputs(scenario, out)
    print(f"{out / 'settle.in'} and {out / 'in.liggghts'}: the settling and the release of "
          f"{scenario.label} (contact: {scenario.contact_model.source}); run them with: "
          f"cd {out} && liggghts -in settle.in && liggghts -in in.liggghts")
    return 0


def cmd_plot(a) -> int:
    from ..models import load_model
    from ..runstore import read_record

    read_record(a.run_dir)                  # a damaged or unfinished run is never read
    return _report(Path(a.run_dir), Path(a.out) if a.out else Path(a.run_dir) / "report",
                   load_model(a.model))


def cmd_demo(a) -> int:
    a.cluster, a.shape, a.angle, a.offset, a.bed = "C1", "clumps", 45.0, 0.0, "perforated"
    a.seed, a.spheres_per_clump, a.max_time, a.stone_shape = 1, None, 4.0, "rounded-v1"
    a.contact, a.calibration, a.verify, a.export = "calibrated", None, False, False
    print("demo: C1 (53 stones, 8 kg), 45 deg, wall at the toe, clumps, perforated bed")
    return cmd_run(a)


def _heldout_metrics(model) -> dict:
    """An adopted model's held-out figures, from the criticism that chose it (parameters
    fitted on one cluster, judged on the other): copied from its report, per shape."""
    report = model.provenance.get("report")
    if not report or not Path(report).exists():
        return {}
    from ..diagnosis.round2 import heldout_by_shape

    return {"heldout": heldout_by_shape(json.loads(Path(report).read_text()))}


def _campaign_from_runs(a, model) -> int:
    """The tables of a campaign's finished runs read by ``model``'s pads (no LIGGGHTS)."""
    import pandas as pd

    from ..campaign.results import run_row, runs_table, write_results

    if model.contact:
        raise FlumeInputError("--from-runs", a.from_runs,
                              f"a model without contact changes ({model.label()} changes "
                              f"{', '.join(model.contact)}: its runs differ; run the campaign)")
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
    s = load_scenario_file(path).scenario
    if s.contact not in (None, default_contact(s.shape), ContactModel()):
        raise FlumeInputError("--base", path, "a scenario file without [contact] changes (the "
                              "campaign's contact follows each shape: choose it with --contact, "
                              "--calibration or --model)")
    # None: each shape of the grid takes its own default (scenario.default_contact)
    return s.replace(contact=ContactModel() if table6 else None)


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
    from ..models import load_model

    model = load_model(a.model)
    if a.from_runs:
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
        scenarios = [s.replace(contact=_contact_for(a, s.shape)) for s in scenarios]
    scenarios = [model.apply(s) for s in scenarios]
    executor = DaskExecutor(a.scheduler) if a.scheduler else LocalPool(a.workers)
    name = "small" if a.small else "paper"
    print(f"campaign ({name} grid): {len(scenarios)} runs on {executor!r}; contact: "
          f"{sorted({s.contact_model.source for s in scenarios})}; store {a.store}, results {a.out}")
    failed = None
    try:
        extra = {"model": model.label(), "model_source": model.source,
                 "pad_model": model.pad.describe(), "model_contact": model.contact}
        extra.update(_heldout_metrics(model))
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
                _export(Path(run_dir), None, 1, model)
    # figures of what finished, also when some runs failed (their cells have fewer seeds)
    if not a.no_figures and (failed is None or len(failed.failures) < len(scenarios)):
        from postproc.campaign_figures import campaign_figures

        for path in campaign_figures(Path(a.out)):
            print(f"figure: {path}")
    if failed is not None:
        print(f"flume: campaign incomplete: {failed}", file=sys.stderr)
        return 4
    return 0


def cmd_calibrate(a) -> int:
    from .. import calibrated
    from .. import calibration as cal

    out, path = Path(a.out), a.calibration
    if a.quick:                              # a smoke test never replaces inputs/calibrated.toml
        out = out / "quick"
        path = out / "calibrated.toml"
    shapes = calibrated.SHAPES
    if a.shapes is not None:
        shapes = tuple(x.strip() for x in a.shapes.split(","))
        for x in shapes:
            if x not in calibrated.SHAPES:
                raise FlumeInputError("--shapes", a.shapes, "a comma-separated list of "
                                      + ", ".join(calibrated.SHAPES))
    if a.spheres_per_clump is not None:          # checked before the file is started
        check_int("spheres_per_clump", a.spheres_per_clump, 1, MAX_SPHERES_PER_CLUMP)
    model = {"normal_law": a.law, "rolling_model": a.rolling_model,
             "spheres_per_clump": a.spheres_per_clump, "stone_shape": a.stone_shape}
    if path is not None:
        calibrated.start_calibration_file(path, {k: v for k, v in model.items() if v is not None})
    elif any(v is not None for v in model.values()):
        raise FlumeInputError("--law/--rolling-model/--spheres-per-clump", model,
                              "with --calibration FILE (inputs/calibrated.toml is the "
                              "default model's)")
    n_clump = calibrated.calibration_model(path)["spheres_per_clump"]
    if a.test == "drop":
        plan = cal.DropPlan.quick() if a.quick else cal.DropPlan()
        plan = dataclasses.replace(plan, shapes=shapes, spheres_per_clump=n_clump,
                                   modes=(True,) if a.no_tension_only else plan.modes)
        res = cal.calibrate_drop(plan, store_root=a.store, workers=a.workers, out_dir=out,
                                 path=path)
        for shape, s in res["shapes"].items():
            print(f"{shape:8s} damping ratio {s['damping_ratio']:.4f} (input COR "
                  f"{s['restitution']:.4f}, limitForce on) -> simulated COR "
                  f"{s['simulated_cor']:.3f} ± {s['simulated_cor_sd']:.3f} "
                  f"(n = {s['simulated_cor_n']}); target 0.30 ± 0.01; paper 0.28, Eq. 19 "
                  f"{s['eq19_damping_ratio']:.3f}, limitForce off "
                  f"{s['damping_ratio_tension_mode']:.3f}")
    elif a.test == "heap-shape":
        if calibrated.calibration_model(path).get("stone_shape") != "faceted-v1":
            raise FlumeInputError("--calibration", path or "inputs/calibrated.toml",
                                  "a calibration file of the faceted-v1 stones ([model] "
                                  "stone_shape = \"faceted-v1\", e.g. --calibration "
                                  "inputs/calibrated-faceted-v1.toml --stone-shape faceted-v1)")
        plan = cal.ShapeHeapPlan.quick() if a.quick else cal.ShapeHeapPlan()
        changes = {"spheres_per_clump": n_clump}
        if a.shape_parameter:
            changes["parameter"] = a.shape_parameter
        if a.shape_values:
            changes["values"] = tuple((int if a.shape_parameter == "vertices" else float)(v)
                                      for v in a.shape_values.split(","))
        if a.seeds_sweep:
            changes["seeds"] = tuple(int(v) for v in a.seeds_sweep.split(","))
        plan = dataclasses.replace(plan, **changes)
        res = cal.calibrate_shape_heap(plan, store_root=a.store, workers=a.workers, out_dir=out,
                                       path=path)
        s = res["shapes"]["clumps"]
        print(f"clumps   stone shape {s['stone_shape']}, friction {s['friction']:.4f}, rolling "
              f"friction {s['rolling_friction']:.4f} -> repose {s['simulated_repose_deg']:.2f} "
              f"± {s['simulated_repose_sem_deg']:.2f} deg (SEM, n = {s['simulated_repose_n']}); "
              f"target 26.2 ± 0.46")
    else:
        plan = cal.HeapPlan.quick() if a.quick else cal.HeapPlan()
        plan = dataclasses.replace(plan, shapes=shapes, spheres_per_clump=n_clump)
        res = cal.calibrate_heap(plan, store_root=a.store, workers=a.workers, out_dir=out,
                                 path=path)
        for shape, s in res["shapes"].items():
            roll = f", rolling friction {s['rolling_friction']:.4f}" if s["rolling_friction"] else ""
            print(f"{shape:8s} friction {s['friction']:.4f}{roll} -> repose "
                  f"{s['simulated_repose_deg']:.2f} ± {s['simulated_repose_sd_deg']:.2f} deg "
                  f"(n = {s['simulated_repose_n']}); target 26.2 ± 0.46; paper 0.38")
    print(f"{res['runs']} runs ({res['computed']} computed now, the others from {a.store}/) in "
          f"{res['wallclock_s']:.0f} s; {res['toml']}; tables and figures in {out}")
    return 0


def _response_times(a):
    """--response-times as seconds (None: the defaults); checked before anything runs."""
    raw = getattr(a, "response_times", None)
    if raw is None:
        return None
    from postproc.design_loads import check_response_times

    try:
        vals = [float(v) for v in str(raw).split(",")]
    except ValueError:
        raise FlumeInputError("--response-times", raw, "comma-separated times in seconds, "
                              "e.g. 0.005,0.02,0.05") from None
    return check_response_times(vals)


def _report(run_dir: Path, out: Path, model=None, response_times_s=None) -> int:
    from postproc.report import flume_report

    summary = flume_report(run_dir, out, pad=None if model is None else model.pad,
                           model_label="baseline" if model is None else model.label(),
                           response_times_s=response_times_s)
    meas = ""
    n_stones = json.loads((Path(run_dir) / "manifest.json").read_text())["parameters"].get(
        "n_stones")
    if n_stones is not None:       # a reduced cluster: the lab's value is of the full one
        meas = f"   (a reduced cluster of {n_stones} stones: no lab value to compare)"
    elif summary["measured_mean_N"] is not None:
        meas = (f"   measured {summary['measured_mean_N']:.1f} ± {summary['measured_sd_N']:.1f} N "
                f"(Table 2, 3 tests)")
    print(f"impact force on the wall (sensed): {summary['impact_force_N']:.1f} N{meas}")
    print(f"raw peak force: {summary['raw_peak_force_N'] + 0.0:.1f} N; stones inserted "
          f"{summary['n_stones_inserted']}, lost {summary['n_stones_lost']}; "
          f"LIGGGHTS wall-clock {summary['wallclock_s']:.0f} s")
    loads = summary["design_loads"]["loads"]
    avg = [k for k in loads if k.startswith("averaged_peak_")]
    print("design loads (the DEM's wall force, not a pad reading): impulse "
          f"{loads['impulse_Ns']:.1f} N s; peak averaged over "
          + ", ".join(f"{k[len('averaged_peak_'):-2]} {loads[k]:.0f} N" for k in avg)
          + ("; energy past the toe: none (the wall stands at the toe) "
             if loads["impact_energy_J"] is None else
             f"; energy past the toe {loads['impact_energy_J']:.1f} J ")
          + "(validated by the seed scatter and their sensitivity to the wall's contact "
          "stiffness, results/design-loads/; the sensed force by the pad comparison)")
    print(f"summary and figures: {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="flume", description=__doc__,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)

    # outputs={option: "dir" | "file"}: paths main() checks are writable before anything runs
    p = sub.add_parser("mesh", help="write the STL files of one flume")
    _scenario_args(p, ("flume",))
    p.add_argument("--out", default="meshes", help="parent directory (default meshes)")
    p.set_defaults(func=cmd_mesh, outputs={"out": "dir"})

    p = sub.add_parser("stones", help="print a cluster's templates and gradation")
    _scenario_args(p, ("stones",))
    p.set_defaults(func=cmd_stones)

    p = sub.add_parser("run", help="run one flume case (reuses a finished run)")
    p.add_argument("file", nargs="?", default=None,
                   help="a scenario file (flume init writes one); instead of the flags")
    _scenario_args(p)
    p.add_argument("--out", default=None, help="report directory (default RUN_DIR/report)")
    p.add_argument("--response-times", default=None, metavar="S,S,...",
                   help="structural response times (s) the wall force is averaged over for "
                        "the design loads (default 0.005,0.02,0.05)")
    p.set_defaults(func=cmd_run, outputs={"store": "dir", "out": "dir"})

    p = sub.add_parser("deck", help="write one flume case's inputs (deck, meshes, stones) "
                                    "without running LIGGGHTS")
    _scenario_args(p)
    p.add_argument("--out", required=True, help="a new or empty directory")
    p.set_defaults(func=cmd_deck, outputs={"out": "dir"})

    p = sub.add_parser("plot", help="summary and figures of a finished run")
    p.add_argument("run_dir")
    p.add_argument("--model", default="baseline", help="the pads that read the run (a model)")
    p.add_argument("--out", default=None, help="report directory (default RUN_DIR/report)")
    p.set_defaults(func=cmd_plot, outputs={"out": "dir"})

    p = sub.add_parser("demo", help="the default case end to end")
    p.add_argument("--out", default="results/demo")
    p.add_argument("--store", default="runs")
    p.add_argument("--model", default="baseline",
                   help="baseline or an adopted model (inputs/models/NAME.toml or a file)")
    p.set_defaults(func=cmd_demo, outputs={"store": "dir", "out": "dir"})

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
    p.add_argument("--model", default="baseline",
                   help="baseline or an adopted model (inputs/models/NAME.toml or a file)")
    p.add_argument("--export", action="store_true",
                   help="write each finished run's ParaView time series (RUN_DIR/paraview)")
    p.add_argument("--from-runs", default=None,
                   help="a campaign's runs.csv: read those finished runs with --model's pads "
                        "instead of running (only for a model without contact changes)")
    p.add_argument("--stone-shape", default=None, choices=("faceted-v1", "rounded-v1"),
                   help="the clumps' stones, each with its calibration (default rounded-v1, "
                        "the stones of results/campaign; faceted-v1: issue 26's faceted stones)")
    _contact_args(p)
    p.set_defaults(func=cmd_campaign, outputs={"store": "dir", "out": "dir"},
                   counts=("seeds", "workers"))

    p = sub.add_parser("calibrate", help="drop or heap test calibration (Tables 4, 5) -> "
                                         "inputs/calibrated.toml")
    p.add_argument("test", choices=("drop", "heap", "heap-shape"),
                   help="drop: damping (Table 4, Fig. 10); heap: friction (Table 5, Fig. 12), "
                        "with the drop's damping; heap-shape: the clumps' angularity (faceted "
                        "stones, vertices) at friction 0.38 without rolling friction (issue 26)")
    p.add_argument("--quick", action="store_true",
                   help="a coarse smoke test of the chain, written to OUT/quick/ (not inputs/)")
    p.add_argument("--workers", type=int, default=None,
                   help="parallel LIGGGHTS runs (default: os.cpu_count())")
    p.add_argument("--store", default="runs", help="directory of run directories (default runs)")
    p.add_argument("--out", default="results/calibration",
                   help="tables and figures (default results/calibration)")
    p.add_argument("--calibration", default=None, metavar="FILE",
                   help="the calibration file to write (default inputs/calibrated.toml); a new "
                        "file records the model below in its [model] table")
    p.add_argument("--law", default=None, choices=("hooke", "hertz"),
                   help="normal contact law of a new calibration file (default hooke)")
    p.add_argument("--rolling-model", default=None, choices=("epsd2", "epsd3", "cdt"),
                   help="rolling-resistance model of a new calibration file (default epsd2)")
    p.add_argument("--spheres-per-clump", type=int, default=None,
                   help="clump resolution of a new calibration file (default 12)")
    p.add_argument("--shapes", default=None, help="comma-separated: clumps,spheres (default both)")
    p.add_argument("--shape-parameter", default=None, choices=("irregularity", "vertices"),
                   help="heap-shape: the faceted stones' parameter swept (default irregularity)")
    p.add_argument("--shape-values", default=None,
                   help="heap-shape: comma-separated values of --shape-parameter to sweep")
    p.add_argument("--seeds-sweep", default=None,
                   help="heap-shape: comma-separated fill seeds of the sweep's heaps")
    p.add_argument("--stone-shape", default=None, choices=("faceted-v1", "rounded-v1"),
                   help="the clumps' stone-shape preset of a new calibration file ([model]); "
                        "heap-shape calibrates faceted-v1 (inputs/calibrated-faceted-v1.toml)")
    p.add_argument("--no-tension-only", action="store_true",
                   help="drop: sweep only the no-tension mode the flume uses (skips the "
                        "limitForce-off comparison curve)")
    p.set_defaults(func=cmd_calibrate, outputs={"store": "dir", "out": "dir"}, counts=("workers",))

    p = sub.add_parser("recalibrate", help="model variants with a calibration of their own "
                                           "(contact law, clump resolution, rolling model): "
                                           "calibrate, then run the paper's 24 configurations")
    p.add_argument("names", nargs="*", help="e.g. contact_law=hertz clump_resolution=24 "
                                            "(default: every variant)")
    p.add_argument("--calibrate-only", action="store_true", help="calibrate, run no flume")
    p.add_argument("--store", default="runs")
    p.add_argument("--workers", type=int, default=None)
    p.set_defaults(func=cmd_recalibrate, outputs={"store": "dir"}, counts=("workers",))

    p = sub.add_parser("synthesize", help="measured-like data from the pipeline with effects "
                                          "planted (for testing the diagnosis)")
    p.add_argument("--effect", action="append", default=[], metavar="NAME=VALUE",
                   help="a cause switched on (repeatable); none: the baseline model")
    p.add_argument("--scenario", default="small", help="small (reduced flume) or paper")
    p.add_argument("--seed", type=int, default=1, help="packings and measurement noise")
    p.add_argument("--out", required=True, help="CSV in the schema of inputs/measured")
    p.add_argument("--truth", default=None, help="JSON with the planted effects")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--store", default="runs")
    p.set_defaults(func=cmd_synthesize, outputs={"store": "dir", "out": "file", "truth": "file"},
                   counts=("workers",))

    p = sub.add_parser("diagnose", help="what the simulation gets wrong, the cause, the gain")
    p.add_argument("--measured", default=None, help="CSV: cluster, angle_deg, offset_m, "
                   "location, test, force_N (as inputs/measured/*.csv); default: the paper's "
                   "Tables 2-3 (with --scenario paper only)")
    p.add_argument("--scenario", default="small", help="small (reduced flume) or paper")
    p.add_argument("--out", required=True, help="report directory (report.md, report.json)")
    p.add_argument("--causes", default=None, help="comma-separated subset of the registry")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--store", default="runs")
    p.set_defaults(func=cmd_diagnose, outputs={"store": "dir", "out": "dir"}, counts=("workers",))

    p = sub.add_parser("criticize", help="model criticism round 2: every cause alone, then a "
                       "forward selection of up to three, held out by cluster")
    p.add_argument("--features", default="results/diagnosis/features.csv.gz",
                   help="the features table to read, or (with --rerun) to write")
    p.add_argument("--out", default="results/diagnosis", help="report directory")
    p.add_argument("--measured", default=None, help="measured CSV (default Tables 2-3)")
    p.add_argument("--rerun", action="store_true",
                   help="recompute the features from the run store's finished flume runs, "
                        "running the campaign grid and the --variant runs that are missing")
    p.add_argument("--variant", action="append", default=None,
                   help="with --rerun: CAUSE=V1,V2,... run the grid's 24 configurations at "
                        "these values (spheres, seed 1), e.g. runout_friction=0.7,1.0")
    p.add_argument("--from-store", action="store_true",
                   help="with --rerun: only the runs already in the store (run nothing)")
    p.add_argument("--merge-store", default=None, metavar="STORE",
                   help="add the features of STORE's finished flume runs that the --features "
                        "table lacks (e.g. new variant runs), then criticize")
    p.add_argument("--store", default="runs")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--bootstrap", type=int, default=2000, help="bootstrap resamples (default 2000)")
    p.set_defaults(func=cmd_criticize, outputs={"store": "dir", "out": "dir"},
                   counts=("workers", "bootstrap"))

    p = sub.add_parser("screen", help="screen every surface's friction, restitution and "
                       "stiffness: a two-level fractional design over their plausible ranges "
                       "(32 points x the configurations of one cluster), resumable")
    p.add_argument("--cluster", default="C1", help="C1 or C2 (default C1: 12 configurations)")
    p.add_argument("--shape", default="spheres", help="spheres or clumps (default spheres)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default="results/screening", help="directory of the tables")
    p.add_argument("--store", default="runs")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--design-loads", default=None, metavar="DIR",
                   help="also the wall's design loads against the wall pad's stiffness, from "
                        "the same runs -> DIR/load_sensitivity.csv (e.g. results/design-loads)")
    p.set_defaults(func=cmd_screen, outputs={"store": "dir", "out": "dir",
                                             "design_loads": "dir"}, counts=("workers",))

    p = sub.add_parser("export", help="a finished run as a ParaView time series "
                       "(stones.pvd, meshes.pvd, pads.pvd, view.py)")
    p.add_argument("run_dir")
    p.add_argument("--out", default=None, help="directory (default RUN_DIR/paraview)")
    p.add_argument("--every", type=int, default=1, help="every Nth particle frame (default 1)")
    p.add_argument("--model", default="baseline", help="the pad model of the pressures")
    p.set_defaults(func=cmd_export, outputs={"out": "dir"}, counts=("every",))

    p = sub.add_parser("adopt", help="write a criticism's selected causes as a named model "
                       "(inputs/models/NAME.toml) with their provenance")
    p.add_argument("--report", default="results/diagnosis/report.json")
    p.add_argument("--name", default=None,
                   help="default: the next free extended-vN in inputs/models")
    p.add_argument("--version", type=int, default=None,
                   help="default: N of the name's -vN, else 1")
    p.add_argument("--out", default=None, help="file (default inputs/models/NAME.toml)")
    p.add_argument("--allow-implausible", action="store_true",
                   help="adopt even where an estimate lies outside its cause's plausible range "
                        "(diagnosis/plausible.py): the fit absorbing another error")
    p.set_defaults(func=cmd_adopt, outputs={"out": "file"})

    p = sub.add_parser("store", help="list (check) or remove (clean) broken runs and stale "
                       ".tmp-* entries of a run store")
    p.add_argument("action", choices=("check", "clean"))
    p.add_argument("--store", default="runs", help="the run store (default runs)")
    p.add_argument("--verify", action="store_true",
                   help="re-hash every file (default: where size or mtime changed)")
    p.set_defaults(func=cmd_store)

    from ..sweep.verbs import add_parsers   # init, sweep, chart (scenario files, issue 17)

    add_parsers(sub)
    return parser


def _export(run_dir, out, every, model) -> None:
    import time

    from postproc.export import export_run

    t0 = time.monotonic()
    info = export_run(run_dir, out, every=every, pad=model.pad)
    print(f"ParaView: {info['frames']} frames, {info['bytes'] / 1e6:.1f} MB in "
          f"{time.monotonic() - t0:.1f} s -> {Path(info['files']['stones']).parent}; open with "
          f"pvpython {Path(info['files']['stones']).parent / 'view.py'}")


def cmd_export(a) -> int:
    from ..models import load_model
    from ..runstore import read_record

    run_dir = Path(a.run_dir)
    read_record(run_dir)                    # a damaged or unfinished run is never read
    _export(run_dir, a.out, a.every, load_model(a.model))
    return 0


def _version_of(name: str) -> int:
    import re

    m = re.search(r"-v(\d+)$", name)
    return int(m.group(1)) if m else 1


def cmd_adopt(a) -> int:
    from ..models import MODEL_DIR, load_model, model_toml, next_model_name

    path = Path(a.report)
    if not path.exists():
        raise ReadError(f"{path}: no criticism report (flume criticize writes it)")
    try:
        report = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ReadError(f"{path}: not JSON ({exc})") from None
    if not report.get("selected"):
        raise FlumeInputError("report", str(path), "a report that selected at least one cause")
    from ..diagnosis.causes import contact_changes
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
    text = model_toml(name, version, report, str(path), contact_of=contact_changes)
    if out.exists() and out.read_text() != text:
        # an adopted model is a record other runs, charts and scenario files refer to
        raise FlumeInputError("name", name, f"a name no adopted model has: {out} exists and "
                              f"differs (the next free name is {next_model_name()})")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    model = load_model(out)                       # what was written reads back valid
    print(f"model {model.label()} -> {out}: contact {model.contact or '-'}; pads: "
          f"{model.pad.describe()}" + (f"; shape {model.shape}" if model.shape else ""))
    return 0


def cmd_screen(a) -> int:
    from ..diagnosis.screening import screen
    from ..errors import check_choice

    check_choice("cluster", a.cluster, ("C1", "C2"))
    check_choice("shape", a.shape, ("spheres", "clumps"))
    summ = screen(a.out, cluster=a.cluster, shape=a.shape, seed=a.seed, store_root=a.store,
                  workers=a.workers)
    top = summ.head(6)
    print("largest effects (RMS over the cells, in SE of an effect): " + ", ".join(
        f"{r.factor} {r.rms_effect_se:.1f}" for r in top.itertuples()) + f"; tables in {a.out}")
    if a.design_loads:
        from ..diagnosis.screening import load_sensitivity

        eff = load_sensitivity(a.design_loads, cluster=a.cluster, shape=a.shape, seed=a.seed,
                               store_root=a.store, workers=a.workers)
        allc = eff[eff["configuration"] == "all"]
        print("wall loads at wall pad stiffness high / low: " + ", ".join(
            f"{r.load} x{r.ratio_high_over_low:.2f}" for r in allc.itertuples())
            + f"; {a.design_loads}/load_sensitivity.csv")
    return 0


def cmd_criticize(a) -> int:
    from ..diagnosis import features as F
    from ..diagnosis.round2 import criticize

    if a.merge_store is not None and not Path(a.merge_store).is_dir():
        # a missing store is not an empty one: it would add nothing and say so as a success
        raise FlumeInputError("--merge-store", a.merge_store, "an existing run store directory")
    for flag, used in (("--variant", a.variant), ("--from-store", a.from_store),
                       ("--workers", a.workers is not None)):
        if used and not a.rerun:
            raise FlumeInputError(flag, getattr(a, flag[2:].replace("-", "_")),
                                  "only with --rerun (without it the features table is read)")
    if a.rerun:
        from ..diagnosis.variants import (ensure_runs, finished_flume_runs, one_run_per_scenario,
                                         parse_variants, variant_scenarios)

        variants = parse_variants(a.variant)
        if not a.from_store:
            from ..campaign.grid import paper_grid

            scenarios = paper_grid() + variant_scenarios(variants)
            failed = [(s.label, r) for s, r in ensure_runs(scenarios, store_root=a.store,
                                                           workers=a.workers)
                      if isinstance(r, Exception)]
            for label, err in failed:
                print(f"flume: run failed, left out: {label}: {err}", file=sys.stderr)
        runs, dropped = one_run_per_scenario(finished_flume_runs(a.store, paper_only=True))
        for d, kept in dropped:
            print(f"flume: {d.name} is {kept.name}'s scenario under an older deck digest: "
                  "read once", file=sys.stderr)
        if not runs:
            raise ReadError(f"{a.store}: no finished flume runs to read")
        df = F.collect_features(runs, workers=a.workers, cache_dir=Path(a.store) / ".features")
        F.write_features(df, a.features)
        print(f"features of {df['run_key'].nunique()} runs -> {a.features}")
    elif a.merge_store:
        import pandas as pd

        from ..diagnosis.variants import finished_flume_runs, scenarios_not_in

        df = F.read_features(a.features)
        new = scenarios_not_in(finished_flume_runs(a.merge_store, paper_only=True),
                               set(df["run_key"]))
        n_new = 0
        if new:
            add = F.collect_features(new, workers=a.workers,
                                     cache_dir=Path(a.merge_store) / ".features")
            add = F.new_runs_only(df, add)     # a re-run of a run already in the table: once
            n_new = add["run_key"].nunique()
            F.write_features(F.with_model_columns(pd.concat([df, add], ignore_index=True)),
                             a.features)
        print(f"features: {n_new} runs of {a.merge_store} added ({len(new) - n_new} already "
              f"in the table under another key) -> {a.features}")
    df = F.read_features(a.features)
    rep = criticize(df, a.out, measured_path=a.measured, n_boot=a.bootstrap)
    path = " -> ".join(["baseline"] + [s["cause"] for s in rep["selected"]])
    last = rep["selection_path"][-1]
    print(f"selected: {path}; held-out log-RMSE {rep['selection_path'][0]['heldout_log_rmse']:.3f}"
          f" -> {last['heldout_log_rmse']:.3f}; report: {Path(a.out) / 'report.md'}")
    return 0


def cmd_recalibrate(a) -> int:
    from ..diagnosis.recalibrated import RECALIBRATIONS, main

    known = [r.name for r in RECALIBRATIONS]
    for n in a.names:                  # an unknown name would silently select nothing
        if n not in known:
            raise FlumeInputError("variant", n, "one of " + ", ".join(known))
    argv = list(a.names) + ["--store", a.store] + (["--workers", str(a.workers)]
                                                   if a.workers else [])
    return main(argv + (["--calibrate-only"] if a.calibrate_only else []))


def cmd_synthesize(a) -> int:
    from ..diagnosis import parse_effects, synthesize
    from ..diagnosis.scenarios import get_scenario

    get_scenario(a.scenario)
    effects = parse_effects(a.effect)
    df = synthesize(effects, a.scenario, seed=a.seed, out=a.out, truth=a.truth,
                    store_root=a.store, workers=a.workers)
    print(f"{len(df)} tests in {df.groupby(['cluster', 'angle_deg', 'offset_m', 'location']).ngroups}"
          f" cells -> {a.out}" + (f" (truth: {a.truth})" if a.truth else ""))
    return 0


def cmd_diagnose(a) -> int:
    from ..diagnosis import diagnose
    from ..diagnosis.diagnose import read_measured
    from ..diagnosis.scenarios import get_scenario

    sc = get_scenario(a.scenario)
    if a.measured is None and a.scenario != "paper":
        raise FlumeInputError("--measured", None, f"a measured CSV: the default (the paper's "
                              f"Tables 2-3) has only cells of --scenario paper, not of "
                              f"{a.scenario!r} (flume synthesize makes one)")
    read_measured(a.measured, sc)          # the whole file checked before any run
    causes = [c.strip() for c in a.causes.split(",")] if a.causes is not None else None
    if causes:
        from ..diagnosis.causes import get_cause

        for c in causes:
            if not c:                        # "a,,b": an empty name is no cause
                raise FlumeInputError("--causes", a.causes, "a comma-separated list of causes")
            get_cause(c)
    rep = diagnose(a.measured, a.scenario, out_dir=a.out, causes=causes, store_root=a.store,
                   workers=a.workers)
    g = rep["gain"] or {}
    print(f"discrepancy: {'yes' if rep['discrepancy_detected'] else 'no'} "
          f"(chi2 {rep['statistic']:.1f} / {rep['dof']} cells, p = {rep['p_value']:.3g}); "
          f"best cause: {rep['best_cause']}"
          + (f" = {rep['ranking'][0]['estimate']}" if rep["best_cause"] else "")
          + (f"; gain {g['before'] - g['after']:.3f} in {g['metric']}" if g else "")
          + f"\nreport: {Path(a.out) / 'report.md'}")
    return 0


def cmd_store(a) -> int:
    from ..runstore import clean, scan

    root = Path(a.store)
    if not root.is_dir():
        raise FlumeInputError("--store", a.store, "an existing run store directory")
    entries = scan(root, verify=a.verify)
    bad = [e for e in entries if e.status != "ok"]
    for e in bad:
        print(f"{e.status:10s} {e.name}  {e.detail}")
    counts = {}
    for e in entries:
        counts[e.status] = counts.get(e.status, 0) + 1
    summary = ", ".join(f"{n} {k}" for k, n in sorted(counts.items())) or "empty"
    if a.action == "clean":
        removed = clean(root, entries)
        print(f"{root}: {summary}; removed {len(removed)} (runs in progress and finished runs "
              "are kept)")
        return 0
    n_removable = sum(e.removable for e in entries)
    print(f"{root}: {summary}" + (f"; flume store clean removes {n_removable}" if n_removable
                                  else ""))
    return 1 if n_removable else 0


# the positional arguments (named as they are, not as --options, in an error)
_POSITIONAL = ("file", "sweep_file", "sweep_dir", "run_dir", "names", "test", "action")
# OS errors of a file the user named or a disk the run writes to: one line, not a traceback
# (any other OSError is a bug and keeps its traceback)
_FILE_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM,
                errno.EISDIR, errno.ENOTDIR, errno.ENAMETOOLONG}


def _check_args(a) -> None:
    """No option is empty, counts are >= 1 and output paths writable: checked before
    anything runs or is made."""
    for name, value in vars(a).items():
        flag = name if name in _POSITIONAL else f"--{name.replace('_', '-')}"
        for v in (value if isinstance(value, list) else [value]):
            check_nonempty(flag, v)
    for name in getattr(a, "counts", ()):
        value = getattr(a, name, None)
        if value is not None:
            check_int(f"--{name}", value, 1, None)
    for name, kind in getattr(a, "outputs", {}).items():
        value = getattr(a, name, None)
        if value is not None:
            check_writable(name if name in _POSITIONAL else f"--{name}", value, kind)


class _StderrHandler(logging.Handler):
    """Warnings of the library (a damaged run set aside) as 'flume: warning: ...' lines;
    sys.stderr is looked up when written (tests redirect it)."""

    def emit(self, record):
        print(f"flume: warning: {record.getMessage()}", file=sys.stderr)


def _setup_logging() -> None:
    log = logging.getLogger("liggghts_flume")
    if not any(isinstance(h, _StderrHandler) for h in log.handlers):
        log.addHandler(_StderrHandler(logging.WARNING))
        log.propagate = False


def main(argv: list[str] | None = None) -> int:
    """``flume ARGS``: parse, check, run the verb through :func:`handled`."""
    args = build_parser().parse_args(argv)
    command = shlex.join(["flume", *(sys.argv[1:] if argv is None else argv)])

    def call():
        _check_args(args)
        return args.func(args)
    return handled(call, command)


def handled(call, command: str) -> int:
    """The one top-level handler: a project error -> its message, exit 2 (also a file that
    cannot be written: a full disk, a read-only or wrong-kind path); a LIGGGHTS failure -> its
    error line and run directory, exit 3; some runs of a study failed -> which, exit 4;
    SIGINT/SIGTERM -> what finished and how to resume, exit 130/143; anything else is a bug
    and keeps its traceback."""
    from ..interrupts import EXIT_CODES, handle_signals

    _setup_logging()
    try:
        with handle_signals():
            return call()
    except Interrupted as err:
        done = ""
        if getattr(err, "total", None) is not None:
            done = f" {err.finished} of {err.total} runs finished and are kept;"
        print(f"flume: interrupted by {err.signal_name}:{done} the run(s) in progress were "
              f"stopped; to resume, run again: {command}", file=sys.stderr)
        return EXIT_CODES.get(err.signum, 130)
    except SolverFailed as err:
        line = err.error_line or str(err).splitlines()[0]
        where = f" (run directory: {err.run_dir})" if err.run_dir is not None else ""
        print(f"flume: LIGGGHTS failed: {line}{where}", file=sys.stderr)
        return 3
    except SolverNotFound as err:
        print(f"flume: {err}", file=sys.stderr)
        return 3
    except RunsFailed as err:
        # the runs that finished are kept and their rows written; the others are listed
        print(f"flume: incomplete: {err}", file=sys.stderr)
        return 4
    except FlumeError as err:
        print(f"flume: error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        if err.errno not in _FILE_ERRNOS:
            raise
        where = err.filename if err.filename is not None else "a file"
        print(f"flume: error: {where}: {err.strerror or err} (free the space or choose "
              "another path, then run again: finished runs are kept)", file=sys.stderr)
        return 2
