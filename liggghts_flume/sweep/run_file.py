"""Running one scenario file: the run carries the file it came from.

A new run directory gets ``scenario.toml`` (:func:`..scenario_file.canonical_toml`: every
value explicit, no paths, so ``flume run RUN_DIR/scenario.toml`` gives the same run key and
reuses the run) and its manifest gets ``scenario_file``: the path and the text of the file as
the user wrote it.  A run that loses a stone is retried once at a finer step, as the
campaign's runs are (experiments.retry.run_or_retry).
"""

from __future__ import annotations

from pathlib import Path

from ..experiments.retry import run_or_retry, run_path
from ..runstore import RunStore
from ..scenario_file import ScenarioFile, canonical_toml

SCENARIO_FILE = "scenario.toml"


def _run_one(sf: ScenarioFile, scenario, store: RunStore, profile, progress: bool) -> Path:
    from ..experiments.flume import run_flume

    canonical = canonical_toml(ScenarioFile(scenario, sf.pad, sf.model))
    source = {"path": str(sf.path) if sf.path else None, "text": sf.text or canonical}
    record = run_flume(scenario, store=store, profile=profile, progress=progress,
                       extra_files={SCENARIO_FILE: canonical},
                       extra_manifest={"scenario_file": source})
    return record.path


def run_scenario(sf: ScenarioFile, store: RunStore | Path | str = "runs", *, profile=None,
                 progress: bool = True) -> Path:
    """The finished run directory of ``sf`` (found in ``store``, or run now)."""
    store = store if isinstance(store, RunStore) else RunStore(store)
    done = run_or_retry(sf.scenario, store,
                        run=lambda s: _run_one(sf, s, store, profile, progress))
    if not (done / SCENARIO_FILE).exists() and done == run_path(sf.scenario, store):
        # a run made before it had a scenario file (CLI flags, the campaign): the canonical
        # file is a function of its parameters, so it is true of the run; the manifest is
        # left as it was
        (done / SCENARIO_FILE).write_text(canonical_toml(sf))
    return done
