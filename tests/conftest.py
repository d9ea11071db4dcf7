"""The test tiers (issue 12, item 7), enforced here rather than trusted to each file.

* A test that runs LIGGGHTS carries ``@pytest.mark.liggghts``.  Where the binary is not found
  (``$LIGGGHTS_BINARY``, else ``liggghts`` on PATH: the Profile's own rule) it is skipped with
  a reason that says so and how to get it.
* Every other test runs with ``LIGGGHTS_BINARY`` pointing nowhere: one that starts the solver
  without the marker fails (SolverNotFound) instead of quietly needing LIGGGHTS, so
  ``pytest -m "not liggghts"`` runs no LIGGGHTS at all and passes on a machine without it.
"""

from __future__ import annotations

import os
import shutil

import pytest

NOWHERE = "/nonexistent/liggghts-outside-the-liggghts-tier"


def _binary() -> str:
    return os.environ.get("LIGGGHTS_BINARY", "liggghts")


def pytest_collection_modifyitems(config, items):
    if shutil.which(_binary()) is not None:
        return
    skip = pytest.mark.skip(reason=f"LIGGGHTS not found (LIGGGHTS_BINARY={_binary()!r} is not an "
                                   "executable on PATH): make system-deps installs Debian's "
                                   "liggghts, or point LIGGGHTS_BINARY at a binary")
    for item in items:
        if item.get_closest_marker("liggghts") is not None:
            item.add_marker(skip)


@pytest.fixture(autouse=True)
def _no_solver_outside_the_liggghts_tier(request, monkeypatch):
    if request.node.get_closest_marker("liggghts") is None:
        monkeypatch.setenv("LIGGGHTS_BINARY", NOWHERE)


def pytest_terminal_summary(terminalreporter):
    """Every fresh seed drawn (tests/seeds.py), so a passing run's draws are on record too."""
    from tests.seeds import DRAWN

    if not DRAWN:
        return
    terminalreporter.section("fresh seeds drawn (FLUME_REPLAY_SEED=<seed> replays a draw)")
    for test, seed in DRAWN:
        terminalreporter.write_line(f"{seed:>7d}  {test}")
