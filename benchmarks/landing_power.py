"""Power and false inclusion of the criticism for a surface property planted in real runs.

A planted landing pads' restitution (drawn over its plausible range, diagnosis/plausible.py)
on the ``landing`` scenario (diagnosis/scenarios.py: walls set back 0.20-0.30 m at 30/45/60
deg, held out by slope angle), with the candidates a pad fit could use to absorb it (the pad's
window, scan rate and capacity).  Each draw: three new packings a configuration with the
property planted (and the same packings without it, for its effect in standard errors of a
three-test cell mean), read by the baseline pad times the lab's scatter; only that CSV reaches
the criticism.  It records what a hidden-effect test would assert, without asserting it (the
method does not pass yet: docs/criticism.md, Round 7):

* above the bar: the restitution kept first (and its estimate); below: nothing kept;
* never a cause that was not planted, unless the report says it is not told apart from it.

    .venv/bin/python benchmarks/landing_power.py --draws 10 [--seeds 3051,3115] [--store DIR]
      -> benchmarks/landing_power.csv (one row a draw, appended: a resumable record)
"""

from __future__ import annotations

import argparse
import random
import sys
import tempfile
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CAUSE = "landing_pads_restitution"
CANDIDATES = [CAUSE, "sensor_window", "sensor_scan_rate", "sensor_capacity"]


def one_draw(seed: int, store: str) -> dict:
    from liggghts_flume.diagnosis.causes import get_cause
    from liggghts_flume.diagnosis.round2 import criticize
    from liggghts_flume.diagnosis.scenarios import get_scenario
    from tests import test_criticism_hidden as H

    sc = get_scenario("landing")
    cause = get_cause(CAUSE)
    base_value = cause.baseline(sc.base, sc.sensors)
    feats = H._features(store, sc, [CAUSE])
    value = random.Random(seed).uniform(cause.plausible.lo, cause.plausible.hi)
    with tempfile.TemporaryDirectory() as tmp:
        measured, runs = H._synthesized(store, sc, {CAUSE: value}, seed, Path(tmp) / "m.csv")
        _, unplanted = H._synthesized(store, sc, {}, seed, Path(tmp) / "none.csv")
        effect = H._run_effect_in_se(runs, unplanted)
        rep = criticize(feats, Path(tmp) / "report", measured_path=measured,
                        fold_by="angle_deg", candidates=CANDIDATES, figures=False)
    kept = [c for st in rep["steps"] if st["kept"] for c in st["added_causes"]]
    invented = [c for st in rep["steps"] if st["kept"] for c in st["added_causes"]
                if c != CAUSE and CAUSE not in st["tied_singles"]]
    est = {s["cause"]: s["estimate"] for s in rep["selected"]}
    first = rep["steps"][0]
    return {"seed": seed, "variant_seeds": len(sc.variant_seeds), "value": round(value, 4),
            "baseline": round(base_value, 4),
            "effect_se": round(effect, 3), "kept": "+".join(kept) or "nothing",
            "invented": "+".join(invented), "estimate": est.get(CAUSE),
            "step1_lead": first["added"], "step1_kept": first["kept"],
            "step1_gain_low": min(first["gain_low_one_sided"].values()),
            "step1_not_separated_from": "+".join(first.get("not_separated_from", []))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--draws", type=int, default=10, help="fresh draws (besides --seeds)")
    ap.add_argument("--seeds", default="", help="comma-separated seeds to replay")
    ap.add_argument("--store", default=str(ROOT / "runs"))
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "landing_power.csv"))
    a = ap.parse_args(argv)
    seeds = [int(s) for s in a.seeds.split(",") if s.strip()]
    seeds += [random.SystemRandom().randrange(10 ** 5) for _ in range(a.draws)]
    out = Path(a.out)
    for seed in seeds:
        row = one_draw(seed, a.store)
        print(row, flush=True)
        pd.DataFrame([row]).to_csv(out, mode="a", header=not out.exists(), index=False)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
