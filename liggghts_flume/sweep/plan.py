"""Sweep files: a base scenario, the values to vary, seeds per case; run resumably.

A sweep file (TOML)::

    base = "my-flume.toml"          # a scenario file, relative to this file ...
    # [base.flume] ...              # ... or the scenario inline, as [base.<section>] tables
    seeds = 3                       # seeds 1..3 for every case, or a list: [1, 2, 5]
    combine = "product"             # "product" of the lists, or "zip" (lists of one length)
    [vary]                          # any scenario-file key, as "section.key" = [values]
    "wall.offset_m" = [0.5, 1.0, 1.5, 2.0]
    [run]                           # optional: where and how
    workers = 2                     # local processes (default: one per core) ...
    # scheduler = "tcp://host:8786" # ... or a Dask scheduler (campaign.execute.DaskExecutor)
    store = "runs"                  # the run store, relative to the current directory

Every case and seed is a scenario file's document with the values put in, validated like a
file (errors name the sweep file, the case and the key).  The runs go through the campaign's
executors (:mod:`..campaign.execute`); a finished run is never recomputed, so a killed sweep
resumes where it stopped.  ``runs.csv`` (one row per run: the varied values, the seed and
:func:`.rows.sweep_row`) is written when every run was tried, with sweep.json; the rows so far
are in runs.in-progress.csv while it runs.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from ..atomic import write_text
from ..campaign.execute import DaskExecutor, LocalPool
from ..campaign.results import (finish_in_progress, write_csv_atomic, write_in_progress,
                                write_json_atomic)
from ..errors import FlumeInputError, RunsFailed, check_choice, check_int
from ..runstore import RunStore, start_stamp_utc
from ..scenario_file import SECTIONS, ScenarioFile, canonical_toml, read_toml, scenario_from_dict
from .rows import ROW_COLUMNS, sweep_row

SWEEP_KEYS = ("base", "seeds", "combine", "vary", "run")
RUN_KEYS = ("workers", "scheduler", "store")


@dataclass(frozen=True)
class SweepCase:
    index: int
    values: dict                # "section.key" -> value
    seed: int
    scenario_file: ScenarioFile

    @property
    def label(self) -> str:
        v = ", ".join(f"{k} = {x}" for k, x in self.values.items())
        return f"case {self.index} ({v}), seed {self.seed}"


@dataclass(frozen=True)
class SweepPlan:
    path: Path
    text: str
    base: ScenarioFile
    vary: dict                  # "section.key" -> list of values
    combine: str
    seeds: tuple[int, ...]
    cases: tuple[SweepCase, ...]
    run: dict = field(default_factory=dict)

    @property
    def varied_keys(self) -> list[str]:
        return list(self.vary)


def _seeds(value, where: str) -> tuple[int, ...]:
    if isinstance(value, int) and not isinstance(value, bool):
        return tuple(range(1, check_int(f"{where}: seeds", value, 1, 1000) + 1))
    if (isinstance(value, list) and value and len(set(value)) == len(value)
            and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in value)):
        return tuple(value)
    raise FlumeInputError(f"{where}: seeds", value, "a count >= 1 or a list of distinct seeds >= 0")


def load_sweep(path: Path | str) -> SweepPlan:
    """Read and validate a sweep file and every case it makes."""
    path, text, doc = read_toml(path, "sweep file")
    where = str(path)
    for key in doc:
        if key not in SWEEP_KEYS:
            raise FlumeInputError(f"{where}: key", key, ", ".join(SWEEP_KEYS))
    base_doc, base_dir, base_path, base_text = _base(doc.get("base"), path)
    base = scenario_from_dict(copy.deepcopy(base_doc), where=f"{where}: base",
                              base_dir=base_dir, path=base_path, text=base_text)
    seeds = _seeds(doc.get("seeds", 1), where)
    combine = check_choice(f"{where}: combine", doc.get("combine", "product"), ("product", "zip"))
    vary = doc.get("vary", {})
    if not isinstance(vary, dict):
        raise FlumeInputError(f"{where}: vary", vary, 'a table of "section.key" = [values]')
    for key, values in vary.items():
        sec, _, name = key.partition(".")
        if sec not in SECTIONS or name not in SECTIONS[sec]:
            raise FlumeInputError(f"{where}: [vary] key", key,
                                  'a scenario-file key "section.key", e.g. "wall.offset_m"')
        if key == "cluster.seed":
            raise FlumeInputError(f"{where}: [vary] key", key, "not the seed (use seeds = ...)")
        if not isinstance(values, list) or not values:
            raise FlumeInputError(f"{where}: [vary] {key}", values, "a non-empty list of values")
    if combine == "zip" and len({len(v) for v in vary.values()}) > 1:
        raise FlumeInputError(f"{where}: combine", "zip",
                              "lists of one length in [vary] (got "
                              + ", ".join(f"{k}: {len(v)}" for k, v in vary.items()) + ")")
    run = doc.get("run", {})
    for key in run:
        if key not in RUN_KEYS:
            raise FlumeInputError(f"{where}: [run] key", key, ", ".join(RUN_KEYS))
    keys = list(vary)
    combos = (list(zip(*vary.values())) if combine == "zip"
              else list(itertools.product(*vary.values()))) if keys else [()]
    cases = []
    for i, combo in enumerate(combos, start=1):
        values = dict(zip(keys, combo))
        for seed in seeds:
            d = copy.deepcopy(base_doc)
            for key, v in values.items():
                sec, _, name = key.partition(".")
                d.setdefault(sec, {})[name] = v
            d.setdefault("cluster", {})["seed"] = seed
            label = f"case {i} ({_fmt(values)}) seed {seed}"
            sf = scenario_from_dict(d, where=f"{where}: {label}", base_dir=base_dir)
            # what a run's manifest embeds: the sweep file and this case, every value explicit
            sf = dataclasses.replace(sf, path=path, text=f"# {label} of the sweep {path}\n"
                                     + canonical_toml(sf))
            cases.append(SweepCase(i, values, seed, sf))
    return SweepPlan(path, text, base, dict(vary), combine, seeds, tuple(cases), dict(run))


def _fmt(values: dict) -> str:
    return ", ".join(f"{k} = {v}" for k, v in values.items()) or "base"


def _base(base, path: Path):
    if isinstance(base, str):
        p = Path(base)
        p = p if p.is_absolute() else path.parent / p
        if not p.is_file():
            raise FlumeInputError(f"{path}: base", base, f"a scenario file (looked for {p})")
        _, text, doc = read_toml(p, f"{path}: base")
        return doc, p.parent, p, text
    if isinstance(base, dict):
        return base, path.parent, None, ""
    raise FlumeInputError(f"{path}: base", base,
                          "a scenario file's path or [base.<section>] tables")


def sweep_task(sf: ScenarioFile, store_root: str, profile=None) -> dict:
    """The one task of every executor: run (or reuse) the case, return its row."""
    from .run_file import run_scenario

    run_dir = run_scenario(sf, RunStore(store_root), profile=profile, progress=False)
    return sweep_row(run_dir, sf.pad)


def executor_for(plan: SweepPlan, workers: int | None = None, scheduler: str | None = None):
    scheduler = scheduler or plan.run.get("scheduler")
    if scheduler:
        return DaskExecutor(scheduler)
    return LocalPool(workers if workers is not None else plan.run.get("workers"))


def run_sweep(plan: SweepPlan, out: Path | str, *, store: Path | str | None = None,
              executor=None, profile=None, progress: bool = True) -> dict:
    """Every case and seed of ``plan`` (finished runs reused); writes OUT/runs.csv and
    OUT/sweep.json.  Returns the sweep's facts; raises RuntimeError after writing the rows
    of the runs that finished if any failed."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    store_root = str(Path(store or plan.run.get("store", "runs")).resolve())
    executor = executor or executor_for(plan)
    started = start_stamp_utc()        # a run made before it is reused, after it computed
    t0 = time.monotonic()
    rows, failures = [], []
    calls = [(c.scenario_file, store_root, profile) for c in plan.cases]
    bar = None
    if progress:
        from ..progress import counter

        bar = counter(len(calls), "sweep")
    for i, row, err in executor.map_unordered(sweep_task, calls):
        if bar is not None:
            bar.update(1)
        case = plan.cases[i]
        if err is not None:
            if not isinstance(err, Exception):
                raise err
            failures.append({"case": case.index, "seed": case.seed, "label": case.label,
                             "error": f"{type(err).__name__}: {(str(err).splitlines() or [''])[0]}"})
        else:
            rows.append({"case": case.index, **case.values, "seed": case.seed,
                         "shape": case.scenario_file.scenario.shape,
                         **dict(row, run_dir=_display_path(row["run_dir"]))})
        write_in_progress(_table(rows, plan), out)
    if bar is not None:
        bar.close()
    # the sweep's files together, once every run was tried: a runs.csv there is a finished one
    write_text(out / "sweep.toml", plan.text)
    write_text(out / "base-scenario.toml", canonical_toml(plan.base))
    write_csv_atomic(_table(rows, plan), out / "runs.csv")
    wall = time.monotonic() - t0
    computed = sum(r["created_utc"] >= started for r in rows)
    facts = {"sweep_file": str(plan.path), "cases": len(plan.cases) // len(plan.seeds),
             "seeds": list(plan.seeds), "runs": len(plan.cases), "varied": plan.varied_keys,
             "combine": plan.combine, "computed": int(computed),
             "reused": len(rows) - int(computed), "failed": failures,
             "wallclock_s": round(wall, 1), "executor": repr(executor),
             "sensor": plan.base.pad.describe(), "pad": dataclasses.asdict(plan.base.pad),
             "model": plan.base.model.label(),
             "model_source": plan.base.model.source,
             # each shape's cases may run under their own model (the default is the shape's)
             "model_by_shape": {c.scenario_file.scenario.shape: {
                 "model": c.scenario_file.model.label(), "source": c.scenario_file.model.source,
                 "pad": dataclasses.asdict(c.scenario_file.pad)} for c in plan.cases},
             "shape": plan.base.scenario.shape, "started_utc": started,
             "store": store_root}
    write_json_atomic(facts, out / "sweep.json")
    finish_in_progress(out)
    if failures:
        raise RunsFailed(f"{len(failures)} of {len(plan.cases)} runs failed (the others' rows "
                         f"in {out / 'runs.csv'}):\n"
                         + "\n".join(f"  {f['label']}: {f['error']}" for f in failures), failures)
    return facts


def _display_path(path: str) -> str:
    """Relative to the current directory (a committed table names no machine's paths)."""
    try:
        return os.path.relpath(path)
    except ValueError:
        return path


def _table(rows: list[dict], plan: SweepPlan) -> pd.DataFrame:
    cols = ["case", *plan.varied_keys, "seed", "shape", *ROW_COLUMNS]
    df = pd.DataFrame(rows, columns=cols)
    return df.sort_values(["case", "seed"]).reset_index(drop=True)
