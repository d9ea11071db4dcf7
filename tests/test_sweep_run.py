"""A small real sweep through `flume sweep`, `flume run RUN_DIR/scenario.toml` and `flume chart`.

Four C1 stones as spheres on a 1.0 m chute at 30 deg (Table 6 contact, so that they roll: the
calibrated rolling friction can stop so few stones short of a wall), the wall at 0.10 and
0.30 m, one seed: two LIGGGHTS runs of about 10-20 s each.
"""

import json
import math
import shutil

import pandas as pd
import pytest

from liggghts_flume.cli import main
from liggghts_flume.runstore import read_record
from postproc.design_chart import REPORT

pytestmark = [pytest.mark.liggghts,
              pytest.mark.skipif(shutil.which("liggghts") is None,
                                 reason="LIGGGHTS not installed (make system-deps)")]

BASE = """\
[flume]
slope_angle_deg = 30.0
slope_length_m = 1.0
[release]
box_length_m = 0.3
[pads]
base_pad_length_m = 0.05
[cluster]
reduced_to = 4
seed = 3
[stones]
shape = "spheres"
[contact]
base = "table6"
[control]
settle_time_s = 0.5
max_time_s = 1.5
min_time_s = 0.8
quench_time_s = 0.3
"""
SWEEP = """\
base = "base.toml"
seeds = [3]
[vary]
"wall.offset_m" = [0.1, 0.3]
"""


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    (d / "base.toml").write_text(BASE)
    (d / "sweep.toml").write_text(SWEEP)
    out, store = d / "out", d / "runs"
    assert main(["sweep", str(d / "sweep.toml"), "--out", str(out), "--store", str(store),
                 "--workers", "2"]) == 0
    return d, out, store


def test_one_tidy_row_per_run_with_what_the_wall_felt(swept):
    _, out, _ = swept
    runs = pd.read_csv(out / "runs.csv")
    assert list(runs["wall.offset_m"]) == [0.1, 0.3]
    assert (runs["n_stones"] == 4).all()
    assert runs["cluster_mass_kg"].to_numpy() == pytest.approx(8.0 * 4 / 53, rel=1e-5)  # CSV: 6 digits
    assert (runs["stones_reaching_wall"] >= 1).all()
    assert (runs["raw_peak_N"] > 0).all() and (runs["impulse_Ns"] > 0).all()
    # the stones need longer to reach the farther wall
    near, far = runs["first_impact_s"]
    assert 0 < near < far
    # a peak is at least the 50 ms mean, which is at least the mean over the flow
    assert (runs["raw_peak_N"] >= runs["wall_force_50ms_peak_N"]).all()
    # the formula's inputs came from the flow at the wall
    assert (runs["flow_speed_m_s"] > 0).all() and (runs["formula_kwan2012_N"] > 0).all()
    assert runs["formula_kwan2012_N"].to_numpy() == pytest.approx(
        runs["formula_hungr1984_N"].to_numpy() * 2.5 / 1.5, rel=1e-5)


def test_a_sweep_resumes_and_a_run_repeats_from_its_scenario_file(swept, capsys):
    d, out, store = swept
    before = sorted(p.name for p in store.glob("flume-*"))
    assert len(before) == 2
    capsys.readouterr()
    assert main(["sweep", str(d / "sweep.toml"), "--out", str(out), "--store", str(store),
                 "--workers", "1"]) == 0
    facts = json.loads((out / "sweep.json").read_text())
    assert (facts["computed"], facts["reused"]) == (0, 2)
    run_dir = store / before[0]
    rec = read_record(run_dir)
    assert "[cluster]" in rec.manifest["scenario_file"]["text"]
    capsys.readouterr()
    assert main(["run", str(run_dir / "scenario.toml"), "--store", str(store)]) == 0
    assert f"run directory: {run_dir}" in capsys.readouterr().out
    assert sorted(p.name for p in store.glob("flume-*")) == before


def test_the_chart_draws_the_sweep_with_its_bands(swept, capsys):
    _, out, _ = swept
    # by default a design load: the wall force's peak averaged over 20 ms, not a pad reading
    assert main(["chart", str(out)]) == 0
    load = pd.read_csv(out / "design_chart_load-20ms.csv")
    runs = pd.read_csv(out / "runs.csv")
    assert load["mean_N"].to_numpy() == pytest.approx(runs["wall_force_20ms_peak_N"].to_numpy(),
                                                      rel=1e-5)
    # a 20 ms window is four 5 ms ones: its best mean is at most theirs, and that the peak
    assert (runs["wall_force_20ms_peak_N"] <= runs["wall_force_5ms_peak_N"] * (1 + 1e-9)).all()
    assert (runs["wall_force_5ms_peak_N"] <= runs["raw_peak_N"] * (1 + 1e-9)).all()
    assert "structural response time of 20ms" in (out / "design_chart_load-20ms.md").read_text()
    assert main(["chart", str(out), "--force", "sensed"]) == 0
    assert (out / "design_chart_sensed.png").stat().st_size > 20000
    table = pd.read_csv(out / "design_chart_sensed.csv")
    assert list(table["x"]) == [0.1, 0.3]
    assert table["mean_N"].to_numpy() == pytest.approx(runs["sensed_peak_N"].to_numpy(), rel=1e-5)
    # baseline pads, spheres: the band is the criticism's held-out log-RMSE of that model
    rmse = json.loads(REPORT.read_text())["per_shape"]["spheres"]["baseline"]["heldout_log_rmse"]
    assert (table["error_band_hi_N"] / table["mean_N"]).to_numpy() == pytest.approx(math.exp(rmse),
                                                                                    rel=1e-5)
    caption = (out / "design_chart_sensed.md").read_text()
    assert "integrating 10 ms frames at 100 Hz" in caption and "Hungr" in caption
    assert main(["chart", str(out), "--force", "raw"]) == 0
    raw = pd.read_csv(out / "design_chart_raw.csv")
    assert raw["mean_N"].to_numpy() == pytest.approx(runs["raw_peak_N"].to_numpy(), rel=1e-5)
    assert "never measured" in (out / "design_chart_raw.md").read_text()


def test_a_chart_refuses_a_table_its_runs_contradict(swept, tmp_path, capsys):
    # issue 29: the chart trusted runs.csv; a row edited to another force is now caught by
    # reading the run it names
    _, out, _ = swept
    bad = tmp_path / "out"
    shutil.copytree(out, bad)
    for old in bad.glob("design_chart_*"):
        old.unlink()
    runs = pd.read_csv(bad / "runs.csv")
    runs.loc[0, "sensed_peak_N"] *= 1.5
    runs.to_csv(bad / "runs.csv", index=False)
    capsys.readouterr()
    assert main(["chart", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "row 1 has sensed_peak_N=" in err and "does not match its runs" in err
    assert not (bad / "design_chart_sensed.png").exists()


def test_run_file_verify_rehashes_an_edit_that_keeps_size_and_mtime(swept, tmp_path, capsys,
                                                                    monkeypatch):
    # issue 29: `flume run FILE --verify` dropped --verify, so a same-size, same-mtime edit of
    # forces.txt was read back as a result.  A copy of the store (copy2 keeps the mtimes),
    # and no LIGGGHTS: without --verify the edited copy is what reuse trusts (exit 0); with it
    # the run is not reused, so a new one is needed and cannot start (exit 3).
    import os

    from liggghts_flume.runstore import inspect_run

    _, _, store = swept
    copy = tmp_path / "runs"
    shutil.copytree(store, copy)
    run_dir = sorted(copy.glob("flume-*"))[0]
    forces = run_dir / "forces.txt"
    st = forces.stat()
    text = forces.read_text()
    i = text.rindex("\n", 0, len(text) - 1) + 1          # the last line: one digit changed
    last = text[i:]
    j = next(k for k, c in enumerate(last) if c.isdigit() and c != "9")
    forces.write_text(text[:i] + last[:j] + str(int(last[j]) + 1) + last[j + 1:])
    os.utime(forces, ns=(st.st_atime_ns, st.st_mtime_ns))
    assert forces.stat().st_size == st.st_size
    scenario = run_dir / "scenario.toml"
    capsys.readouterr()
    assert main(["run", str(scenario), "--store", str(copy), "--out", str(tmp_path / "r")]) == 0
    assert inspect_run(run_dir)[0] is None                  # size and mtime: unchanged
    assert inspect_run(run_dir, verify=True)[0].startswith(
        "damaged: forces.txt differs from its SHA-256")
    monkeypatch.setenv("LIGGGHTS_BINARY", "no-such-liggghts")
    capsys.readouterr()
    assert main(["run", str(scenario), "--store", str(copy), "--verify"]) == 3
    assert "LIGGGHTS binary 'no-such-liggghts' not found" in capsys.readouterr().err
