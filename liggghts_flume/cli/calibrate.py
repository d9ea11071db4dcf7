"""``flume calibrate`` (the drop and heap tests -> a calibration file) and ``flume
recalibrate`` (model variants, each calibrated, then run on the paper's configurations)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ..constants import MAX_SPHERES_PER_CLUMP
from ..errors import FlumeInputError, check_int


def add_parsers(sub) -> None:
    p = sub.add_parser("calibrate", help="drop or heap test calibration (Tables 4, 5) -> "
                                         "inputs/calibrated.toml")
    p.add_argument("test", choices=("drop", "heap", "heap-shape"),
                   help="drop: damping (Table 4, Fig. 10); heap: friction (Table 5, Fig. 12), "
                        "with the drop's damping; heap-shape: the clumps' angularity (faceted "
                        "stones, vertices) at friction 0.38 without rolling friction (issue 26)")
    p.add_argument("--quick", action="store_true",
                   help="a coarse smoke test of the chain, written to OUT/quick/ (not inputs/)")
    p.add_argument("--workers", type=int, default=None,
                   help="parallel LIGGGHTS runs (default: os.cpu_count())")
    p.add_argument("--store", default="runs", help="directory of run directories (default runs)")
    p.add_argument("--out", default="results/calibration",
                   help="tables and figures (default results/calibration)")
    p.add_argument("--calibration", default=None, metavar="FILE",
                   help="the calibration file to write (default inputs/calibrated.toml); a new "
                        "file records the model below in its [model] table")
    p.add_argument("--law", default=None, choices=("hooke", "hertz"),
                   help="normal contact law of a new calibration file (default hooke)")
    p.add_argument("--rolling-model", default=None, choices=("epsd2", "epsd3", "cdt"),
                   help="rolling-resistance model of a new calibration file (default epsd2)")
    p.add_argument("--spheres-per-clump", type=int, default=None,
                   help="clump resolution of a new calibration file (default 12)")
    p.add_argument("--shapes", default=None, help="comma-separated: clumps,spheres (default both)")
    p.add_argument("--shape-parameter", default=None, choices=("irregularity", "vertices"),
                   help="heap-shape: the faceted stones' parameter swept (default irregularity)")
    p.add_argument("--shape-values", default=None,
                   help="heap-shape: comma-separated values of --shape-parameter to sweep")
    p.add_argument("--seeds-sweep", default=None,
                   help="heap-shape: comma-separated fill seeds of the sweep's heaps")
    p.add_argument("--stone-shape", default=None, choices=("faceted-v1", "rounded-v1"),
                   help="the clumps' stone-shape preset of a new calibration file ([model]); "
                        "heap-shape calibrates faceted-v1 (inputs/calibrated-faceted-v1.toml)")
    p.add_argument("--no-tension-only", action="store_true",
                   help="drop: sweep only the no-tension mode the flume uses (skips the "
                        "limitForce-off comparison curve)")
    p.set_defaults(func=cmd_calibrate, outputs={"store": "dir", "out": "dir"}, counts=("workers",))

    p = sub.add_parser("recalibrate", help="model variants with a calibration of their own "
                                           "(contact law, clump resolution, rolling model): "
                                           "calibrate, then run the paper's 24 configurations")
    p.add_argument("names", nargs="*", help="e.g. contact_law=hertz clump_resolution=24 "
                                            "(default: every variant)")
    p.add_argument("--calibrate-only", action="store_true", help="calibrate, run no flume")
    p.add_argument("--store", default="runs")
    p.add_argument("--workers", type=int, default=None)
    p.set_defaults(func=cmd_recalibrate, outputs={"store": "dir"}, counts=("workers",))


def cmd_calibrate(a) -> int:
    from .. import calibrated
    from .. import calibration as cal

    out, path = Path(a.out), a.calibration
    if a.quick:                              # a smoke test never replaces inputs/calibrated.toml
        out = out / "quick"
        path = out / "calibrated.toml"
    shapes = calibrated.SHAPES
    if a.shapes is not None:
        shapes = tuple(x.strip() for x in a.shapes.split(","))
        for x in shapes:
            if x not in calibrated.SHAPES:
                raise FlumeInputError("--shapes", a.shapes, "a comma-separated list of "
                                      + ", ".join(calibrated.SHAPES))
    if a.spheres_per_clump is not None:          # checked before the file is started
        check_int("spheres_per_clump", a.spheres_per_clump, 1, MAX_SPHERES_PER_CLUMP)
    model = {"normal_law": a.law, "rolling_model": a.rolling_model,
             "spheres_per_clump": a.spheres_per_clump, "stone_shape": a.stone_shape}
    if path is not None:
        calibrated.start_calibration_file(path, {k: v for k, v in model.items() if v is not None})
    elif any(v is not None for v in model.values()):
        raise FlumeInputError("--law/--rolling-model/--spheres-per-clump", model,
                              "with --calibration FILE (inputs/calibrated.toml is the "
                              "default model's)")
    n_clump = calibrated.calibration_model(path)["spheres_per_clump"]
    if a.test == "drop":
        plan = cal.DropPlan.quick() if a.quick else cal.DropPlan()
        plan = dataclasses.replace(plan, shapes=shapes, spheres_per_clump=n_clump,
                                   modes=(True,) if a.no_tension_only else plan.modes)
        res = cal.calibrate_drop(plan, store_root=a.store, workers=a.workers, out_dir=out,
                                 path=path)
        for shape, s in res["shapes"].items():
            print(f"{shape:8s} damping ratio {s['damping_ratio']:.4f} (input COR "
                  f"{s['restitution']:.4f}, limitForce on) -> simulated COR "
                  f"{s['simulated_cor']:.3f} ± {s['simulated_cor_sd']:.3f} "
                  f"(n = {s['simulated_cor_n']}); target 0.30 ± 0.01; paper 0.28, Eq. 19 "
                  f"{s['eq19_damping_ratio']:.3f}, limitForce off "
                  f"{s['damping_ratio_tension_mode']:.3f}")
    elif a.test == "heap-shape":
        if calibrated.calibration_model(path).get("stone_shape") != "faceted-v1":
            raise FlumeInputError("--calibration", path or "inputs/calibrated.toml",
                                  "a calibration file of the faceted-v1 stones ([model] "
                                  "stone_shape = \"faceted-v1\", e.g. --calibration "
                                  "inputs/calibrated-faceted-v1.toml --stone-shape faceted-v1)")
        plan = cal.ShapeHeapPlan.quick() if a.quick else cal.ShapeHeapPlan()
        changes = {"spheres_per_clump": n_clump}
        if a.shape_parameter:
            changes["parameter"] = a.shape_parameter
        if a.shape_values:
            changes["values"] = tuple((int if a.shape_parameter == "vertices" else float)(v)
                                      for v in a.shape_values.split(","))
        if a.seeds_sweep:
            changes["seeds"] = tuple(int(v) for v in a.seeds_sweep.split(","))
        plan = dataclasses.replace(plan, **changes)
        res = cal.calibrate_shape_heap(plan, store_root=a.store, workers=a.workers, out_dir=out,
                                       path=path)
        s = res["shapes"]["clumps"]
        print(f"clumps   stone shape {s['stone_shape']}, friction {s['friction']:.4f}, rolling "
              f"friction {s['rolling_friction']:.4f} -> repose {s['simulated_repose_deg']:.2f} "
              f"± {s['simulated_repose_sem_deg']:.2f} deg (SEM, n = {s['simulated_repose_n']}); "
              f"target 26.2 ± 0.46")
    else:
        plan = cal.HeapPlan.quick() if a.quick else cal.HeapPlan()
        plan = dataclasses.replace(plan, shapes=shapes, spheres_per_clump=n_clump)
        res = cal.calibrate_heap(plan, store_root=a.store, workers=a.workers, out_dir=out,
                                 path=path)
        for shape, s in res["shapes"].items():
            roll = f", rolling friction {s['rolling_friction']:.4f}" if s["rolling_friction"] else ""
            print(f"{shape:8s} friction {s['friction']:.4f}{roll} -> repose "
                  f"{s['simulated_repose_deg']:.2f} ± {s['simulated_repose_sd_deg']:.2f} deg "
                  f"(n = {s['simulated_repose_n']}); target 26.2 ± 0.46; paper 0.38")
    print(f"{res['runs']} runs ({res['computed']} computed now, the others from {a.store}/) in "
          f"{res['wallclock_s']:.0f} s; {res['toml']}; tables and figures in {out}")
    return 0


def cmd_recalibrate(a) -> int:
    from ..diagnosis.recalibrated import main
    from ..recalibration_files import RECALIBRATIONS

    known = [r.name for r in RECALIBRATIONS]
    for n in a.names:                  # an unknown name would silently select nothing
        if n not in known:
            raise FlumeInputError("variant", n, "one of " + ", ".join(known))
    argv = list(a.names) + ["--store", a.store] + (["--workers", str(a.workers)]
                                                   if a.workers else [])
    return main(argv + (["--calibrate-only"] if a.calibrate_only else []))
