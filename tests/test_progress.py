"""Progress that fits where it goes (issue 13): a bar on a terminal, a few lines in a log,
100 % when a run ends early, no 'nan s/run'."""

import io

import pytest

from liggghts_flume.progress import LineProgress, progress_bar
from liggghts_flume.runner import execute


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_a_terminal_gets_a_bar_and_a_log_gets_lines():
    from tqdm.auto import tqdm

    bar = progress_bar(10, "x", "runs", "{desc}: {n}/{total}", file=_Terminal())
    assert isinstance(bar, tqdm)
    bar.close()
    log = io.StringIO()
    line = progress_bar(10, "x", "runs", "{desc}: {n}/{total}", file=log)
    assert isinstance(line, LineProgress)
    for _ in range(10):
        line.update(1)                      # ten updates within a second: one line, then the end
    line.close()
    assert log.getvalue().splitlines() == ["x:  10% (1/10 runs, 0 s)", "x: 100% (10/10 runs, 0 s)"]


@pytest.mark.liggghts
def test_a_run_that_ends_early_reads_100_percent_in_a_few_lines(tmp_path, capsys):
    # 1000 steps printed every 10 (100 thermo lines) reaching 1 s of a 2 s budget: as a run
    # at rest before its max time.  The old bar wrote an update per line and stopped at 50 %.
    (tmp_path / "in.liggghts").write_text(
        "units si\natom_style granular\nboundary f f f\nregion d block 0 1 0 1 0 1\n"
        "create_box 1 d\natom_modify sort 0 0.0\ntimestep 0.001\n"
        "variable t_release equal step*dt\n"
        "thermo_style custom step v_t_release atoms\nthermo 10\nrun 1000\n")
    execute(tmp_path, progress_total_s=2.0, time_columns={"v_t_release": 0.0},
            description="tiny")
    err = capsys.readouterr().err.splitlines()
    assert 1 <= len(err) <= 3
    assert err[-1].startswith("tiny: 100% (2.00/2.00 s simulated")


def test_a_campaign_whose_runs_all_fail_shows_no_nan(tmp_path, capsys):
    from liggghts_flume.campaign import CampaignFailed, LocalPool, run_campaign
    from liggghts_flume.runner import Profile

    from .tiny_campaign import scenarios

    with pytest.raises(CampaignFailed):
        run_campaign(scenarios(2), out=tmp_path / "out", store=tmp_path / "runs",
                     executor=LocalPool(1), profile=Profile(binary="no-such-liggghts"))
    err = capsys.readouterr().err
    assert "2/2 runs" in err and "nan" not in err


def test_a_pool_counter_in_a_log_writes_a_few_lines_not_one_an_update():
    """The criticism's, the features' and the sweep's counters (issue 28: a non-terminal
    `flume diagnose` printed hundreds of carriage-return updates)."""
    import io

    from liggghts_flume.progress import counter

    log = io.StringIO()
    with counter(1000, "criticism runs", file=log) as bar:
        for _ in range(1000):
            bar.update(1)
    lines = log.getvalue().splitlines()
    assert 1 <= len(lines) <= 3 and "\r" not in log.getvalue()
    assert lines[-1].startswith("criticism runs: 100% (1000/1000 run")
