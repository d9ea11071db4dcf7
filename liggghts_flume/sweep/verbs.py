"""The CLI verbs of scenario files and sweeps: ``flume init``, ``flume run FILE``,
``flume sweep``, ``flume chart`` (liggghts_flume/cli only registers them)."""

from __future__ import annotations

from pathlib import Path

from ..errors import FlumeInputError

# the run verb's scenario flags and their defaults: with a FILE they must stay unset
RUN_FLAG_DEFAULTS = {"cluster": "C1", "shape": "clumps", "angle": 45.0, "offset": 0.0,
                     "bed": "perforated", "seed": 1, "spheres_per_clump": None, "max_time": 4.0,
                     "stone_shape": "rounded-v1",
                     "model": "default"}


def add_parsers(sub) -> None:
    p = sub.add_parser("init", help="write a commented scenario file of the paper's default case")
    p.add_argument("file", help="the scenario file to write (.toml)")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")
    p.set_defaults(func=cmd_init, outputs={"file": "file"})

    p = sub.add_parser("sweep", help="run a sweep file: a base scenario, values to vary, "
                       "seeds (resumable) -> OUT/runs.csv")
    p.add_argument("sweep_file")
    p.add_argument("--out", default=None, help="sweep directory (default results/<file stem>)")
    p.add_argument("--store", default=None, help="run store (default: the file's, else runs)")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: the "
                   "file's, else one per core)")
    p.add_argument("--scheduler", default=None, help="a Dask scheduler address instead")
    p.add_argument("--check", action="store_true", help="validate every case, run nothing")
    p.set_defaults(func=cmd_sweep, outputs={"out": "dir", "store": "dir"}, counts=("workers",))

    p = sub.add_parser("chart", help="the design chart of a sweep directory (PNG, CSV, caption)")
    p.add_argument("sweep_dir")
    p.add_argument("--force", default="load-20ms",
                   choices=("load-5ms", "load-20ms", "load-50ms", "sensed", "raw"),
                   help="load-Tms: the wall force's peak averaged over a structural response "
                        "time T (default load-20ms, a design load); sensed: the pad model's "
                        "reading (what was validated); raw: the contact peak")
    p.add_argument("--out", default=None, help="directory (default SWEEP_DIR)")
    p.set_defaults(func=cmd_chart, outputs={"out": "dir"})


def cmd_init(a) -> int:
    from ..atomic import write_text
    from ..scenario_file import default_file_text, load_scenario_file

    path = Path(a.file)
    if path.exists() and not a.force:
        raise FlumeInputError("file", str(path), "a path that does not exist yet (or --force)")
    # atomic: a full disk leaves no 0-byte file (an empty scenario file is the default case,
    # so half a file would read back as a valid, different scenario)
    write_text(path, default_file_text())
    sf = load_scenario_file(path)            # what was written reads back valid
    print(f"scenario file {path}: {sf.scenario.label}; edit it, then: flume run {path}")
    return 0


def run_file(a, report) -> int:
    """``flume run FILE``: ``report(run_dir, out, model)`` is cli.common.report_run."""
    from ..runstore import read_record
    from ..scenario_file import load_scenario_file
    from .run_file import run_scenario

    changed = [f"--{k.replace('_', '-')}" for k, v in RUN_FLAG_DEFAULTS.items()
               if getattr(a, k) != v]
    if changed:
        raise FlumeInputError("run FILE", ", ".join(changed),
                              "no scenario flags with a file (put them in the file)")
    from ..runstore import RunStore

    sf = load_scenario_file(a.file)
    # --verify re-hashes every file of a run that is reused (issue 29: it was dropped here)
    run_dir = run_scenario(sf, RunStore(a.store, verify=a.verify))
    rec = read_record(run_dir)
    print(f"run directory: {run_dir} (from {a.file}; model {sf.model.label()}; pads: "
          f"{sf.pad.describe()}); repeat with: flume run {run_dir / 'scenario.toml'}")
    model = sf.model
    if model.pad != sf.pad:
        import dataclasses

        model = dataclasses.replace(model, pad=sf.pad)
    rc = report(rec.path, Path(a.out) if a.out else rec.path / "report", model)
    return rc


def cmd_sweep(a) -> int:
    from .plan import executor_for, load_sweep, run_sweep

    plan = load_sweep(a.sweep_file)
    n_cases = len(plan.cases) // len(plan.seeds)
    print(f"sweep {a.sweep_file}: {n_cases} case(s) x {len(plan.seeds)} seed(s) = "
          f"{len(plan.cases)} runs; varied: {', '.join(plan.varied_keys) or 'nothing'} "
          f"({plan.combine}); shape {plan.base.scenario.shape}; model {plan.base.model.label()}; "
          f"pads: {plan.base.pad.describe()}")
    if a.check:
        for c in plan.cases:
            print(f"  {c.label}: {c.scenario_file.scenario.label}")
        return 0
    out = Path(a.out) if a.out else Path("results") / Path(a.sweep_file).stem
    executor = executor_for(plan, a.workers, a.scheduler)
    facts = run_sweep(plan, out, store=a.store, executor=executor)
    print(f"{facts['computed']} run(s) computed, {facts['reused']} reused, "
          f"{facts['wallclock_s']:.0f} s on {facts['executor']}; table: {out / 'runs.csv'}; "
          f"chart: flume chart {out}")
    return 0


def cmd_chart(a) -> int:
    from postproc.design_chart import design_chart

    res = design_chart(a.sweep_dir, a.out, force=a.force)
    bands = "; ".join(
        f"{shape}: error band ×/÷ {b['factor']:.2f} (held-out log-RMSE "
        f"{b['heldout_log_rmse']:.3f}, {b['source']})" if b else
        f"{shape}: no validated error band for this pad model" for shape, b in res["bands"].items())
    print(f"chart: {res['png']}; numbers: {res['csv']}; caption: {res['caption']}; {bands}")
    return 0
