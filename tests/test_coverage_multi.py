"""The noise bootstrap behind the bootstrap intervals reproduces the measurement's own noise residual.

The intervals of ``calibrate`` / ``calibrate_tests`` / ``diagnose`` (covariance "bootstrap") are
J⁺ Cov(ε) J⁺ᵀ with Cov(ε) from :func:`damperlab.calibration.lackoffit.noise_bootstrap`; their
coverage is right only if those draws have the scatter (and mean) of the residual a real
noisy measurement leaves at the truth. Coverage itself (many fits) is measured by
``benchmarks/calibrate_multi.py --coverage N``; here the cause is checked directly and
deterministically: the draws against residuals made through the measurement's own path
(``CalibrationProblem.measured_log_psd``), and against Welch statistics in pure noise.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import special

import damperlab as dl
from damperlab.calibration import CalibrationProblem
from damperlab.calibration.lackoffit import LN10, effective_segments, noise_bootstrap
from damperlab.measurement import Measurement
from damperlab.spectra import white_noise_psd

NOISE = 2.0  # m/s^2 rms: the upper band noise-dominated, the lower band signal-dominated


@pytest.fixture(scope="module")
def clean():
    params = dl.default_parameters()
    return dl.synthesize(params, dl.RandomDrive(duration=2.0, seed=3)), params


def _problem(record, params, noise: float, seed: int):
    channels = dict(record.channels)
    rng = np.random.default_rng(seed)
    channels["rod_acceleration"] = record["rod_acceleration"] + noise * rng.standard_normal(record.n_samples)
    noisy = Measurement(channels, record.sample_rate, record.units, dict(record.metadata), synthetic=True)
    return CalibrationProblem(noisy, params, ["rig.servo_valve.damping_ratio"],
                              noise_floor=white_noise_psd(noise, record.sample_rate))


def test_bootstrap_matches_the_measurements_noise_residual(clean):
    """Per bin, mean and scatter of the draws = those of log10 y − log10(g + n) over noisy records."""
    record, params = clean
    problem = _problem(record, params, NOISE, 0)
    signal = np.asarray(record["rod_acceleration"][:problem.n_samples], dtype=float)
    reference = problem.model.log_psd_of(signal)  # the model at the truth, with the noise floor
    observed = np.array([_problem(record, params, NOISE, 1 + s).measured_log_psd - reference for s in range(150)])
    draws = noise_bootstrap(problem.model, signal, problem.model.noise_floor, 300, seed=7)
    share = 1.0 - problem.model.noise_floor / 10.0 ** reference  # the model's share g / (g + n) of each bin
    noisy = share < 0.5  # noise-dominated bins
    assert noisy.sum() >= 20 and (~noisy).sum() >= 20  # both regimes are in the band
    for rows in (noisy, ~noisy):
        sd_obs, sd_boot = observed[:, rows].std(axis=0), draws[:, rows].std(axis=0)
        ratio = np.sqrt(np.mean(sd_boot ** 2) / np.mean(sd_obs ** 2))
        assert 0.9 < ratio < 1.1, ratio  # double-counted floor: 0.5-0.6 in the noise-dominated bins
        bias = np.mean(draws[:, rows]) - np.mean(observed[:, rows])
        assert abs(bias) < 0.2 * np.sqrt(np.mean(sd_obs ** 2)), bias  # double-counted floor: +log10 2 ≈ +0.3


def test_bootstrap_in_pure_noise_has_welch_statistics():
    """Model acceleration zero: draws are log10 of a Welch average of noise over its mean, so
    var = ψ′(K_eff)/ln²10 and mean ≈ (ψ(K_eff) − ln K_eff)/ln 10 (both < 0.01 off), not log10 2."""
    from damperlab.calibration.problem import WELCH_DEFAULTS, ModelSpectrum

    rate, n, first = 2000.0, 6000, 1000
    floor = white_noise_psd(0.1, rate)
    bins = np.zeros(257, dtype=bool)
    bins[5:200] = True
    model = ModelSpectrum(None, None, rate, bins, first, dict(WELCH_DEFAULTS), 1, 1e-7, floor)
    draws = noise_bootstrap(model, np.zeros(n), floor, 200, seed=1)
    k_eff = effective_segments(n - first, WELCH_DEFAULTS)
    assert np.var(draws) == pytest.approx(special.polygamma(1, k_eff) / LN10 ** 2, rel=0.1)
    assert np.mean(draws) == pytest.approx((special.digamma(k_eff) - np.log(k_eff)) / LN10, abs=0.01)
