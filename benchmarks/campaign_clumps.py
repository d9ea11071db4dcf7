"""The paper grid's clumps of a stone shape for the seeds asked for, through the campaign machinery
(resumable).  python benchmarks/campaign_clumps.py OUT SEEDS [STONE_SHAPE], e.g.
python benchmarks/campaign_clumps.py results/campaign-faceted-v1-seed1 1 faceted-v1 (issue 26)."""
import sys
from liggghts_flume.campaign import LocalPool, run_campaign
from liggghts_flume.campaign.grid import grid
from liggghts_flume.runstore import RunStore
from liggghts_flume.models import load_model

if __name__ == "__main__":
    seeds = [int(s) for s in sys.argv[2].split(",")]
    stone = sys.argv[3] if len(sys.argv) > 3 else "faceted-v1"
    from liggghts_flume.scenario import Scenario
    base = Scenario(stone_shape=stone)
    sc = grid(shapes=("clumps",), seeds=seeds, base=base)
    model = load_model("baseline")
    res = run_campaign(sc, out=sys.argv[1], store=RunStore("runs"), executor=LocalPool(2),
                       grid_name="paper clumps seeds " + ",".join(map(str, seeds)), pad=model.pad,
                       extra_metrics={"model": model.label(), "stone_shape": stone})
    print(res.n_computed, res.n_reused, res.wallclock_s)
