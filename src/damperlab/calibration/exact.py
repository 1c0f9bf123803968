"""The exact-Jacobian options of a calibration, one test or several: where they apply, the fallback, its words.

``jacobian="sensitivity"`` (the optimiser's Jacobians) and ``uncertainty_jacobian="sensitivity"``
(the one at the estimate: intervals, identifiability checks, lack of fit, stationarity) ask for
∂ε/∂u from one run with forward sensitivities (:mod:`damperlab.tangent`) instead of forward or
central differences. Where it does not apply to the problem (its model's
``exact_jacobian_refusal``: the physics, topology or parameters the sensitivity solver does not
carry, or, in a multi-test calibration, a test it does not differentiate), each option falls
back to its differences and the result's ``fit["jacobian_check"]`` says why (:func:`choose`,
:meth:`JacobianChoice.check_entries`); the CLI prints it as a NOTE.

Several tests (:class:`~damperlab.calibration.multitest.StackedModel`): each random test's
rows are its scaled log-PSD Jacobian, each sine test's its harmonics'
(:meth:`~damperlab.calibration.sinetest.SineModel.exact_jacobian`),
each from one run with sensitivities of that test's own set, the tests on the calibration's
workers; an F–v ladder's peak
forces have no exact Jacobian (the tangent carries the rod acceleration, not the force at the
peaks), so a problem with one falls back as a whole.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .evaluation import JACOBIANS

UNCERTAINTY_JACOBIANS = ("central", "sensitivity")  # calibrate(uncertainty_jacobian=...), calibrate_tests(...)


@dataclass(frozen=True)
class JacobianChoice:
    """The Jacobians asked for and used by a calibration, and why the exact one was refused (or None)."""

    asked: str  # the optimiser's, asked for: "fd" or "sensitivity"
    used: str
    uncertainty_asked: str  # at the estimate, asked for: "central" or "sensitivity"
    uncertainty_used: str
    refused: str | None

    def check_entries(self, uncertainty_step: float) -> dict:
        """Keys for ``fit["jacobian_check"]``: each option that was asked for, and each fallback with its reason.

        None with the defaults (whose results stay as they were).
        """
        entries = {}
        if self.asked != "fd":
            entries["optimiser_jacobian"] = self.used
        if self.uncertainty_asked != "central":
            entries["uncertainty_jacobian"] = self.uncertainty_used
        if self.refused and self.asked == "sensitivity":
            entries["exact_jacobian_refused"] = (f"the exact Jacobian was asked for but does not apply "
                                                 f"({self.refused}); the optimiser used forward differences")
        if self.refused and self.uncertainty_asked == "sensitivity":
            entries["uncertainty_jacobian_refused"] = (
                f"the exact Jacobian was asked for the intervals and identifiability checks but does not apply "
                f"({self.refused}); they used central differences (step {uncertainty_step:g})")
        return entries


def choose(problem, jacobian: str, uncertainty_jacobian: str) -> JacobianChoice:
    """Check both options and fall back to differences where the exact Jacobian does not apply to ``problem``.

    Raises
    ------
    InputError
        For an option out of its domain.
    """
    if jacobian not in JACOBIANS:
        raise InputError(f"jacobian must be one of {', '.join(JACOBIANS)}, got {jacobian!r}")
    if uncertainty_jacobian not in UNCERTAINTY_JACOBIANS:
        raise InputError(f"uncertainty_jacobian must be one of {', '.join(UNCERTAINTY_JACOBIANS)}, "
                         f"got {uncertainty_jacobian!r}")
    exact_asked = "sensitivity" in (jacobian, uncertainty_jacobian)
    refused = problem.model.exact_jacobian_refusal(problem.paths) if exact_asked else None
    return JacobianChoice(jacobian, "fd" if refused else jacobian, uncertainty_jacobian,
                          "central" if refused else uncertainty_jacobian, refused)


def stacked_refusal(stacked, names) -> str | None:
    """Why the exact Jacobian does not apply to a stacked model's tests (the first test refused), or None."""
    for test, model, route in zip(stacked.names, stacked.models, stacked.routes):
        refusal = getattr(model, "exact_jacobian_refusal", None)
        if refusal is None:
            return (f"test {test} is an F–v ladder, whose peak forces the sensitivity solver does not differentiate "
                    "(random and sine tests only)")
        reason = refusal([path for name, path in route if name in names])
        if reason:
            return f"test {test}: {reason}"
    return None


def stacked_parts(stacked, updates, names, pattern=None) -> list[tuple]:
    """Per test of a stacked model: (its index, its updates {path: value}, its paths, its step pattern or None),
    the runs of :func:`stacked_jacobian` (``pattern``: the stacked model's centre's, one per test)."""
    parts = []
    for index, route in enumerate(stacked.routes):
        pairs = [(name, path) for name, path in route if name in names]
        parts.append((index, {path: updates[name] for name, path in pairs if name in updates},
                      [path for _, path in pairs], None if pattern is None else pattern[index]))
    return parts


def stacked_jacobian(stacked, updates, names, map=None, pattern=None) -> tuple[np.ndarray, np.ndarray]:
    """A stacked model's output at ``updates`` {unknown: value} and its exact Jacobian (rows, len(names))
    [per unit of each unknown], test by test (module notes); ``map`` runs the parts (:func:`stacked_parts`),
    e.g. on workers (:meth:`~damperlab.calibration.evaluation.ModelPool.map_exact`); default here, in turn.
    ``pattern``: each test's steps (the stacked model's ``centre``)."""
    parts = stacked_parts(stacked, updates, names, pattern)
    results = map(parts) if map is not None else [stacked.models[i].exact_jacobian(u, p, s)
                                                  for i, u, p, s in parts]
    outputs, blocks = [], []
    for (index, _, _, _), (out, jac) in zip(parts, results):
        factor = stacked.factors[index]
        block = np.zeros((len(out), len(names)))
        for k, (name, _) in enumerate(pair for pair in stacked.routes[index] if pair[0] in names):
            block[:, list(names).index(name)] = factor * jac[:, k]
        outputs.append(factor * np.asarray(out, dtype=float))
        blocks.append(block)
    return np.concatenate(outputs), np.vstack(blocks)


__all__ = ["UNCERTAINTY_JACOBIANS", "JacobianChoice", "choose", "stacked_jacobian", "stacked_parts",
           "stacked_refusal"]
