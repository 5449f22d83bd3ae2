"""The result protocol on the signal and pressure-map results (see ``tests/result_protocol.py``).

Spectrum, Transmissibility, Analysis, Excitation and PressureMap: the whole contract on
small examples, exact round trips through the JSON (NaN, complex H1/H2, custom excitation
classes, non-default muscles and grids), what the provenance records, that the files the
commands write are read back by ``results.load``, and that a damaged file is refused.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from result_protocol import _same, assert_result_protocol

from pamident.errors import DataError
from pamident.results import Result, load, sha256_of
from pamident.seat.pressure_map import PressureMap, pressure_map
from pamident.signals import spectral
from pamident.signals.excitation import Excitation, ExcitationClass, synthesize


def _record(n=2048, fs=64.0, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(n)
    return x, np.convolve(x, [0.5, 0.3, 0.2], mode="same"), fs


@pytest.fixture(scope="module")
def analysis():
    x, y, fs = _record()
    return spectral.analyze(None, x, y, fs=fs, resolution=1.0)


def test_spectrum(tmp_path):
    x, _, fs = _record()
    spec = spectral.welch_psd(x, fs, resolution=2.0, window=("tukey", 0.25), overlap=0.25)
    assert_result_protocol(spec, tmp_path=tmp_path)
    s = spec.summary()
    assert s["resolution_Hz"] == 2.0 and s["rms"] == pytest.approx(np.std(x), rel=0.1)
    assert spec.provenance.parameters["overlap"] == 0.25
    assert spec.provenance.parameters["window"] == ("tukey", 0.25)
    again = spectral.Spectrum.from_dict(spec.to_dict())
    np.testing.assert_array_equal(again.upper, spec.upper)
    assert again.window == str(("tukey", 0.25))


def test_transmissibility(tmp_path, analysis):
    tr = analysis.transmissibility
    assert_result_protocol(tr, tmp_path=tmp_path)
    again = spectral.Transmissibility.from_dict(tr.to_dict())
    np.testing.assert_array_equal(again.h1, tr.h1)           # complex, exactly
    np.testing.assert_array_equal(again.h2, tr.h2)
    np.testing.assert_array_equal(again.mask, tr.mask)
    assert again.summary() == tr.summary()
    # without the cross spectrum (a Transmissibility built by hand) H1 and H2 are stored
    bare = dataclasses.replace(tr, csd=None)
    assert "h1_real" in bare.to_dict() and "csd_real" not in bare.to_dict()
    assert_result_protocol(bare, plot=False)
    np.testing.assert_array_equal(spectral.Transmissibility.from_dict(bare.to_dict()).h2, tr.h2)


def test_transmissibility_without_input_power_round_trips_its_nans(tmp_path):
    # a still platform: G_platform = 0 everywhere, so Tp, H1, coherence and the band are NaN
    _, y, fs = _record()
    tr = spectral.transmissibility(np.zeros_like(y), y, fs, resolution=1.0)
    assert np.all(np.isnan(tr.tp)) and not tr.mask.any() and np.isnan(tr.band[0])
    assert_result_protocol(tr, tmp_path=tmp_path)
    again = spectral.Transmissibility.from_dict(json.loads(tr.to_json()))
    assert np.all(np.isnan(again.h1)) and np.isnan(again.band[1])
    assert np.isnan(again.summary()["tp_peak"])


def test_analysis(tmp_path, analysis):
    assert_result_protocol(analysis, tmp_path=tmp_path)
    s = analysis.summary()
    assert s["seat"] == analysis.metrics["seat"]
    assert s["body_aw_mps2"] == analysis.metrics["body"]["aw_mps2"]
    assert s["resolution_Hz"] == pytest.approx(1.0)
    again = spectral.Analysis.from_dict(analysis.to_dict())
    assert again.report() == analysis.report() and again.platform_acc is None
    p = analysis.provenance.parameters
    assert p["weighting"] == "Wd" and p["resolution_requested_Hz"] == 1.0


def test_analysis_json_keeps_the_analyze_contract_and_adds_the_tag(analysis):
    from test_spectral import assert_analyze_contract

    d = analysis.to_dict()
    assert_analyze_contract(json.loads(json.dumps(d)))
    assert d["kind"] == "analysis" and d["version"] == 1 and "provenance" in d


def test_excitation(tmp_path):
    rec = synthesize("EM6", 10.0, 100.0, seed=5, scale=0.5, method="gaussian")
    assert_result_protocol(rec, tmp_path=tmp_path)
    again = Excitation.from_dict(rec.to_dict())
    np.testing.assert_array_equal(again.acceleration, rec.acceleration)
    assert rec.provenance.seed == 5 and rec.provenance.parameters["method"] == "gaussian"
    s = rec.summary()
    assert (s["band_lo_Hz"], s["band_hi_Hz"]) == (0.5, 20.0) and s["seed"] == 5


def test_excitation_of_a_custom_class_round_trips(tmp_path):
    mine = ExcitationClass("XX1", "my test rig", 2, 1.0, 2, 6.0, 0.5, 1.0, False)
    rec = synthesize(mine, 8.0, 100.0, band=(1.0, 8.0), seed=2)
    assert_result_protocol(rec, tmp_path=tmp_path, plot=False)
    assert Excitation.from_dict(rec.to_dict()).excitation_class == mine


def test_excitation_whose_recipe_does_not_give_its_numbers_is_refused():
    d = synthesize("EM3", 10.0, 100.0, seed=1).to_dict()
    d["rms_mps2"] *= 1.01
    with pytest.raises(DataError, match="rms"):
        Excitation.from_dict(d)
    d["params"]["method"] = "nonsense"
    with pytest.raises(DataError, match="method"):
        Excitation.from_dict(d)


def test_pressure_map(tmp_path):
    from pamident.muscle.models import Muscle

    pmap = pressure_map(Muscle(params={"nu_m": 0.05}), force=[0.0, 50.0, 200.0, 400.0, 700.0],
                        z=np.linspace(-0.02, 0.02, 5))            # non-uniform force grid
    assert_result_protocol(pmap, tmp_path=tmp_path)
    again = PressureMap.from_dict(pmap.to_dict())
    np.testing.assert_array_equal(again.p1, pmap.p1)
    np.testing.assert_array_equal(again.saturated2, pmap.saturated2)
    assert again.muscle.params == pmap.muscle.params
    s = pmap.summary()
    assert s["n_force"] == 5 and s["set_level_delivered_gauge_bar"] == pytest.approx(1.01325)
    assert s["saturated_fraction_1"] == float(pmap.saturated1.mean())


def test_missing_key_is_a_data_error(analysis):
    for cls, result in ((spectral.Analysis, analysis),
                        (spectral.Spectrum, analysis.transmissibility.psd_body)):
        d = result.to_dict()
        del d["frequency_Hz"]
        with pytest.raises(DataError, match="frequency_Hz"):
            cls.from_dict(d)
    d = pressure_map(force=[0.0, 100.0], z=[-0.01, 0.01]).to_dict()
    del d["muscle_si"]
    with pytest.raises(DataError, match="muscle_si"):
        Result.from_dict(d)


def test_command_outputs_are_read_back_by_load(run_cli, tmp_path):
    import pandas as pd

    from pamident.io.timeseries import read_timeseries, write_timeseries

    x, y, fs = _record(n=4000, fs=100.0)
    csv = tmp_path / "run.csv"
    write_timeseries(csv, pd.DataFrame({"time_s": np.arange(x.size) / fs,
                                        "platform_acc_mps2": x, "body_acc_mps2": y}))
    js = tmp_path / "a.json"
    assert run_cli("analyze", csv, "--resolution", "1", "--json", js)[0] == 0
    back = load(js)
    assert isinstance(back, spectral.Analysis)
    direct = spectral.analyze(read_timeseries(csv)[1], resolution=1.0)
    assert _same(back.summary(), direct.summary())
    (record,) = back.provenance.inputs
    assert record.path == str(csv) and record.sha256 == sha256_of(csv)

    js = tmp_path / "e.json"
    assert run_cli("excite", "EM5", "--duration", "10", "--fs", "100", "--seed", "4",
                   "-o", tmp_path / "e.csv", "--json", js)[0] == 0
    exc = load(js)
    assert isinstance(exc, Excitation) and exc.seed == 4
    assert _same(exc.summary(), synthesize("EM5", 10.0, 100.0, seed=4).summary())

    js = tmp_path / "m.json"
    assert run_cli("map", "-o", tmp_path / "m.csv", "--n-force", "5", "--n-z", "3",
                   "--json", js)[0] == 0
    assert isinstance(load(js), PressureMap) and load(js).summary()["n_z"] == 3


def test_prefetched_digest_is_the_file_digest_and_a_changed_file_is_hashed_again(tmp_path):
    """prefetch_sha256 hashes beside the reading; sha256_of takes that digest only for the
    unchanged file, and pipes (read once) and missing files are left alone."""
    import hashlib
    import os

    from pamident.results import _PREFETCHED, prefetch_sha256

    f = tmp_path / "rec.csv"
    f.write_bytes(b"time_s,x\n" + b"0.0,1.0\n" * 50_000)
    prefetch_sha256([f, None, tmp_path / "missing.csv"])
    assert sha256_of(f) == hashlib.sha256(f.read_bytes()).hexdigest()
    prefetch_sha256([f])
    f.write_bytes(b"time_s,x\n0.0,2.0\n")                  # changed after the prefetch
    os.utime(f, ns=(1, 1))
    assert sha256_of(f) == hashlib.sha256(f.read_bytes()).hexdigest()
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    prefetch_sha256([fifo])                                 # would block or eat the stream
    assert not any(key[0] == os.path.realpath(fifo) for key in _PREFETCHED)
