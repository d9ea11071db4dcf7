"""``synthesize``: measured-like data from the pipeline with effects planted.

Each cell gets three tests, as in the lab.  Each test is its own flume run (a new random
packing, as the lab packed its stones afresh for every test: seeds
``DiagnosisScenario.synthetic_seeds(seed, i)`` for the i-th configuration, never the
baseline's and never another configuration's) with the
effects switched on, read by the pad model with the pad effects switched on (the expected
peak over the frame phase, as the criticism's features read every run), times a
lognormal measurement error whose SD is the relative scatter of the paper's tests (Tables 2-3,
pooled in log: ``MEASURED_LOG_SD``).  The CSV has the schema of inputs/measured and says
nothing of the effects; they go to the truth file only.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import FlumeInputError, check_int
from .causes import get_cause
from .predict import run_and_observe
from .scenarios import DiagnosisScenario, get_scenario
from .stats import log_force, pooled_variance


def measured_log_sd() -> float:
    """Pooled single-test SD of log force over the 42 cells of Tables 2-3."""
    from postproc.measured import read_impact_forces

    df = read_impact_forces()
    s2, _ = pooled_variance([log_force(g["force_N"]) for _, g in
                             df.groupby(["cluster", "angle_deg", "offset_m", "location"])])
    return math.sqrt(s2)


def parse_effects(items: list[str] | None) -> dict:
    """``["rolling_friction=0.3", "bed=smooth"]`` -> {name: value}, each checked."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise FlumeInputError("effect", item, "NAME=VALUE, e.g. rolling_friction=0.3")
        name, raw = (s.strip() for s in item.split("=", 1))
        c = get_cause(name)
        value = raw if c.kind == "categorical" else _number(name, raw)
        if name in out:
            raise FlumeInputError("effect", item, "each cause at most once")
        out[name] = c.check(value)
    return out


def _number(name, raw):
    try:
        return float(raw)
    except ValueError:
        raise FlumeInputError(name, raw, "a number") from None


def synthesize(effects: dict, scenario: str | DiagnosisScenario = "small", *, seed: int = 1,
               out: Path | str, truth: Path | str | None = None, store_root: str = "runs",
               workers: int | None = None) -> pd.DataFrame:
    """Write the synthetic measured CSV (and the truth JSON); return the tests."""
    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    seed = check_int("seed", seed, 0, 10**6)
    effects = {k: get_cause(k).check(v) for k, v in (effects or {}).items()}
    sensors = sc.sensors
    for name, v in effects.items():
        sensors = get_cause(name).apply_sensor(sensors, v)
    test_seeds = {cfg: sc.synthetic_seeds(seed, i) for i, cfg in enumerate(sc.configurations)}
    jobs, keys = [], []
    for cfg in sc.configurations:
        for test, s in enumerate(test_seeds[cfg], 1):
            scen = sc.scenario(*cfg, s)
            for name, v in effects.items():
                scen = get_cause(name).apply_run(scen, v)
            jobs.append((scen, (sensors,)))
            keys.append((cfg, test))
    results = run_and_observe(jobs, store_root=store_root, workers=workers,
                              desc="synthetic tests")
    sd = measured_log_sd()
    rng = np.random.default_rng(seed)
    rows = []
    for (cfg, test), res in zip(keys, results):
        ob = res["observations"][0]
        for loc in sc.locations(cfg[2]):
            f = ob[loc] * math.exp(rng.normal(0.0, sd))
            rows.append({"cluster": cfg[0], "angle_deg": cfg[1], "offset_m": cfg[2],
                         "location": loc, "test": test, "force_N": round(f, 3)})
    df = pd.DataFrame(rows).sort_values(["cluster", "angle_deg", "offset_m", "location",
                                         "test"])
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    with open(tmp, "w") as fh:
        fh.write(f"# synthetic impact forces (liggghts-flume synthesize, scenario {sc.name}, "
                 f"seed {seed}); force in N\n")
        df.to_csv(fh, index=False)
    tmp.replace(out)
    if truth is not None:
        Path(truth).write_text(json.dumps(
            {"effects": effects, "scenario": sc.name, "seed": seed,
             "test_seeds": [{"configuration": list(cfg), "seeds": list(v)}
                            for cfg, v in test_seeds.items()],
             "measurement_log_sd": sd,
             "run_dirs": [r["run_dir"] for r in results]}, indent=2))
    return df
