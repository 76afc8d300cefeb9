"""PSD, peaks, reduction and settling on signals with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal

from flexarm.analysis import Spectrum, psd, psd_peaks, reduction_db, settling
from flexarm.analysis.psd import psd_at
from flexarm.exceptions import InvalidParameterError

FS = 1000.0


def test_psd_peaks_of_known_sinusoids_and_parseval():
    t = np.arange(0, 4.0, 1 / FS)
    x = 2e-3 * np.sin(2 * math.pi * 13 * t) + 5e-4 * np.sin(2 * math.pi * 37 * t + 0.3)
    spec = psd(x, FS)
    assert spec.frequency[1] - spec.frequency[0] == pytest.approx(1.0)  # 1 s segments
    np.testing.assert_allclose(psd_peaks(spec), [13.0, 37.0])
    np.testing.assert_allclose(psd_peaks(spec, max_peaks=1), [13.0])
    variance = np.sum(spec.density) * (spec.frequency[1] - spec.frequency[0])
    assert variance == pytest.approx((2e-3**2 + 5e-4**2) / 2, rel=0.02)


def test_reduction_is_the_ratio_in_decibels():
    t = np.arange(0, 2.0, 1 / FS)
    big = np.sin(2 * math.pi * 20 * t)
    small = 0.1 * big  # power ratio 100 -> 20 dB
    r = reduction_db(psd(big, FS), psd(small, FS), np.array([20.0]))
    np.testing.assert_allclose(r, [20.0], atol=1e-9)


@pytest.mark.parametrize(
    ("samples", "segment_s", "overlap"),
    [(2001, 1.0, 0.5), (777, 0.1, 0.0), (1000, 0.301, 0.25), (64, 0.011, 0.9)],
)
def test_psd_in_a_few_bins_is_scipys_welch_there(samples, segment_s, overlap):
    rng = np.random.default_rng(5)
    t = np.arange(samples) / FS
    x = 0.3 + np.sin(2 * math.pi * 13.3 * t) * rng.uniform(0.1, 2.0, (6, 1))
    x += 1e-3 * rng.standard_normal(x.shape)
    nperseg = min(samples, max(8, round(segment_s * FS)))
    f, p = scipy.signal.welch(
        x, FS, "hann", nperseg, min(nperseg - 1, round(overlap * nperseg)), detrend="constant"
    )
    wanted = np.array([0.0, 13.2, 37.0, 499.7, 500.0])  # DC, off-grid, Nyquist twice
    bins = [int(np.argmin(np.abs(f - v))) for v in wanted]
    some = psd_at(x, FS, wanted, segment_s, overlap)
    np.testing.assert_array_equal(some.frequency, f[bins])
    np.testing.assert_allclose(some.density, p[:, bins], rtol=1e-9, atol=1e-15 * p.max())
    one = psd_at(x[2], FS, wanted, segment_s, overlap)
    np.testing.assert_allclose(one.density, p[2, bins], rtol=1e-9, atol=1e-15 * p.max())


def test_reduction_of_many_spectra_is_each_ratio_in_decibels():
    f = np.arange(6.0)
    open_loop = Spectrum(f, np.array([1.0, 2.0, 8.0, 1e-300, 1.0, 1.0]))
    closed = np.array([[1.0, 1.0, 0.08, 1e-300, 1.0, 1.0], [1.0, 2.0, 8.0, 0.0, 1.0, 1.0]])
    r = reduction_db(open_loop, Spectrum(f, closed), np.array([2.2, 3.0]))  # bins 2 and 3
    tiny = np.finfo(float).tiny  # a closed-loop density of 0 counts as the smallest double
    np.testing.assert_allclose(r, [[20.0, 0.0], [0.0, 10 * math.log10(1e-300 / tiny)]])


def test_settling_time_of_an_exponential():
    t = np.arange(0, 3.0, 1 / FS)
    tau = 0.2
    y = np.exp(-t / tau)
    s = settling(t, y, band=0.02, steady_window=0.05)
    assert s.settled
    # the mean of the last 5 % is ~1e-6, so the crossing is tau ln(1 / 0.02) to within a sample
    assert s.time_s == pytest.approx(tau * math.log(50), abs=2 / FS)


def test_settling_of_a_decaying_oscillation_and_offset():
    t = np.arange(0, 4.0, 1 / FS)
    y = 0.5 + np.exp(-t / 0.3) * np.cos(2 * math.pi * 10 * t)
    s = settling(t, y)
    assert s.steady_state == pytest.approx(0.5, abs=1e-5)
    bound = 0.3 * math.log(50)
    assert bound - 0.1 < s.time_s <= bound  # last peak above the band, within a period


def test_a_ramp_or_a_sustained_oscillation_has_not_settled():
    t = np.arange(0, 2.0, 1 / FS)
    assert settling(t, t).time_s is None
    assert not settling(t, np.sin(2 * math.pi * 5 * t)).settled


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: psd(np.ones(4), FS), "at least 8 samples"),
        (lambda: psd(np.full(100, np.nan), FS), "finite"),
        (lambda: psd(np.ones(100), -1.0), "rate_hz"),
        (lambda: psd(np.ones(100), FS, overlap=1.0), "overlap"),
        (lambda: settling(np.arange(3.0), np.arange(4.0)), "same length"),
        (lambda: settling(np.arange(3.0), np.arange(3.0), band=0.0), "band"),
    ],
)
def test_bad_input(call, message):
    with pytest.raises(InvalidParameterError, match=message):
        call()
