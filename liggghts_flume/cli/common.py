"""What several verbs share: the scenario and contact options, the Scenario they ask
for, the report and ParaView export of a run, and the checks of every verb's arguments."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import FlumeInputError, check_int, check_nonempty, check_writable


def scenario_args(p: argparse.ArgumentParser, parts=("flume", "stones", "run")) -> None:
    """The scenario options; a verb gets only the ``parts`` it uses (mesh: the flume's,
    stones: the cluster's, run: all)."""
    g = p.add_argument_group("scenario (defaults: the paper's C1, 45 deg, wall at the toe)")
    if "stones" in parts:
        g.add_argument("--cluster", default="C1", help="Table 1 cluster: C1 or C2 (default C1)")
        g.add_argument("--shape", default="clumps", help="clumps or spheres (default clumps)")
    if "flume" in parts:
        g.add_argument("--angle", type=float, default=45.0,
                       help="slope angle, deg (10-75; default 45)")
        g.add_argument("--offset", type=float, default=0.0,
                       help="wall offset from the toe, m (paper: 0, 0.25, 0.40, 0.60; default 0)")
        g.add_argument("--bed", default="perforated",
                       help="perforated or smooth (default perforated)")
    if "stones" in parts:
        g.add_argument("--seed", type=int, default=1, help="random seed of the cluster (default 1)")
        g.add_argument("--spheres-per-clump", type=int, default=None,
                       help="clump resolution (default: the stone shape's calibrated one, 12 "
                            "for rounded-v1, 24 for faceted-v1)")
        g.add_argument("--stone-shape", default="rounded-v1",
                       help="the clumps' stone shape: rounded-v1 (the smooth stones of "
                            "results/campaign, default) or faceted-v1 (the heap-calibrated "
                            "faceted stones of issue 26)")
    if "run" not in parts:
        return
    contact_args(g)
    g.add_argument("--max-time", type=float, default=4.0,
                   help="end time after the door opens, s, unless at rest before (default 4)")
    g.add_argument("--store", default="runs", help="directory of run directories (default runs)")
    g.add_argument("--model", default="default",
                   help="default (the shape's best validated adopted model: the lowest "
                        "held-out error of those with plausible values; the baseline when "
                        "--contact table6 or --calibration is given), baseline (calibrated "
                        "contact, assumed pads), a name in inputs/models (e.g. "
                        "extended-v3-clumps) or a .toml file")
    g.add_argument("--export", action="store_true",
                   help="also write the ParaView time series (RUN_DIR/paraview)")


def contact_args(g) -> None:
    """The contact options: in the scenario group of run and deck, and campaign's own."""
    g.add_argument("--contact", choices=("calibrated", "table6"), default="calibrated",
                   help="calibrated: the drop/heap calibration of the shape (an error if there is "
                        "none); table6: the paper's Table 6 values, uncalibrated")
    g.add_argument("--calibration", default=None, metavar="FILE",
                   help="the calibration file (default inputs/calibrated.toml)")
    g.add_argument("--verify", action="store_true",
                   help="re-hash every file of a finished run before reusing it (default: the "
                        "hash only where a file's size or mtime changed)")


def contact_for(a, shape: str):
    """The ContactModel the options ask for, or None for the default (inputs/calibrated.toml,
    which the Scenario checks itself)."""
    from ..contact import ContactModel

    choice, path = getattr(a, "contact", "calibrated"), getattr(a, "calibration", None)
    if choice == "table6":
        if path is not None:
            raise FlumeInputError("--calibration", path, "not with --contact table6")
        return ContactModel()
    if path is None:
        return None
    from ..calfile import require
    from ..calibrated import calibrated_contact, read_calibrated

    if not Path(path).is_file():
        raise FlumeInputError("--calibration", path, "an existing calibration file (TOML, as "
                              "inputs/calibrated.toml)")
    require(read_calibrated(path), shape, path)
    return calibrated_contact(shape, path)


def scenario_from_args(a):
    """The Scenario the scenario options ask for (run, deck, demo)."""
    from ..geometry import Flume
    from ..scenario import RunControl, Scenario

    flume = Flume(slope_angle_deg=a.angle, wall_offset_m=a.offset, bed=a.bed)
    # min_time_s (1 s) may not exceed the end time: --max-time 0.5 lowers it too
    control = RunControl(max_time_s=a.max_time,
                         min_time_s=min(RunControl.min_time_s, a.max_time))
    return Scenario(flume=flume, cluster=a.cluster, shape=a.shape, seed=a.seed,
                    spheres_per_clump=a.spheres_per_clump, control=control,
                    stone_shape=a.stone_shape, contact=contact_for(a, a.shape))


def report_run(run_dir: Path, out: Path, model=None, response_times_s=None,
               shape: str | None = None) -> int:
    """A finished run's summary and figures written to ``out`` and its headline numbers
    printed (run, plot, demo and, through sweep.verbs.run_file, ``flume run FILE``), with
    the model's measured error band (``models.error_band``) beside the sensed force."""
    from postproc.report import flume_report
    from postproc.run_files import RunFiles

    from ..models import FlumeModel, error_band

    model = FlumeModel() if model is None else model
    params = RunFiles(run_dir).read_manifest()["parameters"]
    shape = shape or params.get("shape")
    band = error_band(model, shape) if shape in ("spheres", "clumps") else None
    summary = flume_report(run_dir, out, pad=model.pad, model_label=model.label(),
                           response_times_s=response_times_s, error_band=band)
    meas = ""
    n_stones = params.get("n_stones")
    if n_stones is not None:       # a reduced cluster: the lab's value is of the full one
        meas = f"   (a reduced cluster of {n_stones} stones: no lab value to compare)"
    elif summary["measured_mean_N"] is not None:
        meas = (f"   measured {summary['measured_mean_N']:.1f} ± {summary['measured_sd_N']:.1f} N "
                f"(Table 2, 3 tests)")
    print(f"impact force on the wall (sensed): {summary['impact_force_N']:.1f} N{meas}")
    b = summary["error_band"]
    print(f"model {model.label()}: " + (
        f"measured error ×/÷ {b['factor']:.2f} (held-out log-RMSE {b['heldout_log_rmse']:.3f} "
        f"against Tables 2-3; {b['source']}): {b['impact_force_lo_N']:.0f}-"
        f"{b['impact_force_hi_N']:.0f} N" if b else
        "no measured error band (no validation scored this model and pad for this shape)"))
    print(f"raw peak force: {summary['raw_peak_force_N'] + 0.0:.1f} N; stones inserted "
          f"{summary['n_stones_inserted']}, lost {summary['n_stones_lost']}; "
          f"LIGGGHTS wall-clock {summary['wallclock_s']:.0f} s")
    loads = summary["design_loads"]["loads"]
    avg = [k for k in loads if k.startswith("averaged_peak_")]
    print("design loads (the DEM's wall force, not a pad reading): impulse "
          f"{loads['impulse_Ns']:.1f} N s; peak averaged over "
          + ", ".join(f"{k[len('averaged_peak_'):-2]} {loads[k]:.0f} N" for k in avg)
          + ("; energy past the toe: none (the wall stands at the toe) "
             if loads["impact_energy_J"] is None else
             f"; energy past the toe {loads['impact_energy_J']:.1f} J ")
          + "(validated by the seed scatter and their sensitivity to the wall's contact "
          "stiffness, results/design-loads/; the sensed force by the pad comparison)")
    print(f"summary and figures: {out}")
    return 0


def export_paraview(run_dir, out, every, model) -> None:
    """A finished run's ParaView time series, and how to open it, printed (export, and
    run and campaign with --export)."""
    import time

    from postproc.export import export_run

    t0 = time.monotonic()
    info = export_run(run_dir, out, every=every, pad=model.pad)
    print(f"ParaView: {info['frames']} frames, {info['bytes'] / 1e6:.1f} MB in "
          f"{time.monotonic() - t0:.1f} s -> {Path(info['files']['stones']).parent}; open with "
          f"pvpython {Path(info['files']['stones']).parent / 'view.py'}")


# the positional arguments (named as they are, not as --options, in an error)
_POSITIONAL = ("file", "sweep_file", "sweep_dir", "run_dir", "names", "test", "action")


def check_args(a) -> None:
    """No option is empty, counts are >= 1 and output paths writable: checked before
    anything runs or is made."""
    for name, value in vars(a).items():
        flag = name if name in _POSITIONAL else f"--{name.replace('_', '-')}"
        for v in (value if isinstance(value, list) else [value]):
            check_nonempty(flag, v)
    for name in getattr(a, "counts", ()):
        value = getattr(a, name, None)
        if value is not None:
            check_int(f"--{name}", value, 1, None)
    for name, kind in getattr(a, "outputs", {}).items():
        value = getattr(a, name, None)
        if value is not None:
            check_writable(name if name in _POSITIONAL else f"--{name}", value, kind)
