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
from dataclasses import dataclass
from pathlib import Path

from ..calibration import (ROOT, DropPlan, HeapPlan, calibrate_drop, calibrate_heap,
                           calibrated_contact, calibration_model, read_calibrated,
                           start_calibration_file)
from ..errors import FlumeInputError
from ..scenario import Scenario


@dataclass(frozen=True)
class Recalibration:
    """One re-calibrated model variant: the cause it is a value of, the value, its file."""

    cause: str
    value: object
    file: str                          # relative to the repository root
    model: tuple[tuple[str, object], ...]
    shapes: tuple[str, ...]

    @property
    def path(self) -> Path:
        return ROOT / self.file

    @property
    def name(self) -> str:
        return f"{self.cause}={self.value}"


RECALIBRATIONS = (
    Recalibration("contact_law", "hertz", "inputs/calibrated-hertz.toml",
                  (("normal_law", "hertz"),), ("spheres", "clumps")),
    Recalibration("clump_resolution", 24, "inputs/calibrated-clumps24.toml",
                  (("spheres_per_clump", 24),), ("clumps",)),
    Recalibration("rolling_model", "epsd3", "inputs/calibrated-epsd3.toml",
                  (("rolling_model", "epsd3"),), ("clumps",)),
    Recalibration("rolling_model", "cdt", "inputs/calibrated-cdt.toml",
                  (("rolling_model", "cdt"),), ("clumps",)),
    Recalibration("clump_resolution", 48, "inputs/calibrated-clumps48.toml",
                  (("spheres_per_clump", 48),), ("clumps",)),
)


def recalibration(cause: str, value) -> Recalibration:
    for r in RECALIBRATIONS:
        if r.cause == cause and r.value == value:
            return r
    known = ", ".join(r.name for r in RECALIBRATIONS if r.cause == cause)
    raise FlumeInputError(cause, value, f"one of the re-calibrated variants ({known})")


def recalibrated_scenario(scenario: Scenario, rec: Recalibration) -> Scenario:
    """``scenario`` with ``rec``'s calibrated contact and clump resolution (spheres keep
    the default resolution: it does not describe a sphere)."""
    if scenario.shape not in rec.shapes:
        raise FlumeInputError(rec.cause, rec.value,
                              f"a variant calibrated for {', '.join(rec.shapes)}, "
                              f"not {scenario.shape}")
    if not calibrated(rec):
        raise FlumeInputError(rec.cause, rec.value,
                              f"a calibrated variant: {rec.file} lacks its drop and heap "
                              "calibration (python -m liggghts_flume.diagnosis.recalibrated "
                              f"{rec.name} --calibrate-only makes it)")
    m = calibration_model(rec.path)
    changes = {"contact": calibrated_contact(scenario.shape, rec.path)}
    if scenario.shape == "clumps":
        changes["spheres_per_clump"] = int(m["spheres_per_clump"])
    return scenario.replace(**changes)


def calibrated(rec: Recalibration) -> bool:
    """Both tests of every shape of ``rec`` are in its file (the final drop included)."""
    data = read_calibrated(rec.path)
    return all("drop" in data.get(s, {}) and "heap" in data.get(s, {})
               and data[s]["drop"].get("rolling_friction") == data[s]["heap"]["rolling_friction"]
               for s in rec.shapes)


def calibrate(rec: Recalibration, *, store_root: str = "runs", workers: int | None = None
              ) -> dict:
    """Drop, heap, drop again (as ``make calibrate``) into ``rec``'s file."""
    start_calibration_file(rec.path, dict(rec.model))
    n = int(calibration_model(rec.path)["spheres_per_clump"])
    out = ROOT / "results" / "calibration" / rec.file.split("/")[-1].removesuffix(".toml")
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
    from ..campaign.grid import ANGLES_DEG, CLUSTERS, OFFSETS_M, cell_scenario

    return [recalibrated_scenario(cell_scenario(Scenario(), c, a, o, shape, s), rec)
            for shape in rec.shapes for c in CLUSTERS for a in ANGLES_DEG for o in OFFSETS_M
            for s in seeds]


def main(argv=None) -> int:
    from .variants import ensure_runs

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("names", nargs="*", help="variants, e.g. contact_law=hertz (default all)")
    p.add_argument("--store", default="runs")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--calibrate-only", action="store_true")
    a = p.parse_args(argv)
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
