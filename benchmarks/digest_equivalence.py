"""Check that the current code writes every input of stored flume runs byte for byte, and print
the digest equivalence that then keeps their keys (inputs/digest-equivalences.toml, read by
``deck.templates_digest``).

Usage (from the repository root)::

    python benchmarks/digest_equivalence.py --store /path/to/runs [--limit N] [--out FILE]

Every finished flume run of the store (or the first ``--limit`` of each shape) is rebuilt as a
Scenario from its manifest's parameters (the clumps as stone shape rounded-v1: a run stored
before issue 26 has no ``stone_shape``), its key parameters checked equal to the stored ones
(all but the digest), its inputs written with the current code into a temporary folder
(``write_flume_inputs``) and every file written there compared with the run's file of the same
name.  Exit 1 if any run differs or no run was checked.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from collections import Counter
from pathlib import Path

from liggghts_flume.contact import ContactModel
from liggghts_flume.deck import code_digest
from liggghts_flume.experiments.flume import run_key, write_flume_inputs
from liggghts_flume.geometry import Flume
from liggghts_flume.scenario import RunControl, Scenario


def _sha(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def scenario_of(params: dict) -> Scenario:
    return Scenario(flume=Flume(**params["flume"]), cluster=params["cluster"],
                    shape=params["shape"], seed=params["seed"],
                    spheres_per_clump=params["spheres_per_clump"], n_stones=params["n_stones"],
                    contact=ContactModel(**params["contact"]),
                    control=RunControl(**params["control"]),
                    stone_shape=params.get("stone_shape", "rounded-v1"))


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--store", default="runs")
    ap.add_argument("--limit", type=int, default=None, help="runs per shape (default all)")
    ap.add_argument("--out", default=None, help="a JSON summary of the check")
    a = ap.parse_args()
    bad, checked, files, records = [], Counter(), 0, Counter()
    for man in sorted(Path(a.store).glob("flume-*/manifest.json")):
        d = man.parent
        m = json.loads(man.read_text())
        stored = dict(m["parameters"])
        if "stone_shape" in stored or stored.get("experiment") != "flume":
            continue
        shape = stored["shape"]
        if a.limit is not None and checked[shape] >= a.limit:
            continue
        digest = stored.pop("deck_templates")
        s = scenario_of(stored)
        key = run_key(s)
        key.pop("deck_templates")
        if json.loads(json.dumps(key)) != stored:
            bad.append((str(d), "parameters differ"))
            continue
        with tempfile.TemporaryDirectory() as tmp:
            write_flume_inputs(s, Path(tmp))
            for f in sorted(p for p in Path(tmp).rglob("*") if p.is_file()):
                rel = f.relative_to(tmp)
                files += 1
                if not (d / rel).is_file() or _sha(d / rel) != _sha(f):
                    bad.append((str(d), f"{rel} differs"))
        checked[shape] += 1
        records[digest] += 1
    summary = {"runs_checked": dict(checked), "input_files_compared": files,
               "runs_differing": len({d for d, _ in bad}), "stored_digests": dict(records),
               "code_digest": code_digest("flume"), "differences": bad[:50]}
    print(json.dumps(summary, indent=1))
    if a.out:
        Path(a.out).write_text(json.dumps(summary, indent=1) + "\n")
    return 1 if bad or not checked else 0


if __name__ == "__main__":
    sys.exit(main())
