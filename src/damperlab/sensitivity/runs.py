"""Planning, executing and loading the runs of a study through an executor and a store."""

from __future__ import annotations

import functools
import hashlib
import json
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..errors import InputError, ParameterError, SimulationError
from ..executor import Executor, TaskOutcome
from ..parameters import Parameters, parameter_hash, replace
from .store import StudyStore, run_key


@dataclass(frozen=True)
class Run:
    """One planned run: a label, the parameter changes and the resulting parameter set.

    Attributes
    ----------
    key : str
        Store key (parameter values + computation).
    label : str
        Human-readable name, e.g. ``"topmount_stiffness x1.1"``.
    changes : dict
        Dotted path → value, relative to the study's base parameter set.
    parameters : Parameters or None
        The parameter set, or None if the changes were rejected (see ``error``).
    error : str or None
        Why the parameter set could not be built.
    """

    key: str
    label: str
    changes: dict[str, Any]
    parameters: Parameters | None
    error: str | None = None


def plan_run(base: Parameters, changes: Mapping[str, Any], label: str, computation: Mapping[str, Any]) -> Run:
    """A :class:`Run` of ``base`` with ``changes``; invalid changes give a run that fails at once.

    Parameters
    ----------
    base : Parameters
        The study's nominal parameter set.
    changes : mapping
        Dotted path → value.
    label : str
        Name of the run.
    computation : mapping
        Description of what is computed (``response.describe()``), part of the key.
    """
    changes = dict(changes)
    try:
        params = replace(base, changes, source=f"sensitivity run {label}")
    except ParameterError as exc:
        text = json.dumps({"base": parameter_hash(base), "changes": sorted(changes.items()),
                           "computation": computation}, sort_keys=True, default=str)
        return Run(hashlib.sha256(text.encode()).hexdigest()[:20], label, changes, None, f"ParameterError: {exc}")
    return Run(run_key(params, computation), label, changes, params)


@dataclass
class RunReport:
    """How the runs of a study went.

    Attributes
    ----------
    total : int
        Distinct runs of the study.
    computed : int
        Runs executed by this call.
    reused : int
        Runs found complete in the store.
    failed : int
        Runs without a result (this call's failures and earlier ones not retried).
    failures : list of dict
        The failure records: label, parameter changes, error text, traceback.
    """

    total: int
    computed: int
    reused: int
    failed: int
    failures: list[dict[str, Any]] = field(default_factory=list)

    def summary(self) -> str:
        """One line, e.g. ``"33 runs: 33 computed, 0 reused, 1 failed"``."""
        return f"{self.total} runs: {self.computed} computed, {self.reused} reused, {self.failed} failed"


def _evaluate(response: Callable[[Parameters], Mapping[str, Any]], parameters: Parameters) -> dict[str, np.ndarray]:
    """Run ``response`` on one parameter set and check its spectrum (executed on a worker)."""
    out = response(parameters)
    try:
        f = np.asarray(out["frequency"], dtype=float)
        psd = np.asarray(out["psd"], dtype=float)
    except (KeyError, TypeError):
        raise InputError("a response must return a mapping with 'frequency' and 'psd' arrays") from None
    if f.ndim != 1 or psd.shape != f.shape:
        raise InputError(f"response: frequency and psd must be 1-D of equal length, got {f.shape} and {psd.shape}")
    if not np.all(np.isfinite(psd)):
        raise InputError("response: the PSD holds NaN or inf")
    return {"frequency": f, "psd": psd}


def evaluate_runs(runs: Sequence[Run], response, executor: Executor, store: StudyStore, *,
                  progress: bool = True, retry_failed: bool = False, description: str = "runs") -> RunReport:
    """Compute the runs missing from ``store`` and persist each as soon as it finishes.

    Parameters
    ----------
    runs : sequence of Run
        The study's runs (duplicated keys are computed once).
    response : callable
        ``response(parameters) -> {"frequency", "psd"}`` with ``describe()`` (see
        :mod:`damperlab.sensitivity.response`).
    executor : Executor
        Where the runs execute.
    store : StudyStore
        Where finished runs and failures are kept.
    progress : bool
        Show the executor's progress bar.
    retry_failed : bool
        Run again the runs recorded as failed by an earlier call.
    description : str
        Label of the progress bar.

    Returns
    -------
    RunReport
    """
    first: dict[str, Run] = {}
    for run in runs:
        first.setdefault(run.key, run)
    unique = list(first.values())
    computation = response.describe()
    reused = sum(1 for run in unique if run.key in store)
    todo = []
    for run in unique:
        if run.key in store or (store.failure(run.key) is not None and not retry_failed):
            continue
        if run.parameters is None:
            store.record_failure(run.key, _meta(run, computation), run.error or "invalid parameters")
            continue
        todo.append(run)

    def persist(outcome: TaskOutcome) -> None:
        run = todo[outcome.index]
        meta = _meta(run, computation, outcome.elapsed)
        if outcome.ok:
            store.save(run.key, outcome.value, meta)
        else:
            store.record_failure(run.key, meta, outcome.error or "", outcome.traceback)

    executor.map(functools.partial(_evaluate, response), [run.parameters for run in todo], on_result=persist,
                 progress=progress, description=description)
    failures = [record for record in (store.failure(run.key) for run in unique) if record is not None]
    return RunReport(len(unique), len(todo), reused, len(failures), failures)


def _meta(run: Run, computation: Mapping[str, Any], elapsed: float | None = None) -> dict[str, Any]:
    meta: dict[str, Any] = {"label": run.label, "changes": run.changes, "computation": dict(computation)}
    if run.parameters is not None:
        meta["parameter_hash"] = parameter_hash(run.parameters)
        meta["parameter_set"] = run.parameters.name
    if elapsed is not None:
        meta["run_time"] = elapsed
    return meta


def load_spectra(runs: Sequence[Run], store: StudyStore) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies and PSDs of ``runs`` from the store, NaN rows for runs without a result.

    Returns
    -------
    frequency : ndarray
        Frequencies [Hz], shared by all runs.
    psd : ndarray
        PSD per run, shape ``(len(runs), len(frequency))`` [(unit)^2/Hz].

    Raises
    ------
    SimulationError
        If no run has a result.
    InputError
        If two runs disagree on the frequency grid.
    """
    frequency = None
    rows: list[np.ndarray | None] = []
    for run in runs:
        if run.key not in store:
            rows.append(None)
            continue
        arrays, _ = store.load(run.key)
        if frequency is None:
            frequency = arrays["frequency"]
        elif arrays["frequency"].shape != frequency.shape or not np.allclose(arrays["frequency"], frequency):
            raise InputError(f"run {run.label!r} has a different frequency grid from the others")
        rows.append(arrays["psd"])
    if frequency is None:
        raise SimulationError(f"no run of the study has a result: all {len(runs)} failed (see {store.root / 'failures'})")
    psd = np.full((len(runs), len(frequency)), np.nan)
    for i, row in enumerate(rows):
        if row is not None:
            psd[i] = row
    return frequency, psd
