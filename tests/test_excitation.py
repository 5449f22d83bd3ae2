"""ISO 7096 excitation classes and their synthesis (pamident.signals.excitation, docs/model/excitation.md)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal

from pamident.errors import DataError, UsageError
from pamident.io.outputs import to_json_text
from pamident.io.timeseries import read_timeseries
from pamident.signals import excitation as ex

# Rms [m/s²] that each row's G0 gives through its measuring band (full band), as the code
# computes it. All rows agree with their tabulated target within 0.4 % except EM7, whose
# G0 gives 2.255 m/s² against a target of 2.36 (see ExcitationClass).
COMPUTED_RMS = {"EM1": 1.7114, "EM2": 2.0462, "EM3": 1.7236, "EM4": 0.9610, "EM5": 1.9342,
                "EM6": 1.6436, "EM7": 2.2548, "EM8": 1.0487, "EM9": 1.6299}

# Welch settings of the tolerance tests: 0.2 Hz, Hann, 75 % overlap (see Excitation.psd_check
# for why 50 % overlap or finer resolution scatter beyond ±0.1·Gmax even for exact spectra).
RES, OVERLAP = 0.2, 0.75


def _welch(x, fs, res=RES):
    nper = int(round(fs / res))
    return signal.welch(x, fs=fs, window="hann", nperseg=nper, noverlap=int(OVERLAP * nper))


@pytest.fixture(scope="module")
def records():
    """One 180 s / 1 kHz random-phase record per class (the default use)."""
    return {name: ex.synthesize(name, 180.0, 1000.0, seed=7) for name in ex.CLASSES}


# ---------------------------------------------------------------- the table as data

@pytest.mark.parametrize("name", list(ex.CLASSES))
def test_each_row_states_its_computed_rms(name):
    cls = ex.CLASSES[name]
    rms = cls.computed_rms()
    assert rms == pytest.approx(COMPUTED_RMS[name], abs=2e-4)
    if name == "EM7":
        assert rms == pytest.approx(2.26, abs=0.01) and cls.rms_target == 2.36
    else:
        assert rms == pytest.approx(cls.rms_target, rel=4e-3)


def test_computed_rms_matches_a_dense_sum():
    cls = ex.CLASSES["EM6"]
    f = np.arange(1, 400_001) * 5e-4
    dense = math.sqrt(np.sum(cls.psd(f) * cls.measuring_gain2(f)) * 5e-4)
    assert cls.computed_rms() == pytest.approx(dense, rel=1e-6)
    m = (f >= 0.5) & (f <= 20.0)
    assert cls.computed_rms((0.5, 20.0)) == pytest.approx(
        math.sqrt(np.sum((cls.psd(f) * cls.measuring_gain2(f))[m]) * 5e-4), rel=1e-4)


def _scipy_butter2(f, order, fc, kind):
    b, a = signal.butter(order, 2 * np.pi * fc, btype=kind, analog=True)
    _, h = signal.freqs(b, a, worN=2 * np.pi * f)
    return np.abs(h) ** 2


@pytest.mark.parametrize("name", list(ex.CLASSES))
def test_psd_is_g0_times_butterworth_magnitudes(name):
    # scipy's exact Butterworth poles against the sections with the Q values of docs/model/excitation.md#iso-7096-classes, which are
    # rounded to 3 digits (0.541 for 0.5412, 2.563 for 2.5629): up to 0.5 % near the cut-offs
    cls = ex.CLASSES[name]
    f = np.geomspace(0.1, 100.0, 400)
    ref = (cls.g0 * _scipy_butter2(f, cls.hp_order, cls.hp_fc, "high")
           * _scipy_butter2(f, cls.lp_order, cls.lp_fc, "low"))
    np.testing.assert_allclose(cls.psd(f), ref, rtol=6e-3, atol=1e-12 * cls.g0)


@pytest.mark.parametrize("order", [1, 2, 3, 4, 5, 6, 8])
@pytest.mark.parametrize("kind", ["low", "high"])
def test_butterworth_sections_for_any_order(order, kind):
    f = np.geomspace(0.05, 50.0, 300)
    np.testing.assert_allclose(ex.butterworth_gain2(f, order, 2.0, kind),
                               _scipy_butter2(f, order, 2.0, kind), rtol=6e-3, atol=1e-14)
    # −3 dB at the cut-off whatever the order
    assert ex.butterworth_gain2(2.0, order, 2.0, kind) == pytest.approx(0.5, rel=2e-3)


def test_tabulated_q_values_are_the_butterworth_ones():
    for order, qs in ex._BUTTERWORTH_Q.items():
        exact = sorted(1 / (2 * math.sin((2 * k - 1) * math.pi / (2 * order)))
                       for k in range(1, order // 2 + 1))
        np.testing.assert_allclose(sorted(qs), exact, atol=1e-3)
    assert ex.butterworth_q(3) == pytest.approx((1.0,))
    with pytest.raises(UsageError):
        ex.butterworth_q(0)


def test_measuring_band_follows_the_low_pass_order():
    for name, cls in ex.CLASSES.items():
        want = (0.89, 11.22) if name in ("EM1", "EM2", "EM3", "EM4", "EM7") else (0.89, 17.78)
        assert cls.measuring_band() == want


def test_default_bands():
    for name, band in ex.PAPER_BANDS.items():
        assert ex.CLASSES[name].default_band() == band
    assert ex.PAPER_BANDS == {"EM3": (0.5, 5.0), "EM5": (0.5, 12.5), "EM6": (0.5, 20.0)}
    for name, cls in ex.CLASSES.items():
        if name in ex.PAPER_BANDS:
            continue
        lo, hi = cls.default_band()
        g_max = cls.peak()[1]
        assert lo == 0.5 and hi % 0.5 == 0
        assert cls.psd(hi) <= 0.01 * g_max < cls.psd(hi - 0.5)
        # the band keeps almost all of the rms
        assert cls.computed_rms((lo, hi)) > 0.99 * cls.computed_rms()


def test_peak_is_the_maximum():
    for cls in ex.CLASSES.values():
        f_peak, g_max = cls.peak()
        f = np.linspace(0.01, 60, 200_001)
        assert g_max >= cls.psd(f).max() * (1 - 1e-9)
        assert f_peak == pytest.approx(f[np.argmax(cls.psd(f))], abs=1e-3)


def test_get_class_is_case_insensitive_and_strict():
    assert ex.get_class("em5") is ex.CLASSES["EM5"]
    assert ex.get_class(ex.CLASSES["EM6"]) is ex.CLASSES["EM6"]
    with pytest.raises(UsageError, match="EM1, EM2"):
        ex.get_class("EM10")
    assert [c.name for c in ex.CLASSES.values() if c.confirmed] == ["EM3", "EM5", "EM6"]


def test_target_psd_is_band_limited_and_level_scaled():
    f = np.linspace(0, 30, 3001)
    g = ex.target_psd("EM5", f)
    assert np.all(g[(f < 0.5) | (f > 12.5)] == 0)
    cls = ex.CLASSES["EM5"]
    ratio = g[(f > 1) & (f < 12)] / cls.psd(f[(f > 1) & (f < 12)])
    np.testing.assert_allclose(ratio, (1.94 / cls.computed_rms((0.5, 12.5))) ** 2)
    assert ratio[0] == pytest.approx(1.094, abs=1e-3)
    np.testing.assert_allclose(ex.target_psd("EM5", f, level="psd")[(f > 1) & (f < 12)],
                               cls.psd(f[(f > 1) & (f < 12)]))
    # the rms of the target through the measuring band is the tabulated one
    df = f[1] - f[0]
    assert math.sqrt(np.sum(g * cls.measuring_gain2(f)) * df) == pytest.approx(1.94, rel=2e-3)


# ---------------------------------------------------------------- synthesis

@pytest.mark.parametrize("name", list(ex.CLASSES))
def test_psd_lies_inside_the_tolerance_band(records, name):
    rec = records[name]
    f, p = _welch(rec.acceleration, rec.fs)
    lo, hi = rec.band
    sel = (f >= lo) & (f <= hi)
    target = ex.target_psd(name, f[sel])
    g_max = ex.target_psd(name, np.linspace(lo, hi, 20001)).max()
    assert np.max(np.abs(p[sel] - target)) <= 0.1 * g_max
    check = rec.psd_check()
    assert check["inside"] and check["max_deviation"] <= 0.1
    assert check["resolution_Hz"] == pytest.approx(RES)


def test_the_paper_signals_meet_the_tabulated_psd_too(records):
    # EM3 and EM6 lose little to the band limits, so even G0 as tabulated is within tolerance
    for name in ("EM3", "EM6"):
        rec = records[name]
        f, p = _welch(rec.acceleration, rec.fs)
        sel = (f >= rec.band[0]) & (f <= rec.band[1])
        g = ex.CLASSES[name].psd(f[sel])
        assert np.max(np.abs(p[sel] - g)) <= 0.1 * ex.CLASSES[name].peak()[1]


def _time_domain_band_rms(acc, fs, band):
    """Independent check: digital 8-pole HP and LP (bilinear, as HVLab), periodic steady state."""
    lo, hi = band
    sos = np.vstack([signal.butter(8, lo, "highpass", fs=fs, output="sos"),
                     signal.butter(8, hi, "lowpass", fs=fs, output="sos")])
    y = signal.sosfilt(sos, np.tile(acc, 2))[acc.size:]  # the record is one period
    return float(np.sqrt(np.mean(y ** 2)))


@pytest.mark.parametrize("name", list(ex.CLASSES))
def test_rms_hits_the_target(records, name):
    rec = records[name]
    assert rec.target_rms == ex.CLASSES[name].rms_target
    assert rec.rms == pytest.approx(rec.target_rms, rel=1e-9)
    band = ex.CLASSES[name].measuring_band()
    assert _time_domain_band_rms(rec.acceleration, rec.fs, band) == pytest.approx(
        rec.target_rms, rel=2e-3)


def test_level_psd_keeps_g0_as_tabulated():
    rec = ex.synthesize("EM5", 120.0, 500.0, level="psd", seed=3)
    assert rec.params["psd_gain"] == 1.0
    assert rec.target_rms == pytest.approx(ex.CLASSES["EM5"].computed_rms((0.5, 12.5)), rel=1e-4)
    assert rec.rms == pytest.approx(rec.target_rms, rel=1e-9)
    ref = ex.synthesize("EM5", 120.0, 500.0, seed=3)
    # same phases, amplitude ratio = sqrt of the level gain
    np.testing.assert_allclose(ref.acceleration,
                               rec.acceleration * math.sqrt(ref.params["psd_gain"]), atol=1e-12)


def test_scale_multiplies_the_amplitude():
    a = ex.synthesize("EM6", 60.0, 500.0, seed=5)
    b = ex.synthesize("EM6", 60.0, 500.0, seed=5, scale=0.5)
    np.testing.assert_allclose(b.acceleration, 0.5 * a.acceleration, atol=1e-12)
    np.testing.assert_allclose(b.displacement, 0.5 * a.displacement, atol=1e-15)
    assert b.target_rms == pytest.approx(0.5 * 1.65) and b.rms == pytest.approx(0.5 * 1.65)


@pytest.mark.parametrize("method", ex.METHODS)
def test_reproducible_from_the_seed(method):
    a = ex.synthesize("EM3", 30.0, 200.0, seed=11, method=method)
    b = ex.synthesize("EM3", 30.0, 200.0, seed=11, method=method)
    c = ex.synthesize("EM3", 30.0, 200.0, seed=12, method=method)
    for attr in ("acceleration", "velocity", "displacement", "time"):
        assert np.array_equal(getattr(a, attr), getattr(b, attr))
    r = np.corrcoef(a.acceleration, c.acceleration)[0, 1]
    assert abs(r) < 0.2
    assert a.params == b.params and a.params["seed"] == 11 and c.seed == 12


def test_phases_do_not_depend_on_the_band():
    a = ex.synthesize("EM5", 40.0, 200.0, seed=2, band=(0.5, 12.5))
    b = ex.synthesize("EM5", 40.0, 200.0, seed=2, band=(0.5, 6.0))
    fa, fb = np.fft.rfft(a.acceleration), np.fft.rfft(b.acceleration)
    f = np.fft.rfftfreq(a.acceleration.size, 1 / 200.0)
    common = (f >= 0.5) & (f <= 6.0)
    np.testing.assert_allclose(np.angle(fa[common] * np.conj(fb[common])), 0.0, atol=1e-8)


@pytest.mark.parametrize("name", ["EM3", "EM5", "EM6", "EM7"])
def test_no_content_outside_the_band(records, name):
    rec = records[name]
    spec = np.abs(np.fft.rfft(rec.acceleration)) ** 2
    f = np.fft.rfftfreq(rec.acceleration.size, 1 / rec.fs)
    lo, hi = rec.band
    outside = (f < lo) | (f > hi)
    assert spec[outside].sum() <= 1e-20 * spec.sum()
    for x in (rec.velocity, rec.displacement):
        s = np.abs(np.fft.rfft(x)) ** 2
        assert s[outside].sum() <= 1e-20 * s.sum()
    # per bin, random phase means the exact target amplitude
    inband = ~outside
    n = rec.acceleration.size
    per_bin = 2 * spec[inband] / (n * n) / (rec.fs / n)
    np.testing.assert_allclose(per_bin, rec.target(f[inband]), rtol=1e-9)


def _periodic_derivative(x, fs):
    return (np.roll(x, -1) - np.roll(x, 1)) * fs / 2


@pytest.mark.parametrize("name", ["EM3", "EM5", "EM6"])
def test_velocity_and_displacement_are_consistent(records, name):
    rec = records[name]
    acc_rms = np.sqrt(np.mean(rec.acceleration ** 2))
    # central differences lose (2πf/fs)²/6 ≈ 3e-3 at 20 Hz and 1 kHz
    acc_from_vel = _periodic_derivative(rec.velocity, rec.fs)
    acc_from_disp = (np.roll(rec.displacement, -1) - 2 * rec.displacement
                     + np.roll(rec.displacement, 1)) * rec.fs ** 2
    vel_from_disp = _periodic_derivative(rec.displacement, rec.fs)
    assert np.sqrt(np.mean((acc_from_vel - rec.acceleration) ** 2)) < 5e-3 * acc_rms
    assert np.sqrt(np.mean((acc_from_disp - rec.acceleration) ** 2)) < 5e-3 * acc_rms
    vel_rms = np.sqrt(np.mean(rec.velocity ** 2))
    assert np.sqrt(np.mean((vel_from_disp - rec.velocity) ** 2)) < 5e-3 * vel_rms
    # the public integrator gives the same signals from the acceleration alone
    vel, disp = ex.integrate_acceleration(rec.acceleration, rec.fs, rec.band[0])
    np.testing.assert_allclose(vel, rec.velocity, atol=1e-12)
    np.testing.assert_allclose(disp, rec.displacement, atol=1e-12)


def test_stroke_is_bounded_and_does_not_drift(records):
    # strokes of the paper's three signals (docs/model/excitation.md#platform-stroke: EM3 11.7 mm rms, EM5 8.3 mm with G0
    # as tabulated, EM6 1.3 mm); rms scaling lifts EM5 by sqrt(1.094)
    expect_rms_mm = {"EM3": 11.7, "EM5": 8.3 * math.sqrt(1.094), "EM6": 1.3}
    for name, want in expect_rms_mm.items():
        rec = records[name]
        d = rec.displacement
        assert abs(d.mean()) < 1e-12
        assert 1e3 * np.sqrt(np.mean(d ** 2)) == pytest.approx(want, rel=0.08)
        assert rec.peak_displacement == pytest.approx(np.max(np.abs(d)))
        assert rec.peak_displacement < 6 * np.sqrt(np.mean(d ** 2))
        thirds = np.array_split(d, 3)
        rms_thirds = [np.sqrt(np.mean(t ** 2)) for t in thirds]
        assert max(rms_thirds) < 1.3 * min(rms_thirds)


def test_gaussian_matches_the_target_on_average():
    name, seeds, fs, dur = "EM5", range(24), 100.0, 120.0
    recs = [ex.synthesize(name, dur, fs, seed=s, method="gaussian") for s in seeds]
    f, _ = _welch(recs[0].acceleration, fs)
    mean_psd = np.mean([_welch(r.acceleration, fs)[1] for r in recs], axis=0)
    lo, hi = recs[0].band
    sel = (f >= lo) & (f <= hi)
    g_max = recs[0].target(np.linspace(lo, hi, 4001)).max()
    assert np.max(np.abs(mean_psd[sel] - recs[0].target(f[sel]))) <= 0.1 * g_max
    ms = np.array([r.rms ** 2 for r in recs])
    assert ms.mean() == pytest.approx(1.94 ** 2, rel=0.02)
    # and it really is random in amplitude: per-bin power is exponential (CV ≈ 1), and the
    # realised rms scatters from record to record, unlike random phase
    n = recs[0].acceleration.size
    spec = np.abs(np.fft.rfft(recs[0].acceleration)) ** 2
    fk = np.fft.rfftfreq(n, 1 / fs)
    inb = (fk >= 1.0) & (fk <= 12.0)
    ratio = spec[inb] / recs[0].target(fk[inb])
    assert 0.8 < ratio.std() / ratio.mean() < 1.2
    assert ms.std() > 1e-3 * ms.mean()


def test_gaussian_mean_rms_through_bins():
    # E|X_k|² is exactly the random-phase |X_k|²: compare bin by bin over many seeds
    n_seeds = 200
    rp = ex.synthesize("EM6", 10.0, 100.0, seed=0)
    spec_rp = np.abs(np.fft.rfft(rp.acceleration)) ** 2
    acc = np.mean([np.abs(np.fft.rfft(ex.synthesize("EM6", 10.0, 100.0, seed=s,
                                                    method="gaussian").acceleration)) ** 2
                   for s in range(n_seeds)], axis=0)
    f = np.fft.rfftfreq(rp.acceleration.size, 1 / 100.0)
    inb = (f >= rp.band[0]) & (f <= rp.band[1])
    ratio = acc[inb] / spec_rp[inb]
    assert ratio.mean() == pytest.approx(1.0, abs=3 / math.sqrt(n_seeds * inb.sum()) + 0.01)


# ---------------------------------------------------------------- integration, band rms

def test_integrate_acceleration_analytic():
    fs, n = 200.0, 4000
    t = np.arange(n) / fs
    f0, f_slow = 2.5, 0.1  # both on FFT bins (df = 0.05 Hz)
    w = 2 * np.pi * f0
    acc = 3.0 * np.cos(w * t) + 1.0 * np.cos(2 * np.pi * f_slow * t) + 0.7
    vel, disp = ex.integrate_acceleration(acc, fs, f_lo=0.5)
    np.testing.assert_allclose(vel, 3.0 / w * np.sin(w * t), atol=1e-12)
    np.testing.assert_allclose(disp, -3.0 / w ** 2 * np.cos(w * t), atol=1e-12)


def test_integrate_acceleration_rejects_bad_input():
    with pytest.raises(DataError):
        ex.integrate_acceleration([1.0, np.nan, 2.0], 100.0, 0.5)
    with pytest.raises(DataError):
        ex.integrate_acceleration(np.ones((3, 3)), 100.0, 0.5)
    with pytest.raises(UsageError):
        ex.integrate_acceleration(np.ones(10), 100.0, 0.0)
    with pytest.raises(UsageError):
        ex.integrate_acceleration(np.ones(10), -1.0, 0.5)


@pytest.mark.parametrize("f0", [0.3, 0.89, 5.0, 11.22, 30.0])
def test_measuring_band_rms_of_a_tone(f0):
    fs, n = 500.0, 50_000  # df = 0.01 Hz: the tones sit on bins
    t = np.arange(n) / fs
    a = 2.0
    band = (0.89, 11.22)
    gain2 = (ex.butterworth_gain2(f0, 8, band[0], "high")
             * ex.butterworth_gain2(f0, 8, band[1], "low"))
    got = ex.measuring_band_rms(a * np.sin(2 * np.pi * f0 * t), fs, band)
    assert got == pytest.approx(a / math.sqrt(2) * math.sqrt(gain2), rel=1e-9)


# ---------------------------------------------------------------- input checking

@pytest.mark.parametrize("kwargs, match", [
    (dict(name="EM10"), "unknown excitation class"),
    (dict(band=(5.0, 1.0)), "below its upper edge"),
    (dict(band=(1.0, 1.0)), "below its upper edge"),
    (dict(band=(0.0, 5.0)), "must be > 0"),
    (dict(band=(-1.0, 5.0)), "must be > 0"),
    (dict(band=(0.5, float("nan"))), "finite"),
    (dict(band=(0.5, 600.0)), "fs/2"),
    (dict(band=(0.5, 500.0)), "fs/2"),
    (dict(band="wide"), "two numbers"),
    (dict(fs=30.0), "fs/2"),  # EM5's 12.5 Hz band needs fs > 25 Hz; EM6 here needs 40
    (dict(duration=0.0), "duration"),
    (dict(duration=-3.0), "duration"),
    (dict(duration=float("inf")), "duration"),
    (dict(duration=0.04), "no frequency bin"),  # resolution 25 Hz
    (dict(fs=0.0), "sampling rate"),
    (dict(scale=0.0), "scale"),
    (dict(scale=float("nan")), "scale"),
    (dict(method="pink"), "method"),
    (dict(level="peak"), "level"),
    (dict(seed=-1), "seed"),
    (dict(seed=1.5), "seed"),
    (dict(scale=1e300), "overflow"),  # was an OverflowError traceback from scale ** 2
    (dict(band=(100.0, 200.0)), "measuring band"),  # rms scaling would multiply G by 1e16
    (dict(name="EM3", band=(12.0, 20.0)), "measuring band"),  # above 0.89–11.22 Hz
    (dict(fs=1e9), "samples"),  # 1e10 samples: refused instead of exhausting memory
])
def test_bad_requests_raise_one_clear_usage_error(kwargs, match):
    args = dict(name="EM6", duration=10.0, fs=1000.0)
    args.update(kwargs)
    with pytest.raises(UsageError, match=match) as info:
        ex.synthesize(args.pop("name"), args.pop("duration"), args.pop("fs"), **args)
    assert "\n" not in str(info.value)


def test_custom_class_with_odd_orders():
    cls = ex.ExcitationClass("X3", "test rig", 3, 1.0, 5, 4.0, 1.0, 1.0, False)
    rec = ex.synthesize(cls, 60.0, 200.0, band=(0.5, 10.0), seed=1)
    assert rec.rms == pytest.approx(1.0, rel=1e-9) and rec.name == "X3"
    f = np.geomspace(0.2, 20, 50)
    np.testing.assert_allclose(cls.psd(f), _scipy_butter2(f, 3, 1.0, "high")
                               * _scipy_butter2(f, 5, 4.0, "low"), rtol=1e-9)
    with pytest.raises(UsageError):
        ex.butterworth_gain2(f, 2, 1.0, "band")


@settings(max_examples=25)
@given(duration=st.floats(2.0, 40.0), fs=st.sampled_from([64.0, 100.0, 250.0, 1000.0]),
       lo=st.floats(0.3, 3.0), width=st.floats(1.0, 25.0), scale=st.floats(0.1, 5.0),
       seed=st.integers(0, 2**32 - 1), name=st.sampled_from(list(ex.CLASSES)))
def test_invariants_over_random_requests(duration, fs, lo, width, scale, seed, name):
    hi = min(lo + width, 0.45 * fs)
    rec = ex.synthesize(name, duration, fs, band=(lo, hi), scale=scale, seed=seed)
    n = int(round(duration * fs))
    assert rec.acceleration.shape == rec.velocity.shape == rec.displacement.shape == (n,)
    assert rec.rms == pytest.approx(rec.target_rms, rel=1e-8)
    assert rec.target_rms == pytest.approx(scale * ex.CLASSES[name].rms_target, rel=1e-12)
    spec = np.abs(np.fft.rfft(rec.displacement)) ** 2
    f = np.fft.rfftfreq(n, 1 / fs)
    assert spec[(f < lo) | (f > hi)].sum() <= 1e-20 * max(spec.sum(), 1e-300)
    assert np.all(np.isfinite(rec.displacement))


# ---------------------------------------------------------------- result object

def test_frame_and_csv_round_trip(tmp_path, records):
    rec = ex.synthesize("EM6", 20.0, 250.0, seed=4)
    frame = rec.to_frame()
    assert list(frame.columns) == ["time_s", "platform_acc_mps2", "platform_vel_mps",
                                   "platform_disp_mm"]
    path = rec.to_csv(tmp_path / "em6.csv")
    meta, back = read_timeseries(path, require=["platform_acc_mps2", "platform_disp_mm"])
    assert back.attrs["fs"] == pytest.approx(250.0)
    np.testing.assert_allclose(back["platform_acc_mps2"], rec.acceleration, rtol=1e-7,
                               atol=1e-8 * np.abs(rec.acceleration).max())
    np.testing.assert_allclose(back["platform_disp_mm"], 1e3 * rec.displacement, rtol=1e-7,
                               atol=1e-8 * 1e3 * rec.peak_displacement)
    assert meta["class"].startswith("EM6") and meta["seed"] == "4"
    assert meta["band_Hz"] == "0.5 20" and float(meta["rms_mps2"]) == pytest.approx(1.65)


def test_summary_string_and_json(records):
    rec = records["EM5"]
    s = rec.summary()
    assert s["rms_mps2"] == pytest.approx(1.94) and s["target_rms_mps2"] == 1.94
    assert s["peak_displacement_mm"] == pytest.approx(1e3 * rec.peak_displacement)
    # summary() is flat (the result protocol): the band as two scalars; to_dict keeps the list
    assert (s["band_lo_Hz"], s["band_hi_Hz"]) == (0.5, 12.5) and s["psd_inside_tolerance"] is True
    d = rec.to_dict()
    assert d["band_Hz"] == [0.5, 12.5] and d["kind"] == "excitation"
    assert d["params"]["class"]["name"] == "EM5" and d["params"]["seed"] == 7
    assert '"psd_gain"' in to_json_text(d)
    text = str(rec)
    assert "EM5" in text and "1.9400" in text and "peak" in text and "0.5–12.5 Hz" in text
    assert rec.excitation_class == ex.CLASSES["EM5"]


def test_plot_returns_a_figure():
    import matplotlib.pyplot as plt

    rec = ex.synthesize("EM5", 30.0, 200.0, seed=1)
    fig = rec.plot(resolution=0.2)
    try:
        assert len(fig.axes) == 3  # acceleration, displacement, PSD
        legend = next(ax.get_legend() for ax in fig.axes if ax.get_legend() is not None)
        labels = [t.get_text() for t in legend.get_texts()]
        assert any("target" in t for t in labels) and any("Welch" in t for t in labels)
    finally:
        plt.close(fig.figure)


def test_band_far_from_the_measuring_band_keeps_g0_with_level_psd():
    # level="psd" needs no rms scaling, so a band outside the measuring band is fine there
    rec = ex.synthesize("EM6", 20.0, 1000.0, band=(100.0, 200.0), level="psd", seed=1)
    assert rec.params["psd_gain"] == 1.0 and np.all(np.isfinite(rec.acceleration))
    # a band that keeps a fair share of the measured mean square is still scaled to the target
    part = ex.synthesize("EM6", 20.0, 1000.0, band=(10.0, 20.0), seed=1)
    assert part.rms == pytest.approx(ex.CLASSES["EM6"].rms_target, rel=1e-9)
