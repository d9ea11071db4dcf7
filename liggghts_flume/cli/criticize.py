"""``flume criticize``: model criticism round 2 from the features table (optionally
recomputed from the run store first)."""

from __future__ import annotations

import sys
from pathlib import Path

from ..errors import FlumeInputError, ReadError


def add_parser(sub) -> None:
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


def cmd_criticize(a) -> int:
    from ..diagnosis import features as F
    from ..diagnosis.round2 import criticize
    from .diagnose import summary_line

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
    print(summary_line(rep) + f"\nreport: {Path(a.out) / 'report.md'}")
    return 0
