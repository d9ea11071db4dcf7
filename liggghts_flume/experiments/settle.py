"""Settle once, release many: the settled state of a flume run is a run-store entry of its own.

A flume run settles its cluster in the closed release box (``settle.in``, from
``flume-settle.in.j2``) and then opens the door (``in.liggghts``, from ``flume.in.j2``, which
starts with ``read_restart``).  The settling sees only the release box's parts, so the four
wall offsets of one (cluster, shape, angle, seed, contact) settle exactly the same packing:
the first of them settles it, ``write_restart`` keeps it in ``STORE/settle-<hash16>``, and the
others read that file.  LIGGGHTS 3.8.0 continues a multisphere run from its restart bit for
bit (docs/settle-once.md: positions, velocities and the wall-pad force at every step; only
the first box-car sample of ``forces.txt`` differs, by the release ``run``'s set-up step).

The key of a settled state is what LIGGGHTS settles from: the settle deck's text (every
number: materials, time step, domain, box meshes, stone templates, insertion seeds, settle
control), the SHA-256 of every file it reads, and the LIGGGHTS version.  Two scenarios share a
settled state exactly when LIGGGHTS would settle them identically.

This module is not in ``deck.INPUT_SOURCES`` (like ``retry.py``): it writes no input, it
says where a settled state comes from.
"""

from __future__ import annotations

import fcntl
import json
import os
import re
import shutil
from pathlib import Path

from ..errors import SolverFailed, StonesLost
from ..runner import Profile, execute, liggghts_version
from ..runstore import RunRecord, RunStore, file_sha256, params_hash

SETTLE_DECK = "settle.in"
SETTLE_FACTS = "settle.json"      # what the settle deck reads and must give (write_flume_inputs)
RESTART = "settled.restart"
SETTLED_FROM = "settled_from.json"  # in a flume run: the settled state it was released from
# Part of every flume run key: a release from a stored state never poses as a run that
# settled in the same process (their forces.txt differ in the first box-car sample).
RELEASE_MODE = "from-settled-state-v1"
_MARK = re.compile(r"^(FLUME_\w+) (.*)$", re.MULTILINE)


def settle_params(run_dir: Path, version: str) -> dict:
    """The store key of the settled state that ``run_dir``'s release deck starts from."""
    run_dir = Path(run_dir)
    facts = json.loads((run_dir / SETTLE_FACTS).read_text())
    return {"experiment": "settle", "format": 1, "liggghts_version": version,
            "deck_sha256": file_sha256(run_dir / SETTLE_DECK),
            "files": {rel: file_sha256(run_dir / rel) for rel in sorted(facts["reads"])}}


def _wait_for_others(store: RunStore, name: str) -> None:
    """Wait while another process settles the same state: each settling holds an exclusive
    flock on its ``.tmp-settle-*`` directory until the state is published (the kernel drops
    it if that process dies).  Two that start at the same instant both settle, and the store
    keeps the first: a wasted settling, never a wrong one."""
    for tmp in sorted(store.root.glob(f".tmp-{name}-*")):
        try:
            fd = os.open(tmp, os.O_RDONLY)
        except OSError:
            continue                                  # published or removed meanwhile
        try:
            fcntl.flock(fd, fcntl.LOCK_SH)           # returns when its owner is done
        finally:
            os.close(fd)


def _check_settled(directory: Path, facts: dict, screen: str) -> dict:
    marks = {m.group(1): m.group(2) for m in _MARK.finditer(screen)}
    for key in ("FLUME_INSERTED", "FLUME_SETTLED"):
        if key not in marks:
            raise SolverFailed(f"LIGGGHTS output lacks its {key} line: the settling did not finish",
                               directory)
    inserted = int(re.search(r"atoms=(\d+)", marks["FLUME_INSERTED"]).group(1))
    if inserted != facts["n_spheres_expected"]:
        raise StonesLost(f"inserted {inserted} of {facts['n_spheres_expected']} spheres "
                         f"({facts['n_stones_expected']} stones): the release box is too small "
                         "for this cluster", directory)
    if not (directory / RESTART).is_file():
        raise SolverFailed(f"the settling wrote no {RESTART}", directory)
    step = int(re.search(r"step=(\d+)", marks["FLUME_SETTLED"]).group(1))
    return {"n_spheres_inserted": inserted, "n_stones_expected": facts["n_stones_expected"],
            "settled": marks["FLUME_SETTLED"], "settled_step": step}


def ensure_settled(run_dir: Path, store: RunStore, profile: Profile | None = None, *,
                   timeout_s: float = 3600.0, progress_s: float | None = None,
                   description: str = "settling") -> tuple[RunRecord, float]:
    """The settled state ``run_dir``'s release starts from (found in ``store``, or settled now
    from the inputs in ``run_dir``), and the seconds spent settling it here (0 if reused)."""
    profile = profile or Profile()
    run_dir = Path(run_dir)
    params = settle_params(run_dir, liggghts_version(profile.binary))
    facts = json.loads((run_dir / SETTLE_FACTS).read_text())

    held = []

    def produce(tmp: Path) -> dict:
        fd = os.open(tmp, os.O_RDONLY)
        held.append(fd)
        fcntl.flock(fd, fcntl.LOCK_EX)          # until published: see _wait_for_others
        for rel in [SETTLE_DECK, *facts["reads"]]:
            (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(run_dir / rel, tmp / rel)
        screen = execute(tmp, SETTLE_DECK, profile=profile, timeout_s=timeout_s,
                         progress_total_s=progress_s, time_columns={"v_t_settle": 0.0},
                         description=description)
        return {"liggghts_version": params["liggghts_version"],
                **_check_settled(tmp, facts, screen)}

    found = store.find("settle", params)
    if found is None and store.root.is_dir():
        _wait_for_others(store, f"settle-{params_hash(params)}")
        found = store.find("settle", params)
    if found is not None:
        return found, 0.0
    try:
        record = store.run("settle", params, produce)
    finally:
        for fd in held:
            os.close(fd)
    return record, float(record.manifest["wallclock_s"])


def release_variables(settled: RunRecord, run_dir: Path) -> dict[str, str]:
    """``-var`` of the release deck: the settled state's restart file, relative to the run
    directory (both live in the same store, so the path holds after the run is renamed)."""
    rel = Path("..") / settled.path.name / RESTART
    if not (Path(run_dir) / rel).is_file():
        raise SolverFailed(f"the settled state {settled.path} is not beside the run "
                           f"({run_dir}): a flume run is made inside its store", Path(run_dir))
    return {"settled_restart": rel.as_posix()}


def record_settled_from(run_dir: Path, settled: RunRecord, settle_wallclock_s: float) -> None:
    """Write settled_from.json: which state the release started from, its restart's SHA-256,
    its settle facts and the settling time spent by this run (0 when it was reused)."""
    m = settled.manifest
    (Path(run_dir) / SETTLED_FROM).write_text(json.dumps({
        "settled_from": settled.path.name, "restart_sha256": m["files"][RESTART],
        "settled": m.get("settled", ""), "settled_step": m.get("settled_step"),
        "settle_wallclock_s": m.get("wallclock_s"),
        "settle_wallclock_s_in_this_run": round(settle_wallclock_s, 3)}, indent=1))


def read_settled_from(run_dir: Path) -> dict:
    path = Path(run_dir) / SETTLED_FROM
    return json.loads(path.read_text()) if path.exists() else {}
