"""Spectra: the Welch preset, the H1 estimator on a known filter, band integration, 1/3 octaves."""

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy import signal

from damperlab.errors import InputError
from damperlab.spectra import (band_levels, band_rms, log_psd, third_octave_bands, to_db, to_g2_per_hz,
                               transfer_function_h1, welch_psd)
from damperlab.units import G0

FS = 2000.0


@pytest.fixture
def noise():
    return np.random.default_rng(7).standard_normal(2**15)


def test_welch_preset_equals_scipy(noise):
    f, psd = welch_psd(noise)
    f_ref, psd_ref = signal.welch(noise, fs=2000.0, window="hamming", nperseg=512, noverlap=256,
                                  detrend="constant", scaling="density")
    assert_array_equal(f, f_ref)
    assert_array_equal(psd, psd_ref)
    assert f[1] == pytest.approx(3.90625)  # the paper's 3.9 Hz bins


def test_welch_settings_are_overridable(noise):
    f, psd = welch_psd(noise, 1000.0, nperseg=256, window="hann", overlap=0.75, detrend="linear",
                       scaling="spectrum")
    f_ref, psd_ref = signal.welch(noise, fs=1000.0, window="hann", nperseg=256, noverlap=192,
                                  detrend="linear", scaling="spectrum")
    assert_array_equal(f, f_ref)
    assert_array_equal(psd, psd_ref)


def test_welch_rejects_overlap_outside_unit_interval(noise):
    with pytest.raises(InputError, match="overlap"):
        welch_psd(noise, overlap=1.0)


def test_h1_recovers_the_response_of_a_digital_filter(noise):
    # A band-pass Butterworth filter is the "system"; measurement noise is added to the output.
    b, a = signal.butter(2, [50.0, 300.0], btype="band", fs=FS)
    response = signal.lfilter(b, a, noise) + 0.01 * np.random.default_rng(8).standard_normal(noise.size)
    f, h, coherence = transfer_function_h1(noise, response, FS)
    _, exact = signal.freqz(b, a, worN=f, fs=FS)
    trusted = coherence > 0.95
    assert trusted[(f > 30) & (f < 600)].all()
    relative_error = np.abs(h[trusted] - exact[trusted]) / np.abs(exact[trusted])
    assert relative_error.max() < 0.05  # Welch leakage on the steep skirts, 512-sample Hamming
    assert np.median(relative_error) < 0.01
    assert np.all((coherence[np.isfinite(coherence)] >= 0) & (coherence[np.isfinite(coherence)] <= 1 + 1e-12))


def test_h1_coherence_is_low_for_unrelated_signals(noise):
    other = np.random.default_rng(9).standard_normal(noise.size)
    _, _, coherence = transfer_function_h1(noise, other, FS)
    assert np.mean(coherence) < 0.05


def test_band_rms_of_white_noise_is_its_standard_deviation():
    sigma = 2.0
    x = sigma * np.random.default_rng(3).standard_normal(2**17)
    f, psd = welch_psd(x, FS)
    total, lower_half = band_rms(f, psd, [(0.0, FS / 2), (0.0, FS / 4)])
    assert total == pytest.approx(sigma, rel=0.01)
    assert lower_half == pytest.approx(sigma / np.sqrt(2.0), rel=0.01)


def test_band_levels_integrate_a_known_psd_with_partial_bins():
    f = np.arange(0.0, 1001.0)  # 1 Hz bins
    constant = np.full_like(f, 3.0)
    assert_allclose(band_levels(f, constant, [(10.25, 20.75)]), [3.0 * 10.5], rtol=1e-12)
    # A linear PSD: bin-wise integration with half edge bins is the trapezoidal rule, exact here.
    assert_allclose(band_levels(f, f, [(100.0, 200.0)]), [(200.0**2 - 100.0**2) / 2], rtol=1e-12)
    assert_allclose(band_levels(f, constant, [(2000.0, 3000.0)]), [0.0])
    stacked = np.vstack([constant, 2 * constant])
    assert band_levels(f, stacked, [(10.0, 20.0), (30.0, 50.0)]).shape == (2, 2)
    assert_allclose(band_rms(f, constant, [(10.0, 20.0)]), [np.sqrt(30.0)])


@pytest.mark.parametrize("bands", [[(20.0, 10.0)], [], [(1.0, 2.0, 3.0)]])
def test_band_levels_reject_malformed_bands(bands):
    with pytest.raises(InputError, match="band"):
        band_levels(np.arange(10.0), np.ones(10), bands)


def test_band_levels_reject_nonuniform_frequencies():
    with pytest.raises(InputError, match="uniformly"):
        band_levels(np.array([0.0, 1.0, 3.0]), np.ones(3), [(0.0, 2.0)])


def test_third_octave_bands_match_the_standard_nominal_values():
    bands = third_octave_bands(20.0, 20000.0)
    nominal = [20, 25, 31.5, 40, 50, 63, 80, 100, 125, 160, 200, 250, 315, 400, 500, 630, 800, 1000,
               1250, 1600, 2000, 2500, 3150, 4000, 5000, 6300, 8000, 10000, 12500, 16000, 20000]
    assert_allclose(bands.nominal, nominal)
    assert_allclose(bands.centre[[7, 17, 27]], [100.0, 1000.0, 10000.0], rtol=1e-12)
    assert_allclose(bands.centre[2], 1000.0 * 10 ** (-1.5), rtol=1e-12)  # 31.5 Hz band: 31.62 Hz exact
    assert_allclose(bands.upper[:-1], bands.lower[1:], rtol=1e-12)  # contiguous
    assert_allclose(bands.upper / bands.lower, 10 ** 0.1, rtol=1e-12)
    assert_allclose(np.sqrt(bands.lower * bands.upper), bands.centre, rtol=1e-12)
    assert len(third_octave_bands(30.0, 500.0)) == 13  # 31.5 … 500


def test_third_octave_band_levels_add_up_to_the_covered_range(noise):
    f, psd = welch_psd(noise, FS)
    bands = third_octave_bands(25.0, 630.0)
    levels = band_levels(f, psd, bands)
    assert levels.shape == (len(bands),)
    assert levels.sum() == pytest.approx(band_levels(f, psd, [(bands.lower[0], bands.upper[-1])])[0], rel=1e-12)


def test_log_psd_floors_zeros():
    assert_allclose(log_psd([0.0, 1e-3, 10.0]), [-20.0, -3.0, 1.0])
    assert_allclose(log_psd([0.0, 1e-3], floor=1e-6), [-6.0, -3.0])


def test_display_conversions():
    assert_allclose(to_g2_per_hz([G0**2, 0.5 * G0**2]), [1.0, 0.5])
    assert_allclose(to_db([100.0, 1.0, 0.01]), [20.0, 0.0, -20.0])
    assert_allclose(to_db(G0**2, reference=G0**2), 0.0)
    assert np.isfinite(to_db(0.0))
