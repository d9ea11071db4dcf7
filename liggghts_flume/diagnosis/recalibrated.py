"""Model variants that need their own calibration: another normal contact law, clump
resolution or rolling-resistance model changes what the drop and heap tests give, so each
variant is re-calibrated by the same tests (``calibration.calibrate_drop`` /
``calibrate_heap``, the path ``make calibrate`` takes: drop, heap, drop again) into a file of
its own, and its flume runs take that file's contact.  The criticism then compares each
variant, at its own calibration, with the baseline at the default one (issue 15, items 4-5).

``python -m liggghts_flume.diagnosis.recalibrated [NAME ...]`` calibrates what is missing and
runs the paper's 24 configurations of each variant (seed 1); both are resumable (finished runs
are reused from the store, a calibration whose file has both sections is not redone).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..calibrated import calibration_model, start_calibration_file
from ..calibration import DropPlan, HeapPlan, calibrate_drop, calibrate_heap
from ..campaign.grid import ANGLES_DEG, CLUSTERS, OFFSETS_M, cell_scenario
from ..scenario import Scenario
from ..recalibrated_scenarios import calibrated, recalibrated_scenario
from ..recalibration_files import RECALIBRATIONS, Recalibration
from .variants import ensure_runs


def calibrate(rec: Recalibration, *, store_root: str = "runs", workers: int | None = None
              ) -> dict:
    """Drop, heap, drop again (as ``make calibrate``) into ``rec``'s file."""
    start_calibration_file(rec.path, dict(rec.model))
    n = int(calibration_model(rec.path)["spheres_per_clump"])
    out = Path("results") / "calibration" / rec.file.split("/")[-1].removesuffix(".toml")
    drop = DropPlan(shapes=rec.shapes, modes=(True,), spheres_per_clump=n)
    heap = HeapPlan(shapes=rec.shapes, spheres_per_clump=n)
    t0 = time.monotonic()
    calibrate_drop(drop, store_root=store_root, workers=workers, out_dir=out, path=rec.path)
    calibrate_heap(heap, store_root=store_root, workers=workers, out_dir=out, path=rec.path)
    res = calibrate_drop(drop, store_root=store_root, workers=workers, out_dir=out,
                         path=rec.path)
    return {"name": rec.name, "wallclock_s": time.monotonic() - t0, "drop": res["shapes"]}


def variant_grid(rec: Recalibration, seeds=(1,)) -> list[Scenario]:
    """The paper's 24 configurations of each of ``rec``'s shapes at its calibration."""
    return [recalibrated_scenario(cell_scenario(Scenario(), c, a, o, shape, s), rec)
            for shape in rec.shapes for c in CLUSTERS for a in ANGLES_DEG for o in OFFSETS_M
            for s in seeds]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("names", nargs="*", help="variants, e.g. contact_law=hertz (default all)")
    p.add_argument("--store", default="runs")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--calibrate-only", action="store_true")
    a = p.parse_args(argv)
    unknown = [n for n in a.names if n not in {r.name for r in RECALIBRATIONS}]
    if unknown:
        p.error(f"unknown variant {unknown[0]!r} (one of "
                + ", ".join(r.name for r in RECALIBRATIONS) + ")")
    recs = [r for r in RECALIBRATIONS if not a.names or r.name in a.names]
    for r in recs:
        t0 = time.monotonic()
        if not calibrated(r):
            print(f"[{r.name}] calibrating into {r.file}", flush=True)
            calibrate(r, store_root=a.store, workers=a.workers)
        if a.calibrate_only:
            continue
        out = ensure_runs(variant_grid(r), store_root=a.store, workers=a.workers)
        bad = [sc.label for sc, res in out if isinstance(res, BaseException)]
        print(f"[{r.name}] {len(out) - len(bad)} runs finished, {len(bad)} failed "
              f"({', '.join(bad) or 'none'}) in {time.monotonic() - t0:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
