"""Parameter uncertainty at the optimum from the Jacobian, and which parameters the data identify.

Linearised nonlinear least squares: with J = ∂ε/∂u at the estimate (m bins × n parameters,
unit coordinates u, :mod:`damperlab.calibration.free`) and the residual ε, the classical

    σ² = εᵀε / (m − n),        Cov(u) = σ² (JᵀJ)⁻¹        (by the SVD of J),

or (the default, ``covariance="robust"``) the HC3 sandwich that lets each bin have its own
residual variance, Cov(u) = (JᵀJ)⁻¹ [Σ_k J_kᵀ J_k ε_k² / (1 − h_k)²] (JᵀJ)⁻¹,

mapped to the transformed coordinates T = value or log10(value) by the constant factor
T(upper) − T(lower). Intervals are T̂ ± t(m − n)·se(T), mapped back to the parameter's unit
(so they are asymmetric for log10 parameters). The correlation matrix is that of Cov(u).
Directions in which J is singular give infinite standard errors.

Why robust by default: the classical form assumes one residual variance for all bins. With
sensor noise that is false: noise dominates the log-PSD residual where the spectrum is low
(high frequencies) and is negligible in the drive band. Linearised Monte Carlo runs on 3 s
synthetic records (200 and 300 noise seeds, c_TM and ζ_v free, 0.02 and 0.05 m/s² rms noise)
gave 69–85 % coverage for the nominal 95 % classical intervals and 86–96 % for HC3. Adjacent
Welch bins are also correlated (Hamming window, 50 % overlap), sensor noise biases the PSD
upward where it is low, and the model is linearised: read the intervals as indicative.

A parameter is flagged **not identifiable** if

- its 95 % interval is wider than 100 % of the estimate (or infinite), or
- moving it across its whole bound range changes the log10 PSD by less than ``min_effect``
  rms over the band (linearised, ``‖J[:, i]‖/√m``; default 0.01, i.e. 2.3 % in PSD or
  0.1 dB — about a fifth of the scatter of a 10 s Welch estimate, 0.43/√K for K ≈ 77
  segments). This second test does not depend on the noise level, so it also speaks for
  noiseless synthetic data, where σ and with it every interval can be tiny.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from ..errors import InputError
from .free import FreeParameter

COVARIANCES = ("classical", "robust")

MIN_EFFECT = 0.01  # whole-range rms change of log10 PSD below which a parameter is flagged [-]
MAX_RELATIVE_WIDTH = 1.0  # 95 % interval width / estimate above which a parameter is flagged [-]
STRONG_CORRELATION = 0.95  # |r| above which a pair is noted as strongly correlated [-]
AT_BOUND = 1e-3  # distance from a bound in unit coordinates below which an estimate is "at the bound" [-]


@dataclass(frozen=True)
class Uncertainty:
    """Standard errors, intervals, correlation and identifiability of the estimate.

    Attributes
    ----------
    paths : tuple of str
        Free parameters.
    estimate : ndarray
        Estimate [units].
    standard_error : ndarray
        Standard error in the transformed coordinate [unit, or decades for log10].
    lower, upper : ndarray
        Confidence interval [units].
    level : float
        Confidence level of the interval [-], e.g. 0.95.
    covariance : str
        ``"classical"`` or ``"robust"`` (see :func:`parameter_uncertainty`).
    sigma : float
        Residual standard deviation [log10 units].
    dof : int
        Degrees of freedom m − n.
    correlation : ndarray
        Parameter correlation matrix [-].
    singular_values : ndarray
        Singular values of J in unit coordinates [-].
    effect : ndarray
        Linearised rms change of log10 PSD across each parameter's bound range [-].
    identifiable : ndarray of bool
        False for flagged parameters.
    reasons : tuple of tuple of str
        Why each parameter is flagged, and other notes (bound, correlations).
    """

    paths: tuple
    estimate: np.ndarray
    standard_error: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    level: float
    covariance: str
    sigma: float
    dof: int
    correlation: np.ndarray
    singular_values: np.ndarray
    effect: np.ndarray
    identifiable: np.ndarray
    reasons: tuple

    @property
    def condition_number(self) -> float:
        """Ratio of the largest to the smallest singular value of J [-] (inf if singular)."""
        s = self.singular_values
        return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")

    @property
    def relative_width(self) -> np.ndarray:
        """Interval width over the estimate [-]."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return (self.upper - self.lower) / np.abs(self.estimate)

    def to_dict(self) -> dict:
        """JSON-friendly form (infinite values as None)."""
        def plain(x):
            return [None if not np.isfinite(v) else float(v) for v in np.asarray(x, dtype=float).ravel()]

        condition = self.condition_number
        return {"level": self.level, "covariance": self.covariance, "sigma": self.sigma, "dof": self.dof,
                "condition_number": condition if np.isfinite(condition) else None,
                "singular_values": plain(self.singular_values),
                "parameters": {path: {"estimate": float(self.estimate[i]),
                                      "standard_error_transformed": plain([self.standard_error[i]])[0],
                                      "lower": plain([self.lower[i]])[0], "upper": plain([self.upper[i]])[0],
                                      "relative_width": plain([self.relative_width[i]])[0],
                                      "whole_range_effect": float(self.effect[i]),
                                      "identifiable": bool(self.identifiable[i]), "notes": list(self.reasons[i])}
                               for i, path in enumerate(self.paths)},
                "correlation": [plain(row) for row in self.correlation]}


def parameter_uncertainty(jacobian, residual, free: tuple[FreeParameter, ...], u, *, level: float = 0.95,
                          covariance: str = "robust", min_effect: float = MIN_EFFECT) -> Uncertainty:
    """Linearised uncertainty and identifiability at the estimate (see the module notes).

    Parameters
    ----------
    jacobian : array_like
        ∂ε/∂u at the estimate, shape (m, n).
    residual : array_like
        ε at the estimate, length m [log10 units].
    free : tuple of FreeParameter
        The free parameters (bounds and transforms).
    u : array_like
        Estimate in unit coordinates.
    level : float
        Confidence level, in (0, 1).
    covariance : {"robust", "classical"}
        ``"classical"``: σ²(JᵀJ)⁻¹. ``"robust"``: the heteroscedasticity-consistent sandwich
        (JᵀJ)⁻¹ [Σ_k J_kᵀ J_k ε_k² / (1 − h_k)²] (JᵀJ)⁻¹ (HC3, h_k the leverage of bin k),
        which lets the residual variance differ between bins (see the module notes).
    min_effect : float
        Whole-range rms effect on log10 PSD below which a parameter is flagged [-].

    Returns
    -------
    Uncertainty
    """
    if covariance not in COVARIANCES:
        raise InputError(f"covariance must be one of {', '.join(COVARIANCES)}, got {covariance!r}")
    J = np.asarray(jacobian, dtype=float)
    r = np.asarray(residual, dtype=float)
    u = np.asarray(u, dtype=float)
    m, n = J.shape
    dof = m - n
    sigma = float(np.sqrt(r @ r / dof))
    left, s, vt = np.linalg.svd(J, full_matrices=False)
    determined = s > s[0] * 1e-12 if s[0] > 0 else np.zeros(n, dtype=bool)
    v = vt.T
    inverse = (v * np.where(determined, 1.0 / np.where(determined, s, 1.0) ** 2, 0.0)) @ v.T  # (JᵀJ)⁺
    if covariance == "classical":
        cov_u = sigma ** 2 * inverse
    else:  # HC3: each bin's squared residual, inflated by its leverage h = diag(J (JᵀJ)⁺ Jᵀ)
        leverage = np.sum(left[:, determined] ** 2, axis=1)
        scores = J * (r / (1.0 - np.minimum(leverage, 1.0 - 1e-12)))[:, None]
        cov_u = inverse @ (scores.T @ scores) @ inverse
    variance = np.diag(cov_u).copy()
    undetermined = np.any(np.abs(v[:, ~determined]) > 1e-12, axis=1)  # moves along a null direction of J
    variance[undetermined] = np.inf
    se_u = np.sqrt(variance)
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = cov_u / np.outer(se_u, se_u)
    correlation[undetermined, :] = np.nan
    correlation[:, undetermined] = np.nan
    np.fill_diagonal(correlation, 1.0)
    span = np.array([f.span for f in free])
    t_hat = np.array([float(f.transformed(f.from_unit(x))) for f, x in zip(free, u)])
    se_t = se_u * span
    k = float(stats.t.ppf(0.5 + level / 2.0, dof))
    lower = np.array([float(f.untransformed(t - k * e)) for f, t, e in zip(free, t_hat, se_t)])
    upper = np.array([float(f.untransformed(t + k * e)) for f, t, e in zip(free, t_hat, se_t)])
    estimate = np.array([float(f.from_unit(x)) for f, x in zip(free, u)])
    effect = np.linalg.norm(J, axis=0) / np.sqrt(m)
    with np.errstate(divide="ignore", invalid="ignore"):
        width = (upper - lower) / np.abs(estimate)
    identifiable, reasons = [], []
    for i, f in enumerate(free):
        notes = []
        if not np.isfinite(width[i]) or width[i] > MAX_RELATIVE_WIDTH:
            notes.append(f"{level:.0%} interval wider than {MAX_RELATIVE_WIDTH:.0%} of the estimate "
                         f"({_percent(width[i])})")
        if effect[i] < min_effect:
            notes.append(f"insensitive: across its whole range [{f.lower:g}, {f.upper:g}] it moves the log10 PSD "
                         f"by {effect[i]:.2g} rms (< {min_effect:g})")
        identifiable.append(not notes)
        if u[i] <= AT_BOUND or u[i] >= 1 - AT_BOUND:
            notes.append(f"estimate at its {'lower' if u[i] <= AT_BOUND else 'upper'} bound: the interval is a "
                         "linearisation that ignores the bound")
        for j in range(n):
            if j != i and np.isfinite(correlation[i, j]) and abs(correlation[i, j]) > STRONG_CORRELATION:
                notes.append(f"strongly correlated with {free[j].path} (r = {correlation[i, j]:+.3f})")
        reasons.append(tuple(notes))
    return Uncertainty(tuple(f.path for f in free), estimate, se_t, lower, upper, float(level), covariance, sigma,
                       int(dof), correlation, s, effect, np.array(identifiable), tuple(reasons))


__all__ = ["COVARIANCES", "MAX_RELATIVE_WIDTH", "MIN_EFFECT", "Uncertainty", "parameter_uncertainty"]


def _percent(width: float) -> str:
    """A relative interval width for a message: infinite, above 10^4 %, or in per cent."""
    if not np.isfinite(width):
        return "infinite"
    return "over 10000%" if width > 100.0 else f"{width:.0%}"
