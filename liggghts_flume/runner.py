"""Running LIGGGHTS: a Profile says how, ``execute`` runs one deck in one directory.

Failures are raised, never returned: a missing binary (:class:`SolverNotFound`, with the
install command), a non-zero exit or an ``ERROR`` line (:class:`SolverFailed`, carrying the
LIGGGHTS error line, the run directory and the log tail), lost atoms (:class:`StonesLost`)
and a timeout.

LIGGGHTS runs in a process group of its own, so that stopping it stops everything it started
(an ``mpirun`` launcher's ranks too): on a timeout, an interrupt (SIGINT, SIGTERM raised as
:class:`Interrupted`) or any other exception while it runs, the whole group is killed before
the exception goes on.  On Linux it is also killed if the Python process that started it dies
without a chance to clean up (SIGKILL): nothing keeps running unowned.
"""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import signal
import subprocess
import tempfile
import sys
import threading
import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from postproc.run_files import LOG  # a run directory's file names have one home

from .errors import SolverFailed, SolverNotFound, StonesLost, check_positive
from .progress import progress_bar

INSTALL_HINT = "install it with: sudo apt-get install -y liggghts (Debian/Ubuntu), or set LIGGGHTS_BINARY"
_VERSION_RE = re.compile(r"LIGGGHTS \(Version ([^,)]+)")
_ERROR_RE = re.compile(r"^(ERROR.*)$", re.MULTILINE)


@dataclass(frozen=True)
class Profile:
    """Which LIGGGHTS binary, and how it is launched.  The physics never sees this."""

    binary: str = field(default_factory=lambda: os.environ.get("LIGGGHTS_BINARY", "liggghts"))
    launcher: tuple[str, ...] = ()   # e.g. ("mpirun", "-np", "1"); multisphere runs are serial

    def resolve(self) -> str:
        path = shutil.which(self.binary)
        if path is None:
            raise SolverNotFound(f"LIGGGHTS binary {self.binary!r} not found on PATH; {INSTALL_HINT}")
        return path

    def command(self, deck: str, log: str, variables: dict[str, str] | None = None) -> list[str]:
        """The command line; ``variables`` become ``-var NAME VALUE`` (they override a deck's
        ``variable NAME index ...`` default)."""
        # stdbuf: unbuffered output, else an error printed just before MPI_Abort is lost.
        unbuffer = ["stdbuf", "-o0", "-e0"] if shutil.which("stdbuf") else []
        var = [w for name, value in (variables or {}).items() for w in ("-var", name, str(value))]
        return [*unbuffer, *self.launcher, self.resolve(), *var, "-in", deck, "-log", log]


@lru_cache(maxsize=8)
def liggghts_version(binary: str | None = None) -> str:
    """The version string LIGGGHTS prints at start-up, e.g. 'LIGGGHTS-PUBLIC 3.8.0', of
    ``binary`` (None: the Profile's, i.e. $LIGGGHTS_BINARY or ``liggghts``)."""
    exe = (Profile() if binary is None else Profile(binary)).resolve()
    # -log none in a scratch directory: the probe writes nothing where it is called from
    with tempfile.TemporaryDirectory(prefix="liggghts-version-") as tmp:
        out = subprocess.run([exe, "-log", "none"], input="", capture_output=True, text=True,
                             timeout=60, cwd=tmp).stdout
    m = _VERSION_RE.search(out)
    if not m:
        raise SolverFailed(f"could not read the LIGGGHTS version from {exe!r}: {out[:200]!r}")
    return m.group(1).strip()


def find_error_line(text: str) -> str | None:
    m = _ERROR_RE.search(text)
    return m.group(1).strip() if m else None


def _thermo_headers(name: str) -> tuple[str, ...]:
    """How LIGGGHTS may print a thermo column's name: as given, or without the ``v_``/``c_``/
    ``f_`` prefix and cut to 8 characters (``v_t_release`` appears as ``t_releas``)."""
    bare = name[2:] if name[:2] in ("v_", "c_", "f_") else name
    return tuple(dict.fromkeys((name, bare, bare[:8])))


def _die_with_parent_hook():
    """A preexec_fn: the child gets SIGKILL when the thread that started it dies (Linux
    prctl PR_SET_PDEATHSIG), so a killed worker leaves no LIGGGHTS behind.  None elsewhere.
    The libc function is looked up here, in the parent: the child only calls it."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    pr_set_pdeathsig, sigkill = 1, int(signal.SIGKILL)

    def hook():
        prctl(pr_set_pdeathsig, sigkill, 0, 0, 0)
    return hook


_PREEXEC = _die_with_parent_hook()


def kill_group(proc: subprocess.Popen, grace_s: float = 3.0) -> None:
    """Stop ``proc``'s process group: SIGTERM, then SIGKILL after ``grace_s``; reap it."""
    for sig, wait_s in ((signal.SIGTERM, grace_s), (signal.SIGKILL, 10.0)):
        try:
            os.killpg(proc.pid, sig)
        except (ProcessLookupError, PermissionError):
            break
        try:
            proc.wait(timeout=wait_s)
            break
        except subprocess.TimeoutExpired:
            continue
    # the group may outlive its leader (an mpirun's ranks): make sure it is gone
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        pass


class _ProgressReader(threading.Thread):
    """Reads LIGGGHTS' screen output, keeps it, and moves a progress bar by simulated time."""

    def __init__(self, stream, bar, time_columns: dict[str, float]):
        super().__init__(daemon=True)
        self.stream, self.bar, self.time_columns = stream, bar, time_columns
        self.lines: list[str] = []

    def run(self):
        col, offset = None, 0.0
        for line in self.stream:
            self.lines.append(line)
            if self.bar is None:
                continue
            words = line.split()
            if words[:1] == ["Step"]:
                col = None
                for name, off in self.time_columns.items():
                    for printed in _thermo_headers(name):
                        if printed in words:
                            col, offset = words.index(printed), off
            elif col is not None and len(words) > col and words[0].isdigit():
                try:
                    t = float(words[col]) + offset
                except ValueError:
                    continue
                self.bar.n = round(max(0.0, min(t, self.bar.total)), 3)
                self.bar.refresh()


def execute(run_dir: Path, deck: str = "in.liggghts", *, profile: Profile | None = None,
            timeout_s: float = 3600.0, progress_total_s: float | None = None,
            time_columns: dict[str, float] | None = None, description: str = "LIGGGHTS",
            variables: dict[str, str] | None = None) -> str:
    """Run ``deck`` in ``run_dir``; return LIGGGHTS' screen output.  Raise on any failure.
    ``variables``: the deck's index variables set on the command line (``-var``).

    The progress bar follows simulated time: ``time_columns`` maps thermo column names to
    the offset (s) added to them, e.g. settling first, then the release after it.
    """
    profile = profile or Profile()
    timeout_s = check_positive("timeout_s", timeout_s, "s")
    run_dir = Path(run_dir)
    cmd = profile.command(deck, LOG, variables)
    bar = None
    if progress_total_s:
        bar = progress_bar(progress_total_s, description, "s simulated",
                           "{desc}: {percentage:3.0f}%|{bar}| {n:.2f}/{total:.2f} s simulated "
                           "[{elapsed}<{remaining}]", fmt_n=lambda v: f"{v:.2f}")
    start = time.monotonic()
    proc = subprocess.Popen(cmd, cwd=run_dir, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, bufsize=1, errors="replace",   # LIGGGHTS may print
                            # a stray non-UTF-8 byte (seen: 0x93 in a run's screen output)
                            start_new_session=True, preexec_fn=_PREEXEC)
    reader = _ProgressReader(proc.stdout, bar, time_columns or {"v_t_release": 0.0})
    reader.start()
    try:
        proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        kill_group(proc, grace_s=0.0)
        reader.join(5)
        raise SolverFailed(f"LIGGGHTS did not finish within {timeout_s:.0f} s and was stopped",
                           run_dir, None, "".join(reader.lines[-20:])) from None
    except BaseException:
        kill_group(proc)          # an interrupt: LIGGGHTS must not outlive us
        raise
    finally:
        if bar is not None:
            if proc.returncode == 0:
                bar.n = bar.total       # a run that came to rest early is done: 100 %
                bar.refresh()
            bar.close()
    reader.join(10)
    screen = "".join(reader.lines)
    (run_dir / "screen.txt").write_text(screen)
    log_path = run_dir / LOG
    log = log_path.read_text(errors="replace") if log_path.exists() else ""
    error = find_error_line(screen) or find_error_line(log)
    tail = "".join(reader.lines[-20:])
    if error or proc.returncode != 0:
        kind = StonesLost if error and "Lost atoms" in error else SolverFailed
        raise kind(f"LIGGGHTS failed (exit code {proc.returncode}, "
                   f"{time.monotonic() - start:.1f} s): {' '.join(cmd)}", run_dir, error, tail)
    return screen
