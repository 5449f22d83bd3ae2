"""ISO 2631-1 weightings and metrics against the standard's values and analytic results.

phonometry (an independent implementation) is not installable here, so the independent
checks are built in this file: the analog response re-assembled from the standard's own
normalised formulas, and weighting applied in the frequency domain (FFT × analog response)
against the time-domain digital filter.
"""

import math

import numpy as np
import pytest
import scipy.signal as ss
from hypothesis import given
from hypothesis import strategies as st

from pamident.errors import DataError, UsageError
from pamident.signals import comfort

# ISO 2631-1:1997 Table 3, Wk (factor × 1000 / 1000) at the nominal one-third-octave
# frequencies 0.5–80 Hz. Source: the standard's table as transcribed in several public codes
# found with the search tool (e.g. an "ISO2631Analyzer" script, "Exact frequency weightings
# from ISO 2631-1 Tables 3 and 4", and road-comfort scripts), which agree with one another.
TABLE3_F = np.array([0.5, 0.63, 0.8, 1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3, 8, 10, 12.5, 16,
                     20, 25, 31.5, 40, 50, 63, 80])
TABLE3_WK = np.array([0.418, 0.459, 0.477, 0.482, 0.484, 0.494, 0.531, 0.631, 0.804, 0.967,
                      1.039, 1.054, 1.036, 0.988, 0.902, 0.768, 0.636, 0.513, 0.405, 0.314,
                      0.246, 0.186, 0.132])


def iso_formula(f, f3, f4, q4, f5=None, q5=None, f6=None, q6=None):
    """ISO 2631-1 Annex A as printed: normalised sections, upward step times (ω5/ω6)²."""
    s = 2j * np.pi * np.asarray(f, float)
    w1, w2, w3, w4 = (2 * np.pi * v for v in (0.4, 100.0, f3, f4))
    hh = 1 / (1 + math.sqrt(2) * w1 / s + (w1 / s) ** 2)
    hl = 1 / (1 + math.sqrt(2) * s / w2 + (s / w2) ** 2)
    ht = (1 + s / w3) / (1 + s / (q4 * w4) + (s / w4) ** 2)
    h = hh * hl * ht
    if f5 is not None:
        w5, w6 = 2 * np.pi * f5, 2 * np.pi * f6
        h = h * (1 + s / (q5 * w5) + (s / w5) ** 2) / (1 + s / (q6 * w6) + (s / w6) ** 2) \
            * (w5 / w6) ** 2
    return h


def fft_weight(x, fs, weighting):
    """Weighting in the frequency domain (circular): an independent route to a_w."""
    spectrum = np.fft.rfft(x)
    f = np.fft.rfftfreq(x.size, 1 / fs)
    return np.fft.irfft(spectrum * comfort.weighting_response(f, weighting), n=x.size)


def sine(f0, duration, fs, amplitude=1.0):
    t = np.arange(int(round(duration * fs))) / fs
    return t, amplitude * np.sin(2 * np.pi * f0 * t)


# --- the weightings ---------------------------------------------------------------------

def test_wd_reference_values():
    got = np.abs(comfort.weighting_response([1, 2, 4, 8], "Wd"))
    np.testing.assert_allclose(got, [1.011, 0.890, 0.512, 0.253], atol=6e-4)


def test_wk_matches_iso_2631_1_table_3():
    got = np.abs(comfort.weighting_response(TABLE3_F, "Wk"))
    np.testing.assert_allclose(got, TABLE3_WK, rtol=4e-3)
    # the known slip (upward step multiplied by (ω6/ω5)² once more) would give 1.93 at 4 Hz
    assert abs(comfort.weighting_response(4.0, "Wk")) == pytest.approx(0.967, abs=1e-3)


@pytest.mark.parametrize("name, args", [
    ("Wd", (2.0, 2.0, 0.63)), ("Wk", (12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91)),
])
def test_response_equals_the_standards_formula_assembled_independently(name, args):
    f = np.logspace(-2, 3, 300)
    np.testing.assert_allclose(comfort.weighting_response(f, name), iso_formula(f, *args),
                               rtol=1e-10)


def test_band_limits_and_upward_step_asymptotes():
    wk = comfort.WEIGHTINGS["Wk"]
    # far below every corner: s²/ω1² · (ω5/ω6)² ; far above: ω2²ω4²/(ω3 s³)
    f = 1e-3
    low = (f / wk.f1) ** 2 * (wk.f5 / wk.f6) ** 2
    assert abs(comfort.weighting_response(f, "Wk")) == pytest.approx(low, rel=1e-2)
    f = 1e4
    high = wk.f2 ** 2 * wk.f4 ** 2 / (wk.f3 * f ** 3)
    assert abs(comfort.weighting_response(f, "Wk")) == pytest.approx(high, rel=1e-2)


@pytest.mark.parametrize("name", ["Wd", "Wk"])
def test_digital_filter_against_analog_response(name):
    f = np.logspace(-1, np.log10(80), 200)
    errors = {}
    for fs in (1000.0, 2000.0):
        _, h = ss.sosfreqz(comfort.weighting_sos(fs, name), worN=f, fs=fs)
        a = comfort.weighting_response(f, name)
        mag = np.abs(np.abs(h) / np.abs(a) - 1)
        phase = np.abs(np.angle(h / a, deg=True))
        low = f <= 20
        errors[fs] = mag.max()
        # the accuracy stated in weighting_sos's docstring
        assert mag[low].max() < (1.3e-3 if fs == 1000 else 3.5e-4)
        assert phase[low].max() < (0.6 if fs == 1000 else 0.15)
        assert mag.max() < (1.5e-2 if fs == 1000 else 4e-3)
    # bilinear warping error falls as 1/fs²
    assert errors[1000.0] / errors[2000.0] == pytest.approx(4.0, rel=0.1)


@pytest.mark.parametrize("name", ["Wd", "Wk"])
def test_time_domain_filter_agrees_with_frequency_domain_weighting(name):
    fs = 1000.0
    rng = np.random.default_rng(7)
    sos = ss.butter(4, [0.3, 40], btype="bandpass", fs=fs, output="sos")
    x = ss.sosfilt(sos, rng.standard_normal(int(90 * fs)))
    a_time = comfort.weight(x, fs, name)
    a_freq = fft_weight(x, fs, name)
    mid = slice(int(10 * fs), int(80 * fs))  # away from start-up and circular wrap
    rms = np.sqrt(np.mean(a_freq[mid] ** 2))
    # sample by sample (phase included: the digital filter is within ~0.5° below 20 Hz)
    assert np.sqrt(np.mean((a_time[mid] - a_freq[mid]) ** 2)) < 1e-2 * rms
    assert np.sqrt(np.mean(a_time[mid] ** 2)) == pytest.approx(rms, rel=2e-3)


# --- metrics on analytic signals --------------------------------------------------------

@pytest.mark.parametrize("name", ["Wd", "Wk"])
@pytest.mark.parametrize("f0", [0.8, 1.0, 2.0, 4.0, 8.0, 16.0])
def test_weighted_rms_of_tone_is_weighting_times_tone_rms(name, f0):
    fs, amplitude = 1000.0, 2.5
    _, x = sine(f0, 100.0, fs, amplitude)
    expected = abs(comfort.weighting_response(f0, name)) * amplitude / math.sqrt(2)
    assert comfort.weighted_rms(x, fs, name) == pytest.approx(expected, rel=3e-3)


@pytest.mark.parametrize("f0", [1.0, 4.0])
def test_vdv_of_sine(f0):
    # ∫ (A sin ωt)^4 dt over whole periods = 3 A^4 T / 8
    fs, duration, amplitude = 1000.0, 120.0, 1.3
    _, x = sine(f0, duration, fs, amplitude)
    aw = abs(comfort.weighting_response(f0, "Wd")) * amplitude
    assert comfort.vdv(x, fs) == pytest.approx(aw * (3 * duration / 8) ** 0.25, rel=2e-3)


@pytest.mark.parametrize("f0", [2.0, 8.0])
def test_crest_factor_of_faded_in_sine_is_sqrt2_over_envelope_rms(f0):
    # fade in so the filter's start-up transient does not add a peak (see weight())
    fs, duration, ramp = 1000.0, 60.0, 5.0
    t, x = sine(f0, duration, fs)
    env = np.where(t < ramp, np.sin(np.pi * t / (2 * ramp)) ** 2, 1.0)
    expected = math.sqrt(2) / math.sqrt(np.mean(env ** 2))
    assert comfort.crest_factor(env * x, fs) == pytest.approx(expected, rel=3e-3)


def test_mtvv_of_burst_and_of_steady_sine():
    fs, f0, amplitude = 1000.0, 4.0, 2.0
    t = np.arange(int(40 * fs)) / fs
    # a 4 s burst with 0.5 s cosine edges, in 40 s of stillness
    env = np.clip(np.minimum(t - 10.0, 14.0 - t) / 0.5, 0, 1)
    env = np.sin(np.pi / 2 * env) ** 2
    x = amplitude * env * np.sin(2 * np.pi * f0 * t)
    steady = abs(comfort.weighting_response(f0, "Wd")) * amplitude / math.sqrt(2)
    assert comfort.mtvv(x, fs) == pytest.approx(steady, rel=5e-3)
    assert comfort.mtvv(x, fs) > 2.5 * comfort.weighted_rms(x, fs)
    # a longer window averages the edges in: lower MTVV
    assert comfort.mtvv(x, fs, window=4.0) < 0.95 * steady
    _, tone = sine(f0, 60.0, fs, amplitude)
    assert comfort.mtvv(tone, fs) == pytest.approx(comfort.weighted_rms(tone, fs), rel=0.05)


def test_comfort_metrics_bundle_and_k_factor():
    fs = 500.0
    x = ss.sosfilt(ss.butter(2, [0.5, 10], btype="bandpass", fs=fs, output="sos"),
                   np.random.default_rng(8).standard_normal(int(60 * fs)))
    m = comfort.comfort_metrics(x, fs, "Wd")
    assert m["aw_mps2"] == pytest.approx(comfort.weighted_rms(x, fs, "Wd"))
    assert m["vdv"] == pytest.approx(comfort.vdv(x, fs, "Wd"))
    assert m["mtvv"] == pytest.approx(comfort.mtvv(x, fs, "Wd"))
    assert m["crest_factor"] == pytest.approx(comfort.crest_factor(x, fs, "Wd"))
    assert m["k"] == 1.0 and m["weighting"] == "Wd"
    health = comfort.comfort_metrics(x, fs, "Wd", k=comfort.k_factor("x"))
    for key in ("aw_mps2", "vdv", "mtvv"):
        assert health[key] == pytest.approx(1.4 * m[key])
    assert health["crest_factor"] == m["crest_factor"]
    assert comfort.k_factor("z") == 1.0 and comfort.k_factor("y", "comfort") == 1.0


def test_seat_time_domain_and_from_psd_agree_on_long_random_record():
    from pamident.signals.spectral import welch_psd

    fs = 500.0
    rng = np.random.default_rng(9)
    platform = ss.sosfilt(ss.butter(4, [0.5, 20], btype="bandpass", fs=fs, output="sos"),
                          rng.standard_normal(int(300 * fs)))
    # a lightly damped 2 Hz "seat" (bilinear-discretised 1-DOF transmissibility)
    wn, zeta = 2 * np.pi * 2.0, 0.15
    b, a = ss.bilinear([2 * zeta * wn, wn ** 2], [1, 2 * zeta * wn, wn ** 2], fs)
    body = ss.lfilter(b, a, platform)
    time_domain = comfort.seat(platform, body, fs, "Wd")
    gp, gb = welch_psd(platform, fs, resolution=0.05), welch_psd(body, fs, resolution=0.05)
    from_psd = comfort.seat_from_psd(gp.f, gp.psd, gb.psd, "Wd")
    assert time_domain == pytest.approx(from_psd, rel=0.015)
    assert 0.5 < time_domain < 3.0


# --- bad input --------------------------------------------------------------------------

def test_bad_input():
    x = np.ones(1000)
    with pytest.raises(UsageError, match="unknown frequency weighting"):
        comfort.weighted_rms(x, 100.0, "Wz")
    with pytest.raises(UsageError):
        comfort.weighting_sos(-1.0)
    y = x.copy()
    y[3] = np.inf
    with pytest.raises(DataError, match="non-finite"):
        comfort.weight(y, 100.0)
    with pytest.raises(DataError, match="1-D"):
        comfort.weight(np.ones((10, 2)), 100.0)
    with pytest.raises(DataError, match="shorter than the MTVV window"):
        comfort.mtvv(np.ones(50), 100.0)
    with pytest.raises(DataError, match="SEAT is undefined"):
        comfort.seat(np.zeros(1000), x, 100.0)
    with pytest.raises(UsageError):
        comfort.k_factor("w")
    assert math.isnan(comfort.crest_factor(np.zeros(100), 100.0))


# --- invariants --------------------------------------------------------------------------

@given(scale=st.floats(1e-3, 1e3), seed=st.integers(0, 2**16),
       name=st.sampled_from(["Wd", "Wk"]))
def test_metrics_are_homogeneous_and_seat_scale_free(scale, seed, name):
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(3000)
    y = np.convolve(x, [0.6, 0.4], mode="same")
    m1 = comfort.comfort_metrics(x, 300.0, name)
    m2 = comfort.comfort_metrics(-scale * x, 300.0, name)
    for key in ("aw_mps2", "vdv", "mtvv"):
        assert m2[key] == pytest.approx(scale * m1[key], rel=1e-9)
    assert m2["crest_factor"] == pytest.approx(m1["crest_factor"], rel=1e-9)
    assert comfort.seat(scale * x, scale * y, 300.0, name) == pytest.approx(
        comfort.seat(x, y, 300.0, name), rel=1e-9)


@pytest.mark.parametrize("name", ["Wd", "Wk"])
@pytest.mark.parametrize("fs, f0", [(200.0, 10.0), (200.0, 20.0), (100.0, 20.0),
                                    (100.0, 40.0), (50.0, 20.0), (20.0, 8.0)])
def test_weighted_rms_of_tone_at_low_sampling_rates(name, fs, f0):
    # A recording at 200 Hz or less: the filter at the record's own rate read 3 % (200 Hz)
    # to 58 % (20 Hz) low near Nyquist (bilinear warping); weight() upsamples first.
    _, x = sine(f0, 60.0, fs, 1.7)
    skip = int(10 * fs)  # past the start transient
    got = float(np.sqrt(np.mean(comfort.weight(x, fs, name)[skip:] ** 2)))
    expected = abs(comfort.weighting_response(f0, name)) * 1.7 / math.sqrt(2)
    assert got == pytest.approx(expected, rel=6e-3)


def test_weighting_at_low_rate_agrees_with_the_frequency_domain_route():
    fs = 100.0
    sos = ss.butter(4, [0.5, 40], btype="bandpass", fs=fs, output="sos")
    x = ss.sosfilt(sos, np.random.default_rng(3).standard_normal(int(120 * fs)))
    a_time = comfort.weight(x, fs, "Wd")
    a_freq = fft_weight(x, fs, "Wd")
    mid = slice(int(15 * fs), int(105 * fs))
    assert a_time.shape == x.shape
    assert float(np.std(a_time[mid] - a_freq[mid])) < 0.01 * float(np.std(a_freq[mid]))


def test_comfort_metrics_of_a_record_shorter_than_the_mtvv_window():
    from pamident.errors import DataWarning

    _, x = sine(4.0, 0.5, 1000.0)
    with pytest.warns(DataWarning, match="MTVV not computed"):
        m = comfort.comfort_metrics(x, 1000.0)
    assert math.isnan(m["mtvv"])
    assert m["aw_mps2"] == pytest.approx(comfort.weighted_rms(x, 1000.0))
    assert m["vdv"] > 0 and m["crest_factor"] > 1
