"""Calibration from the laboratory tests: drop tests (Table 4) and heap tests (Table 5).

A study beside ``campaign/`` and ``diagnosis/``: it runs experiments and writes what it finds
into the calibration file, which ``liggghts_flume.calibrated`` reads (that loader runs
nothing, so the low layers need no import of this package).

* ``plans``: what a sweep runs (``DropPlan``, ``HeapPlan``) and the paper's targets;
* ``pool``: the process pool and its workers (one run -> a row of the sweep table);
* ``fits``: the monotone fit of a sweep and where it crosses the target;
* ``drop``, ``heap``: ``calibrate_drop`` and ``calibrate_heap`` (``flume calibrate drop|heap``);
* ``shape_heap``: ``calibrate_shape_heap``, the clumps' angularity on the heap test
  (``flume calibrate heap-shape``, issue 26).

Every sweep point is one run directory under ``runs/`` (``RunStore``: cached, so a re-run skips
finished points), run in parallel (one LIGGGHTS per worker: multisphere LIGGGHTS is serial),
with a progress bar.  The input reproducing the target is found by interpolation on the sweep
and *checked by a run at that input* (refined by secant steps until within tolerance); the
achieved value of that last run is what ``simulated_cor`` / ``simulated_repose_deg`` report.
Tables (CSV) and figures (the analogs of Figs. 10 and 12) go to ``results/calibration/``.
"""

from .drop import calibrate_drop
from .fits import crossing, monotone, secant
from .heap import calibrate_heap
from .plans import (PAPER_DAMPING_RATIO, PAPER_FRICTION, TARGET_COR, TARGET_COR_SD,
                    TARGET_REPOSE_DEG, TARGET_REPOSE_SD_DEG, DropPlan, HeapPlan, ShapeHeapPlan)
from .shape_heap import calibrate_shape_heap
from .pool import default_workers, run_parallel

__all__ = ["calibrate_drop", "calibrate_heap", "calibrate_shape_heap", "ShapeHeapPlan", "crossing", "monotone", "secant", "DropPlan",
           "HeapPlan", "default_workers", "run_parallel", "PAPER_DAMPING_RATIO",
           "PAPER_FRICTION", "TARGET_COR", "TARGET_COR_SD", "TARGET_REPOSE_DEG",
           "TARGET_REPOSE_SD_DEG"]
