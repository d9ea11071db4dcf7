
import pytest

from liggghts_flume.errors import SolverFailed, SolverNotFound
from liggghts_flume.runner import Profile, execute, liggghts_version
from liggghts_flume.runstore import RunStore, params_hash

# the solver tier: skipped with the reason where LIGGGHTS is not found (tests/conftest.py)
needs_liggghts = pytest.mark.liggghts


def test_missing_binary_says_how_to_install(tmp_path):
    (tmp_path / "in.liggghts").write_text("units si\n")
    with pytest.raises(SolverNotFound) as err:
        execute(tmp_path, profile=Profile(binary="no-such-liggghts-binary"))
    assert "apt-get install -y liggghts" in str(err.value)


@needs_liggghts
def test_version_is_read_from_the_binary_and_writes_nothing_here(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    liggghts_version.cache_clear()
    assert liggghts_version().startswith("LIGGGHTS-PUBLIC 3.")
    assert list(tmp_path.iterdir()) == []          # no log.liggghts in the caller's directory


def test_the_version_probe_follows_liggghts_binary(monkeypatch):
    monkeypatch.setenv("LIGGGHTS_BINARY", "/nonexistent/liggghts")
    liggghts_version.cache_clear()
    with pytest.raises(SolverNotFound, match="/nonexistent/liggghts"):
        liggghts_version()


@needs_liggghts
def test_failed_deck_raises_with_the_error_line_and_run_directory(tmp_path):
    (tmp_path / "in.liggghts").write_text("units si\nthis_is_not_a_command 1 2\n")
    with pytest.raises(SolverFailed) as err:
        execute(tmp_path)
    assert err.value.error_line.startswith("ERROR")
    assert "this_is_not_a_command" in err.value.error_line or "Unknown command" in err.value.error_line
    assert err.value.run_dir == tmp_path
    assert str(tmp_path) in str(err.value)


@needs_liggghts
def test_timeout_stops_the_run(tmp_path):
    (tmp_path / "in.liggghts").write_text(
        "units si\natom_style granular\nregion d block 0 1 0 1 0 1\ncreate_box 1 d\n"
        "variable a loop 100000000\nlabel l\nnext a\njump SELF l\n")
    with pytest.raises(SolverFailed) as err:
        execute(tmp_path, timeout_s=2)
    assert "did not finish within 2 s" in str(err.value)


def test_run_store_never_recomputes_and_never_shows_unfinished(tmp_path):
    store = RunStore(tmp_path)
    calls = []

    def produce(d):
        calls.append(d)
        (d / "out.txt").write_text("42\n")
        return {"answer": 42}

    a = store.run("demo", {"x": 1}, produce)
    b = store.run("demo", {"x": 1}, produce)
    assert len(calls) == 1 and a.path == b.path
    assert a.manifest["answer"] == 42 and "out.txt" in a.manifest["files"]
    assert a.path.name == f"demo-{params_hash({'x': 1})}"

    def fails(d):
        (d / "half.txt").write_text("half")
        raise SolverFailed("boom", d)

    with pytest.raises(SolverFailed):
        store.run("demo", {"x": 2}, fails)
    assert store.find("demo", {"x": 2}) is None
    assert not store.path_for("demo", {"x": 2}).exists()
    assert any(p.name.startswith(".tmp-demo-") for p in tmp_path.iterdir())


@needs_liggghts
def test_progress_bar_follows_the_simulated_time(tmp_path, capsys):
    # LIGGGHTS prints the column v_t_release as "t_releas": the bar must still find it
    (tmp_path / "in.liggghts").write_text(
        "units si\natom_style granular\nboundary f f f\nregion d block 0 1 0 1 0 1\n"
        "create_box 1 d\natom_modify sort 0 0.0\ntimestep 0.001\n"
        "variable t_release equal step*dt\n"
        "thermo_style custom step v_t_release atoms\nthermo 100\nrun 1000\n")
    screen = execute(tmp_path, progress_total_s=1.0, time_columns={"v_t_release": 0.0},
                     description="tiny")
    assert "t_releas" in screen
    err = capsys.readouterr().err
    assert "1.00/1.00 s simulated" in err and "100%" in err
