"""The one lost-stone retry of a flume run, for every study (campaign, diagnosis, a scenario
file's run): a run in which LIGGGHTS loses a stone is run once more at a finer time step.

Not part of ``experiments/flume.py`` on purpose: that module writes the flume's inputs, so its
hash is in every flume run's key (deck.INPUT_SOURCES); how a failed run is retried is not.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from ..errors import StonesLost
from ..runstore import RunStore
from ..scenario import Scenario
from . import flume as _flume


def run_path(scenario: Scenario, store: RunStore) -> Path:
    """The directory of ``scenario``'s run: its key's, or the finished run of the same inputs
    that the key names (RunStore.find)."""
    key = _flume.run_key(scenario)
    found = store.find("flume", key)
    return found.path if found is not None else store.path_for("flume", key)


# A run in which LIGGGHTS loses a stone is run once more with this many steps per shortest
# contact (the default is 10).  Measured: the two campaign runs of 2026-12-12 that lost a clump
# through the bed-wall corner at the toe (C1 45 deg and C2 60 deg, seed 2) kept every stone at
# 30.  The retry is a run of its own (its own key), so resuming finds it.
RETRY_TIMESTEP_SAFETY = 30.0


def retry_contact(contact):
    """The finer-step ContactModel a lost-stone run is retried with, or None if it already
    is at the retry's step (a flume run's and a calibration drop's: one rule)."""
    if contact.timestep_safety >= RETRY_TIMESTEP_SAFETY:
        return None
    return replace(contact, timestep_safety=RETRY_TIMESTEP_SAFETY)


def retry_scenario(scenario: Scenario) -> Scenario | None:
    """The finer-step Scenario a lost-stone run is retried with, or None if it already is."""
    contact = retry_contact(scenario.contact_model)
    return None if contact is None else scenario.replace(contact=contact)


def finished_run(scenario: Scenario, store: RunStore) -> Path | None:
    """The directory of ``scenario``'s finished run -- or of its finer-step retry, which exists
    only because the original lost a stone -- or None."""
    for s in (scenario, retry_scenario(scenario)):
        found = None if s is None else store.find("flume", _flume.run_key(s))
        if found is not None:
            return found.path
    return None


def run_or_retry(scenario: Scenario, store: RunStore, profile=None, *, run=None) -> Path:
    """The finished run of ``scenario`` (found, or run now): the directory.

    A run that loses a stone (:class:`StonesLost`) is retried once at
    ``RETRY_TIMESTEP_SAFETY`` steps per contact; its manifest says which step it ran at.
    The one lost-stone retry: the campaign, the diagnosis and a scenario file's run all get
    their runs here.  ``run(scenario) -> Path`` makes a run (default ``run_flume`` without
    a progress bar; a scenario file's run adds its file)."""
    done = finished_run(scenario, store)     # a retried run is not tried at the default again
    if done is not None:
        return done
    if run is None:
        def run(s):
            return _flume.run_flume(s, store=store, profile=profile, progress=False).path
    try:
        return run(scenario)
    except StonesLost:
        finer = retry_scenario(scenario)
        if finer is None:
            raise
        return run(finer)
