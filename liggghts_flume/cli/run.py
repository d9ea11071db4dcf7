"""One flume case: ``flume run`` (flags or a scenario file), ``flume deck`` (its inputs
only), ``flume plot`` (the report of a finished run), ``flume demo`` (the default case)."""

from __future__ import annotations

from pathlib import Path

from ..errors import FlumeInputError
from .common import export_paraview, report_run, scenario_args, scenario_from_args


def add_parsers(sub) -> None:
    p = sub.add_parser("run", help="run one flume case (reuses a finished run)")
    p.add_argument("file", nargs="?", default=None,
                   help="a scenario file (flume init writes one); instead of the flags")
    scenario_args(p)
    p.add_argument("--out", default=None, help="report directory (default RUN_DIR/report)")
    p.add_argument("--response-times", default=None, metavar="S,S,...",
                   help="structural response times (s) the wall force is averaged over for "
                        "the design loads (default 0.005,0.02,0.05)")
    p.set_defaults(func=cmd_run, outputs={"store": "dir", "out": "dir"})

    p = sub.add_parser("deck", help="write one flume case's inputs (deck, meshes, stones) "
                                    "without running LIGGGHTS")
    scenario_args(p)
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
    p.add_argument("--model", default="default",
                   help="default (the clumps' best validated adopted model), baseline, or an "
                        "adopted model (inputs/models/NAME.toml or a file)")
    p.set_defaults(func=cmd_demo, outputs={"store": "dir", "out": "dir"})


def cmd_run(a) -> int:
    from ..experiments.flume import run_flume
    from ..recalibrated_scenarios import apply_model, resolve_model
    from ..runstore import RunStore

    if getattr(a, "file", None):
        from ..sweep.verbs import run_file

        rc = run_file(a, report_run)
        if a.export:
            from ..runstore import read_record
            from ..scenario_file import load_scenario_file
            from ..sweep.run_file import run_scenario

            sf = load_scenario_file(a.file)
            store = RunStore(a.store, verify=a.verify)
            export_paraview(read_record(run_scenario(sf, store), verify=a.verify).path, None,
                            1, sf.model)
        return rc
    scenario = scenario_from_args(a)
    model, why = resolve_model(a.model, a.shape, scenario=scenario)
    scenario = apply_model(model, scenario)
    model.pad.check_run(scenario.control)      # the model's pads can read this run
    print(f"model: {model.label()}" + (f" ({why})" if why else ""))
    record = run_flume(scenario, store=RunStore(a.store, verify=getattr(a, "verify", False)))
    print(f"run directory: {record.path} (model: {model.label()})")
    rc = report_run(record.path, Path(a.out) if a.out else record.path / "report", model,
                    response_times_s=_response_times(a), shape=scenario.shape)
    if getattr(a, "export", False):
        export_paraview(record.path, None, 1, model)
    return rc


def cmd_deck(a) -> int:
    """The inputs of one flume run (deck, meshes, stone templates) without running LIGGGHTS:
    what ``flume run`` would give the solver, to read or to run by hand."""
    from ..experiments.flume import write_flume_inputs
    from ..recalibrated_scenarios import apply_model, resolve_model

    scenario = scenario_from_args(a)
    model, why = resolve_model(a.model, a.shape, scenario=scenario)
    scenario = apply_model(model, scenario)
    print(f"model: {model.label()}" + (f" ({why})" if why else ""))
    out = Path(a.out)
    if out.exists() and any(out.iterdir()):
        raise FlumeInputError("--out", a.out, "a new or empty directory")
    write_flume_inputs(scenario, out)
    print(f"{out / 'settle.in'} and {out / 'in.liggghts'}: the settling and the release of "
          f"{scenario.label} (model {model.label()}; contact: {scenario.contact_model.source}); "
          f"run them with: "
          f"cd {out} && liggghts -in settle.in && liggghts -in in.liggghts")
    return 0


def cmd_plot(a) -> int:
    from ..models import load_model
    from ..runstore import read_record

    read_record(a.run_dir)                  # a damaged or unfinished run is never read
    return report_run(Path(a.run_dir), Path(a.out) if a.out else Path(a.run_dir) / "report",
                      load_model(a.model))


def cmd_demo(a) -> int:
    a.cluster, a.shape, a.angle, a.offset, a.bed = "C1", "clumps", 45.0, 0.0, "perforated"
    a.seed, a.spheres_per_clump, a.max_time, a.stone_shape = 1, None, 4.0, "rounded-v1"
    a.contact, a.calibration, a.verify, a.export = "calibrated", None, False, False
    print("demo: C1 (53 stones, 8 kg), 45 deg, wall at the toe, clumps, perforated bed")
    return cmd_run(a)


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
