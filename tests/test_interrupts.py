"""Clean interrupts (issue 13), with real LIGGGHTS runs of a tiny campaign (tests/tiny_campaign):
SIGTERM to the campaign, Ctrl-C to its terminal's process group, SIGKILL of the campaign --
each time no process it started is left, and a resume reuses every finished run."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parent.parent

pytestmark = [pytest.mark.liggghts,
              pytest.mark.skipif(shutil.which("liggghts") is None,
                                 reason="LIGGGHTS not installed (make system-deps)")]


def _marked(mark: str) -> list[tuple[int, str]]:
    """(pid, command) of every process whose environment carries ``mark`` (ours only)."""
    found = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            if mark.encode() in (d / "environ").read_bytes():
                found.append((int(d.name), (d / "cmdline").read_bytes().replace(b"\0", b" ")
                              .decode(errors="replace")))
        except OSError:
            continue
    return [(pid, cmd) for pid, cmd in found if pid != os.getpid()]


def _start(tmp_path, n, mark, *, session=False):
    env = dict(os.environ, FLUME_TEST_MARK=mark, PYTHONPATH=str(ROOT),
               LIGGGHTS_FLUME_CACHE=str(tmp_path / "cache"))
    return subprocess.Popen(
        [sys.executable, "-m", "tests.tiny_campaign", str(tmp_path / "runs"),
         str(tmp_path / "out"), str(n)], cwd=ROOT, env=env, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True, start_new_session=session)


def _wait_for(cond, timeout_s, what):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        if cond():
            return
        time.sleep(0.2)
    raise AssertionError(f"timed out waiting for {what}")


def _finished_rows(tmp_path) -> int:
    path = tmp_path / "out" / "runs.in-progress.csv"      # runs.csv: only once all were tried
    return len(pd.read_csv(path)) if path.exists() else 0


def _liggghts_running(mark) -> bool:
    return any("liggghts" in cmd and "-in" in cmd for _, cmd in _marked(mark))


def _interrupt(tmp_path, send, *, session=False, after_first=True):
    """Start 3 runs, wait until the first finished (``after_first``) and a LIGGGHTS runs,
    ``send``."""
    mark = uuid.uuid4().hex
    proc = _start(tmp_path, 3, mark, session=session)
    try:
        if after_first:
            _wait_for(lambda: _finished_rows(tmp_path) >= 1, 300, "the first run to finish")
        _wait_for(lambda: _liggghts_running(mark), 120, "the second run's LIGGGHTS")
        send(proc)
        out, err = proc.communicate(timeout=120)
        # nothing the campaign started is left: pool workers, resource tracker, LIGGGHTS
        _wait_for(lambda: not _marked(mark), 30, f"no process left: {_marked(mark)}")
    finally:
        if proc.poll() is None:
            proc.kill()
        for pid, _ in _marked(mark):                 # only ours, if the test failed
            os.kill(pid, signal.SIGKILL)
    return proc.returncode, out, err


def _resume(tmp_path):
    mark = uuid.uuid4().hex
    proc = _start(tmp_path, 3, mark)
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    assert not _marked(mark)
    return json.loads(out.strip().splitlines()[-1])


def test_sigterm_stops_everything_and_the_resume_reuses_what_finished(tmp_path):
    code, _, err = _interrupt(tmp_path, lambda p: p.send_signal(signal.SIGTERM))
    assert code == 143, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("flume: interrupted by SIGTERM: 1 of 3 runs finished and are kept;")
    assert "to resume, run again: python -m tests.tiny_campaign" in last
    assert "Traceback" not in err
    store = tmp_path / "runs"
    assert not [p for p in store.iterdir() if p.name.startswith(".tmp-")]   # nothing half-made
    assert len([p for p in store.iterdir() if p.name.startswith("flume-")]) == 1
    # the killed campaign's table is marked unfinished: no runs.csv, the row so far aside
    out = tmp_path / "out"
    assert not (out / "runs.csv").exists() and _finished_rows(tmp_path) == 1
    assert _resume(tmp_path) == {"computed": 2, "reused": 1}
    assert len(pd.read_csv(out / "runs.csv")) == 3
    assert not (out / "runs.in-progress.csv").exists()


def test_ctrl_c_in_a_terminal_stops_everything(tmp_path):
    # a terminal's Ctrl-C: SIGINT to the whole foreground process group (the workers too)
    code, _, err = _interrupt(tmp_path, lambda p: os.killpg(p.pid, signal.SIGINT), session=True,
                              after_first=False)
    assert code == 130, err
    assert err.strip().splitlines()[-1].startswith("flume: interrupted by SIGINT: 0 of 3 runs")
    assert "Traceback" not in err


def test_sigkill_of_the_campaign_leaves_no_orphan(tmp_path):
    # no chance to clean up: the workers and LIGGGHTS die with it (PR_SET_PDEATHSIG)
    code, _, _ = _interrupt(tmp_path, lambda p: p.kill(), after_first=False)
    assert code == -signal.SIGKILL
    # the worker is told by PR_SET_PDEATHSIG, stops its LIGGGHTS and removes its .tmp-*
    assert not list((tmp_path / "runs").iterdir())
