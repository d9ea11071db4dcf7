"""One interface for every experiment (ASE's ``CalculatorTemplate`` habit): a template says
how to write an experiment's inputs, how to run LIGGGHTS on them and how to read what the run
gives; :func:`run_experiment` is the one place that strings the three together inside the
run store, for the flume run, the drop test and the heap test alike.

* ``key(spec)``: what the run directory is named by -- the experiment, the digest of the code
  that writes its inputs (``deck.templates_digest(kind)``) and the spec's parameters;
* ``write_inputs(spec, directory) -> facts``: deck, meshes, stone templates (no LIGGGHTS);
* ``execute(spec, directory, profile, progress) -> screen``: the solver, through
  ``runner.execute`` (the Profile says which binary and how it is launched);
* ``read_results(spec, directory, facts, screen) -> dict``: the checks (every stone inserted,
  none lost) and what the experiment measures, for the manifest.

A failed check raises (``SolverFailed``/``StonesLost``) and the run is never renamed into
place; a finished run is reused from the store without LIGGGHTS.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

from ..runner import Profile, liggghts_version
from ..runstore import RunRecord, RunStore


class ExperimentTemplate(Protocol):
    kind: str

    def key(self, spec) -> dict: ...

    def write_inputs(self, spec, directory: Path) -> dict: ...

    def execute(self, spec, directory: Path, profile: Profile, progress: bool) -> str: ...

    def read_results(self, spec, directory: Path, facts: dict, screen: str) -> dict: ...


def run_experiment(template: ExperimentTemplate, spec, *, store: RunStore | None = None,
                   profile: Profile | None = None, progress: bool = False,
                   extra_files: dict[str, str] | None = None,
                   extra_manifest: dict | None = None) -> RunRecord:
    """The finished run of ``spec`` (from the store, or made now by ``template``).

    ``extra_files`` (name -> text) are written into a new run's directory and
    ``extra_manifest`` is added to its manifest; neither is part of the run key, and a reused
    run keeps its own."""
    store = store or RunStore("runs")
    profile = profile or Profile()
    version = liggghts_version(profile.binary)

    written = {}

    def prepare(tmp: Path) -> None:
        # the inputs first: a finished run with the same files under an older code digest
        # is this run (RunStore.same_inputs), and nothing is run
        written["facts"] = template.write_inputs(spec, tmp)

    def produce(tmp: Path) -> dict:
        facts = written["facts"]
        screen = template.execute(spec, tmp, profile, progress)
        results = template.read_results(spec, tmp, facts, screen)
        for name, text in (extra_files or {}).items():
            (tmp / name).write_text(text)
        return {"liggghts_version": version, **results, **(extra_manifest or {})}

    return store.run(template.kind, template.key(spec), produce, prepare)
