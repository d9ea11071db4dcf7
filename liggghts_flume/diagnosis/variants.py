"""The runs a round-2 criticism reads: the paper's grid (the campaign's baseline) and each run
cause's variants (the grid's configurations at other values of one contact input), run on the
campaign's executor where missing, and the store's finished flume runs as features."""

from __future__ import annotations

import json
from pathlib import Path

from ..progress import counter

from ..campaign.execute import LocalPool
from ..experiments.retry import run_or_retry
from ..campaign.grid import ANGLES_DEG, CLUSTERS, OFFSETS_M, cell_scenario
from ..errors import DamagedRun, FlumeInputError
from ..runstore import MANIFEST, RunStore
from ..scenario import Scenario
from .causes import get_cause
from ..recalibration_files import RECALIBRATIONS


def parse_variants(items: list[str] | None) -> dict[str, list]:
    """``["runout_friction=0.2,0.7", "contact_law=hertz"]`` -> {"runout_friction": [0.2, 0.7],
    "contact_law": ["hertz"]}, each checked."""
    out: dict[str, list] = {}
    for item in items or []:
        if "=" not in item:
            raise FlumeInputError("variant", item, "CAUSE=V1,V2,... e.g. runout_friction=0.7,1.0")
        name, raw = (s.strip() for s in item.split("=", 1))
        c = get_cause(name)
        if not c.needs_runs or name in ("shape", "bed"):
            raise FlumeInputError("variant", name, "a cause that needs runs (not shape or bed)")
        if c.kind == "categorical":
            cats = {str(v): v for v in c.categories}
            vals = [v.strip() for v in raw.split(",") if v.strip()]
            bad = [v for v in vals if v not in cats]
            if bad or not vals:
                raise FlumeInputError(name, raw, f"comma-separated values of {', '.join(cats)}")
            out[name] = [cats[v] for v in vals]
            continue
        try:
            values = [float(v) for v in raw.split(",") if v.strip()]
        except ValueError:
            raise FlumeInputError(name, raw, "comma-separated numbers") from None
        if not values:
            raise FlumeInputError(name, raw, "at least one value")
        out[name] = [float(c.check(v)) for v in values]
    return out


def variant_scenarios(variants: dict[str, list[float]], shapes=("spheres",), seeds=(1,)
                      ) -> list[Scenario]:
    """The grid's 24 configurations at each variant value, for ``shapes`` and ``seeds``; a
    re-calibrated choice's value (diagnosis/recalibrated.py) for the shapes it is calibrated
    for."""
    out = []
    for name, values in variants.items():
        cause = get_cause(name)
        recal = {r.value: r.shapes for r in RECALIBRATIONS if r.cause == name}
        for v in values:
            for shape in recal.get(v, shapes):
                for c in CLUSTERS:
                    for a in ANGLES_DEG:
                        for o in OFFSETS_M:
                            for s in seeds:
                                sc = cell_scenario(Scenario(), c, a, o, shape, s)
                                out.append(cause.apply_run(sc, v))
    return out


def ensure_runs(scenarios: list[Scenario], *, store_root: str = "runs",
                workers: int | None = None, executor=None) -> list:
    """Run the scenarios that have no finished run (reusing the others) on ``executor`` (the
    campaign's: ``LocalPool(workers)`` by default, or a ``DaskExecutor``, whose workers get
    the store's absolute path); returns [(scenario, run dir or the exception)]."""
    if executor is None:
        executor = LocalPool(workers)
    else:                    # the workers share the store at the same absolute path
        store_root = str(Path(store_root).resolve())
    calls = [(sc, store_root) for sc in scenarios]
    out: list = [None] * len(calls)
    with counter(len(calls), "criticism runs") as bar:
        for i, res, err in executor.map_unordered(_run, calls):
            out[i] = (scenarios[i], err if err is not None else res)
            bar.update(1)
    return out


def _run(scenario: Scenario, store_root: str) -> str:
    return str(run_or_retry(scenario, RunStore(store_root)))


def finished_flume_runs(store_root: str = "runs", *, paper_only: bool = False) -> list[Path]:
    """Every finished flume run directory of a store (a manifest that says kind flume; a
    directory without one is unfinished and skipped).  ``paper_only``: only runs of the
    paper's set-up (its flume at any angle and offset, whole clusters, the default run
    control), as the criticism of Tables 2-3 reads them; a reduced test run is left out."""
    from ..runstore import inspect_run

    root = Path(store_root)
    out = []
    for d in sorted(root.glob("flume-*")):
        if not (d / MANIFEST).exists():
            continue
        problem, manifest = inspect_run(d)     # its files as they were when it finished
        if problem is not None:
            raise DamagedRun(d, f"{problem} (flume store check lists the broken runs)")
        if manifest.get("kind") != "flume":
            continue
        if paper_only and not is_paper_setup(manifest.get("parameters") or {}):
            continue
        out.append(d)
    return out


def one_run_per_scenario(run_dirs: list[Path]) -> tuple[list[Path], list[tuple[Path, Path]]]:
    """The runs with one run per scenario: runs whose parameters differ only in the deck
    digest (``deck_templates``: the same Scenario run before and after a change to the code
    that writes inputs) are one scenario, and counting both would double its seeds.  The run
    of the current digest is kept, else the latest made.  Returns (kept, [(dropped, kept)])."""
    from ..deck import templates_digest

    current = templates_digest("flume")
    groups: dict[str, list[tuple[dict, Path]]] = {}
    for d in run_dirs:
        m = json.loads((Path(d) / MANIFEST).read_text())
        params = dict(m.get("parameters") or {})
        params.pop("deck_templates", None)
        groups.setdefault(json.dumps(params, sort_keys=True), []).append((m, Path(d)))
    kept, dropped = [], []
    for runs in groups.values():
        runs.sort(key=lambda md: (md[0]["parameters"].get("deck_templates") == current,
                                  md[0].get("created_utc", "")), reverse=True)
        kept.append(runs[0][1])
        dropped += [(d, runs[0][1]) for _, d in runs[1:]]
    order = {Path(d): i for i, d in enumerate(run_dirs)}
    return sorted(kept, key=order.get), dropped


def scenarios_not_in(run_dirs: list[Path], keys: set[str]) -> list[Path]:
    """One run per scenario (``one_run_per_scenario``) of the scenarios none of whose runs has
    a key in ``keys``: what a features table of those keys lacks.  A scenario re-run under a
    newer deck digest is the same scenario, so its features are not computed again."""
    kept, dropped = one_run_per_scenario(run_dirs)
    held = {d for d in run_dirs if _key(d) in keys}       # each manifest's key read once
    seen = {kept_d for d, kept_d in dropped if d in held}
    return [d for d in kept if d not in held and d not in seen]


def _key(run_dir: Path) -> str:
    return json.loads((Path(run_dir) / MANIFEST).read_text())["key"]


def is_paper_setup(params: dict) -> bool:
    """A run of the paper's flume (any slope angle, wall offset and bed), whole cluster,
    default run control."""
    import dataclasses

    from ..geometry import Flume
    from ..scenario import RunControl

    from ..runstore import canonical_json

    def plain(obj):                     # tuples as the manifest's JSON lists
        return json.loads(canonical_json(obj))

    flume = dict(params.get("flume") or {})
    ref = plain(dataclasses.asdict(Flume()))
    for k in ("slope_angle_deg", "wall_offset_m", "bed"):
        flume.pop(k, None)
        ref.pop(k, None)
    return (flume == ref and params.get("n_stones") is None
            and params.get("control") == plain(dataclasses.asdict(RunControl())))
