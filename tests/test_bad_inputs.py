"""The bad-input matrix (issue 13): every case gets one clear line and the right exit code,
before any LIGGGHTS process starts and before any directory is made.

LIGGGHTS_BINARY points at a binary that does not exist, so a case that got as far as the
solver would end in SolverNotFound (exit 3) instead of its own error; the few cases that are
valid input end exactly there, which proves they passed validation.  Nothing here runs
LIGGGHTS: the matrix is in the fast tier.
"""

from __future__ import annotations

import io
import json
import os
import re
import traceback
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

from liggghts_flume.cli import main
from liggghts_flume.sweep.rows import ROW_COLUMNS as _ROW

CALIBRATED = (Path(__file__).resolve().parent.parent / "inputs" / "calibrated.toml").read_text()
REPORT = Path(__file__).resolve().parent.parent / "results" / "diagnosis" / "report.json"
MEASURED_OK = ("cluster,angle_deg,offset_m,location,test,force_N\n"
               "C1,45,0,wall,1,80\nC1,45,0,wall,2,90\n")


def _files(root: Path) -> dict[str, Path]:
    """The bad files the cases name (made fresh in each test's directory)."""
    f = {}

    def put(name, text, mode="w"):
        p = root / "in" / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(text) if mode == "wb" else p.write_text(text)
        f[name] = p

    put("a_file", "not a directory\n")
    put("empty.toml", "")
    put("not.toml", "this is = = not toml [\n")
    put("binary.toml", bytes(range(256)) * 4, "wb")
    put("mistyped.toml", CALIBRATED.replace("[clumps.drop]", "[clump.drop]"))
    put("drip.toml", CALIBRATED.replace("[clumps.drop]", "[clumps.drip]"))
    put("no_tension.toml", CALIBRATED.replace("no_tension = true", 'no_tension = "no"', 1))
    put("cor15.toml", CALIBRATED.replace("restitution = 0.3450326727428499", "restitution = 1.5"))
    put("cor_text.toml", CALIBRATED.replace("restitution = 0.3450326727428499",
                                            'restitution = "0.34"'))
    put("unknown_key.toml", CALIBRATED.replace("no_tension = true",
                                               "no_tension = true\nrestitutoin = 0.3", 1))
    put("friction_neg.toml", CALIBRATED.replace("[clumps.heap]\nfriction = 0.38",
                                                "[clumps.heap]\nfriction = -0.38"))
    put("no_clumps.toml", re.sub(r"\[clumps\.(drop|heap)\]", r"[unused.\1]", CALIBRATED))
    put("header_only.csv", "cluster,angle_deg,offset_m,location,test,force_N\n")
    put("binary.csv", bytes(range(256)) * 8, "wb")
    put("measured_ok.csv", MEASURED_OK)
    put("bad_model.toml", "[model]\nname = 3\n[nonsense]\nx = 1\n")
    put("corrupt.json", "{not json")
    put("base_contact.toml", "[cluster]\nreduced_to = 4\n[contact]\nfriction = 0.5\n")
    run = root / "in" / "no_manifest_run"
    (run).mkdir()
    (run / "forces.txt").write_text("# t f\n0 1\n")
    f["no_manifest_run"] = run
    bad = root / "in" / "corrupt_manifest_run"
    bad.mkdir()
    (bad / "manifest.json").write_text("{\"kind\": \"flume\", ")
    f["corrupt_manifest_run"] = bad
    dam = root / "in" / "damaged_run"
    dam.mkdir()
    (dam / "forces.txt").write_text("# t wall\n0.0 1.0\n0.1 94.8\n0.2 3.0\n")
    from liggghts_flume.runstore import file_sha256
    manifest = {"kind": "flume", "key": "damaged_run", "parameters": {},
                "files": {"forces.txt": file_sha256(dam / "forces.txt")}}
    (dam / "manifest.json").write_text(json.dumps(manifest))
    (dam / "forces.txt").write_text("# t wall\n0.0 1.0\n")          # cut at a line boundary
    f["damaged_run"] = dam
    _files_29(root, put, f)
    return f


def _files_29(root: Path, put, f) -> None:
    """Issue 29's files: the faults a hostile trial found."""
    put("window_100.toml", "[sensor]\nwindow_s = 100.0\n")
    put("window_10.toml", "[sensor]\nwindow_s = 10.0\n")
    put("window_1e-9.toml", "[sensor]\nwindow_s = 1e-9\n")
    put("rate_1e9.toml", "[sensor]\nrate_hz = 1e9\n")
    put("small_box.toml", "[release]\nbox_length_m = 0.05\nbox_height_m = 0.05\n")
    put("empty.csv", "")
    put("sizes_empty.toml", '[cluster]\nname = "mine"\nsizes_csv = "empty.csv"\n')
    put("sizes_binary.toml", '[cluster]\nname = "mine"\nsizes_csv = "binary.csv"\n')
    put("foreign.csv", "a,b\n1,2\n")
    put("sweep_binary_base.toml", 'base = "binary.toml"\n')
    put("sweep_small_box.toml", 'combine = "zip"\n[base.stones]\nshape = "spheres"\n'
        '[vary]\n"release.box_length_m" = [0.05, 0.30]\n'
        '"release.box_height_m" = [0.05, 0.30]\n')
    put("report.json", REPORT.read_text())
    f["features"] = REPORT.parent / "features.csv.gz"
    put("sweep_window.toml", '[base.sensor]\nwindow_s = 100.0\n[vary]\n"wall.offset_m" = [0.0]\n')
    put("c1_only.csv", "cluster,angle_deg,offset_m,location,test,force_N\n"
        + "".join(f"C1,{a},{o},wall,{t},{80 + t}\n" for a in (30, 45, 60)
                  for o in (0.0, 0.25) for t in (1, 2, 3)))
    # sweep directories for `flume chart`
    cols = ["case", "wall.offset_m", "seed", "shape", *_ROW]
    row = dict.fromkeys(_ROW, 10.0)
    row.update(sensor="s", created_utc="2026-01-01T00:00:00+00:00", run_dir="runs/flume-x")
    sweep = {"sweep_file": "s.toml", "pad": {}, "varied": ["wall.offset_m"], "sensor": "s",
             "model": "baseline", "shape": "spheres"}
    for name, forces, sweep_json in (("sweep_negative", (-500.0, float("nan")), sweep),
                                     ("sweep_corrupt_json", (100.0, 120.0), None),
                                     ("sweep_empty_csv", None, sweep)):
        d = root / "in" / name
        d.mkdir()
        if forces is None:
            (d / "runs.csv").write_text("")
        else:
            import pandas as pd
            rows = [dict(row, case=i + 1, seed=1, shape="spheres", sensed_peak_N=v,
                         **{"wall.offset_m": 0.5 * i}) for i, v in enumerate(forces)]
            pd.DataFrame(rows, columns=cols).to_csv(d / "runs.csv", index=False)
        (d / "sweep.json").write_text("{not json" if sweep_json is None
                                      else json.dumps(sweep_json))
        f[name] = d


# (id, argv with {name} placeholders for the files above and {tmp} for the test directory,
#  exit code, a regex the first line of stderr must match)
E = r"^flume: error: "
CLI = [
    # scenario options of `run`
    ("run-cluster-C3", ["run", "--cluster", "C3"], 2, E + r"cluster='C3' is not allowed: one of 'C1', 'C2'"),
    ("run-shape", ["run", "--shape", "cubes"], 2, E + r"shape='cubes' is not allowed"),
    ("run-angle-80", ["run", "--angle", "80"], 2, E + r"slope_angle_deg=80.0 is not allowed"),
    ("run-angle-nan", ["run", "--angle", "nan"], 2, E + r"slope_angle_deg=nan is not allowed"),
    ("run-offset", ["run", "--offset", "2.0"], 2, E + r"wall_offset_m=2.0 is not allowed"),
    ("run-bed", ["run", "--bed", "bumpy"], 2, E + r"bed='bumpy' is not allowed"),
    ("run-seed-neg", ["run", "--seed", "-1"], 2, E + r"seed=-1 is not allowed"),
    ("run-seed-float", ["run", "--seed", "2.5"], 2, E + r"argument --seed: .*2\.5"),
    ("run-spc-0", ["run", "--spheres-per-clump", "0"], 2, E + r"spheres_per_clump=0 is not allowed"),
    ("run-max-time-0", ["run", "--max-time", "0"], 2, E + r"max_time_s=0.0 is not allowed"),
    ("run-max-time-100", ["run", "--max-time", "100"], 2, E + r"max_time_s=100.0 is not allowed"),
    ("run-max-time-0.5-is-valid", ["run", "--max-time", "0.5", "--store", "{tmp}/s"], 3,
     r"^flume: LIGGGHTS .*not found"),
    ("run-store-under-file", ["run", "--store", "{a_file}/runs"], 2, E + r"--store=.*is not allowed: .*writable"),
    ("run-out-under-file", ["run", "--out", "{a_file}/rep"], 2, E + r"--out=.*is not allowed: .*writable"),
    ("run-model-unknown", ["run", "--model", "nosuch"], 2, E + r"model='nosuch' is not allowed"),
    ("run-model-bad-file", ["run", "--model", "{bad_model.toml}"], 2, E + r".*bad_model.toml"),
    ("run-contact-choice", ["run", "--contact", "table7"], 2, E + r"argument --contact: .*table7"),
    ("run-calibration-missing", ["run", "--calibration", "{tmp}/nosuch.toml"], 2,
     E + r"--calibration=.*nosuch.toml.* is not allowed"),
    ("run-calibration-empty", ["run", "--calibration", "{empty.toml}"], 2,
     E + r".*empty.toml: no calibration of clumps"),
    ("run-calibration-no-shape", ["run", "--calibration", "{no_clumps.toml}"], 2,
     E + r".*no_clumps.toml: (line \d+: )?.*unused"),
    ("run-calibration-mistyped-section", ["run", "--calibration", "{mistyped.toml}"], 2,
     E + r".*mistyped.toml: line \d+: .*\[clump\b"),
    ("run-calibration-mistyped-part", ["run", "--calibration", "{drip.toml}"], 2,
     E + r".*drip.toml: line \d+: .*drip"),
    ("run-calibration-no-tension-no", ["run", "--calibration", "{no_tension.toml}"], 2,
     E + r".*no_tension.toml: line \d+: .*no_tension.*'no'.*true or false"),
    ("run-calibration-cor-1.5", ["run", "--calibration", "{cor15.toml}"], 2,
     E + r".*cor15.toml: line \d+: .*restitution.*1.5"),
    ("run-calibration-cor-text", ["run", "--calibration", "{cor_text.toml}"], 2,
     E + r".*cor_text.toml: line \d+: .*restitution.*'0.34'.*number"),
    ("run-calibration-unknown-key", ["run", "--calibration", "{unknown_key.toml}"], 2,
     E + r".*unknown_key.toml: line \d+: .*restitutoin"),
    ("run-calibration-friction-neg", ["run", "--calibration", "{friction_neg.toml}"], 2,
     E + r".*friction_neg.toml: line \d+: .*friction.*-0.38"),
    ("run-calibration-not-toml", ["run", "--calibration", "{not.toml}"], 2, E + r".*not.toml: .*TOML"),
    ("run-calibration-binary", ["run", "--calibration", "{binary.toml}"], 2, E + r".*binary.toml: .*"),
    ("run-calibration-with-table6", ["run", "--contact", "table6", "--calibration", "{empty.toml}"],
     2, E + r"--calibration=.*not with --contact table6"),
    ("run-table6-is-valid", ["run", "--contact", "table6", "--store", "{tmp}/s"], 3,
     r"^flume: LIGGGHTS .*not found"),
    ("demo-store-under-file", ["demo", "--store", "{a_file}/runs"], 2, E + r"--store=.*writable"),
    ("demo-out-under-file", ["demo", "--out", "{a_file}/demo"], 2, E + r"--out=.*writable"),
    # campaign
    ("campaign-seeds-0", ["campaign", "--small", "--seeds", "0"], 2, E + r"--seeds=0 is not allowed"),
    ("campaign-seeds-neg", ["campaign", "--seeds", "-1"], 2, E + r"--seeds=-1 is not allowed"),
    ("campaign-seeds-text", ["campaign", "--seeds", "two"], 2, E + r"argument --seeds: .*two"),
    ("campaign-workers-0", ["campaign", "--small", "--workers", "0"], 2, E + r"--workers=0 is not allowed"),
    ("campaign-workers-neg", ["campaign", "--small", "--workers", "-2"], 2, E + r"--workers=-2 is not allowed"),
    ("campaign-scheduler-malformed", ["campaign", "--small", "--scheduler", "not an address"], 2,
     E + r"--scheduler='not an address' is not allowed"),
    ("campaign-scheduler-unreachable", ["campaign", "--small", "--scheduler", "tcp://127.0.0.1:1"],
     2, E + r"--scheduler='tcp://127.0.0.1:1' is not allowed: .*(reach|refused)"),
    ("campaign-scheduler-and-workers", ["campaign", "--small", "--scheduler", "tcp://127.0.0.1:1",
                                        "--workers", "2"], 2, E + r"--workers=2 is not allowed"),
    ("campaign-out-under-file", ["campaign", "--small", "--out", "{a_file}/c"], 2, E + r"--out=.*writable"),
    ("campaign-store-under-file", ["campaign", "--small", "--store", "{a_file}/r"], 2, E + r"--store=.*writable"),
    ("campaign-from-runs-missing", ["campaign", "--from-runs", "{tmp}/nosuch.csv"], 2,
     E + r".*nosuch.csv"),
    ("campaign-from-runs-seeds", ["campaign", "--from-runs", "{tmp}/r.csv", "--seeds", "2"], 2,
     E + r"--seeds=2 is not allowed: not with --from-runs"),
    ("campaign-model-unknown", ["campaign", "--small", "--model", "nosuch"], 2, E + r"model='nosuch'"),
    ("campaign-two-models-one-shape", ["campaign", "--small", "--model", "extended-v3-spheres",
                                       "--model", "extended-v3-spheres"], 2,
     E + r"--model='extended-v3-spheres, extended-v3-spheres' is not allowed: one model, or two"),
    ("campaign-two-models-from-runs", ["campaign", "--from-runs", "{tmp}/r.csv", "--model",
                                       "extended-v3-spheres", "--model", "extended-v3-clumps"], 2,
     E + r"--model=.* is not allowed: one model for both shapes with --from-runs"),
    ("campaign-calibration-mistyped", ["campaign", "--small", "--calibration", "{mistyped.toml}"],
     2, E + r".*mistyped.toml: line \d+"),
    # diagnose, synthesize, criticize, calibrate
    ("diagnose-no-measured-small", ["diagnose", "--out", "{tmp}/d"], 2, E + r"--measured"),
    ("diagnose-scheduler-malformed", ["diagnose", "--measured", "{measured_ok.csv}", "--out",
                                      "{tmp}/d", "--scheduler", "not an address"], 2,
     E + r"--scheduler='not an address' is not allowed"),
    ("diagnose-scheduler-and-workers", ["diagnose", "--measured", "{measured_ok.csv}", "--out",
                                        "{tmp}/d", "--scheduler", "tcp://127.0.0.1:1",
                                        "--workers", "2"], 2, E + r"--workers=2 is not allowed"),
    ("diagnose-scenario-file-missing", ["diagnose", "--measured", "{measured_ok.csv}", "--out",
                                        "{tmp}/d", "--scenario", "{tmp}/nosuch.toml"], 2,
     E + r"diagnosis scenario file=.*nosuch.toml"),
    ("diagnose-header-only", ["diagnose", "--measured", "{header_only.csv}", "--out", "{tmp}/d"], 2,
     E + r".*header_only.csv: .*no (data )?rows"),
    ("diagnose-binary-csv", ["diagnose", "--measured", "{binary.csv}", "--out", "{tmp}/d"], 2,
     E + r".*binary.csv: "),
    ("diagnose-missing-csv", ["diagnose", "--measured", "{tmp}/nosuch.csv", "--out", "{tmp}/d"], 2,
     E + r".*nosuch.csv: file not found"),
    ("diagnose-workers-0", ["diagnose", "--measured", "{measured_ok.csv}", "--out", "{tmp}/d",
                            "--workers", "0"], 2, E + r"--workers=0 is not allowed"),
    ("diagnose-out-under-file", ["diagnose", "--measured", "{measured_ok.csv}", "--out",
                                 "{a_file}/d"], 2, E + r"--out=.*writable"),
    ("diagnose-scenario", ["diagnose", "--scenario", "huge", "--measured", "{measured_ok.csv}",
                           "--out", "{tmp}/d"], 2, E + r"scenario='huge' is not allowed"),
    ("diagnose-causes", ["diagnose", "--measured", "{measured_ok.csv}", "--out", "{tmp}/d",
                         "--causes", "nosuch"], 2, E + r".*nosuch"),
    ("synthesize-effect-unknown", ["synthesize", "--effect", "bogus=1", "--out", "{tmp}/m.csv"], 2,
     E + r".*bogus"),
    ("synthesize-effect-no-value", ["synthesize", "--effect", "rolling_friction", "--out",
                                    "{tmp}/m.csv"], 2, E + r"effect='rolling_friction' is not allowed"),
    ("synthesize-scenario", ["synthesize", "--scenario", "huge", "--out", "{tmp}/m.csv"], 2,
     E + r"scenario='huge'"),
    ("synthesize-out-under-file", ["synthesize", "--out", "{a_file}/m.csv"], 2, E + r"--out=.*writable"),
    ("synthesize-workers-0", ["synthesize", "--out", "{tmp}/m.csv", "--workers", "0"], 2,
     E + r"--workers=0 is not allowed"),
    ("criticize-features-missing", ["criticize", "--features", "{tmp}/nosuch.csv.gz", "--out",
                                    "{tmp}/c"], 2, E + r".*nosuch.csv.gz"),
    ("criticize-bootstrap-0", ["criticize", "--bootstrap", "0", "--out", "{tmp}/c"], 2,
     E + r"--bootstrap=0 is not allowed"),
    ("criticize-variant-without-rerun", ["criticize", "--variant", "runout_friction=0.7", "--out",
                                         "{tmp}/c"], 2, E + r"--variant=.*only with --rerun"),
    ("criticize-from-store-without-rerun", ["criticize", "--from-store", "--out", "{tmp}/c"], 2,
     E + r"--from-store=True is not allowed: only with --rerun"),
    ("criticize-out-under-file", ["criticize", "--out", "{a_file}/c"], 2, E + r"--out=.*writable"),
    ("calibrate-workers-0", ["calibrate", "drop", "--quick", "--workers", "0", "--out", "{tmp}/c"],
     2, E + r"--workers=0 is not allowed"),
    ("calibrate-store-under-file", ["calibrate", "heap", "--quick", "--store", "{a_file}/r",
                                    "--out", "{tmp}/c"], 2, E + r"--store=.*writable"),
    ("calibrate-test-choice", ["calibrate", "bake"], 2, E + r"argument test: .*bake"),
    # options a verb cannot use are not offered
    ("mesh-no-cluster", ["mesh", "--cluster", "C1"], 2, E + r"unrecognized arguments: --cluster"),
    ("mesh-no-seed", ["mesh", "--seed", "3"], 2, E + r"unrecognized arguments: --seed"),
    ("mesh-no-store", ["mesh", "--store", "x"], 2, E + r"unrecognized arguments: --store"),
    ("stones-no-angle", ["stones", "--angle", "30"], 2, E + r"unrecognized arguments: --angle"),
    ("stones-no-max-time", ["stones", "--max-time", "1"], 2, E + r"unrecognized arguments: --max-time"),
    ("stones-cluster-C3", ["stones", "--cluster", "C3"], 2, E + r"cluster='C3' is not allowed"),
    ("stones-shape", ["stones", "--shape", "cubes"], 2, E + r"shape='cubes' is not allowed"),
    ("mesh-out-under-file", ["mesh", "--out", "{a_file}/m"], 2, E + r"--out=.*writable"),
    ("mesh-angle", ["mesh", "--angle", "5"], 2, E + r"slope_angle_deg=5.0 is not allowed"),
    # run directories given by the user
    ("plot-no-manifest", ["plot", "{no_manifest_run}"], 2, E + r".*no_manifest_run.*unfinished"),
    ("plot-corrupt-manifest", ["plot", "{corrupt_manifest_run}"], 2,
     E + r".*corrupt_manifest_run.*manifest.json"),
    ("plot-damaged", ["plot", "{damaged_run}"], 2, E + r".*damaged_run.*damaged: forces.txt"),
    ("plot-missing-dir", ["plot", "{tmp}/nosuch"], 2, E + r".*nosuch"),
    ("plot-out-under-file", ["plot", "{damaged_run}", "--out", "{a_file}/r"], 2, E + r"--out=.*writable"),
    ("export-no-manifest", ["export", "{no_manifest_run}"], 2, E + r".*no_manifest_run.*unfinished"),
    ("export-damaged", ["export", "{damaged_run}"], 2, E + r".*damaged_run.*damaged: forces.txt"),
    ("export-every-0", ["export", "{damaged_run}", "--every", "0"], 2, E + r"--every=0 is not allowed"),
    ("adopt-report-missing", ["adopt", "--report", "{tmp}/nosuch.json", "--out", "{tmp}/m.toml"], 2,
     E + r".*nosuch.json"),
    ("adopt-report-corrupt", ["adopt", "--report", "{corrupt.json}", "--out", "{tmp}/m.toml"], 2,
     E + r".*corrupt.json: not JSON"),
    # the store verb
    ("campaign-base-missing", ["campaign", "--small", "--base", "{tmp}/nosuch.toml"], 2,
     E + r"--base=.*nosuch.toml.* is not allowed: an existing scenario file"),
    ("campaign-base-contact", ["campaign", "--small", "--base", "{base_contact.toml}"], 2,
     E + r"--base=.*base_contact.toml.* is not allowed: a scenario file without \[contact\] changes"),
    ("campaign-base-from-runs", ["campaign", "--from-runs", "{tmp}/r.csv", "--base",
                                 "{base_contact.toml}"], 2, E + r"--base=.* not with --from-runs"),
    ("store-verb-choice", ["store", "wipe"], 2, E + r"argument action: .*wipe"),
    ("store-missing", ["store", "check", "--store", "{tmp}/nosuch"], 2, E + r"--store=.*nosuch.*not allowed"),
    # issue 29: the faults a hostile trial found
    ("run-file-window-100", ["run", "{window_100.toml}", "--store", "{tmp}/s"], 2,
     E + r".*window_100.toml: \[sensor\] window_s=100.0 is not allowed: a number in \(0, 60\] s"),
    ("run-file-window-10", ["run", "{window_10.toml}", "--store", "{tmp}/s"], 2,
     E + r".*window_10.toml: \[sensor\] window_s=10.0 is not allowed: .*shorter than the run"),
    ("run-file-window-1e-9", ["run", "{window_1e-9.toml}", "--store", "{tmp}/s"], 2,
     E + r".*window_1e-9.toml: \[sensor\] window_s=1e-09 is not allowed: .*force series"),
    ("run-file-rate-1e9", ["run", "{rate_1e9.toml}", "--store", "{tmp}/s"], 2,
     E + r".*rate_1e9.toml: \[sensor\] rate_hz=1000000000.0 is not allowed"),
    ("run-file-release-box-too-small", ["run", "{small_box.toml}", "--store", "{tmp}/s"], 2,
     E + r".*small_box.toml: \[release\] box_length_m=0.05 is not allowed: .*cluster"),
    ("run-file-binary", ["run", "{binary.toml}", "--store", "{tmp}/s"], 2,
     E + r".*binary.toml: not a (UTF-8 )?TOML file"),
    ("run-file-sizes-empty", ["run", "{sizes_empty.toml}", "--store", "{tmp}/s"], 2,
     E + r".*\[cluster\] sizes_csv='empty.csv' is not allowed: .*empty"),
    ("run-file-sizes-binary", ["run", "{sizes_binary.toml}", "--store", "{tmp}/s"], 2,
     E + r".*\[cluster\] sizes_csv='binary.csv' is not allowed: a CSV"),
    ("run-max-time-1e-9", ["run", "--max-time", "1e-9"], 2, E + r"max_time_s=1e-09 is not allowed"),
    ("run-model-path-name", ["run", "--model", "../../x"], 2, E + r"model='../../x' is not allowed"),
    ("run-store-empty", ["run", "--store", ""], 2, E + r"--store='' is not allowed: a non-empty"),
    ("sweep-binary", ["sweep", "{binary.toml}", "--check"], 2, E + r".*binary.toml: not a"),
    ("sweep-binary-base", ["sweep", "{sweep_binary_base.toml}", "--check"], 2,
     E + r".*binary.toml: not a"),
    ("sweep-check-small-box", ["sweep", "{sweep_small_box.toml}", "--check"], 2,
     E + r".*case 1 .*\[release\] box_length_m=0.05 is not allowed"),
    ("sweep-check-window", ["sweep", "{sweep_window.toml}", "--check"], 2,
     E + r".*\[sensor\] window_s=100.0 is not allowed"),
    ("sweep-out-under-file", ["sweep", "{sweep_window.toml}", "--out", "{a_file}/o"], 2,
     E + r"--out=.*writable"),
    ("init-under-file", ["init", "{a_file}/x.toml"], 2, E + r"file=.*is not allowed: .*writable"),
    ("init-directory", ["init", "{tmp}/in", "--force"], 2, E + r"file=.*is not allowed: .*writable file"),
    ("init-empty-name", ["init", ""], 2, E + r"file='' is not allowed: a non-empty"),
    ("chart-negative-nan", ["chart", "{sweep_negative}", "--out", "{tmp}/o"], 2,
     E + r".*runs.csv: .*sensed_peak_N.*(-500|nan)"),
    ("chart-corrupt-sweep-json", ["chart", "{sweep_corrupt_json}", "--out", "{tmp}/o"], 2,
     E + r".*sweep.json: not JSON"),
    ("chart-empty-runs-csv", ["chart", "{sweep_empty_csv}", "--out", "{tmp}/o"], 2,
     E + r".*runs.csv: (empty|no rows)"),
    ("chart-out-under-file", ["chart", "{sweep_negative}", "--out", "{a_file}/o"], 2,
     E + r"--out=.*writable"),
    ("chart-out-a-file", ["chart", "{sweep_negative}", "--out", "{a_file}"], 2,
     E + r"--out=.*is not allowed: a writable directory \(.* is a file\)"),
    ("sweep-out-a-file", ["sweep", "{sweep_window.toml}", "--out", "{a_file}"], 2,
     E + r"--out=.*is not allowed: a writable directory \(.* is a file\)"),
    ("campaign-from-runs-empty", ["campaign", "--from-runs", "{empty.csv}", "--out", "{tmp}/c"], 2,
     E + r".*empty.csv: .*empty"),
    ("campaign-from-runs-foreign", ["campaign", "--from-runs", "{foreign.csv}", "--out",
                                    "{tmp}/c"], 2, E + r".*foreign.csv: .*run_dir"),
    ("recalibrate-unknown", ["recalibrate", "nosuch=1", "--store", "{tmp}/s"], 2,
     E + r"variant='nosuch=1' is not allowed: one of"),
    ("recalibrate-unknown-value", ["recalibrate", "contact_law=foo", "--store", "{tmp}/s"], 2,
     E + r"variant='contact_law=foo' is not allowed"),
    ("adopt-name-traversal", ["adopt", "--report", "{report.json}", "--name", "../../evil",
                              "--allow-implausible"], 2,
     E + r"--name='../../evil' is not allowed: a name"),
    ("adopt-name-separator", ["adopt", "--report", "{report.json}", "--name", "a/b",
                              "--allow-implausible"], 2,
     E + r"--name='a/b' is not allowed: a name"),
    ("criticize-one-cluster", ["criticize", "--measured", "{c1_only.csv}", "--features", "{features}",
                               "--out", "{tmp}/c",
                               "--bootstrap", "20"], 2,
     E + r".*c1_only.csv.* is not allowed: .*both"),
    ("criticize-merge-store-missing", ["criticize", "--merge-store", "{tmp}/nosuch", "--features",
                                       "{features}", "--out",
                                       "{tmp}/c"], 2, E + r"--merge-store=.*nosuch.*not allowed"),
    ("calibrate-shapes-empty", ["calibrate", "drop", "--quick", "--shapes", "", "--out",
                                "{tmp}/c"], 2, E + r"--shapes='' is not allowed"),
    ("calibrate-shapes-unknown", ["calibrate", "drop", "--quick", "--shapes", "cubes", "--out",
                                  "{tmp}/c"], 2, E + r"--shapes='cubes' is not allowed"),
    ("calibrate-spc-300", ["calibrate", "drop", "--quick", "--spheres-per-clump", "300",
                           "--out", "{tmp}/c"], 2, E + r"spheres_per_clump=300 is not allowed"),
    ("diagnose-causes-empty", ["diagnose", "--measured", "{measured_ok.csv}", "--out", "{tmp}/d",
                               "--causes", ""], 2, E + r"--causes='' is not allowed"),
    ("stones-seed-2e31", ["stones", "--seed", "2147483648"], 2,
     E + r"seed=2147483648 is not allowed: an integer in \[0, 2.14748e\+09\]"),
    ("stones-spheres-spc-300", ["stones", "--shape", "spheres", "--spheres-per-clump", "300"], 2,
     E + r"spheres_per_clump=300 is not allowed: an integer in \[1, 200\]"),
    ("stones-spc-300", ["stones", "--spheres-per-clump", "300"], 2,
     E + r"spheres_per_clump=300 is not allowed: an integer in \[1, 200\]"),
]


def _fill(argv, files, tmp):
    out = []
    for a in argv:
        for name, path in files.items():
            a = a.replace("{" + name + "}", str(path))
        out.append(a.replace("{tmp}", str(tmp)))
    return out


def run_cli(argv) -> tuple[object, str]:
    """(exit code or 'traceback: <type>', first line of stderr) of ``flume argv``."""
    err, out = io.StringIO(), io.StringIO()
    try:
        with redirect_stderr(err), redirect_stdout(out):
            code = main(argv)
    except SystemExit as exc:
        code = exc.code
    except BaseException as exc:             # a bug: the handler re-raises it
        code = f"traceback: {type(exc).__name__}"
        err.write(traceback.format_exception_only(exc)[-1])
    lines = [ln for ln in err.getvalue().splitlines() if ln.strip()]
    return code, (lines[0] if lines else "")


def _census(case_id, code, first, want_code, pattern):
    """Record good / partial / bad for the issue's before/after count (BAD_INPUT_CENSUS=file)."""
    path = os.environ.get("BAD_INPUT_CENSUS")
    if not path:
        return
    good = code == want_code and re.search(pattern, first) is not None
    partial = not good and code == want_code and isinstance(code, int) and code != 0
    verdict = "good" if good else "partial" if partial else "bad"
    with open(path, "a") as f:
        f.write(json.dumps({"case": case_id, "verdict": verdict, "code": str(code),
                            "first_line": first}) + "\n")


@pytest.fixture
def sandbox(tmp_path, monkeypatch):
    """A scratch working directory, no LIGGGHTS, a packing cache of its own."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("LIGGGHTS_BINARY", "no-such-liggghts-for-the-matrix")
    monkeypatch.setenv("LIGGGHTS_FLUME_CACHE", str(tmp_path / "cache"))
    return tmp_path


def _tree(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


@pytest.mark.parametrize("case_id,argv,code,pattern", CLI, ids=[c[0] for c in CLI])
def test_cli_bad_input(case_id, argv, code, pattern, sandbox):
    files = _files(sandbox)
    before = _tree(sandbox)
    got, first = run_cli(_fill(argv, files, sandbox))
    _census(case_id, got, first, code, pattern)
    assert (got, bool(re.search(pattern, first))) == (code, True), first
    # nothing made before the input was found wrong (or, for a valid case, before LIGGGHTS);
    # the packing cache is not an output
    made = {p for p in _tree(sandbox) - before if not p.startswith("cache")}
    assert not made, f"made before failing: {sorted(made)[:5]}"


# --- the Python API: the same checks, as exceptions of the project's family ---------------

def _scenario(**kw):
    from liggghts_flume.scenario import Scenario
    return Scenario(**kw)


def _control(**kw):
    from liggghts_flume.scenario import RunControl
    return RunControl(**kw)


def _contact(**kw):
    from liggghts_flume.contact import ContactModel
    return ContactModel(**kw)


def _pool(n):
    from liggghts_flume.campaign import LocalPool
    return LocalPool(n)


def _dask(address):
    from liggghts_flume.campaign import DaskExecutor
    return DaskExecutor(address)


def _small(seeds):
    from liggghts_flume.campaign import small_grid
    return small_grid(seeds=seeds)


def _calibrated(name, shape="clumps"):
    def call(files):
        from liggghts_flume.calibrated import calibrated_contact
        return calibrated_contact(shape, files[name])
    return call


def _record(name):
    def call(files):
        from liggghts_flume.runstore import read_record
        return read_record(files[name])
    return call


def _flume(**kw):
    from liggghts_flume.geometry import Flume
    return Flume(**kw)


def _campaign_empty():
    from liggghts_flume.campaign import run_campaign
    return run_campaign([])


def _execute_timeout(files):
    from liggghts_flume.runner import execute
    return execute(files["no_manifest_run"], timeout_s=0)


def _stones(name):
    from liggghts_flume.rocks import build_cluster
    return build_cluster(name, "clumps", seed=1)


API = [
    ("api-cluster-C3", lambda f: _scenario(cluster="C3"), "cluster='C3' is not allowed: one of 'C1', 'C2'"),
    ("api-n-stones-54", lambda f: _scenario(n_stones=54), "n_stones=54 is not allowed: an integer in [1, 53]"),
    ("api-n-stones-2000", lambda f: _scenario(n_stones=2000), "n_stones=2000 is not allowed"),
    ("api-n-stones-C2-100", lambda f: _scenario(cluster="C2", n_stones=100),
     "n_stones=100 is not allowed: an integer in [1, 99]"),
    ("api-n-stones-float", lambda f: _scenario(n_stones=6.0), "n_stones=6.0 is not allowed: an integer"),
    ("api-seed-float", lambda f: _scenario(seed=2.0), "seed=2.0 is not allowed: an integer"),
    ("api-seed-text", lambda f: _scenario(seed="1"), "seed='1' is not allowed: an integer"),
    ("api-seed-bool", lambda f: _scenario(seed=True), "seed=True is not allowed: an integer"),
    ("api-spc-float", lambda f: _scenario(spheres_per_clump=12.0), "spheres_per_clump=12.0 is not allowed"),
    ("api-shape", lambda f: _scenario(shape="cubes"), "shape='cubes' is not allowed"),
    ("api-flume-type", lambda f: _scenario(flume="x"), "flume='str' is not allowed"),
    ("api-contact-type", lambda f: _scenario(contact="table6"), "contact='str' is not allowed"),
    ("api-max-time-neg", lambda f: _control(max_time_s=-1), "max_time_s=-1 is not allowed"),
    ("api-min-time-above-max", lambda f: _control(max_time_s=0.5),
     "min_time_s=1.0 is not allowed: a number in [0, 0.5] s"),
    ("api-timeout-0", lambda f: _control(timeout_s=0), "timeout_s=0 is not allowed"),
    ("api-no-tension-no", lambda f: _contact(no_tension="no"), "no_tension='no' is not allowed: one of True, False"),
    ("api-friction-neg", lambda f: _contact(friction=-1), "friction=-1 is not allowed"),
    ("api-restitution-1.5", lambda f: _contact(restitution=1.5), "restitution=1.5 is not allowed"),
    ("api-pool-0", lambda f: _pool(0), "workers=0 is not allowed"),
    ("api-pool-float", lambda f: _pool(2.5), "workers=2.5 is not allowed"),
    ("api-dask-malformed", lambda f: _dask("not an address"), "scheduler='not an address' is not allowed"),
    ("api-dask-unreachable", lambda f: _dask("tcp://127.0.0.1:1"), "scheduler='tcp://127.0.0.1:1' is not allowed"),
    ("api-seeds-0", lambda f: _small(0), "seeds=0 is not allowed"),
    ("api-seeds-dup", lambda f: _small([1, 1]), "seeds=[1, 1] is not allowed"),
    ("api-campaign-empty", lambda f: _campaign_empty(), "scenarios=[] is not allowed"),
    ("api-calibration-mistyped", _calibrated("mistyped.toml"), "mistyped.toml: line"),
    ("api-calibration-no-tension", _calibrated("no_tension.toml"), "no_tension.toml: line"),
    ("api-calibration-unknown-key", _calibrated("unknown_key.toml"), "unknown_key.toml: line"),
    ("api-calibration-not-toml", _calibrated("not.toml"), "not.toml: not valid TOML"),
    ("api-read-record-no-manifest", _record("no_manifest_run"), "unfinished: no manifest.json"),
    ("api-read-record-corrupt", _record("corrupt_manifest_run"), "corrupt_manifest_run"),
    ("api-read-record-damaged", _record("damaged_run"), "damaged_run"),
    ("api-flume-angle", lambda f: _flume(slope_angle_deg=80), "slope_angle_deg=80 is not allowed"),
    ("api-execute-timeout-0", _execute_timeout, "timeout_s=0 is not allowed"),
    ("api-stones-C3", lambda f: _stones("C3"), "cluster='C3' is not allowed"),
]


@pytest.mark.parametrize("case_id,call,first", API, ids=[c[0] for c in API])
def test_api_bad_input(case_id, call, first, sandbox):
    from liggghts_flume import errors

    # (the tuple: so that the before-picture census runs on code without FlumeError)
    FlumeError = getattr(errors, "FlumeError", (errors.FlumeInputError, errors.ReadError))
    files = _files(sandbox)
    try:
        call(files)
        got, line = "no error", ""
    except FlumeError as exc:
        got, line = 2, (str(exc).splitlines() or [""])[0]
    except Exception as exc:                      # noqa: BLE001 - the census counts these
        got, line = f"{type(exc).__name__}", (str(exc).splitlines() or [""])[0]
    _census(case_id, got, line, 2, re.escape(first))
    assert got == 2, f"{got}: {line}"
    assert line.startswith(first) or first in line, line


def test_the_reliability_page_counts_the_matrix_as_it_is():
    readme = (Path(__file__).resolve().parent.parent / "docs" / "reliability.md").read_text()
    m = re.search(r"`tests/test_bad_inputs.py` holds (\d+) cases \((\d+) command lines, "
                  r"(\d+) API\s+calls\)", readme)
    assert m, "docs/reliability.md names the matrix's size"
    assert tuple(map(int, m.groups())) == (len(CLI) + len(API), len(CLI), len(API))
    assert len({c[0] for c in CLI + API}) == len(CLI) + len(API)       # ids are unique


def test_a_corrupt_packing_cache_entry_is_packed_again_with_a_warning(sandbox, capsys):
    # issue 13: a truncated pickle in the cache broke every clump command until deleted
    args = ["stones", "--cluster", "C1", "--spheres-per-clump", "4"]    # a quicker packing
    assert main(args) == 0
    table = capsys.readouterr().out
    entries = sorted((sandbox / "cache").glob("packing-*.pkl"))
    assert entries
    for e in entries:
        e.write_bytes(e.read_bytes()[:40])
    from liggghts_flume.rocks import cluster
    cluster._PACK_CACHE.clear()                   # as a new process
    assert main(args) == 0
    out = capsys.readouterr()
    assert out.out == table                       # the same templates
    assert out.err.startswith("flume: warning: packing cache entry ")
    assert re.search(r"is unreadable \(\w+\): packing again", out.err)


# --- the top-level handler: a solver failure, a bug ------------------------------------

@pytest.mark.liggghts
def test_a_liggghts_failure_is_its_error_line_and_run_directory(tmp_path, capsys):
    from liggghts_flume.cli import handled
    from liggghts_flume.runner import execute

    (tmp_path / "in.liggghts").write_text("units si\nthis_is_not_a_command 1 2\n")
    assert handled(lambda: execute(tmp_path), "flume test") == 3
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1
    assert re.match(r"^flume: LIGGGHTS failed: ERROR: .*this_is_not_a_command", err[0]), err[0]
    assert err[0].endswith(f"(run directory: {tmp_path})")


def test_anything_else_is_a_bug_and_keeps_its_traceback(capsys):
    from liggghts_flume.cli import handled

    with pytest.raises(ZeroDivisionError):
        handled(lambda: 1 / 0, "flume test")
    with pytest.raises(KeyError):                 # not a user error: no "flume: error:" line
        handled(lambda: {}["x"], "flume test")
    assert capsys.readouterr().err == ""
