"""The executor: one map over local processes, this process or Dask, failures captured."""

import math

import pytest

from damperlab.errors import InputError
from damperlab.executor import Executor, make_executor

TASKS = [4.0, -1.0, 9.0, 16.0]  # math.sqrt(-1.0) raises ValueError


def _interrupt_at_three(x):
    if x == 3:
        raise KeyboardInterrupt
    return x


def _check_sqrt_outcomes(outcomes):
    assert [o.index for o in outcomes] == [0, 1, 2, 3]
    assert [o.value for o in outcomes] == [2.0, None, 3.0, 4.0]
    assert [o.ok for o in outcomes] == [True, False, True, True]
    assert outcomes[1].error == "ValueError: math domain error"
    assert "Traceback" in outcomes[1].traceback and "ValueError" in outcomes[1].traceback
    assert all(o.elapsed >= 0.0 for o in outcomes)


@pytest.mark.parametrize("scheduler", [None, "serial"])
def test_map_keeps_task_order_and_captures_failures(scheduler):
    seen = []
    with make_executor(scheduler) as ex:
        outcomes = ex.map(math.sqrt, TASKS, on_result=seen.append, progress=False)
        assert ex.map(math.sqrt, [], progress=False) == []
        # the pool is reused by a second map
        assert [o.value for o in ex.map(math.sqrt, [25.0], progress=False)] == [5.0]
    _check_sqrt_outcomes(outcomes)
    assert sorted(o.index for o in seen) == [0, 1, 2, 3]


def test_default_is_local_processes_on_every_core():
    ex = Executor()
    assert ex.kind == "processes" and ex.workers >= 1
    assert "local process" in ex.description
    assert make_executor(workers=1).workers == 1


def test_progress_bar_shows_done_total_and_failures(capsys):
    with make_executor("serial") as ex:
        ex.map(math.sqrt, TASKS, progress=True, description="sqrt")
    err = capsys.readouterr().err
    assert "sqrt: 4/4" in err
    assert "failed 1" in err
    assert "run/s" in err


@pytest.mark.parametrize("scheduler", [None, "serial"])
def test_keyboard_interrupt_stops_the_map(scheduler):
    seen = []
    with make_executor(scheduler, workers=1 if scheduler is None else None) as ex:
        with pytest.raises(KeyboardInterrupt):
            ex.map(_interrupt_at_three, [1, 2, 3, 4, 5, 6], on_result=seen.append, progress=False)
    assert {o.value for o in seen} >= {1, 2}
    assert 3 not in {o.value for o in seen}


def test_unpicklable_function_is_refused_for_processes():
    with make_executor(workers=1) as ex:
        with pytest.raises(InputError, match="cannot be sent to worker processes"):
            ex.map(lambda x: x, [1], progress=False)
    with make_executor("serial") as ex:  # fine in this process
        assert ex.map(lambda x: 2 * x, [1], progress=False)[0].value == 2


@pytest.mark.parametrize("scheduler, workers, message", [
    ("foo", None, "unknown scheduler"),
    ("local:x", None, "local:N"),
    ("local:2", 3, "once"),
    ("tcp://127.0.0.1:8786", 2, "decides"),
    ("serial", 2, "one task at a time"),
    (None, 0, "positive integer"),
])
def test_bad_scheduler_or_workers(scheduler, workers, message):
    with pytest.raises(InputError, match=message):
        make_executor(scheduler, workers)


def test_dask_local_cluster_gives_the_same_outcomes():
    with make_executor("local:2") as ex:
        assert ex.kind == "dask-local" and ex.workers == 2
        assert "LocalCluster of 2 workers" in ex.description
        outcomes = ex.map(math.sqrt, TASKS, progress=False)
    _check_sqrt_outcomes(outcomes)


def test_dask_scheduler_address():
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        with make_executor(cluster.scheduler_address) as ex:
            assert ex.kind == "dask" and cluster.scheduler_address in ex.description
            outcomes = ex.map(math.sqrt, TASKS, progress=False)
    _check_sqrt_outcomes(outcomes)
