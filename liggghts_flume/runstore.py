"""Content-addressed run directories.

A run lives in ``<root>/<kind>-<hash>`` where the hash is of its parameters (sorted JSON).
It is written in a temporary directory and renamed into place only when LIGGGHTS finished
and its outputs were checked, with a ``manifest.json`` (parameters, seed, LIGGGHTS version,
file hashes, wall-clock).  So a directory with that name is always complete, a killed run
leaves only a ``.tmp-*`` directory behind, and a finished run is never recomputed.

A finished run is reused only while its files match the manifest: each file's size and
mtime are compared with those recorded (cheap), and its SHA-256 is recomputed when they
differ or when the store is opened with ``verify=True``.  A damaged run (or a directory
with that name but no manifest) is never read: it is set aside as ``.broken-*`` with a
warning naming it, and the run is made again.  The manifest itself must match the run: its
kind and parameters hash to the directory's key, and (runs made since issue 29) its content to
its own ``manifest_sha256``.  One key is made by one process at a time: the maker holds a
``flock`` on ``.lock-<key>``; another waits, then reuses the finished run.  ``scan``/``clean``
list and remove broken entries and stale ``.tmp-*`` directories (``flume store check|clean``).

A key holds the digest of the code that writes a run's inputs (``deck_templates``), so any
edit to that code renames every run, also one that writes the same files (a new input check,
a comment).  Such a run is not made again: when a key is missing, its inputs are written first
(``prepare``) and a finished run whose parameters differ only in that digest and whose manifest
records the same SHA-256 for every input file is the run (LIGGGHTS reads nothing else; how it is
launched is keyed by the parameters, e.g. the release mode).  The new key then names it in
``.alias-<key>.json``, so the next look costs no input writing.  Measured on the screening
store (issue 29's input checks): 46 runs made again under the new digest had the same input
files and, LIGGGHTS being deterministic, the same 31 output files as their originals; only
``log.liggghts`` and ``screen.txt`` (timings) differed.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import logging
import os
import platform
import re
import shutil
import time
from dataclasses import dataclass
from datetime import datetime, timedelta, timezone
from pathlib import Path
from typing import Callable

from postproc.run_files import MANIFEST  # a run directory's file names have one home

from . import __version__
from .errors import DamagedRun

VERIFIED = ".verified.json"   # sizes and mtimes whose hashes were re-checked (a cache)
CONTENT_SHA256 = "manifest_sha256"   # the manifest's own content hash, in the manifest
LOCK = ".lock-"               # + the run's key: held (flock) while the run is being made
ALIAS = ".alias-"             # + the run's key + .json: names the finished run with its inputs
CODE_DIGESTS = ("deck_templates",)   # key fields that hash code, not the run's parameters
STALE_AFTER_S = 86400.0       # a .tmp-* directory older than this is stale whatever its owner
_FINAL = re.compile(r"^[a-z][a-z0-9_]*-[0-9a-f]{16}$")
_TMP = re.compile(r"^\.tmp-(?P<key>.+?-[0-9a-f]{16})-(?P<pid>\d+)-(?P<ms>\d+)(?:-(?P<host>.+))?$")
log = logging.getLogger("liggghts_flume")


def canonical_json(params: dict) -> str:
    return json.dumps(params, sort_keys=True, separators=(",", ":"), default=_jsonable)


def _jsonable(obj):
    if hasattr(obj, "tolist"):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def params_hash(params: dict) -> str:
    return hashlib.sha256(canonical_json(params).encode()).hexdigest()[:16]


def _without_code(params: dict) -> dict:
    """``params`` as its manifest holds them (JSON), without the code digests."""
    return {k: v for k, v in json.loads(canonical_json(params)).items() if k not in CODE_DIGESTS}


def file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def start_stamp_utc() -> str:
    """The start of a batch of runs in the manifests' format (``created_utc``, whole seconds),
    waited for: now rounded up to the next whole second.  A run finished before the call then
    has ``created_utc`` < it, and one finished after >= it; with the time truncated instead, a
    run of the batch before, made in the same second, counted as made by this one."""
    now = datetime.now(timezone.utc)
    wait = 1.0 - now.microsecond / 1e6
    time.sleep(wait)
    return (now.replace(microsecond=0) + timedelta(seconds=1)).isoformat(timespec="seconds")


@dataclass(frozen=True)
class RunRecord:
    """A finished run: its directory and manifest."""

    path: Path
    manifest: dict

    @property
    def params(self) -> dict:
        return self.manifest["parameters"]


def _stat(p: Path) -> list[int]:
    st = p.stat()
    return [st.st_size, st.st_mtime_ns]


def inspect_run(path: Path, verify: bool = False) -> tuple[str | None, dict | None]:
    """(None, manifest) for a finished run whose files match its manifest, else (what is
    wrong, None).  Sizes and mtimes first; the hash where they differ, or for every file
    with ``verify``."""
    path = Path(path)
    if not path.is_dir():
        return "no such run directory", None
    try:
        manifest = json.loads((path / MANIFEST).read_text())
    except FileNotFoundError:
        return f"unfinished: no {MANIFEST}", None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return f"damaged: {MANIFEST} is not readable JSON", None
    problem = manifest_problem(path, manifest)
    if problem is not None:
        return problem, None
    files = manifest.get("files") if isinstance(manifest, dict) else None
    if not isinstance(files, dict) or not files:
        return f"damaged: {MANIFEST} lists no files", None
    recorded = manifest.get("file_stats") or {}
    try:
        cached = json.loads((path / VERIFIED).read_text())
    except (OSError, ValueError):
        cached = {}
    rehashed = {}
    for rel, digest in files.items():
        p = path / rel
        try:
            now = _stat(p)
        except FileNotFoundError:
            return f"damaged: {rel} is missing", None
        if not verify and now in (recorded.get(rel), cached.get(rel)):
            continue
        if file_sha256(p) != digest:
            was = recorded.get(rel)
            size = f" ({now[0]} bytes, {was[0]} when finished)" if was and was[0] != now[0] else ""
            return f"damaged: {rel} differs from its SHA-256 in {MANIFEST}{size}", None
        rehashed[rel] = now
    if rehashed:
        # A copied store has new mtimes: remember what was re-hashed so the next look is cheap.
        # A cache only: if the store is read-only the hashes are simply checked again next time.
        try:
            tmp = path / f"{VERIFIED}.{os.getpid()}"
            tmp.write_text(json.dumps({**cached, **rehashed}))
            os.replace(tmp, path / VERIFIED)
        except OSError:
            pass
    return None, manifest


def manifest_digest(manifest: dict) -> str:
    """SHA-256 of a manifest's content without its own digest (as JSON reads it back)."""
    body = {k: v for k, v in manifest.items() if k != CONTENT_SHA256}
    return hashlib.sha256(canonical_json(json.loads(json.dumps(body, default=_jsonable)))
                          .encode()).hexdigest()


def manifest_problem(path: Path, manifest) -> str | None:
    """What is wrong with a manifest's own content, or None.  The run's key is the hash of
    its parameters, so parameters that do not hash to the key were edited (issue 29: the
    slope 45 -> 30 deg in valid JSON read the 45 deg run as a 30 deg one); the rest of the
    manifest is covered by its own SHA-256 where the run recorded one (runs made before
    issue 29 did not: for those the key check is all).  Keys are computed as they always
    were: nothing here changes a run's name."""
    if not isinstance(manifest, dict):
        return f"damaged: {MANIFEST} is not a JSON object"
    key = path.name if _FINAL.match(path.name) else manifest.get("key")
    if isinstance(key, str) and _FINAL.match(key):
        params = manifest.get("parameters")
        if (manifest.get("key") != key or not isinstance(params, dict)
                or f"{manifest.get('kind')}-{params_hash(params)}" != key):
            return (f"damaged: {MANIFEST}'s kind and parameters do not hash to the run's key "
                    f"{key} (edited after the run finished)")
    digest = manifest.get(CONTENT_SHA256)
    if digest is not None and digest != manifest_digest(manifest):
        return f"damaged: {MANIFEST} differs from its own {CONTENT_SHA256} (edited after the run)"
    return None


def read_record(path: Path, verify: bool = False) -> RunRecord:
    """The finished run at ``path``; DamagedRun if it is unfinished or its files changed."""
    problem, manifest = inspect_run(path, verify)
    if problem is not None:
        raise DamagedRun(Path(path), problem + " (a finished run is needed; flume store check "
                         "lists the broken ones)")
    return RunRecord(Path(path), manifest)


class RunStore:
    """Finds or makes the run directory of a parameter set."""

    def __init__(self, root: Path | str = "runs", verify: bool = False):
        self.root = Path(root)
        self.verify = bool(verify)
        # finished runs' (parameters without the code digests, input hashes), read once per
        # store object: a finished run's manifest never changes (same_inputs re-checks the
        # run it picks with inspect_run), so a campaign's misses do not re-read the store
        self._code_free: dict[str, tuple[str, dict]] = {}

    def path_for(self, kind: str, params: dict) -> Path:
        return self.root / f"{kind}-{params_hash(params)}"

    def find(self, kind: str, params: dict) -> RunRecord | None:
        """The intact finished run, or None (also for a damaged one, which is never read).
        A key whose run was found under an older code digest (``.alias-<key>.json``) is
        that run."""
        path = self.path_for(kind, params)
        if path.exists():
            problem, manifest = inspect_run(path, self.verify)
            return RunRecord(path, manifest) if problem is None else None
        return self._aliased(path.name)

    def _aliased(self, name: str) -> RunRecord | None:
        try:
            target = json.loads((self.root / f"{ALIAS}{name}.json").read_text())["run"]
        except (OSError, ValueError, KeyError, TypeError):
            return None
        if not isinstance(target, str) or not _FINAL.match(target):
            return None
        problem, manifest = inspect_run(self.root / target, self.verify)
        return RunRecord(self.root / target, manifest) if problem is None else None

    def same_inputs(self, kind: str, params: dict, directory: Path) -> RunRecord | None:
        """The intact finished run of ``kind`` whose parameters are ``params`` but for the
        code digests (CODE_DIGESTS) and whose manifest has every file now in ``directory``
        (the inputs just written) with the same SHA-256; None if there is none."""
        want = canonical_json(_without_code(params))
        inputs = {p.relative_to(directory).as_posix(): file_sha256(p)
                  for p in sorted(Path(directory).rglob("*")) if p.is_file()}
        if not inputs:
            return None
        for path in sorted(self.root.glob(f"{kind}-*")):
            if not _FINAL.match(path.name):
                continue
            entry = self._code_free.get(path.name)
            if entry is None:
                try:
                    manifest = json.loads((path / MANIFEST).read_text())
                    files, old = manifest["files"], manifest["parameters"]
                except (OSError, ValueError, KeyError, TypeError):
                    continue
                if not isinstance(files, dict) or not isinstance(old, dict):
                    continue
                entry = self._code_free[path.name] = (canonical_json(_without_code(old)), files)
            old, files = entry
            if old != want or any(files.get(rel) != h for rel, h in inputs.items()):
                continue
            problem, manifest = inspect_run(path, self.verify)
            if problem is None:
                return RunRecord(path, manifest)
        return None

    def _alias(self, name: str, record: RunRecord) -> None:
        from .atomic import writing

        with writing(self.root / f"{ALIAS}{name}.json") as tmp:
            tmp.write_text(json.dumps({"run": record.path.name, "reason": (
                "the same parameters and input files; only the code digest differs")}))

    def _set_aside(self, path: Path, problem: str) -> None:
        aside = self.root / f".broken-{path.name}-{time.strftime('%Y%m%dT%H%M%S')}-{os.getpid()}"
        try:
            os.rename(path, aside)
        except FileNotFoundError:
            return                                  # another process set it aside first
        log.warning("run %s is %s: set aside as %s, running it again", path, problem, aside.name)

    def run(self, kind: str, params: dict, produce: Callable[[Path], dict],
            prepare: Callable[[Path], object] | None = None) -> RunRecord:
        """Return the finished run for ``params``, producing it if absent.

        ``produce(tmp_dir)`` writes inputs, runs LIGGGHTS, checks the outputs and returns the
        manifest's extra fields; any exception leaves the final name untouched.  With
        ``prepare(tmp_dir)`` (writes the inputs only; ``produce`` then runs on them), a run
        with the same inputs under an older code digest is reused (``same_inputs``).
        """
        final = self.path_for(kind, params)
        found = self.find(kind, params)     # finished: no lock needed (a read-only store)
        if found is not None:
            return found
        self.root.mkdir(parents=True, exist_ok=True)
        with self._lock(final.name):
            # another process may have finished it while this one waited for the lock
            if final.exists():
                problem, manifest = inspect_run(final, self.verify)
                if problem is None:
                    return RunRecord(final, manifest)
                self._set_aside(final, problem)
            found = self._aliased(final.name)
            if found is not None:
                return found
            return self._make(kind, params, final, produce, prepare)

    @contextlib.contextmanager
    def _lock(self, name: str):
        """An exclusive flock on ``<root>/.lock-<key>`` while the run is made: a second
        process asking for the same run waits, then finds it finished.  The kernel drops the
        lock when its holder dies (even SIGKILL), so a dead holder never blocks.  The holder
        removes the file before it lets go; a waiter that then holds a removed file's lock
        opens the path again (so two processes never both hold the key)."""
        path = self.root / f"{LOCK}{name}"
        waited = False
        while True:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                if not waited:
                    log.warning("run %s is being made by another process: waiting for it, "
                                "then reusing it", name)
                    waited = True
                fcntl.flock(fd, fcntl.LOCK_EX)
            try:
                same = os.path.samestat(os.fstat(fd), os.stat(path))
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        try:
            yield
        finally:
            try:
                os.unlink(path)
            except FileNotFoundError:
                pass
            os.close(fd)                    # releases the lock

    def _make(self, kind: str, params: dict, final: Path, produce, prepare=None) -> RunRecord:
        tmp = self.root / (f".tmp-{final.name}-{os.getpid()}-{int(time.time() * 1000)}-"
                           f"{platform.node() or 'host'}")
        tmp.mkdir()
        start = time.monotonic()
        try:
            if prepare is not None:
                prepare(tmp)
                same = self.same_inputs(kind, params, tmp)
                if same is not None:
                    self._alias(final.name, same)
                    shutil.rmtree(tmp, ignore_errors=True)
                    log.info("run %s has the inputs of the finished run %s (only the code "
                             "digest differs): reusing it", final.name, same.path.name)
                    return same
            extra = produce(tmp)
        except KeyboardInterrupt:
            shutil.rmtree(tmp, ignore_errors=True)   # an interrupted run is of no use
            raise
        except OSError as err:
            if err.errno in (errno.ENOSPC, errno.EDQUOT):
                # a full disk: the half-written inputs are of no use and hold the space
                shutil.rmtree(tmp, ignore_errors=True)
            raise
        try:
            return self._finish(kind, params, final, tmp, extra, start)
        except OSError:
            shutil.rmtree(tmp, ignore_errors=True)   # the manifest could not be written
            raise

    def _finish(self, kind, params, final, tmp, extra, start) -> RunRecord:
        paths = [p for p in sorted(tmp.rglob("*")) if p.is_file()]
        manifest = {
            "kind": kind,
            "key": final.name,
            "parameters": params,
            "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "wallclock_s": round(time.monotonic() - start, 3),
            "host": platform.node(),
            "liggghts_flume_version": __version__,
            **extra,
            "files": {p.relative_to(tmp).as_posix(): file_sha256(p) for p in paths},
            "file_stats": {p.relative_to(tmp).as_posix(): _stat(p) for p in paths},
        }
        manifest[CONTENT_SHA256] = manifest_digest(manifest)
        (tmp / MANIFEST).write_text(json.dumps(manifest, indent=2, default=_jsonable))
        self._publish(tmp, final)
        return read_record(final)

    def _publish(self, tmp: Path, final: Path) -> None:
        """Rename ``tmp`` to ``final``; a broken ``final`` in the way is set aside first."""
        for _ in range(5):
            try:
                os.rename(tmp, final)
                return
            except OSError as err:
                if err.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                    raise
            problem, _ = inspect_run(final)
            if problem is None:
                # Another process finished the same run first: keep theirs, drop ours.
                shutil.rmtree(tmp, ignore_errors=True)
                return
            self._set_aside(final, problem)
        raise OSError(f"could not rename {tmp} to {final}: it keeps reappearing")


# --- flume store check | clean -----------------------------------------------------------

@dataclass(frozen=True)
class Entry:
    name: str
    status: str        # ok, unfinished, damaged, running, stale, set-aside
    detail: str = ""

    @property
    def removable(self) -> bool:
        return self.status in ("unfinished", "damaged", "stale", "set-aside")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _tmp_status(path: Path, now: float) -> Entry:
    m = _TMP.match(path.name)
    started = int(m.group("ms")) / 1000 if m else path.stat().st_mtime
    age_h = (now - started) / 3600
    if now - started > STALE_AFTER_S:
        return Entry(path.name, "stale", f"started {age_h:.0f} h ago")
    host = m.group("host") if m else None
    # The owner's process is judged only on its own host (a store shared with Dask workers);
    # names from before the host was recorded are taken to be from this host.
    if m and host in (None, platform.node()) and not _pid_alive(int(m.group("pid"))):
        return Entry(path.name, "stale", f"its process {m.group('pid')} is gone")
    return Entry(path.name, "running", f"started {age_h * 60:.0f} min ago"
                 + (f" by process {m.group('pid')}" if m else ""))


def scan(root: Path | str, verify: bool = False) -> list[Entry]:
    """Every run-store entry under ``root`` and its state (other names are not the store's)."""
    root, now, out = Path(root), time.time(), []
    for path in sorted(root.iterdir()):
        if not path.is_dir():
            continue
        if _FINAL.match(path.name):
            problem, _ = inspect_run(path, verify)
            status = "ok" if problem is None else problem.split(":")[0]
            out.append(Entry(path.name, status, "" if problem is None else problem))
        elif path.name.startswith(".tmp-"):
            out.append(_tmp_status(path, now))
        elif path.name.startswith(".broken-"):
            out.append(Entry(path.name, "set-aside", "a damaged or unfinished run set aside"))
    return out


def clean(root: Path | str, entries: list[Entry]) -> list[Entry]:
    """Remove the removable ``entries`` (from :func:`scan`); return those removed."""
    removed = []
    for e in entries:
        if e.removable:
            shutil.rmtree(Path(root) / e.name)
            removed.append(e)
    return removed
