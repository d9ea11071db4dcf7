"""`make diagnose` on a fresh clone: the committed features table alone reproduces the
committed report (the selection, its estimates and the clumps' selection), with no LIGGGHTS."""

import json
from pathlib import Path

import pytest

from liggghts_flume.diagnosis.features import read_features
from liggghts_flume.diagnosis.round2 import criticize

ROOT = Path(__file__).resolve().parents[1]
FEATURES = ROOT / "results" / "diagnosis" / "features.csv.gz"
REPORT = ROOT / "results" / "diagnosis" / "report.json"


def _picked(sel):
    return [(s["cause"], s["estimate"]) for s in sel]


def test_the_committed_table_reproduces_the_committed_report(tmp_path):
    committed = json.loads(REPORT.read_text())
    rep = criticize(read_features(FEATURES), tmp_path, n_boot=committed["n_boot"],
                    figures=False)
    assert rep["n_runs"] == committed["n_runs"]
    assert _picked(rep["selected"]) == _picked(committed["selected"])
    for new, old in zip(rep["steps"], committed["steps"]):
        assert new["added"] == old["added"]
        assert new["heldout_log_rmse"] == pytest.approx(old["heldout_log_rmse"], rel=1e-5)
        assert new["gain_ci"] == pytest.approx(old["gain_ci"], rel=1e-5)
    clumps_new = rep["selection_by_shape"]["clumps"]
    clumps_old = committed["selection_by_shape"]["clumps"]
    assert _picked(clumps_new["selected"]) == _picked(clumps_old["selected"])
    assert (tmp_path / "report.md").read_text().startswith("# Model criticism")
