"""One interface for running many independent tasks: local processes or a Dask cluster.

::

    with make_executor() as ex:                 # local processes, one per core
        outcomes = ex.map(fn, tasks)
    make_executor("local:4")                    # start a dask.distributed LocalCluster of 4 workers
    make_executor("tcp://10.0.0.5:8786")        # connect to a running Dask scheduler
    make_executor("serial")                     # in this process, one task after the other

A task that raises an :class:`Exception` does not stop the others: its outcome carries the
error text and traceback. ``KeyboardInterrupt`` (and any other ``BaseException``) stops the
whole map; outcomes already passed to ``on_result`` stay delivered, so a caller that persists
them there can resume. Dask is an optional dependency, imported only when a Dask scheduler is
asked for.
"""

from __future__ import annotations

import functools
import os
import pickle
import sys
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any, Callable, Iterable

from .errors import InputError


@dataclass
class TaskOutcome:
    """What became of one task.

    Attributes
    ----------
    index : int
        Position of the task in the sequence given to :meth:`Executor.map`.
    value : object
        Return value of the function (None if it failed).
    error : str or None
        ``"ExceptionType: message"`` if the task raised, else None.
    traceback : str or None
        Formatted traceback of the failure, from the process that ran the task.
    elapsed : float
        Time spent in the function [s], measured where it ran.
    """

    index: int
    value: Any = None
    error: str | None = None
    traceback: str | None = None
    elapsed: float = 0.0

    @property
    def ok(self) -> bool:
        """True if the task returned normally."""
        return self.error is None


def _guarded(fn: Callable[[Any], Any], task: Any) -> tuple[Any, str | None, str | None, float]:
    """Run ``fn(task)`` where the task runs, turning an exception into error text."""
    start = time.perf_counter()
    try:
        value = fn(task)
    except Exception as exc:  # every ordinary failure of one task is data, not a crash of the map
        return None, f"{type(exc).__name__}: {exc}", traceback.format_exc(), time.perf_counter() - start
    return value, None, None, time.perf_counter() - start


def _available_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class Executor:
    """Runs ``fn(task)`` for many tasks on local processes, in this process, or on Dask.

    Parameters
    ----------
    scheduler : str, optional
        None (default): a pool of local processes (``concurrent.futures``). ``"serial"``: in
        this process. ``"local"`` or ``"local:N"``: start a ``dask.distributed.LocalCluster``
        of N single-threaded worker processes. An address with a scheme (``"tcp://host:port"``,
        ``"tls://…"``, ``"inproc://…"``): connect to that Dask scheduler.
    workers : int, optional
        Number of local processes, or of LocalCluster workers for ``"local"``; default: the
        cores available to this process. Not allowed with a scheduler address (the cluster
        decides) nor together with ``"local:N"``.

    Notes
    -----
    Pools and clusters start at the first :meth:`map` and are reused until :meth:`close`;
    use the executor as a context manager. Tasks and ``fn`` must be picklable for local
    processes (module-level functions, ``functools.partial`` of them, plain data); Dask also
    accepts closures. On a remote cluster every worker needs damperlab installed.
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None):
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
            raise InputError(f"workers must be a positive integer, got {workers!r}")
        self.address: str | None = None
        if scheduler is None or scheduler == "processes":
            self.kind = "processes"
            self.workers = workers or _available_cores()
        elif scheduler == "serial":
            if workers not in (None, 1):
                raise InputError(f"scheduler 'serial' runs one task at a time; got workers={workers}")
            self.kind, self.workers = "serial", 1
        elif scheduler == "local" or scheduler.startswith("local:"):
            self.kind = "dask-local"
            count = scheduler.partition(":")[2]
            if count:
                if workers is not None:
                    raise InputError(f"give the number of workers once: scheduler {scheduler!r} and workers={workers}")
                if not count.isdigit() or int(count) < 1:
                    raise InputError(f"scheduler {scheduler!r}: expected 'local:N' with N a positive integer")
                self.workers = int(count)
            else:
                self.workers = workers or _available_cores()
        elif "://" in scheduler:
            if workers is not None:
                raise InputError(f"workers={workers}: the cluster at {scheduler} decides its own workers")
            self.kind, self.address, self.workers = "dask", scheduler, None
        else:
            raise InputError(f"unknown scheduler {scheduler!r}: expected none (local processes), 'serial', "
                             f"'local:N' or a Dask scheduler address such as tcp://host:8786")
        self._pool: ProcessPoolExecutor | None = None
        self._client = None
        self._cluster = None

    # ------------------------------------------------------------------ description and lifetime

    @property
    def description(self) -> str:
        """A one-line description, e.g. ``"2 local processes"``."""
        if self.kind == "processes":
            return f"{self.workers} local process{'es' if self.workers != 1 else ''}"
        if self.kind == "serial":
            return "serial (this process)"
        if self.kind == "dask-local":
            return f"Dask LocalCluster of {self.workers} worker{'s' if self.workers != 1 else ''}"
        return f"Dask scheduler at {self.address}"

    def close(self) -> None:
        """Shut down the process pool or the Dask client (and a LocalCluster it started)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def __enter__(self) -> "Executor":
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Executor({self.description})"

    # ------------------------------------------------------------------ running

    def map(self, fn: Callable[[Any], Any], tasks: Iterable[Any], *,
            on_result: Callable[[TaskOutcome], None] | None = None, progress: bool = True,
            description: str = "tasks") -> list[TaskOutcome]:
        """Run ``fn(task)`` for every task; return the outcomes in task order.

        Parameters
        ----------
        fn : callable
            Function of one task.
        tasks : iterable
            The tasks.
        on_result : callable, optional
            Called in this process with each :class:`TaskOutcome` as soon as it finishes
            (in completion order), e.g. to persist it.
        progress : bool
            Show a progress bar on stderr: done/total, rate, elapsed and remaining time, and
            the number of failed tasks.
        description : str
            Label of the progress bar.

        Returns
        -------
        list of TaskOutcome
            One per task, ordered as ``tasks``; failed tasks have ``error`` set.

        Raises
        ------
        InputError
            If ``fn`` cannot be sent to local worker processes (not picklable).
        KeyboardInterrupt
            If interrupted (or a task raises it); tasks not started are cancelled.
        """
        tasks = list(tasks)
        outcomes: list[TaskOutcome | None] = [None] * len(tasks)
        if not tasks:
            return []
        bar = _ProgressBar(len(tasks), description, progress)

        def deliver(outcome: TaskOutcome) -> None:
            outcomes[outcome.index] = outcome
            bar.advance(outcome.ok)
            if on_result is not None:
                on_result(outcome)

        try:
            if self.kind == "serial":
                for i, task in enumerate(tasks):
                    deliver(TaskOutcome(i, *_guarded(fn, task)))
            elif self.kind == "processes":
                self._map_processes(fn, tasks, deliver)
            else:
                self._map_dask(fn, tasks, deliver)
        finally:
            bar.close()
        return outcomes  # type: ignore[return-value]

    def _map_processes(self, fn, tasks, deliver) -> None:
        try:
            pickle.dumps(fn)
        except Exception as exc:
            raise InputError(f"the task function cannot be sent to worker processes ({exc}); use a "
                             "module-level function or functools.partial of one, or the 'serial' scheduler") from None
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers)
        call = functools.partial(_guarded, fn)
        futures = {self._pool.submit(call, task): i for i, task in enumerate(tasks)}
        pending = set(futures)
        broken = False
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                interrupt: BaseException | None = None
                for future in sorted(done, key=futures.__getitem__):
                    i = futures[future]
                    try:
                        deliver(TaskOutcome(i, *future.result()))
                    except Exception as exc:  # the worker died (BrokenProcessPool) or the task did not pickle
                        broken = broken or isinstance(exc, BrokenProcessPool)
                        deliver(TaskOutcome(i, error=f"{type(exc).__name__}: {exc}",
                                            traceback="".join(traceback.format_exception(exc))))
                    except BaseException as exc:  # a task was interrupted: deliver the finished ones first
                        interrupt = interrupt or exc
                if interrupt is not None:
                    raise interrupt
        except BaseException:
            for future in pending:
                future.cancel()
            raise
        finally:
            if broken:  # a dead worker leaves the pool unusable: the next map starts a fresh one
                self._pool.shutdown(wait=False, cancel_futures=True)
                self._pool = None

    def _dask_client(self):
        if self._client is None:
            from dask.distributed import Client, LocalCluster

            if self.kind == "dask-local":
                self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                             dashboard_address=None)
                self._client = Client(self._cluster)
            else:
                try:
                    self._client = Client(self.address, timeout="20s")
                except OSError as exc:
                    raise InputError(f"cannot reach the Dask scheduler at {self.address}: {exc}") from None
        return self._client

    def _map_dask(self, fn, tasks, deliver) -> None:
        from dask.distributed import as_completed

        client = self._dask_client()
        futures = client.map(functools.partial(_guarded, fn), tasks, pure=False)
        index = {future.key: i for i, future in enumerate(futures)}
        try:
            for future in as_completed(futures):
                i = index[future.key]
                try:
                    deliver(TaskOutcome(i, *future.result()))
                except Exception as exc:  # a worker was lost (KilledWorker) or the task could not be sent
                    deliver(TaskOutcome(i, error=f"{type(exc).__name__}: {exc}",
                                        traceback="".join(traceback.format_exception(exc))))
        except BaseException:
            client.cancel(futures)
            raise


def make_executor(scheduler: str | None = None, workers: int | None = None) -> Executor:
    """An :class:`Executor`: local processes by default, in this process, or on Dask.

    Parameters
    ----------
    scheduler : str, optional
        None: local processes; ``"serial"``; ``"local"``/``"local:N"``: a Dask LocalCluster
        of N workers; ``"tcp://host:port"``: a running Dask scheduler (see :class:`Executor`).
    workers : int, optional
        Local processes or LocalCluster workers; default: the available cores.

    Returns
    -------
    Executor
    """
    return Executor(scheduler, workers)


class _ProgressBar:
    """tqdm on stderr: done/total, rate, elapsed < remaining, and the failure count."""

    def __init__(self, total: int, description: str, enabled: bool):
        self.failed = 0
        self._bar = None
        if enabled:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=description, unit="run", file=sys.stderr, leave=True,
                             bar_format="{desc}: {n_fmt}/{total_fmt} |{bar}| {rate_fmt} "
                                        "[{elapsed}<{remaining}]{postfix}")
            self._bar.set_postfix_str("failed 0")

    def advance(self, ok: bool) -> None:
        if not ok:
            self.failed += 1
        if self._bar is not None:
            if not ok:
                self._bar.set_postfix_str(f"failed {self.failed}", refresh=False)
            self._bar.update(1)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
