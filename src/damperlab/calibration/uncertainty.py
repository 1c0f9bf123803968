"""Parameter uncertainty at the optimum from the Jacobian, and which parameters the data identify.

Linearised nonlinear least squares: J = ∂ε/∂u at the estimate (m bins × n parameters, unit
coordinates u, :mod:`damperlab.calibration.free`), ε the residual. Four covariances
(``covariance=``):

``"bootstrap"`` (the default when the sensor's noise floor is given)
    Linearised parametric bootstrap: B noise-only residuals r_b at the estimate
    (:func:`damperlab.calibration.lackoffit.noise_bootstrap`: the model's acceleration plus
    fresh sensor noise, Welch-averaged like the measurement) give the estimates' spread
    δu_b = −J⁺ r_b, so the overlap of the segments, the correlation of neighbouring bins and
    the mix of signal and noise in each bin are all as in the measurement. Intervals
    T̂ ± z·se(T).
``"robust"`` (the default without a noise floor)
    A sandwich (JᵀJ)⁻¹ Jᵀ Σ J (JᵀJ)⁻¹ with Σ = S C S: S_k = |ε_k| / (1 − h_k) (HC3, h the
    leverage) lets each bin have its own variance, C is the Welch estimate's correlation
    between bins (:func:`~damperlab.calibration.lackoffit.bin_correlation`; C = I gives HC3).
``"hc3"``
    The same with C = I (bins independent; too narrow: adjacent Hamming bins correlate 0.41).
``"classical"``
    σ²(JᵀJ)⁻¹, σ² = εᵀε/(m − n): one variance for all bins (too narrow with sensor noise).

All are mapped to the transformed coordinates T = value or log10(value) by the constant
factor T(upper) − T(lower); the sandwich intervals are T̂ ± t(m − n)·se(T); then every
interval is mapped back to the parameter's unit and **clipped to the bounds** (noted). An
estimate within 1e-3 of its range from a bound is flagged ``at_bound``: there the linearised
interval means little. Directions in which J is singular give infinite standard errors (the
interval is then the whole bound range). Coverage measured on the virtual rig is in
``tests/test_calibration_trust.py``, ``benchmarks/calibrate.py --coverage`` and
``benchmarks/calibrate_multi.py --coverage``; that the bootstrap's draws have the scatter of
a measurement's own noise residual, in ``tests/test_coverage_multi.py``.

None of these helps when the model is wrong: check the lack-of-fit verdict
(:mod:`damperlab.calibration.lackoffit`) first.

A parameter is flagged **not identifiable** if

- its 95 % interval is wider than 100 % of the estimate (or infinite), or
- moving it across its whole bound range changes the log10 PSD by less than ``min_effect``
  rms over the band (linearised, ``‖J[:, i]‖/√m``; default 0.01, i.e. 2.3 % in PSD or
  0.1 dB — about a fifth of the largest noise scatter of a 10 s Welch estimate,
  √ψ′(K_eff)/ln 10 = 0.054). This second test does not depend on the noise level, so it also speaks for
  noiseless synthetic data, where σ and with it every interval can be tiny.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from ..errors import InputError
from .free import FreeParameter

COVARIANCES = ("auto", "bootstrap", "robust", "hc3", "classical")
INTERVAL_METHODS = {
    "bootstrap": "linearised parametric bootstrap of the sensor noise (normal quantile), clipped to the bounds",
    "robust": "sandwich with per-bin variances (HC3) and the Welch bins' correlation (t quantile), "
              "clipped to the bounds",
    "hc3": "HC3 sandwich, bins independent (t quantile), clipped to the bounds",
    "classical": "sigma^2 (J'J)^-1, one variance for all bins (t quantile), clipped to the bounds",
}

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
        Confidence interval [units], clipped to the bounds.
    level : float
        Confidence level of the interval [-], e.g. 0.95.
    covariance : str
        ``"bootstrap"``, ``"robust"``, ``"hc3"`` or ``"classical"`` (see the module notes).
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
    method : str
        How the intervals were made (:data:`INTERVAL_METHODS`).
    at_bound : tuple of (str or None)
        ``"lower"`` or ``"upper"`` where the estimate sits at that bound, else None.
    clipped : ndarray of bool
        Whether the linearised interval reached beyond a bound and was clipped.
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
    method: str = ""
    at_bound: tuple = ()
    clipped: np.ndarray | None = None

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
        """JSON-friendly form (non-finite values as None)."""
        def plain(x):
            return [None if not np.isfinite(v) else float(v) for v in np.asarray(x, dtype=float).ravel()]

        condition = self.condition_number
        at_bound = self.at_bound or (None,) * len(self.paths)
        clipped = self.clipped if self.clipped is not None else np.zeros(len(self.paths), dtype=bool)
        return {"level": self.level, "covariance": self.covariance, "interval_method": self.method,
                "sigma": plain([self.sigma])[0], "dof": self.dof,
                "condition_number": condition if np.isfinite(condition) else None,
                "singular_values": plain(self.singular_values),
                "parameters": {path: {"estimate": float(self.estimate[i]),
                                      "standard_error_transformed": plain([self.standard_error[i]])[0],
                                      "lower": plain([self.lower[i]])[0], "upper": plain([self.upper[i]])[0],
                                      "relative_width": plain([self.relative_width[i]])[0],
                                      "whole_range_effect": plain([self.effect[i]])[0],
                                      "identifiable": bool(self.identifiable[i]), "at_bound": at_bound[i],
                                      "interval_clipped": bool(clipped[i]), "notes": list(self.reasons[i])}
                               for i, path in enumerate(self.paths)},
                "correlation": [plain(row) for row in self.correlation]}


def parameter_uncertainty(jacobian, residual, free: tuple[FreeParameter, ...], u, *, level: float = 0.95,
                          covariance: str = "robust", min_effect: float = MIN_EFFECT, bootstrap=None,
                          bin_correlation=None) -> Uncertainty:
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
    covariance : {"auto", "bootstrap", "robust", "hc3", "classical"}
        See the module notes; ``"auto"``: ``"bootstrap"`` if ``bootstrap`` is given, else ``"robust"``.
    min_effect : float
        Whole-range rms effect on log10 PSD below which a parameter is flagged [-].
    bootstrap : array_like, optional
        Noise-only residuals at the estimate, shape (B, m), for ``"bootstrap"``.
    bin_correlation : array_like, optional
        Correlation of the bins (m × m) for ``"robust"``; default the identity.

    Returns
    -------
    Uncertainty
    """
    if covariance not in COVARIANCES:
        raise InputError(f"covariance must be one of {', '.join(COVARIANCES)}, got {covariance!r}")
    if covariance == "auto":
        covariance = "bootstrap" if bootstrap is not None else "robust"
    if covariance == "bootstrap" and bootstrap is None:
        raise InputError("bootstrap intervals need the sensor's noise floor (noise_floor, --noise-rms)")
    J = np.asarray(jacobian, dtype=float)
    r = np.asarray(residual, dtype=float)
    u = np.asarray(u, dtype=float)
    m, n = J.shape
    dof = m - n
    sigma = float(np.sqrt(r @ r / dof))
    left, s, vt = np.linalg.svd(J, full_matrices=False)
    determined = s > s[0] * 1e-12 if s[0] > 0 else np.zeros(n, dtype=bool)
    v = vt.T
    inv_s = np.where(determined, 1.0 / np.where(determined, s, 1.0), 0.0)
    inverse = (v * inv_s ** 2) @ v.T  # (JᵀJ)⁺
    if covariance == "classical":
        cov_u = sigma ** 2 * inverse
    elif covariance == "bootstrap":
        pinv = (v * inv_s) @ left.T  # J⁺
        draws = np.asarray(bootstrap, dtype=float) @ pinv.T  # −δu_b (the sign does not matter)
        cov_u = np.atleast_2d(np.cov(draws, rowvar=False))
    else:  # sandwich: bin scale |ε_k|/(1 − h_k) (HC3), bins correlated by C ("robust") or not ("hc3")
        leverage = np.sum(left[:, determined] ** 2, axis=1)
        scale = np.abs(r) / (1.0 - np.minimum(leverage, 1.0 - 1e-12))
        scores = J * scale[:, None]
        c = np.eye(m) if covariance == "hc3" or bin_correlation is None else np.asarray(bin_correlation, dtype=float)
        cov_u = inverse @ (scores.T @ c @ scores) @ inverse
    variance = np.diag(cov_u).copy()
    undetermined = np.any(np.abs(v[:, ~determined]) > 1e-12, axis=1)  # moves along a null direction of J
    variance[undetermined] = np.inf
    se_u = np.sqrt(np.maximum(variance, 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = cov_u / np.outer(se_u, se_u)
    correlation[undetermined, :] = np.nan
    correlation[:, undetermined] = np.nan
    np.fill_diagonal(correlation, 1.0)
    span = np.array([f.span for f in free])
    t_hat = np.array([float(f.transformed(f.from_unit(x))) for f, x in zip(free, u)])
    se_t = se_u * span
    quantile = stats.norm.ppf(0.5 + level / 2.0) if covariance == "bootstrap" else stats.t.ppf(0.5 + level / 2.0, dof)
    k = float(quantile)
    with np.errstate(invalid="ignore", over="ignore"):
        raw_lower = np.array([float(f.untransformed(t - k * e)) for f, t, e in zip(free, t_hat, se_t)])
        raw_upper = np.array([float(f.untransformed(t + k * e)) for f, t, e in zip(free, t_hat, se_t)])
    bounds_lo = np.array([f.lower for f in free])
    bounds_hi = np.array([f.upper for f in free])
    lower, upper = np.maximum(raw_lower, bounds_lo), np.minimum(raw_upper, bounds_hi)
    clipped = (raw_lower < bounds_lo) | (raw_upper > bounds_hi)
    estimate = np.array([float(f.from_unit(x)) for f, x in zip(free, u)])
    effect = np.linalg.norm(J, axis=0) / np.sqrt(m)
    with np.errstate(divide="ignore", invalid="ignore"):
        width = (raw_upper - raw_lower) / np.abs(estimate)  # before clipping: the bounds do not make data informative
    identifiable, reasons, at_bound = [], [], []
    for i, f in enumerate(free):
        notes = []
        if not np.isfinite(width[i]) or width[i] > MAX_RELATIVE_WIDTH:
            notes.append(f"{level:.0%} interval wider than {MAX_RELATIVE_WIDTH:.0%} of the estimate "
                         f"({_percent(width[i])})")
        if effect[i] < min_effect:
            notes.append(f"insensitive: across its whole range [{f.lower:g}, {f.upper:g}] it moves the log10 PSD "
                         f"by {effect[i]:.2g} rms (< {min_effect:g})")
        identifiable.append(not notes)
        side = "lower" if u[i] <= AT_BOUND else "upper" if u[i] >= 1 - AT_BOUND else None
        at_bound.append(side)
        if side:
            notes.append(f"estimate AT ITS {side.upper()} BOUND ({f.lower if side == 'lower' else f.upper:g}): "
                         "the optimum may lie beyond it; widen the bound or fix the parameter")
        if clipped[i]:
            notes.append(f"interval clipped to the bounds [{f.lower:g}, {f.upper:g}]")
        for j in range(n):
            if j != i and np.isfinite(correlation[i, j]) and abs(correlation[i, j]) > STRONG_CORRELATION:
                notes.append(f"strongly correlated with {free[j].path} (r = {correlation[i, j]:+.3f})")
        reasons.append(tuple(notes))
    return Uncertainty(tuple(f.path for f in free), estimate, se_t, lower, upper, float(level), covariance, sigma,
                       int(dof), correlation, s, effect, np.array(identifiable), tuple(reasons),
                       INTERVAL_METHODS[covariance], tuple(at_bound), clipped)


__all__ = ["COVARIANCES", "INTERVAL_METHODS", "MAX_RELATIVE_WIDTH", "MIN_EFFECT", "Uncertainty",
           "parameter_uncertainty"]


def _percent(width: float) -> str:
    """A relative interval width for a message: infinite, above 10^4 %, or in per cent."""
    if not np.isfinite(width):
        return "infinite"
    return "over 10000%" if width > 100.0 else f"{width:.0%}"
