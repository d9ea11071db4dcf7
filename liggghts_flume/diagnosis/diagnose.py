"""``diagnose``: the whole model criticism from a measured CSV -- the runs it needs, their
features, the joint fits, the forward selection and the report.

1. the measured CSV (schema of inputs/measured: cluster, angle_deg, offset_m, location, test,
   force_N) is read and checked against the scenario's configurations;
2. the baseline (the scenario's Scenario) runs at every measured configuration and seed, and
   each run cause among the candidates at its other grid values (the scenario's variant
   seeds); runs the store holds are reused, a run that fails is reported and its value left
   out (a failed baseline run is an error);
3. the runs' features (``features.collect_features``: each pad read by the grid of pad models)
   go to ``round2.criticize``, the same step ``flume criticize`` runs on a committed features
   table: what each cause can move before any fit (``power``), the discrepancy, every cause
   alone, the forward selection held out by the scenario's folds, the report.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import pandas as pd

from ..errors import FlumeInputError, ReadError
from . import features as F
from . import joint
from .causes import get_cause
from .scenarios import DiagnosisScenario, get_scenario

# the candidates the diagnosis tries when none are named: the four pad-model causes (features
# of the baseline runs, no runs of their own) and the stone-contact run causes of the paper's
# calibration (Table 6: friction, restitution; the rolling resistance of the heap calibration)
DEFAULT_CAUSES = ("rolling_friction", "friction", "restitution", "sensor_window",
                  "sensor_scan_rate", "sensor_response_time", "sensor_capacity")


def read_measured(path, scenario: DiagnosisScenario) -> pd.DataFrame:
    """The measured tests, every cell one of the scenario's (ReadError naming the cell)."""
    from postproc.measured import read_impact_forces

    df = read_impact_forces(path)          # None: Tables 2-3
    allowed = set(scenario.cells())
    for (c, a, o, loc), _ in df.groupby(["cluster", "angle_deg", "offset_m", "location"]):
        key = (c, float(a), round(float(o), 4), loc)
        if not any(key[0] == k[0] and math.isclose(key[1], k[1]) and math.isclose(key[2], k[2])
                   and key[3] == k[3] for k in allowed):
            raise ReadError(
                f"{path}: cell (cluster={c}, angle_deg={a:g}, offset_m={o:g}, location={loc}) "
                f"is not a configuration of scenario {scenario.name!r}; allowed cells: "
                + "; ".join(f"{k[0]} {k[1]:g} deg x={k[2]:g} m {k[3]}" for k in sorted(allowed)))
    return df


def check_causes(names) -> list[str]:
    """The candidate causes, each one the joint fits can try (FlumeInputError naming it and
    the ones allowed)."""
    allowed = [*joint.JOINT_CAUSES, *joint.CAUSE_COLUMN]
    out = []
    for n in names:
        get_cause(n)                          # an unknown name: the error lists the known ones
        if n not in allowed:
            raise FlumeInputError("cause", n, "a cause the joint fits can try (its runs differ "
                                  "from the baseline in one features column, or it is a pad "
                                  f"cause): one of {', '.join(sorted(set(allowed)))}")
        if n not in out:
            out.append(n)
    return out


def configurations(measured: pd.DataFrame) -> list[tuple[str, float, float]]:
    return sorted({(r["cluster"], float(r["angle_deg"]), float(r["offset_m"]))
                   for _, r in measured.iterrows()})


def planned_runs(sc: DiagnosisScenario, configs, causes) -> list[tuple[str, object, object]]:
    """The runs a diagnosis needs, as (kind, value, Scenario): every baseline seed of every
    configuration, then each run cause's other grid values at the variant seeds (the stone
    shape's other category included)."""
    out = [("baseline", None, sc.scenario(*cfg, s)) for cfg in configs for s in sc.seeds]
    for name in causes:
        if not (joint.is_run_cause(name) or name == "shape"):
            continue                          # a pad cause re-reads the baseline's runs
        cause = get_cause(name)
        base_v = cause.baseline(sc.base, sc.sensors)
        for v in sc.grid(cause):
            if v == base_v:
                continue
            out += [(name, v, cause.apply_run(sc.scenario(*cfg, s), v))
                    for cfg in configs for s in sc.variant_seeds]
    return out


def run_features(sc: DiagnosisScenario, configs, causes, *, store_root: str = "runs",
                 workers: int | None = None, executor=None
                 ) -> tuple[pd.DataFrame, int, list[dict]]:
    """The features of the runs ``planned_runs`` lists (run where the store lacks them, on
    ``executor``: the local pool by default, or a ``campaign.execute.DaskExecutor``), the
    number of runs, and the variant runs that failed (left out, reported); a failed baseline
    run raises."""
    from .variants import ensure_runs

    plan = planned_runs(sc, configs, causes)
    done = ensure_runs([s for _, _, s in plan], store_root=store_root, workers=workers,
                       executor=executor)
    failed, dirs = [], []
    for (kind, value, _), (scen, res) in zip(plan, done):
        if not isinstance(res, Exception):
            dirs.append(res)
            continue
        if kind == "baseline":
            raise res
        failed.append({"cause": kind, "value": value, "scenario": scen.label,
                       "error": str(getattr(res, "error_line", None) or res)[:300],
                       "run_dir": str(getattr(res, "run_dir", "") or "")})
        print(f"flume: variant run failed, left out: {scen.label}: {res}", file=sys.stderr)
    feats = F.collect_features(dirs, workers=workers, cache_dir=Path(store_root) / ".features")
    return feats, len(plan), failed


def diagnose(measured_path, scenario: str | DiagnosisScenario = "small", *,
             out_dir: Path | str | None = None, causes: list[str] | None = None,
             store_root: str = "runs", workers: int | None = None, n_boot: int = 2000,
             figures: bool = True, scheduler: str | None = None) -> dict:
    """Run the whole criticism on ``measured_path``; write ``out_dir/report.json``,
    ``report.md`` and the figures; return the report.  The runs go to the local pool
    (``workers``), or to the Dask scheduler at ``scheduler`` (tcp://host:8786; the store a
    path every worker shares, docs/many-machines.md)."""
    from ..campaign.execute import DaskExecutor
    from .round2 import criticize

    t0 = time.monotonic()
    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    names = check_causes(DEFAULT_CAUSES if causes is None else causes)
    measured = read_measured(measured_path, sc)
    executor = DaskExecutor(scheduler) if scheduler else None
    feats, n_runs, failed = run_features(sc, configurations(measured), names,
                                         store_root=store_root, workers=workers,
                                         executor=executor)
    t_runs = time.monotonic() - t0
    rep = criticize(feats, out_dir, measured_path=measured_path, n_boot=n_boot,
                    figures=figures, fold_by=sc.fold_by, candidates=names,
                    scenario=sc.name, extra={"runs": n_runs, "failed_runs": failed,
                                             "runs_wallclock_s": round(t_runs, 1)})
    rep["wallclock_s"] = round(time.monotonic() - t0, 1)
    return rep
