"""Linearisation of the coupled model at rest: the tester's loop modes and their stability.

The right-hand side is differentiated by central differences (steps of 1e-8 of each state's
scale, a pressure step of a few mPa: well inside the valve pairs' blend around Δp = 0, whose
slope changes within the band, so that larger steps would mix in the curvature there) at the
static equilibrium with a still command; the eigenvalues of that Jacobian are
the modes of the damper on the closed-loop tester. docs/model.md quotes them for the
stabilising mechanism of the rig.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import N_SIGNALS, N_STATES, compile_parameters, equilibrium_state, evaluate
from .parameters import Parameters

STEP = 1e-8  # central-difference step [fraction of each state's scale]; converged (1e-7 … 1e-9 agree)
DYNAMIC_STATES = N_STATES - 1  # the last state (reserve inflow) is a quadrature, not a dynamic state


@dataclass(frozen=True)
class Mode:
    """One eigenvalue λ of the linearised model at rest.

    Attributes
    ----------
    eigenvalue : complex
        λ [1/s].
    frequency : float
        |Im λ|/2π [Hz] (0 for a real mode).
    growth_rate : float
        Re λ [1/s]; positive means the rest state is unstable.
    damping_ratio : float
        −Re λ/|λ| [-].
    """

    eigenvalue: complex
    frequency: float
    growth_rate: float
    damping_ratio: float


def jacobian_at_rest(params: Parameters) -> np.ndarray:
    """Jacobian ∂f/∂y [SI] of the model's dynamic states at the static equilibrium, still command."""
    model = compile_parameters(params)
    y0 = equilibrium_state(params, model)
    t0, dt = 0.0, 1.0
    xs = np.zeros(4)
    sig = np.empty(0)
    dy = np.empty(N_STATES)

    def f(y):
        evaluate(1.5, y, model.constants, model.table_x, model.table_y, model.table_d, model.table_n,
                 model.scales, t0, dt, xs, xs, dy, sig)
        return dy.copy()

    jac = np.empty((N_STATES, N_STATES))
    for j in range(N_STATES):
        h = STEP * model.state_scale[j]
        step = np.zeros(N_STATES)
        step[j] = h
        jac[:, j] = (f(y0 + step) - f(y0 - step)) / (2.0 * h)
    return jac[:DYNAMIC_STATES, :DYNAMIC_STATES]


def rest_modes(params: Parameters) -> list[Mode]:
    """Modes of the damper on the closed-loop tester at rest, least stable first.

    Examples
    --------
    >>> import damperlab as dl
    >>> from damperlab.modes import rest_modes
    >>> rest_modes(dl.default_parameters())[0].growth_rate < 0   # the rig at rest is stable
    True
    """
    eig = np.linalg.eigvals(jacobian_at_rest(params))
    modes = [Mode(complex(v), abs(v.imag) / (2 * np.pi), float(v.real),
                  float(-v.real / abs(v)) if abs(v) > 0 else 1.0) for v in eig if v.imag >= 0]
    return sorted(modes, key=lambda m: -m.growth_rate)


def least_stable_oscillation(params: Parameters, f_min: float = 20.0) -> Mode:
    """The oscillatory mode above ``f_min`` [Hz] with the largest growth rate (the oil-column pair)."""
    return next(m for m in rest_modes(params) if m.frequency >= f_min)
