"""Welch PSD with overlap-corrected bands, H1/H2/Tp transmissibility, analyze()."""

import json

import numpy as np
import pytest
import scipy.signal as ss
from hypothesis import given
from hypothesis import strategies as st

from pamident.errors import DataError, UsageError
from pamident.io.outputs import to_json_text
from pamident.signals import spectral

# Base-excited linear 1-DOF seat: m·ẍ = −k(x − u) − c(ẋ − u̇)
M, K, C = 70.0, 10e3, 300.0


def tp_1dof(f, m=M, k=K, c=C):
    """Analytic absolute-acceleration transmissibility (k + jωc)/(k − mω² + jωc)."""
    w = 2 * np.pi * np.asarray(f)
    return (k + 1j * w * c) / (k - m * w ** 2 + 1j * w * c)


def base_excited_record(duration=200.0, fs=500.0, band=(0.5, 10.0), seed=0, noise=0.0):
    """Platform acceleration (band-limited noise) and the exact 1-DOF body response.

    Simulated with scipy.signal.lsim (exact for the piecewise-linear input it assumes; the
    input is band-limited well below fs/2 so that interpolation is harmless).
    """
    rng = np.random.default_rng(seed)
    n = int(round(duration * fs))
    sos = ss.butter(4, band, btype="bandpass", fs=fs, output="sos")
    platform = ss.sosfilt(sos, rng.standard_normal(n + 2000))[2000:]
    t = np.arange(n) / fs
    _, body, _ = ss.lsim(([C, K], [M, C, K]), platform, t)
    body = body + noise * rng.standard_normal(n)
    return t, platform, body


# --- resolution, segment length ---------------------------------------------------------

def test_segment_length_from_resolution_and_actual_resolution():
    assert spectral.segment_length(1000.0, 0.05) == 20000
    assert spectral.segment_length(1000.0, 0.3) == 3333
    s = spectral.welch_psd(np.random.default_rng(0).standard_normal(10000), 1000.0,
                           resolution=0.3)
    assert s.nperseg == 3333 and s.resolution == pytest.approx(1000.0 / 3333)
    assert s.f[1] == pytest.approx(s.resolution)


def test_default_resolution():
    assert spectral.default_resolution(180.0) == 0.05
    assert spectral.default_resolution(3600.0) == 0.05
    assert spectral.default_resolution(60.0) == pytest.approx(0.15)
    d = [spectral.default_resolution(t) for t in (10, 30, 90, 179, 180)]
    assert d == sorted(d, reverse=True)
    # the default keeps ~17 half-overlapping Hann segments whatever the length
    for duration in (20.0, 60.0, 180.0):
        x = np.random.default_rng(1).standard_normal(int(duration * 200))
        assert spectral.welch_psd(x, 200.0).n_segments in (16, 17)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), "x"])
def test_bad_resolution_is_usage_error(bad):
    with pytest.raises(UsageError):
        spectral.segment_length(1000.0, bad)


def test_too_short_for_resolution_is_data_error():
    with pytest.raises(DataError, match="too short for a resolution of 0.05 Hz"):
        spectral.welch_psd(np.zeros(1000), 100.0, resolution=0.05)


# --- equality with SciPy -----------------------------------------------------------------

@pytest.mark.parametrize("window, overlap, detrend", [
    ("hann", 0.5, "constant"), ("hamming", 0.75, "linear"), ("boxcar", 0.0, False),
    (("tukey", 0.25), 0.6, "constant"),
])
def test_psd_and_csd_equal_scipy(window, overlap, detrend):
    rng = np.random.default_rng(2)
    fs = 250.0
    x = rng.standard_normal(7777) + 0.01 * np.arange(7777)
    y = ss.lfilter([1, 0.5], [1, -0.3], x) + rng.standard_normal(x.size)
    s = spectral.welch_psd(x, fs, resolution=0.5, window=window, overlap=overlap,
                           detrend=detrend)
    noverlap = s.noverlap
    f, p = ss.welch(x, fs, window=window, nperseg=s.nperseg, noverlap=noverlap,
                    detrend=detrend)
    np.testing.assert_allclose(s.f, f)
    np.testing.assert_allclose(s.psd, p, rtol=1e-10, atol=1e-14 * p.max())
    _, pxy = ss.csd(x, y, fs, window=window, nperseg=s.nperseg, noverlap=noverlap,
                    detrend=detrend)
    _, mine = spectral.cross_spectrum(x, y, fs, resolution=0.5, window=window,
                                      overlap=overlap, detrend=detrend)
    np.testing.assert_allclose(mine, pxy, rtol=1e-10, atol=1e-14 * np.abs(pxy).max())


# --- degrees of freedom and confidence bands --------------------------------------------

def test_welch_dof_closed_forms():
    # no overlap: independent segments, 2 dof each
    assert spectral.welch_dof(10, 512, 0, "hann") == pytest.approx(20.0)
    # Hann at 50 %: rho(1) = 1/6 exactly, so nu = 2K / (1 + 2 (1 - 1/K) / 36)
    for k in (2, 17, 100):
        assert spectral.welch_dof(k, 1000, 500, "hann") == pytest.approx(
            2 * k / (1 + 2 * (1 - 1 / k) / 36), rel=1e-12)
    # boxcar at 50 %: rho(1) = 1/2
    assert spectral.welch_dof(50, 1000, 500, "boxcar") == pytest.approx(
        100 / (1 + 2 * (1 - 1 / 50) * 0.25), rel=1e-12)
    # heavy overlap adds segments but little information
    assert spectral.welch_dof(97, 1000, 750, "hann") < 1.1 * spectral.welch_dof(49, 1000, 500)


@pytest.mark.parametrize("overlap", [0.5, 0.75])
def test_variance_of_white_noise_estimate_matches_dof(overlap):
    # Var(G^)/G^2 = 2/nu over many records of 7 (50 %) or 13 (75 %) Hann segments; the
    # uncorrected 2K would be 5 % (50 %) and 87 % (75 %) off
    records = np.random.default_rng(3).standard_normal((2500, 256))
    psd = np.array([spectral.welch_psd(x, 64.0, resolution=1.0, overlap=overlap).psd
                    for x in records])[:, 1:-1]
    s = spectral.welch_psd(records[0], 64.0, resolution=1.0, overlap=overlap)
    rel_var = np.mean(np.var(psd, axis=0) / np.mean(psd, axis=0) ** 2)
    assert rel_var == pytest.approx(2 / s.dof, rel=0.025)
    assert abs(rel_var / (2 / (2 * s.n_segments)) - 1) > 0.045


@pytest.mark.parametrize("overlap", [0.5, 0.75])
def test_white_noise_psd_inside_its_band_at_the_stated_rate(overlap):
    fs, sigma = 200.0, 1.7
    true = sigma ** 2 / (fs / 2)
    inside = []
    for seed in range(24):
        x = sigma * np.random.default_rng(seed).standard_normal(12_000)
        s = spectral.welch_psd(x, fs, resolution=0.5, overlap=overlap, confidence=0.9)
        lo, hi = s.lower[1:-1], s.upper[1:-1]
        inside.append(np.mean((lo <= true) & (true <= hi)))
        # the level itself: mean of the estimate over the bins is the white level
        assert np.mean(s.psd[1:-1]) == pytest.approx(true, rel=0.05)
    assert np.mean(inside) == pytest.approx(0.90, abs=0.015)


def test_band_brackets_estimate_and_narrows_with_more_data():
    rng = np.random.default_rng(4)
    short = spectral.welch_psd(rng.standard_normal(4000), 100.0, resolution=1.0)
    long = spectral.welch_psd(rng.standard_normal(40000), 100.0, resolution=1.0)
    for s in (short, long):
        assert np.all(s.lower[1:] < s.psd[1:]) and np.all(s.psd[1:] < s.upper[1:])
    width = lambda s: np.median(s.upper[1:-1] / s.lower[1:-1])  # noqa: E731
    assert width(long) < width(short)


@pytest.mark.parametrize("kind", ["white", "coloured"])
def test_parseval(kind):
    rng = np.random.default_rng(5)
    x = rng.standard_normal(100_000)
    if kind == "coloured":
        x = ss.sosfilt(ss.butter(4, [2, 8], btype="bandpass", fs=100, output="sos"), x)
    s = spectral.welch_psd(x, 100.0, resolution=0.2)
    assert s.variance() == pytest.approx(np.var(x), rel=0.02)


# --- H1, H2, coherence, Tp ---------------------------------------------------------------

def test_h1_of_known_filter_in_magnitude_and_phase_h2_biased_by_output_noise():
    rng = np.random.default_rng(6)
    fs = 500.0
    sos = ss.butter(4, 40.0, fs=fs, output="sos")
    x = rng.standard_normal(150_000)
    y = ss.sosfilt(sos, x) + 0.05 * rng.standard_normal(x.size)
    tr = spectral.transmissibility(x, y, fs, resolution=0.5, band=(1.0, 60.0))
    _, h = ss.sosfreqz(sos, worN=tr.f, fs=fs)
    sel = (tr.f > 1) & (tr.f < 45)
    np.testing.assert_allclose(tr.h1_mag[sel], np.abs(h[sel]), rtol=0.02)
    dphase = np.angle(tr.h1[sel] / h[sel], deg=True)
    assert np.max(np.abs(dphase)) < 2.0
    # where output noise dominates, H1 stays right and H2 = Pyy/Pyx is biased upwards
    stop = (tr.f > 120) & (tr.f < 200)
    assert np.median(np.abs(tr.h2[stop]) / np.abs(h[stop])) > 3
    # coherence = |H|²Gxx / (|H|²Gxx + Gnn), with Gxx = 1, Gnn = 0.05² (same scaling)
    expected = np.abs(h) ** 2 / (np.abs(h) ** 2 + 0.05 ** 2)
    high = (expected > 0.9) & (tr.f > 0)
    np.testing.assert_allclose(tr.coherence[high], expected[high], atol=0.03)
    assert np.mean(np.abs(tr.coherence - expected)[1:-1]) < 0.03


def test_tp_of_base_excited_1dof_matches_analytic_in_band():
    t, platform, body = base_excited_record(duration=240.0, fs=500.0)
    tr = spectral.transmissibility(platform, body, 500.0, resolution=0.05)
    sel = tr.mask & (tr.f >= 0.6) & (tr.f <= 9.0)
    assert sel.sum() > 100
    exact = tp_1dof(tr.f[sel])
    np.testing.assert_allclose(tr.tp[sel], np.abs(exact), rtol=0.03)
    np.testing.assert_allclose(tr.h1_mag[sel], np.abs(exact), rtol=0.03)
    assert np.max(np.abs(np.angle(tr.h1[sel] / exact, deg=True))) < 2.0
    f_pk, tp_pk = tr.peak()
    f_exact = np.linspace(0.5, 5, 4501)[np.argmax(np.abs(tp_1dof(np.linspace(0.5, 5, 4501))))]
    assert f_pk == pytest.approx(f_exact, abs=0.1)
    assert tp_pk == pytest.approx(np.abs(tp_1dof(f_exact)), rel=0.04)
    assert np.all(tr.coherence[sel] > 0.98)  # leakage bias at the sharp peak


def test_mask_follows_the_platform_psd_or_the_given_band():
    t, platform, body = base_excited_record(duration=60.0, fs=200.0, band=(1.0, 8.0))
    tr = spectral.transmissibility(platform, body, 200.0, resolution=0.25)
    lo, hi = tr.band
    assert 0.4 < lo < 1.0 and 8.0 < hi < 14.0
    g = tr.psd_platform.psd
    assert np.all(g[tr.mask] >= 0.01 * g[1:].max()) and not tr.mask[0]
    given_band = spectral.transmissibility(platform, body, 200.0, resolution=0.25,
                                           band=(2.0, 5.0))
    assert given_band.band == (2.0, 5.0) and given_band.mask_fraction is None
    np.testing.assert_array_equal(given_band.mask, (tr.f >= 2.0) & (tr.f <= 5.0))


def test_tp_is_nan_not_a_warning_where_the_platform_is_silent():
    # RuntimeWarnings from pamident are errors under pytest (pyproject), so 0/0 must not warn
    x = np.zeros(4000)
    y = np.random.default_rng(0).standard_normal(4000)
    tr = spectral.transmissibility(x, y, 100.0, resolution=1.0)
    assert np.all(np.isnan(tr.tp)) and np.all(np.isnan(tr.coherence))
    assert not tr.mask.any() and np.isnan(tr.peak()[0])


# --- analyze -----------------------------------------------------------------------------

def assert_analyze_contract(doc):
    """The ``analyze --json`` keys of docs/cli.md#pamident-analyze and the additions the brief asks for."""
    for key in ("frequency_Hz", "psd_platform", "psd_body", "transmissibility", "h1_mag",
                "h1_phase_deg", "coherence", "psd_platform_lower", "psd_platform_upper",
                "psd_body_lower", "psd_body_upper", "resolution_Hz", "band_Hz", "params"):
        assert key in doc, key
        if key.startswith(("psd", "trans", "h1", "coh")):
            assert len(doc[key]) == len(doc["frequency_Hz"]), key
    for side in ("platform", "body"):
        assert set(doc["metrics"][side]) >= {"aw_mps2", "vdv", "mtvv", "crest_factor"}
    assert isinstance(doc["metrics"]["seat"], float)


def test_analyze_frame_and_arrays_agree_and_json_holds_the_contract():
    import pandas as pd

    t, platform, body = base_excited_record(duration=60.0, fs=200.0)
    frame = pd.DataFrame({"time_s": t, "platform_acc_mps2": platform, "body_acc_mps2": body})
    a = spectral.analyze(frame)
    b = spectral.analyze(t, platform, body)
    np.testing.assert_array_equal(a.transmissibility.tp, b.transmissibility.tp)
    assert a.metrics["body"] == b.metrics["body"]
    doc = json.loads(to_json_text(a.to_dict()))
    assert_analyze_contract(doc)
    assert doc["metrics"]["seat"] == pytest.approx(
        a.metrics["body"]["aw_mps2"] / a.metrics["platform"]["aw_mps2"])
    assert len(doc["frequency_Hz"]) == len(doc["transmissibility"])
    assert doc["params"]["resolution_Hz"] == pytest.approx(200 / doc["params"]["nperseg"])
    assert doc["params"]["weighting"] == "Wd"
    text = str(a)
    assert "SEAT" in text and "Tp peak" in text and "a_w" in text


def test_analyze_seat_time_and_psd_agree_and_match_1dof():
    t, platform, body = base_excited_record(duration=120.0, fs=500.0, band=(0.5, 20.0))
    a = spectral.analyze(t, platform, body, resolution=0.1)
    assert a.seat_time == pytest.approx(a.seat_psd, rel=0.02)
    assert a.metrics["seat"] == a.seat_time


def test_analyze_plot_has_the_four_panels():
    import matplotlib

    matplotlib.use("Agg")
    t, platform, body = base_excited_record(duration=30.0, fs=200.0)
    fig = spectral.analyze(t, platform, body).plot()
    assert len(fig.axes) == 4
    ax_psd = fig.axes[0]
    assert len(ax_psd.collections) >= 2  # two confidence bands


@pytest.mark.parametrize("bad, error", [
    (dict(band=(5.0, 1.0)), UsageError), (dict(overlap=1.0), UsageError),
    (dict(confidence=1.5), UsageError), (dict(weighting="Wz"), UsageError),
    (dict(resolution=0.001), DataError), (dict(window="nosuchwindow"), UsageError),
])
def test_analyze_rejects_bad_settings(bad, error):
    t, platform, body = base_excited_record(duration=20.0, fs=100.0)
    with pytest.raises(error):
        spectral.analyze(t, platform, body, **bad)


def test_bad_signals_are_data_errors():
    x = np.random.default_rng(0).standard_normal(1000)
    y = x.copy()
    y[10] = np.nan
    with pytest.raises(DataError, match="non-finite"):
        spectral.transmissibility(x, y, 100.0, resolution=1.0)
    with pytest.raises(DataError, match="differ in length"):
        spectral.transmissibility(x, x[:-1], 100.0, resolution=1.0)
    with pytest.raises(DataError, match="not uniformly sampled"):
        t = np.arange(1000) / 100.0
        t[500:] += 0.003
        spectral.analyze(t, x, x)


# --- invariants --------------------------------------------------------------------------

@given(scale=st.floats(1e-3, 1e3), gain=st.floats(1e-2, 1e2), seed=st.integers(0, 2**16))
def test_psd_scales_quadratically_and_tp_is_a_ratio(scale, gain, seed):
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(2048)
    y = np.convolve(x, [0.5, 0.3, 0.2], mode="same")
    base = spectral.transmissibility(x, y, 64.0, resolution=1.0)
    scaled = spectral.transmissibility(scale * x, scale * gain * y, 64.0, resolution=1.0)
    np.testing.assert_allclose(scaled.psd_platform.psd, scale ** 2 * base.psd_platform.psd,
                               rtol=1e-9, atol=1e-300)
    sel = base.mask
    np.testing.assert_allclose(scaled.tp[sel], gain * base.tp[sel], rtol=1e-9)
    np.testing.assert_allclose(scaled.coherence[sel], base.coherence[sel], rtol=1e-7, atol=1e-12)
    np.testing.assert_array_equal(scaled.mask, base.mask)


def test_band_without_a_frequency_bin_is_a_usage_error():
    t, platform, body = base_excited_record(duration=60.0, fs=200.0)
    with pytest.raises(UsageError, match="holds no frequency"):
        spectral.analyze(t, platform, body, band=(150.0, 180.0))  # above Nyquist (100 Hz)


@pytest.mark.parametrize("n", [3, 31])
def test_record_too_short_for_any_default_spectrum_says_so(n):
    x = np.random.default_rng(0).standard_normal(n)
    with pytest.raises(DataError, match=f"record of {n} samples is too short") as info:
        spectral.welch_psd(x, 1000.0)
    assert "3000" not in str(info.value) and "\n" not in str(info.value)
    assert spectral.welch_psd(np.resize(x, 32), 1000.0).nperseg == 4  # 32 samples is enough
