"""The benchmark harness runs on a tiny case (no timing is asserted: benchmarks are not tests)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.liggghts
def test_benchmark_harness_runs_on_a_tiny_case(tmp_path):
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "run.py"), "--quick",
                          "--only", "deck", "bed", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads((tmp_path / "results.json").read_text())
    assert res["quick"] is True
    assert res["deck_vs_handwritten_throughput_ratio"] > 0
    assert res["perforated_vs_smooth_cost_ratio"] > 0
    assert len(res["deck_vs_handwritten"]["ours_s"]) == 1
    assert "| `perforated_vs_smooth_cost_ratio` |" in (tmp_path / "results.md").read_text()
