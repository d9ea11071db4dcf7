"""The verified run store (issue 13): nothing damaged is read, nothing unfinished blocks a run,
``flume store check|clean`` finds and removes what is broken or stale.  No LIGGGHTS here: the
store is exercised with a producer that writes files (test_interrupts.py runs LIGGGHTS)."""

import json
import logging
import os
import time

import pytest

from liggghts_flume.cli import main
from liggghts_flume.errors import DamagedRun
from liggghts_flume.runstore import MANIFEST, RunStore, read_record, scan

FORCES = "# t wall\n0.0 1.0\n0.1 94.8\n0.2 3.0\n"


class Producer:
    def __init__(self, text=FORCES):
        self.calls, self.text = 0, text

    def __call__(self, d):
        self.calls += 1
        (d / "forces.txt").write_text(self.text)
        (d / "sub").mkdir()
        (d / "sub" / "contacts.txt").write_text("1 2 3\n")
        return {"answer": 42}


@pytest.fixture
def store(tmp_path):
    return RunStore(tmp_path / "runs")


def test_a_finished_run_is_reused_while_its_files_match(store):
    produce = Producer()
    a = store.run("flume", {"x": 1}, produce)
    b = store.run("flume", {"x": 1}, produce)
    assert produce.calls == 1 and a.path == b.path
    assert set(a.manifest["file_stats"]) == {"forces.txt", "sub/contacts.txt"}


@pytest.mark.parametrize("damage", ["truncate", "scale", "delete", "manifest"])
def test_a_damaged_run_is_named_set_aside_and_run_again(store, damage, caplog):
    produce = Producer()
    first = store.run("flume", {"x": 1}, produce)
    forces = first.path / "forces.txt"
    if damage == "truncate":                 # the reproduction: cut at a line boundary
        forces.write_text("# t wall\n0.0 1.0\n")
    elif damage == "scale":
        forces.write_text(FORCES.replace("94.8", "189.6"))
    elif damage == "delete":
        (first.path / "sub" / "contacts.txt").unlink()
    else:
        (first.path / MANIFEST).write_text("{\"kind\": ")
    assert store.find("flume", {"x": 1}) is None            # never read
    with caplog.at_level(logging.WARNING, logger="liggghts_flume"):
        again = store.run("flume", {"x": 1}, produce)
    assert produce.calls == 2
    assert again.path == first.path and (again.path / "forces.txt").read_text() == FORCES
    warning = caplog.messages[-1]
    assert first.path.name in warning and "running it again" in warning
    asides = [p.name for p in store.root.iterdir() if p.name.startswith(".broken-")]
    assert len(asides) == 1 and asides[0].startswith(f".broken-{first.path.name}-")


def test_same_size_same_mtime_damage_is_found_with_verify(store):
    produce = Producer()
    first = store.run("flume", {"x": 1}, produce)
    forces = first.path / "forces.txt"
    st = forces.stat()
    forces.write_text(FORCES.replace("94.8", "49.8"))         # same size
    os.utime(forces, ns=(st.st_atime_ns, st.st_mtime_ns))     # and the old mtime
    assert store.find("flume", {"x": 1}) is not None          # the cheap check cannot see it
    verified = RunStore(store.root, verify=True)
    assert verified.find("flume", {"x": 1}) is None
    with pytest.raises(DamagedRun, match="forces.txt differs from its SHA-256"):
        read_record(first.path, verify=True)


def test_a_copied_store_is_rehashed_once_and_reused(store, tmp_path):
    produce = Producer()
    first = store.run("flume", {"x": 1}, produce)
    later = time.time() + 100
    for p in first.path.rglob("*.txt"):
        os.utime(p, (later, later))                           # as after cp without -p
    assert store.find("flume", {"x": 1}) is not None
    cache = json.loads((first.path / ".verified.json").read_text())
    assert set(cache) == {"forces.txt", "sub/contacts.txt"}
    assert store.run("flume", {"x": 1}, produce).path == first.path and produce.calls == 1


def test_a_directory_without_manifest_is_replaced_not_a_blocker(store):
    # the Errno 39: a directory at the final name without manifest.json
    final = store.path_for("flume", {"x": 2})
    final.mkdir(parents=True)
    (final / "forces.txt").write_text("half a run\n")
    produce = Producer()
    rec = store.run("flume", {"x": 2}, produce)
    assert rec.path == final and (final / "forces.txt").read_text() == FORCES
    assert not [p for p in store.root.iterdir() if p.name.startswith(".tmp-")]
    assert store.run("flume", {"x": 2}, produce).path == final and produce.calls == 1


def test_an_unfinished_directory_appearing_during_the_run_is_set_aside(store):
    final = store.path_for("flume", {"x": 3})

    def produce(d):
        final.mkdir()                                         # appears while LIGGGHTS runs
        (final / "junk").write_text("x")
        (d / "forces.txt").write_text(FORCES)
        return {}

    rec = store.run("flume", {"x": 3}, produce)
    assert (rec.path / "forces.txt").read_text() == FORCES and not (rec.path / "junk").exists()


def test_an_interrupted_run_leaves_no_tmp_directory(store):
    def produce(d):
        (d / "forces.txt").write_text("partial")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        store.run("flume", {"x": 4}, produce)
    assert not list(store.root.iterdir())


def _fake_tmp(root, key, pid, age_s, host=None):
    ms = int((time.time() - age_s) * 1000)
    name = f".tmp-{key}-{pid}-{ms}" + (f"-{host}" if host else "")
    (root / name).mkdir(parents=True)
    (root / name / "in.liggghts").write_text("units si\n")
    return name


def _dead_pid():
    pid = 999999
    while True:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return pid
        pid -= 1


def test_store_check_and_clean(store, capsys):
    import platform

    produce = Producer()
    ok = store.run("flume", {"x": 1}, produce)
    bad = store.run("flume", {"x": 2}, produce)
    (bad.path / "forces.txt").write_text("cut\n")
    unfinished = store.path_for("flume", {"x": 3})
    unfinished.mkdir()
    root = store.root
    running = _fake_tmp(root, "flume-" + "a" * 16, os.getpid(), 60, platform.node())
    dead = _fake_tmp(root, "flume-" + "b" * 16, _dead_pid(), 60, platform.node())
    old = _fake_tmp(root, "flume-" + "c" * 16, os.getpid(), 2 * 86400, platform.node())
    other_host = _fake_tmp(root, "flume-" + "d" * 16, _dead_pid(), 60, "elsewhere-node")
    (root / ".features").mkdir()                              # not the store's: left alone
    status = {e.name: e.status for e in scan(root)}
    assert status == {ok.path.name: "ok", bad.path.name: "damaged", unfinished.name: "unfinished",
                      running: "running", dead: "stale", old: "stale", other_host: "running"}

    assert main(["store", "check", "--store", str(root)]) == 1
    out = capsys.readouterr().out
    assert f"damaged    {bad.path.name}" in out and "flume store clean removes 4" in out
    assert main(["store", "clean", "--store", str(root)]) == 0
    left = {p.name for p in root.iterdir()}
    assert left == {ok.path.name, running, other_host, ".features"}
    assert main(["store", "check", "--store", str(root)]) == 0
    assert store.run("flume", {"x": 1}, produce).path == ok.path and produce.calls == 2


@pytest.mark.liggghts
def test_a_damaged_real_run_is_run_again_to_the_same_bytes(tmp_path, caplog, monkeypatch):
    """The issue's reproduction with LIGGGHTS: forces.txt cut at a line boundary is not read
    (it reported 0.0 N with exit 0); the run is made again, byte-identical (same seed)."""
    from liggghts_flume.experiments.flume import run_flume

    from .tiny_campaign import scenarios

    monkeypatch.setenv("LIGGGHTS_FLUME_CACHE", str(tmp_path / "cache"))
    scenario, store = scenarios(1)[0], RunStore(tmp_path / "runs")
    first = run_flume(scenario, store=store, progress=False)
    forces = first.path / "forces.txt"
    original = forces.read_bytes()
    lines = original.splitlines(keepends=True)
    forces.write_bytes(b"".join(lines[: len(lines) // 2]))
    with caplog.at_level(logging.WARNING, logger="liggghts_flume"):
        again = run_flume(scenario, store=store, progress=False)
    assert again.path == first.path and forces.read_bytes() == original
    assert f"run {first.path} is damaged: forces.txt differs" in caplog.messages[-1]


# --- a code digest that moved, inputs that did not ----------------------------------------

class Inputs:
    """prepare(): writes the run's inputs (a deck), counting its calls."""

    def __init__(self, deck="run 1000\n"):
        self.calls, self.deck = 0, deck

    def __call__(self, d):
        self.calls += 1
        (d / "in.liggghts").write_text(self.deck)


def test_a_run_under_an_older_code_digest_with_the_same_inputs_is_reused(store):
    produce, inputs = Producer(), Inputs()
    old = store.run("flume", {"x": 1, "deck_templates": "aaaa"}, produce, inputs)
    assert (old.path / "in.liggghts").is_file() and produce.calls == 1
    new_key = {"x": 1, "deck_templates": "bbbb"}        # an input check added: same files
    again = store.run("flume", new_key, produce, inputs)
    assert again.path == old.path and produce.calls == 1 and inputs.calls == 2
    assert not store.path_for("flume", new_key).exists()
    alias = store.root / f".alias-{store.path_for('flume', new_key).name}.json"
    assert json.loads(alias.read_text())["run"] == old.path.name
    # the alias answers later looks without writing the inputs again
    assert store.find("flume", new_key).path == old.path
    assert store.run("flume", new_key, produce, inputs).path == old.path and inputs.calls == 2
    assert not list(store.root.glob(".tmp-*"))


@pytest.mark.parametrize("change", ["inputs", "parameters"])
def test_a_run_with_other_inputs_or_parameters_is_not_taken_for_it(store, change):
    produce = Producer()
    old = store.run("flume", {"x": 1, "deck_templates": "aaaa"}, produce, Inputs())
    key = {"x": 1 if change == "inputs" else 2, "deck_templates": "bbbb"}
    deck = "run 2000\n" if change == "inputs" else "run 1000\n"
    new = store.run("flume", key, produce, Inputs(deck))
    assert new.path != old.path and produce.calls == 2
    assert new.path == store.path_for("flume", key)
    assert (new.path / "in.liggghts").read_text() == deck


def test_an_alias_to_a_damaged_run_is_not_followed(store):
    produce, inputs = Producer(), Inputs()
    old = store.run("flume", {"x": 1, "deck_templates": "aaaa"}, produce, inputs)
    new_key = {"x": 1, "deck_templates": "bbbb"}
    store.run("flume", new_key, produce, inputs)
    (old.path / "forces.txt").write_text("# t wall\n0.0 9.0\n")        # damaged since
    assert store.find("flume", new_key) is None
    made = store.run("flume", new_key, produce, inputs)
    assert made.path == store.path_for("flume", new_key) and produce.calls == 2
    assert (made.path / "forces.txt").read_text() == FORCES


@pytest.mark.liggghts
def test_a_changed_input_writer_that_writes_the_same_files_reuses_the_run(tmp_path,
                                                                             monkeypatch):
    """Issue 29's input checks moved the flume digest and 46 screening runs were made again,
    byte-identical but for the timings: a new digest over the same input files is the run."""
    from liggghts_flume.experiments import flume
    from liggghts_flume.experiments.flume import run_flume

    from .tiny_campaign import scenarios

    monkeypatch.setenv("LIGGGHTS_FLUME_CACHE", str(tmp_path / "cache"))
    scenario, store = scenarios(1)[0], RunStore(tmp_path / "runs")
    first = run_flume(scenario, store=store, progress=False)
    monkeypatch.setattr(flume, "templates_digest", lambda kind: "0123456789abcdef")
    assert flume.run_key(scenario)["deck_templates"] == "0123456789abcdef"
    again = run_flume(scenario, store=store, progress=False)
    assert again.path == first.path
    assert again.manifest["created_utc"] == first.manifest["created_utc"]
    assert sorted(p.name for p in store.root.glob("flume-*")) == [first.path.name]


def test_a_batch_start_stamp_tells_runs_made_before_it_from_runs_made_after_it():
    """created_utc has whole seconds: a run finished in the second a sweep starts must count
    as reused, and one finished after the start as computed (a sweep once counted a run of the
    sweep before, made in the same second, as its own)."""
    from datetime import datetime, timezone

    from liggghts_flume.runstore import start_stamp_utc

    def created():                    # as RunStore._finish stamps a manifest
        return datetime.now(timezone.utc).isoformat(timespec="seconds")

    before = created()
    stamp = start_stamp_utc()
    after = created()
    assert before < stamp <= after
