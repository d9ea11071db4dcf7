"""Decks of the settle-once study case (case.toml) without running LIGGGHTS: the four wall
offsets (decks/x0.00 ... x0.60), full-size C1/C2 clumps and C2 spheres at 45 deg and the
wall at the toe, and the case as 20 spheres.  Run from the directory the decks go into:

    cd scratch-settle && ../.venv/bin/python ../benchmarks/settle_once/decks.py
"""
import dataclasses
import hashlib
from pathlib import Path

from liggghts_flume.experiments.flume import write_flume_inputs
from liggghts_flume.scenario import Scenario
from liggghts_flume.scenario_file import load_scenario_file

HERE = Path(__file__).resolve().parent
base = load_scenario_file(HERE / "case.toml").scenario
cases = {f"x{x:.2f}": base.replace(flume=dataclasses.replace(base.flume, wall_offset_m=x))
         for x in (0.0, 0.25, 0.40, 0.60)}
cases.update({"C1-clumps": Scenario(cluster="C1", shape="clumps", seed=1),
              "C2-clumps": Scenario(cluster="C2", shape="clumps", seed=1),
              "C2-spheres": Scenario(cluster="C2", shape="spheres", seed=1),
              "spheres20": base.replace(shape="spheres")})
for name, s in cases.items():
    d = Path("decks") / name
    d.mkdir(parents=True, exist_ok=True)
    write_flume_inputs(s, d)
    print(name, {p.name: hashlib.sha256(p.read_bytes()).hexdigest()[:8]
                 for p in sorted((d / "meshes").iterdir())})
