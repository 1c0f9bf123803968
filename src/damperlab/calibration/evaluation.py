"""Model evaluations of a calibration: residuals, a finite-difference Jacobian in parallel, the log.

How the Jacobian is obtained
----------------------------
By forward finite differences in the unit coordinates u (:mod:`damperlab.calibration.free`):
column j is (ε(u + h·e_j) − ε(u)) / h with h = ``fd_step`` (default 1e-4 of the parameter's
range, taken backwards at the upper bound). This is sound because the solver is a fixed-step
SDIRK3 aligned to the output grid: its steps do not change with the parameters, so ε(u) is a
smooth function (with an adaptive solver such differences were wrong by 2–500 %, see
docs/model.md, "Solver"); the model runs use a tight Newton tolerance (1e-7) for the same reason.
Against central differences the columns are accurate to ~0.1–0.4 % on the Table 3 parameters
(a step of 1e-3 gave 1–5 % on the servo-valve coefficients, whose residuals are strongly
curved; at 1e-5 the solver's rounding noise, ~1e-3 of the weak c_TM column, is no smaller).

Cost: one model run per free parameter, on top of the run at u itself (which the optimiser
has already made). The columns are independent runs, computed in parallel by a
:class:`concurrent.futures.ProcessPoolExecutor` of ``workers`` processes (default
min(2, cores)); with 2 workers a 4-parameter Jacobian takes two rounds of model runs.
Single evaluations (trial points, line searches, Nelder–Mead) run one at a time in this
process, where they are the critical path anyway.

The centre's steps. With a solver method that chooses its steps from the solution
(``"esdirk3"``: intervals redone where the embedded estimate is large) the runs at u + h·e_j
would take other steps than the run at u, and the difference would jump by the change of the
solver error (docs/model.md, "Solver"). Every point the evaluator runs is therefore run as a
centre (``model.centre``: its output and the pattern of its steps), and a Jacobian's columns,
forward or central (:func:`central_jacobian`), repeat the centre's pattern. A fixed-step
method has no pattern (None): its runs are the same as before, bit for bit.

With ``jacobian="sensitivity"`` the Jacobian is instead exact: one run in this process with the
states' forward sensitivities (:mod:`damperlab.tangent`; docs/model.md, "Exact Jacobians"),
chained with the unit coordinates' dθ/du (several tests: one run per test, on the workers,
:meth:`ModelPool.map_exact`). It costs about three plain runs (2.9–3.1 CPU, benchmarks/jacobian.py) for four parameters
on one core, against four runs on two workers for the differences, so it is an option, not the
default (README, Speed). The pool is started at the first Jacobian,
after the first evaluation in this process, so the forked workers inherit its loaded code.
"""

from __future__ import annotations

import contextlib
import math
import os
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, ParameterError, SimulationError
from ..executor import MAX_ATTEMPTS, _worker_init, pool_context, portable_warnings, recording_warnings, show_warnings
from .problem import CalibrationProblem

JACOBIANS = ("fd", "sensitivity")  # the Evaluator's ways to the Jacobian (module notes)
_worker_model = None  # the ModelSpectrum of a worker process, set by its pool initializer


def _init_worker(model, parent_pid: int, death_signal: bool) -> None:
    """Pool initializer: the worker dies with this process (as the studies' workers do) and holds the model."""
    global _worker_model
    _worker_init(parent_pid, death_signal)
    _worker_model = model


def _run_in_worker(updates, full=False, pattern=None):
    """:func:`_guarded` in a worker process, with the warnings it raised (shown again by the parent)."""
    with recording_warnings() as caught:
        outcome = _guarded(_worker_model, updates, full, pattern)
    return outcome, portable_warnings(caught)


def _exact_in_worker(part):
    """One test's exact Jacobian (:meth:`~damperlab.calibration.multitest.StackedModel.exact_parts`) in a worker,
    as :func:`_run_in_worker`: ((output, Jacobian) or None, error), and the warnings it raised."""
    index, updates, paths, pattern = part
    with recording_warnings() as caught:
        try:
            outcome = _worker_model.models[index].exact_jacobian(updates, paths, pattern), None
        except (SimulationError, ParameterError) as exc:
            outcome = None, str(exc)
    return outcome, portable_warnings(caught)


def _ready(_) -> int:
    """A worker's first task (:meth:`ModelPool.start`): its process id."""
    return os.getpid()


def _guarded(model, updates, full=False, pattern=None):
    """(model output, None) or (None, failure message): a failed model run is an outcome, not a crash;
    so is a trial point the parameter set refuses (ParameterError: e.g. a diagnosis refit's preload
    and shim together making a disc crack above 1000 bar, each alone within its bounds). ``pattern``:
    the steps of a centre run to repeat (module notes)."""
    try:
        return (model(updates, full) if pattern is None else model(updates, full, pattern=pattern)), None
    except (SimulationError, ParameterError) as exc:
        return None, str(exc)


def _guarded_centre(model, updates, full=False):
    """(:func:`_guarded`'s outcome, the pattern of the run's steps): None with a fixed-step method or a failed run."""
    if not getattr(model, "adaptive", False):
        return _guarded(model, updates, full), None
    try:
        output, pattern = model.centre(updates, full)
        return (output, None), pattern
    except (SimulationError, ParameterError) as exc:
        return (None, str(exc)), None


def available_workers() -> int:
    """Cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class Cancelled(Exception):
    """A calibration's runs were stopped (:meth:`ModelPool.cancel`): raised where the next run would start."""


class ModelPool:
    """Worker processes for the Jacobian columns, started on first use; a context manager.

    Parameters
    ----------
    problem : CalibrationProblem
        Its :attr:`~CalibrationProblem.model` is handed to each worker once, at start-up.
    workers : int, optional
        Number of processes; default min(2, cores). 1 runs everything in this process.

    Notes
    -----
    Shared by the starts of a multi-start run, which call it from several threads at once
    (:func:`~damperlab.calibration.optimisers.run_method`). A worker process that dies (killed,
    out of memory, crashed in native code) is handled as by the studies' executor
    (:mod:`damperlab.executor`): the pool is rebuilt and the runs it lost are submitted again,
    up to :data:`~damperlab.executor.MAX_ATTEMPTS` times each; a run that was lost on every
    attempt is a failed run (``"WorkerLost: ..."``), as a run whose model fails. After
    :meth:`cancel`, every run asked for raises :class:`Cancelled` instead of starting.

    A pool rebuilt in a start's thread has its workers from a fork server, not from this process
    (:func:`damperlab.executor.pool_context`): the other starts' threads run meanwhile, and a fork
    there could copy a lock another thread holds. The first pool is forked from the main thread
    (:meth:`start`, before the starts' threads begin), so that its workers inherit the loaded
    compiled code. The runs in this process and in the workers together are at most
    :attr:`max_runs` at a time (one per core): a start's own run waits while another start's
    Jacobian columns occupy the workers, rather than running a third run on two cores.
    """

    def __init__(self, problem: CalibrationProblem, workers: int | None = None):
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
            raise InputError(f"workers must be a positive integer, got {workers!r}")
        self.model = problem.model
        self.workers = workers if workers is not None else min(2, available_workers())
        self._pool: ProcessPoolExecutor | None = None
        self._seen: set = set()  # warnings of the workers already shown
        self._lock = threading.Lock()
        self._cancelled = threading.Event()
        self.restarts = 0
        """Pools rebuilt after a worker died."""
        self.max_runs = available_workers()
        """Model runs at once, in this process and the workers together (see the class notes)."""
        self._slots = threading.Condition()
        self._busy = 0

    def start(self, task: dict | None = None) -> None:
        """Start the worker processes now, from this thread, after one run of ``task`` here (so that they
        inherit its compiled code), unless they run already or there are none (``workers`` = 1).

        A multi-start run calls it before its starts' threads begin: a worker forked while another
        thread of this process holds a lock would inherit that lock held.
        """
        if self.workers == 1 or self._pool is not None:
            return
        if task is not None:
            self.run(task)
        with self._lock:
            if self._pool is None:
                self._pool = self._new_pool()
            pool = self._pool
        list(pool.map(_ready, range(self.workers)))  # the workers are forked at the first submission

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=self.workers, initializer=_init_worker,
                                   mp_context=pool_context(self.restarts),
                                   initargs=(self.model, os.getpid(), threading.current_thread() is threading.main_thread()))

    @contextlib.contextmanager
    def _cores(self, runs: int):
        """Hold ``runs`` of the :attr:`max_runs` slots (at most all of them) while the block runs."""
        runs = max(1, min(int(runs), self.max_runs))
        with self._slots:
            self._slots.wait_for(lambda: self._busy + runs <= self.max_runs)
            self._busy += runs
        try:
            yield
        finally:
            with self._slots:
                self._busy -= runs
                self._slots.notify_all()

    def cancel(self) -> None:
        """Stop: every later :meth:`run` or :meth:`map` raises :class:`Cancelled` (runs in flight finish)."""
        self._cancelled.set()

    def run(self, task: dict, full: bool = False, pattern=None) -> tuple:
        """One model run in this process (the optimiser's own points): ``(output, error)``, as :meth:`map`."""
        with self._cores(1):
            if self._cancelled.is_set():
                raise Cancelled("calibration cancelled")
            return _guarded(self.model, task, full, pattern)

    def centre(self, task: dict, full: bool = False) -> tuple:
        """One run in this process as the centre of finite differences: ``((output, error), pattern)``, the
        pattern of its steps for the runs about it (None with a fixed-step method; module notes)."""
        with self._cores(1):
            if self._cancelled.is_set():
                raise Cancelled("calibration cancelled")
            return _guarded_centre(self.model, task, full)

    def map(self, tasks: list[dict], full: bool = False, pattern=None) -> list[tuple]:
        """Run the model for each ``{path: value}`` task; ``(output, error)`` pairs in task order.

        The output is the log-PSD over the band, or with ``full`` the pair (log-PSD, rod
        acceleration [m/s^2]); it is None, and the error a message, where the model run failed.
        ``pattern``: the steps of a centre run (:meth:`centre`) every task repeats.
        """
        if self.workers == 1 or len(tasks) == 1:
            return [self.run(task, full, pattern) for task in tasks]
        with self._cores(min(len(tasks), self.workers)):
            return self._map(_run_in_worker, [(task, full, pattern) for task in tasks])

    def map_about(self, tasks: list[dict], full: bool = False) -> list[tuple]:
        """:meth:`map` of finite differences about ``tasks[0]``, their centre: with a model whose steps depend
        on the solution the centre runs first and the others repeat its steps (module notes); otherwise
        all in one :meth:`map`, as before."""
        if not getattr(self.model, "adaptive", False) or not tasks:
            return self.map(tasks, full)
        first, pattern = self.centre(tasks[0], full)
        return [first, *self.map(tasks[1:], full, pattern)]

    def map_exact(self, parts: list[tuple]) -> list[tuple]:
        """The tests' exact Jacobians of a stacked model, ``parts`` as
        :meth:`~damperlab.calibration.multitest.StackedModel.exact_parts` gives them, on the workers (one test
        each; in this process with one worker or one test): (output, Jacobian) per part.

        Raises
        ------
        SimulationError
            If a run fails.
        """
        if self.workers == 1 or len(parts) == 1:
            with self._cores(1):
                if self._cancelled.is_set():
                    raise Cancelled("calibration cancelled")
                return [self.model.models[i].exact_jacobian(updates, paths, pattern)
                        for i, updates, paths, pattern in parts]
        with self._cores(min(len(parts), self.workers)):
            outcomes = self._map(_exact_in_worker, [(part,) for part in parts])
        for (i, updates, _, _), (result, error) in zip(parts, outcomes):
            if result is None:
                raise SimulationError(f"exact Jacobian run at {updates} failed: {error}")
        return [result for result, _ in outcomes]

    def _map(self, function, arguments: list[tuple]) -> list[tuple]:
        """``function(*a)`` for each ``a`` of ``arguments`` on the workers, in order (a worker's death: the class notes)."""
        results: list = [None] * len(arguments)
        attempts = [0] * len(arguments)
        todo = list(range(len(arguments)))
        while todo:
            submitted = [(i, *self._submit(function, *arguments[i])) for i in todo]
            todo = []
            for i, pool, future in submitted:
                attempts[i] += 1
                try:
                    results[i] = future.result()
                except BrokenProcessPool as exc:
                    self._drop(pool)
                    if attempts[i] < MAX_ATTEMPTS:
                        todo.append(i)
                    else:
                        results[i] = ((None, f"WorkerLost: a worker process died during each of the {attempts[i]} "
                                             f"attempts at this run ({exc})"), ())
        with self._lock:
            for _, records in results:
                show_warnings(records, self._seen)
        return [outcome for outcome, _ in results]

    def _submit(self, function, *arguments):
        """(the pool, a future of ``function(*arguments)``), on a fresh pool when the present one is broken."""
        while True:
            if self._cancelled.is_set():
                raise Cancelled("calibration cancelled")
            with self._lock:
                if self._pool is None:
                    self._pool = self._new_pool()
                pool = self._pool
            try:
                return pool, pool.submit(function, *arguments)
            except BrokenProcessPool:
                self._drop(pool)

    def _drop(self, pool: ProcessPoolExecutor) -> None:
        """Discard ``pool`` if it is still the current one (another thread may have replaced it)."""
        with self._lock:
            if self._pool is pool:
                pool.shutdown(wait=False, cancel_futures=True)
                self._pool = None
                self.restarts += 1

    def close(self) -> None:
        """Stop the worker processes."""
        with self._lock:
            pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self) -> "ModelPool":
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


@dataclass(frozen=True)
class Evaluation:
    """One model evaluation of a calibration.

    Attributes
    ----------
    values : tuple of float
        Free values [units of each parameter].
    cost : float
        Σ ε² [-]; inf if the model run failed.
    purpose : str
        ``"point"`` (asked for by the optimiser) or ``"jacobian"`` (a finite-difference column).
    elapsed : float
        Time since the optimiser started [s].
    error : str or None
        Failure message of the model run.
    """

    values: tuple
    cost: float
    purpose: str
    elapsed: float
    error: str | None = None


class Evaluator:
    """Residuals and Jacobians of one optimiser run, cached by point, every evaluation logged.

    Parameters
    ----------
    problem : CalibrationProblem
        The problem.
    pool : ModelPool
        Where batches of model runs go.
    fd_step : float
        Forward-difference step in unit coordinates [-] (fraction of each parameter's range).
    progress : callable, optional
        Called as ``progress(evaluations, best_cost)`` after each evaluation or batch.
    jacobian : {"fd", "sensitivity"}
        Forward differences (default) or the exact Jacobian by forward sensitivities.
    """

    def __init__(self, problem: CalibrationProblem, pool: ModelPool, *, fd_step: float = 1e-4, progress=None,
                 jacobian: str = "fd"):
        if jacobian not in JACOBIANS:
            raise InputError(f"jacobian must be one of {', '.join(JACOBIANS)}, got {jacobian!r}")
        self.problem = problem
        self.pool = pool
        self.jacobian_method = jacobian
        self.fd_step = float(fd_step)
        self.progress = progress
        self.log: list[Evaluation] = []
        self._residuals: dict[bytes, np.ndarray] = {}
        self._patterns: dict[bytes, object] = {}  # the steps of each point's run (module notes)
        self._jacobians: dict[bytes, np.ndarray] = {}
        self._start = time.perf_counter()

    @property
    def evaluations(self) -> int:
        """Model runs so far."""
        return len(self.log)

    @property
    def elapsed(self) -> float:
        """Wall time since the evaluator was made [s]."""
        return time.perf_counter() - self._start

    def _record(self, u, outcome, purpose):
        spectrum, error = outcome
        if spectrum is None:
            r = np.full(self.problem.n_residuals, np.nan)
            cost = np.inf
        else:
            r = self.problem.residual_of(spectrum)
            cost = float(r @ r)
        self.log.append(Evaluation(tuple(self.problem.values(u).tolist()), cost, purpose, self.elapsed, error))
        return r

    def _report(self):
        if self.progress is not None:
            self.progress(self.evaluations, min(e.cost for e in self.log))

    def residual(self, u) -> np.ndarray:
        """ε at unit coordinates ``u`` (NaN entries if the model run failed)."""
        u = np.asarray(u, dtype=float)
        key = u.tobytes()
        if key not in self._residuals:
            outcome, self._patterns[key] = self.pool.centre(self.problem.updates(u))  # here: see module notes
            self._residuals[key] = self._record(u, outcome, "point")
            self._report()
        return self._residuals[key]

    def cost(self, u) -> float:
        """Σ ε² at ``u`` [-]; inf where the model fails."""
        r = self.residual(u)
        return float(r @ r) if np.all(np.isfinite(r)) else np.inf

    def cached_jacobian(self, u) -> np.ndarray | None:
        """The Jacobian at ``u`` if this evaluator has computed it, else None (no model run)."""
        return self._jacobians.get(np.asarray(u, dtype=float).tobytes())

    def jacobian(self, u) -> np.ndarray:
        """∂ε/∂u by forward differences, columns in parallel (see the module notes).

        Raises
        ------
        SimulationError
            If the model fails at u or at a perturbed point.
        """
        u = np.asarray(u, dtype=float)
        key = u.tobytes()
        if key in self._jacobians:
            return self._jacobians[key]
        r0 = self.residual(u)
        if not np.all(np.isfinite(r0)):
            raise SimulationError(f"cannot differentiate at {self.problem.updates(u)}: the model run failed there")
        if self.jacobian_method == "sensitivity":
            self._jacobians[key] = self._exact_jacobian(u)
            return self._jacobians[key]
        steps = np.where(u + self.fd_step <= 1.0, self.fd_step, -self.fd_step)
        points = [u + steps[j] * np.eye(len(u))[j] for j in range(len(u))]
        outcomes = self.pool.map([self.problem.updates(p) for p in points], pattern=self._patterns.get(key))
        columns = []
        for point, step, outcome in zip(points, steps, outcomes):
            r = self._record(point, outcome, "jacobian")
            if outcome[0] is None:
                raise SimulationError(f"finite-difference run at {self.problem.updates(point)} failed: {outcome[1]}")
            columns.append((r - r0) / step)
        self._report()
        self._jacobians[key] = np.column_stack(columns)
        return self._jacobians[key]


    def _exact_jacobian(self, u) -> np.ndarray:
        """∂ε/∂u from one run with forward sensitivities (logged with purpose ``"sensitivity"``), on the steps of
        the run at ``u`` (its pattern: module notes)."""
        values = self.problem.values(u)
        model, updates = self.problem.model, self.problem.updates(u)
        pattern = self._patterns.get(np.asarray(u, dtype=float).tobytes())
        if hasattr(model, "exact_parts"):  # several tests: one per worker
            output, d_output = model.exact_jacobian(updates, self.problem.paths, map=self.pool.map_exact,
                                                    pattern=pattern)
        else:
            with self.pool._cores(1):  # one run in this process, counted as the pool's own runs are
                output, d_output = model.exact_jacobian(updates, self.problem.paths, pattern=pattern)
        # dθ/du of u = (T(θ) − T(lower))/span: span for T = identity, θ·ln 10·span for T = log10
        dtheta = np.array([f.span * (math.log(10.0) * v if f.transform == "log10" else 1.0)
                           for f, v in zip(self.problem.free, values)])
        r = self.problem.residual_of(output)
        self.log.append(Evaluation(tuple(values.tolist()), float(r @ r), "sensitivity", self.elapsed))
        self._report()
        return -d_output * dtheta[None, :]


def central_jacobian(problem: CalibrationProblem, pool: ModelPool, u, step: float = 1e-2) -> np.ndarray:
    """∂ε/∂u by central differences of half-width ``step`` (one-sided within the bounds), 2n runs in parallel.

    Used for the uncertainty at the estimate: a wider, centred step is less sensitive than the
    optimiser's forward step to small non-smooth wiggles of the model's response. With a model whose
    steps depend on the solution, one more run at ``u`` gives the steps the 2n runs repeat (module notes).

    Raises
    ------
    SimulationError
        If a model run fails.
    """
    u = np.asarray(u, dtype=float)
    lows = np.maximum(u - step, 0.0)
    highs = np.minimum(u + step, 1.0)
    points = []
    for j in range(len(u)):
        for end in (lows[j], highs[j]):
            point = u.copy()
            point[j] = end
            points.append(point)
    pattern = None
    if getattr(problem.model, "adaptive", False):
        (output, error), pattern = pool.centre(problem.updates(u))
        if output is None:
            raise SimulationError(f"finite-difference centre run at {problem.updates(u)} failed: {error}")
    outcomes = pool.map([problem.updates(p) for p in points], pattern=pattern)
    for point, (spectrum, error) in zip(points, outcomes):
        if spectrum is None:
            raise SimulationError(f"finite-difference run at {problem.updates(point)} failed: {error}")
    columns = [(problem.residual_of(outcomes[2 * j + 1][0]) - problem.residual_of(outcomes[2 * j][0]))
               / (highs[j] - lows[j]) for j in range(len(u))]
    return np.column_stack(columns)


__all__ = ["JACOBIANS", "Cancelled", "Evaluation", "Evaluator", "ModelPool", "available_workers", "central_jacobian"]
