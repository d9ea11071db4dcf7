"""The runs a round-2 criticism reads: the paper's grid (the campaign's baseline) and each run
cause's variants (the grid's configurations at other values of one contact input), run on the
campaign's executor where missing, and the store's finished flume runs as features."""

from __future__ import annotations

import json
from pathlib import Path

from tqdm import tqdm

from ..campaign.execute import LocalPool, run_or_retry
from ..campaign.grid import ANGLES_DEG, CLUSTERS, OFFSETS_M, cell_scenario
from ..errors import FlumeInputError, SolverFailed
from ..runstore import MANIFEST, RunStore
from ..scenario import Scenario
from .causes import get_cause


def parse_variants(items: list[str] | None) -> dict[str, list[float]]:
    """``["runout_friction=0.2,0.7"]`` -> {"runout_friction": [0.2, 0.7]}, each checked."""
    out: dict[str, list[float]] = {}
    for item in items or []:
        if "=" not in item:
            raise FlumeInputError("variant", item, "CAUSE=V1,V2,... e.g. runout_friction=0.7,1.0")
        name, raw = (s.strip() for s in item.split("=", 1))
        c = get_cause(name)
        if not c.needs_runs or c.kind != "continuous":
            raise FlumeInputError("variant", name, "a continuous cause that needs runs")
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
    """The grid's 24 configurations at each variant value, for ``shapes`` and ``seeds``."""
    out = []
    for name, values in variants.items():
        cause = get_cause(name)
        for shape in shapes:
            for v in values:
                for c in CLUSTERS:
                    for a in ANGLES_DEG:
                        for o in OFFSETS_M:
                            for s in seeds:
                                sc = cell_scenario(Scenario(), c, a, o, shape, s)
                                out.append(cause.apply_run(sc, v))
    return out


def ensure_runs(scenarios: list[Scenario], *, store_root: str = "runs",
                workers: int | None = None) -> list:
    """Run the scenarios that have no finished run (reusing the others); returns
    [(scenario, run dir or the exception)]."""
    calls = [(sc, store_root) for sc in scenarios]
    out: list = [None] * len(calls)
    with tqdm(total=len(calls), desc="criticism runs", unit="run") as bar:
        for i, res, err in LocalPool(workers).map_unordered(_run, calls):
            out[i] = (scenarios[i], err if err is not None else res)
            bar.update(1)
    return out


def _run(scenario: Scenario, store_root: str) -> str:
    return str(run_or_retry(scenario, RunStore(store_root)))


def finished_flume_runs(store_root: str = "runs") -> list[Path]:
    """Every finished flume run directory of a store (a manifest that says kind flume; a
    directory without one is unfinished and skipped)."""
    root = Path(store_root)
    out = []
    for d in sorted(root.glob("flume-*")):
        m = d / MANIFEST
        if not m.exists():
            continue
        try:
            if json.loads(m.read_text()).get("kind") == "flume":
                out.append(d)
        except json.JSONDecodeError:
            raise SolverFailed(f"corrupt manifest in {d}", d) from None
    return out
