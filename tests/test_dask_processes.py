"""A campaign on Dask the way several machines run it (issue 14, item 4): ``dask scheduler``
and ``dask worker ADDRESS --nthreads 1`` as separate OS processes, the campaign through the
command line (``flume campaign --scheduler``), a worker killed mid-campaign and replaced, and
the rows checked against the local pool's for the same tiny campaign.  Every process the test
starts is stopped by its PID (its process group) in a ``finally``.

The tiny campaign is ``flume campaign --small --seeds 1 --base tiny.toml``: C1 at 45 deg,
wall at the toe and at 0.40 m, clumps and spheres, one seed -- 4 runs of 4 stones, 0.2 s of
settling and 0.8 s of flow (15-30 s each on a loaded 2-core machine).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from liggghts_flume.campaign.grid import KEYS
from liggghts_flume.runstore import scan

BIN = Path(sys.executable).parent


def _exe(name: str) -> str | None:
    here = BIN / name
    return str(here) if here.exists() else shutil.which(name)


DASK, FLUME = _exe("dask"), _exe("flume")
pytestmark = [pytest.mark.liggghts,
              pytest.mark.skipif(shutil.which("liggghts") is None,
                                 reason="LIGGGHTS not installed (make system-deps)"),
              pytest.mark.skipif(DASK is None or FLUME is None,
                                 reason="the dask and flume executables (make install)")]

TINY_BASE = """\
# 4 C1 stones on a 1.0 m chute: 0.2 s of settling, 0.8 s of flow
[flume]
slope_length_m = 1.0
[release]
box_length_m = 0.3
[cluster]
reduced_to = 4
[control]
settle_time_s = 0.2
max_time_s = 0.8
min_time_s = 0.8
quench_time_s = 0.05
"""
CAMPAIGN = ["campaign", "--small", "--seeds", "1", "--no-figures"]
N_RUNS = 4
# where, when and how long, not what
VOLATILE = ["run_dir", "created_utc", "wallclock_s", "settle_wallclock_s"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _accepts(port: int) -> bool:
    try:
        socket.create_connection(("127.0.0.1", port), timeout=1.0).close()
        return True
    except OSError:
        return False


def _wait(what: str, ok, timeout_s: float, proc: subprocess.Popen | None = None,
          log: Path | None = None):
    deadline = time.monotonic() + timeout_s
    while not ok():
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"{what}: the process ended (rc {proc.returncode})"
                                 + (f": {log.read_text()[-2000:]}" if log else ""))
        if time.monotonic() > deadline:
            raise AssertionError(f"{what}: not within {timeout_s:g} s"
                                 + (f": {log.read_text()[-2000:]}" if log else ""))
        time.sleep(0.2)


class Processes:
    """Processes this test starts, each in a session (process group) of its own, so that
    stopping one by its PID stops its children too (a nanny's worker)."""

    def __init__(self, logs: Path):
        self.logs = logs
        self.procs: dict[str, subprocess.Popen] = {}

    def start(self, name: str, args: list[str], cwd: Path) -> subprocess.Popen:
        log = open(self.logs / f"{name}.log", "w")
        proc = subprocess.Popen(args, cwd=cwd, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)
        log.close()
        self.procs[name] = proc
        return proc

    def log(self, name: str) -> Path:
        return self.logs / f"{name}.log"

    def kill(self, name: str, sig=signal.SIGKILL) -> None:
        proc = self.procs.pop(name)
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            pass
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)

    def stop_all(self) -> None:
        for name in reversed(list(self.procs)):       # workers and campaigns before the scheduler
            self.kill(name, signal.SIGTERM)


def _children(pid: int) -> set[int]:
    """Every descendant of ``pid`` (from /proc), whatever its session."""
    parents = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            parents[int(stat.parent.name)] = int(fields[1])
        except (OSError, IndexError, ValueError):
            continue
    out, todo = set(), [pid]
    while todo:
        p = todo.pop()
        kids = {c for c, pp in parents.items() if pp == p}
        out |= kids
        todo.extend(kids)
    return out


def _liggghts_under(pid: int) -> set[int]:
    found = set()
    for c in _children(pid):
        try:
            if Path(f"/proc/{c}/comm").read_text().strip() == "liggghts":
                found.add(c)
        except OSError:
            pass
    return found


def _finished(store: Path) -> dict[str, str]:
    return {p.parent.name: json.loads(p.read_text())["created_utc"]
            for p in store.glob("flume-*/manifest.json")}


def _rows(out: Path, drop=()) -> pd.DataFrame:
    df = pd.read_csv(out / "runs.csv")
    df["key"] = df["run_dir"].map(lambda d: Path(d).name)
    return df.drop(columns=list(drop)).sort_values(list(KEYS)).reset_index(drop=True)


def _flume(*args: str, cwd: Path, timeout_s: float = 900) -> str:
    done = subprocess.run([FLUME, *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout_s)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-3000:]
    return done.stdout


def test_campaign_on_dask_processes_survives_a_killed_worker(tmp_path):
    (tmp_path / "tiny.toml").write_text(TINY_BASE)
    base = ["--base", str(tmp_path / "tiny.toml")]
    logs = tmp_path / "logs"
    logs.mkdir()
    t0 = time.monotonic()

    # the local pool's rows for the same tiny campaign
    _flume(*CAMPAIGN, *base, "--workers", "2", "--store", "local/runs", "--out", "local/out",
           cwd=tmp_path)
    local = _rows(tmp_path / "local" / "out")
    assert len(local) == N_RUNS and (local["n_stones_inserted"] == 4).all()
    t_local = time.monotonic() - t0

    procs = Processes(logs)
    try:
        # a scheduler and a worker as the docs start them, each in a directory of its own
        # (a worker on another machine has another working directory)
        port = _free_port()
        address = f"tcp://127.0.0.1:{port}"
        for d in ("scheduler", "worker-a", "worker-b"):
            (tmp_path / d).mkdir()
        sched = procs.start("scheduler", [DASK, "scheduler", "--host", "127.0.0.1",
                                          "--port", str(port), "--no-dashboard"],
                            tmp_path / "scheduler")
        _wait("the scheduler accepts connections", lambda: _accepts(port), 60, sched,
              procs.log("scheduler"))
        worker = [DASK, "worker", address, "--nthreads", "1", "--no-dashboard",
                  "--death-timeout", "120"]
        wa = procs.start("worker-a", worker + ["--name", "a"], tmp_path / "worker-a")
        _wait("worker a registers", lambda: "Registered to" in procs.log("worker-a").read_text(),
              120, wa, procs.log("worker-a"))

        # the campaign through the command line, on the scheduler
        store = tmp_path / "dask" / "runs"
        camp = procs.start("campaign", [FLUME, *CAMPAIGN, *base, "--scheduler", address,
                                        "--store", "dask/runs", "--out", "dask/out"], tmp_path)

        # kill worker a once a run has finished and the next one is in flight
        def one_done_one_running():
            return _finished(store) and any(p.name.startswith(".tmp-") for p in store.iterdir())
        _wait("a run finishes on worker a", one_done_one_running, 600, camp,
              procs.log("campaign"))
        before = _finished(store)
        in_flight = _liggghts_under(wa.pid)
        procs.kill("worker-a")                                  # SIGKILL, nanny and worker
        # its LIGGGHTS dies with it (PR_SET_PDEATHSIG), no orphan keeps a core
        _wait("worker a's LIGGGHTS is gone",
              lambda: not any(Path(f"/proc/{p}").exists() for p in in_flight), 30)
        assert before == _finished(store) and len(before) < N_RUNS

        # a new worker joins; the scheduler gives it the lost task, the campaign completes
        wb = procs.start("worker-b", worker + ["--name", "b"], tmp_path / "worker-b")
        assert camp.wait(timeout=900) == 0, procs.log("campaign").read_text()[-3000:]
        procs.procs.pop("campaign")
        text = procs.log("campaign").read_text()
        assert f"{N_RUNS} run(s) computed, 0 reused" in text, text[-2000:]
        after = _finished(store)
        assert len(after) == N_RUNS
        for key, created in before.items():
            assert after[key] == created          # finished before the kill: not recomputed
        # the run killed in flight left a .tmp-* directory only, which the store calls stale
        leftovers = [e for e in scan(store) if e.name.startswith(".tmp-")]
        assert leftovers and all(e.status == "stale" for e in leftovers), leftovers
        assert "Registered to" in procs.log("worker-b").read_text()

        # the same rows as the local pool's: same run keys, same peak forces, everything
        # but where and when
        dask_rows = _rows(tmp_path / "dask" / "out")
        assert list(dask_rows["key"]) == list(local["key"])
        pd.testing.assert_frame_equal(dask_rows.drop(columns=VOLATILE),
                                      local.drop(columns=VOLATILE))
        assert (dask_rows["wall_raw_peak_N"] > 0).any()

        # the campaign again: every run is reused, the rows are the same to the byte
        again = _flume(*CAMPAIGN, *base, "--scheduler", address, "--store", "dask/runs",
                       "--out", "dask/again", cwd=tmp_path)
        assert f"0 run(s) computed, {N_RUNS} reused" in again, again
        pd.testing.assert_frame_equal(_rows(tmp_path / "dask" / "again"), dask_rows)
        assert _finished(store) == after
        assert wb.poll() is None and sched.poll() is None
    finally:
        procs.stop_all()
    print(f"\nlocal pool {t_local:.0f} s; whole test {time.monotonic() - t0:.0f} s")
