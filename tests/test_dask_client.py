"""Dask: an executor from a real Client or cluster, its dashboard, and a study through it."""

import math
import urllib.request

import pytest

from damperlab.errors import InputError
from damperlab.executor import make_executor

TASKS = [4.0, -1.0, 9.0]


@pytest.fixture(scope="module")
def cluster():
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        yield c


def test_executor_from_a_client_leaves_the_client_open(cluster):
    from dask.distributed import Client

    with Client(cluster) as client:
        with make_executor(client) as ex:
            assert ex.kind == "dask" and cluster.scheduler_address in ex.description
            outcomes = ex.map(math.sqrt, TASKS, progress=False)
        assert [o.value for o in outcomes] == [2.0, None, 3.0]
        assert outcomes[1].error == "ValueError: math domain error"
        assert client.status == "running"  # the caller's client: not closed by the executor
        assert client.submit(math.sqrt, 16.0).result() == 4.0
        with pytest.raises(InputError, match="decides its own workers"):
            make_executor(client, workers=2)


def test_executor_from_a_cluster_object_or_its_address(cluster):
    for scheduler in (cluster, cluster.scheduler_address):
        with make_executor(scheduler) as ex:
            assert [o.value for o in ex.map(math.sqrt, [25.0], progress=False)] == [5.0]


def test_bad_scheduler_object_is_refused():
    with pytest.raises(InputError, match="expected an address string or a dask.distributed.Client"):
        make_executor(42)


def test_a_study_through_a_client_matches_the_local_pool(cluster, tmp_path):
    import xarray as xr
    from dask.distributed import Client
    from test_faults import DEFINITION, N_RUNS, Oscillator

    from damperlab.sensitivity import run_oat_study

    with make_executor("serial") as ex:
        local = run_oat_study(DEFINITION, executor=ex, response=Oscillator(), progress=False)
    with Client(cluster) as client, make_executor(client) as ex:
        remote = run_oat_study(DEFINITION, None, ex, tmp_path / "store", response=Oscillator(), progress=False)
    assert remote.report.computed == N_RUNS and remote.report.failed == 0
    xr.testing.assert_equal(local.dataset, remote.dataset)


def test_local_cluster_serves_its_dashboard_on_localhost():
    pytest.importorskip("bokeh")
    with make_executor("local:1") as ex:
        assert ex.dashboard_link is None  # not started yet
        link = ex.start().dashboard_link
        assert link.startswith("http://127.0.0.1:") and not link.startswith("http://127.0.0.1:8787/")
        with urllib.request.urlopen(link, timeout=20) as page:
            assert page.status == 200
        assert [o.value for o in ex.map(math.sqrt, [9.0], progress=False)] == [3.0]


BATCH_SIZES = []


def _counting_batch(fn, tasks):
    BATCH_SIZES.append(len(tasks))
    return [(fn(t), None, None, 0.0) if t >= 0 else (None, "ValueError: math domain error", "", 0.0) for t in tasks]


def test_large_maps_go_in_batches_and_every_task_comes_back_once(cluster, monkeypatch):
    """executor.DASK_BATCH runs a task for maps of DASK_BATCH_FROM runs or more (93 % efficiency, README)."""
    from dask.distributed import Client

    from damperlab.executor import DASK_BATCH, DASK_BATCH_FROM
    n = DASK_BATCH_FROM + 3  # a last, partial batch too
    tasks = [float(i) - 5.0 for i in range(n)]  # five negative values fail, each alone
    seen = []
    import damperlab.executor as executor
    monkeypatch.setattr(executor, "_guarded_batch", _counting_batch)  # the in-process cluster calls it here
    BATCH_SIZES.clear()
    with Client(cluster) as client, make_executor(client) as ex:
        outcomes = ex.map(math.sqrt, tasks, progress=False, on_result=lambda o: seen.append(o.index))
    assert sorted(seen) == list(range(n))
    assert [o.error is not None for o in outcomes] == [t < 0 for t in tasks]
    assert [o.value for o in outcomes[5:]] == pytest.approx([math.sqrt(t) for t in tasks[5:]])
    assert max(BATCH_SIZES) == DASK_BATCH > 1 and sum(BATCH_SIZES) == n and len(BATCH_SIZES) == -(-n // DASK_BATCH)
