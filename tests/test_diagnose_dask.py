"""``flume diagnose --scheduler``: the criticism's runs on a Dask cluster, the same runs and
features as on the local pool (a tiny case: one configuration, 4 stones, 0.8 s of flow)."""

from __future__ import annotations

import shutil

import pandas as pd
import pytest

from liggghts_flume.diagnosis.diagnose import run_features
from liggghts_flume.diagnosis.scenarios import DiagnosisScenario
from liggghts_flume.geometry import Flume
from liggghts_flume.runstore import scan
from liggghts_flume.scenario import RunControl, Scenario

pytestmark = [pytest.mark.liggghts,
              pytest.mark.skipif(shutil.which("liggghts") is None,
                                 reason="LIGGGHTS not installed (make system-deps)")]

TINY = DiagnosisScenario(
    "tiny", Scenario(flume=Flume(slope_length_m=1.0, box_length_m=0.3), n_stones=4,
                     control=RunControl(settle_time_s=0.2, max_time_s=0.8, min_time_s=0.8,
                                        quench_time_s=0.05)),
    configurations=(("C1", 45.0, 0.0),), seeds=(1,))


def test_the_runs_of_a_diagnosis_go_to_a_dask_cluster_and_match_the_local_pool_s(tmp_path):
    from distributed import Client, LocalCluster, get_task_stream

    from liggghts_flume.campaign.execute import DaskExecutor

    store = tmp_path / "store"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        with get_task_stream(client) as ts:
            on_dask, n, failed = run_features(TINY, TINY.configurations, [],
                                              store_root=str(store),
                                              executor=DaskExecutor(client))
        assert len(ts.data) == 1                       # the one run, made by the cluster
    assert n == 1 and not failed
    made = [e.name for e in scan(store) if e.name.startswith("flume-")]
    assert len(made) == 1
    # the local pool finds the run in the store and reads the same features from it
    local, n, _ = run_features(TINY, TINY.configurations, [], store_root=str(store), workers=1)
    assert [e.name for e in scan(store) if e.name.startswith("flume-")] == made
    assert len(on_dask) > 0
    pd.testing.assert_frame_equal(on_dask, local)
