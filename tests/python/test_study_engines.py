"""The dask engine on a real LocalCluster of 2 worker processes: bitwise the same results as
the local engine, and a worker killed mid-study loses and repeats no run."""

from __future__ import annotations

import os
import signal
from collections import Counter

import numpy as np
import pytest

from flexarm.study import load_study, run_study
from flexarm.study.spec import METRICS

distributed = pytest.importorskip("dask.distributed", reason="needs flexarm[dask]")

STUDY = """
[simulation]
duration_s = 2.0
[study]
controllers = ["dfs", "pd"]
[uncertainty]
samples = 40
seed = 11
[uncertainty.parameters]
"beam.payload_mass" = { distribution = "uniform", low = 0.0, high = 0.1 }
"controllers.dfs.k" = { distribution = "normal", mean = 80.0, std = 40.0 }
"noise.seed" = { values = [1, 2, 3] }
"noise.hub_angle" = { values = [0.0, 1e-5] }
"""


@pytest.fixture(scope="module")
def spec(tmp_path_factory):
    path = tmp_path_factory.mktemp("study") / "study.toml"
    path.write_text(STUDY)
    return load_study(path)


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


def _assert_identical(a, b):
    np.testing.assert_array_equal(a["run_id"], b["run_id"])
    np.testing.assert_array_equal(a["status"], b["status"])
    np.testing.assert_array_equal(a["stable"], b["stable"])
    for m in METRICS:  # bitwise: NaN where NaN, every other bit the same
        assert a[m].tobytes() == b[m].tobytes(), m


def test_dask_and_local_engines_give_identical_results(spec, client):
    local = run_study(spec, "local")
    dask = run_study(spec, "dask", scheduler=client.scheduler.address)
    assert len(local["run_id"]) == spec.size == 80
    _assert_identical(local, dask)
    assert 0 < local["stable"].sum() < spec.size  # the draws reach unstable DFS gains


def test_a_worker_killed_mid_study_loses_and_repeats_no_run(spec, client):
    before = client.run(os.getpid)
    killed: list[int] = []

    def kill_once(done: int, total: int) -> None:
        if not killed and done < total:  # after the first chunk, the others still pending
            # a worker that holds a chunk now (one that had finished its chunks would lose
            # nothing); the first one if the scheduler shows none in flight
            busy = [address for address, keys in client.processing().items() if keys]
            pid = before[busy[0]] if busy else next(iter(before.values()))
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    dask = run_study(spec, "dask", scheduler=client.scheduler.address, progress=kill_once)
    assert killed  # the kill happened mid-study
    # and cost work: the chunks the dead worker held were computed again elsewhere
    log = client.run_on_scheduler(
        lambda dask_scheduler: [(str(t[0]), t[2]) for t in dask_scheduler.transition_log]
    )
    starts = Counter(key for key, to in log if to == "processing" and "run_dask_chunk" in key)
    assert max(starts.values()) >= 2
    np.testing.assert_array_equal(np.sort(dask["run_id"]), np.arange(spec.size))
    assert np.bincount(dask["run_id"]).max() == 1
    _assert_identical(run_study(spec, "local"), dask)
    client.wait_for_workers(2, timeout=30)
    assert killed[0] not in client.run(os.getpid).values()  # the nanny started a new worker
