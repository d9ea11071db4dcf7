"""Fresh seeds for the tests that draw at random, and a record of every one drawn.

A test that draws calls :func:`fresh_seed`; ``FLUME_REPLAY_SEED=<seed>`` replays a draw.
Each seed is kept with the test that drew it and printed at the end of the run
(``conftest.pytest_terminal_summary``), passed or failed, so a CI log says which draws a
green run covered (issue 25: "three fresh clones in a row, with their seeds").
"""

from __future__ import annotations

import os
import random

#: (test node id, seed) for every draw of this pytest process, in order
DRAWN: list[tuple[str, int]] = []


def fresh_seed(upper: int = 10 ** 6) -> int:
    """A seed in ``[0, upper)`` from the system's entropy, or ``$FLUME_REPLAY_SEED``."""
    replay = os.environ.get("FLUME_REPLAY_SEED")
    seed = int(replay) if replay else random.SystemRandom().randrange(upper)
    test = os.environ.get("PYTEST_CURRENT_TEST", "outside a test").rsplit(" (", 1)[0]
    DRAWN.append((test, seed))
    return seed
