"""Settle once, release many (experiments/settle.py), with LIGGGHTS on the reduced case.

Two wall offsets share one settled state, and a release from the stored state is the run that
settles in the same process: the deck that does both in one LIGGGHTS process (the settle deck
with every mesh, then the release part) gives the same files, bit for bit.
"""

import dataclasses
import shutil

import pytest

from liggghts_flume.experiments.flume import run_flume
from liggghts_flume.runner import execute
from liggghts_flume.runstore import RunStore, read_record

from .flume_cases import reduced_scenario

pytestmark = [pytest.mark.liggghts,
              pytest.mark.skipif(shutil.which("liggghts") is None,
                                 reason="LIGGGHTS not installed (make system-deps)")]

COMPARED = ("forces.txt", "bodies.txt", "contacts.txt", "particles.txt", "final_walls.txt",
            "final_pairs.txt", "final_particles.txt")


def _at(offset_m: float):
    s = reduced_scenario()
    return s.replace(flume=dataclasses.replace(s.flume, wall_offset_m=offset_m))


@pytest.fixture(scope="module")
def two_offsets(tmp_path_factory):
    store = RunStore(tmp_path_factory.mktemp("runs"))
    first = run_flume(_at(0.25), store=store, progress=False)
    second = run_flume(_at(0.40), store=store, progress=False)
    return store, first, second


def test_two_offsets_share_one_settled_state(two_offsets):
    store, first, second = two_offsets
    a, b = first.manifest, second.manifest
    assert a["settled_from"] == b["settled_from"]
    assert a["restart_sha256"] == b["restart_sha256"]
    assert a["settle_wallclock_s_in_this_run"] > 0 and b["settle_wallclock_s_in_this_run"] == 0
    settles = sorted(p.name for p in store.root.glob("settle-*"))
    assert settles == [a["settled_from"]]
    settle = read_record(store.root / settles[0])
    assert settle.manifest["kind"] == "settle" and settle.manifest["n_spheres_inserted"] == a["n_spheres_inserted"]
    assert a["release_step"] == b["release_step"] == settle.manifest["settled_step"]


def _one_process_deck(run_dir) -> str:
    """The settle deck with every mesh of the release (in place of the box's five), without
    its write_restart, then the release deck from '# Release' on: the settling and the release
    in one LIGGGHTS process, as every flume run did before settled states were stored."""
    settle = (run_dir / "settle.in").read_text().splitlines()
    release = (run_dir / "in.liggghts").read_text().splitlines()
    meshes = [ln for ln in release if " mesh/surface" in ln or ln.startswith("fix             walls ")]
    first = next(i for i, ln in enumerate(settle) if " mesh/surface" in ln)
    kept = [ln for ln in settle if " mesh/surface" not in ln
            and not ln.startswith(("fix             walls ", "write_restart"))]
    head = kept[:first] + meshes + kept[first:]
    tail = release[next(i for i, ln in enumerate(release) if ln.startswith("# Release")):]
    return "\n".join(head + tail) + "\n"


def test_a_release_from_the_stored_state_is_the_run_settled_in_one_process(two_offsets,
                                                                           tmp_path):
    _, _, second = two_offsets            # it released from a state that the first run stored
    work = tmp_path / "one-process"
    shutil.copytree(second.path / "meshes", work / "meshes")
    shutil.copytree(second.path / "templates", work / "templates")
    (work / "in.liggghts").write_text(_one_process_deck(second.path))
    screen = execute(work, "in.liggghts", timeout_s=600)
    assert "read_restart" not in (work / "in.liggghts").read_text() and "FLUME_FINAL" in screen
    for name in COMPARED:
        ours = (second.path / name).read_text().splitlines()
        theirs = (work / name).read_text().splitlines()
        assert len(ours) == len(theirs), name
        differ = [i for i, (x, y) in enumerate(zip(ours, theirs)) if x != y]
        if name == "forces.txt":
            # the one-process run's first box-car sample includes the release run's set-up
            # step, where LIGGGHTS counts a mesh's force twice (docs/settle-once.md)
            assert differ in ([], [2]), differ[:5]
        else:
            assert differ == [], (name, differ[:5])
