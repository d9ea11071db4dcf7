"""A tiny real campaign for the interrupt tests: ``python -m tests.tiny_campaign STORE OUT N``
runs N reduced scenarios (3 stones, 0.6 s simulated, Table 6; a few seconds of LIGGGHTS each)
on one worker through the CLI's top-level handler, and prints the result as JSON."""

import json
import sys

from liggghts_flume.campaign import LocalPool, run_campaign
from liggghts_flume.cli import handled
from liggghts_flume.contact import ContactModel
from liggghts_flume.scenario import RunControl

from .flume_cases import reduced_scenario

TINY = RunControl(settle_time_s=0.2, max_time_s=0.4, min_time_s=0.2, quench_time_s=0.05)


def scenarios(n: int):
    base = reduced_scenario(contact=ContactModel(), n_stones=3, control=TINY)
    return [base.replace(seed=s) for s in range(1, n + 1)]


def main(store: str, out: str, n: str) -> int:
    def call():
        r = run_campaign(scenarios(int(n)), out=out, store=store, executor=LocalPool(1))
        print(json.dumps({"computed": r.n_computed, "reused": r.n_reused}))
        return 0
    return handled(call, f"python -m tests.tiny_campaign {store} {out} {n}")


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
