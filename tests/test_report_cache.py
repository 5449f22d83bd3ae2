"""The report cache runs no code when it reads: JSON and .npz, verified, never pickle."""

import json
import os
import pickle

import numpy as np
import pytest

from pamident.report import cache


def _arrays_and_more(n, seed=0):
    rng = np.random.default_rng(seed)
    return {"x": rng.standard_normal(n), "ints": np.arange(n), "label": "run", "n": n,
            "pair": (1.5, "two"), "nested": [{"k": np.float64(2.5)}]}


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path))
    return tmp_path


def test_arrays_and_plain_values_round_trip(folder):
    first = cache.cached(_arrays_and_more, 50)
    again = cache.cached(_arrays_and_more, 50)
    np.testing.assert_array_equal(again["x"], first["x"])
    assert again["ints"].dtype == first["ints"].dtype
    assert again["pair"] == (1.5, "two") and again["nested"][0]["k"] == 2.5
    assert sorted(p.suffix for p in folder.iterdir() if p.suffix != ".lock") == [".json", ".npz"]


def test_a_result_round_trips_through_its_json(folder):
    from pamident.seat.pressure_map import pressure_map

    pmap = cache.cached(pressure_map)
    back = cache.cached(pressure_map)
    assert type(back) is type(pmap) and back.to_dict() == pmap.to_dict()


def test_a_crafted_pickle_in_the_folder_is_never_loaded(folder, tmp_path):
    marker = tmp_path / "pwned"

    class Evil:
        def __reduce__(self):
            return (os.system, (f"touch {marker}",))

    cache.cached(_arrays_and_more, 10)
    entry = next(folder.glob("*.json"))
    entry.with_suffix(".pkl").write_bytes(pickle.dumps(Evil()))   # an old-style entry
    entry.with_suffix(".npz").write_bytes(pickle.dumps(Evil()))   # arrays swapped for a pickle
    with pytest.warns(UserWarning, match="recomputing"):
        value = cache.cached(_arrays_and_more, 10)
    assert not marker.exists() and value["n"] == 10


def test_a_tampered_or_foreign_entry_is_recomputed(folder):
    calls = []

    def counted(n):
        calls.append(n)
        return {"y": np.ones(n) * n}

    cache.cached(counted, 3)
    entry = next(folder.glob("*.json"))
    doc = json.loads(entry.read_text())
    doc["key"] = "0" * 32                                        # another cache's entry
    entry.write_text(json.dumps(doc))
    with pytest.warns(UserWarning, match="not an entry of this cache"):
        cache.cached(counted, 3)
    npz = entry.with_suffix(".npz")
    npz.write_bytes(npz.read_bytes()[:-10] + b"0123456789")     # damaged arrays
    with pytest.warns(UserWarning, match="checksum"):
        out = cache.cached(counted, 3)
    assert calls == [3, 3, 3] and out["y"].tolist() == [3.0, 3.0, 3.0]


def test_values_it_cannot_store_are_returned_uncached(folder):
    def opaque():
        return {"f": object()}

    with pytest.warns(UserWarning, match="not cached"):
        value = cache.cached(opaque)
    assert "f" in value and not list(folder.glob("*.json"))


def test_an_entry_naming_a_foreign_type_is_refused(folder):
    from pamident.muscle.models import Muscle

    def muscle():
        return Muscle()

    assert cache.cached(muscle) == Muscle()            # stored by value, read back equal
    entry = next(folder.glob("*.json"))
    doc = json.loads(entry.read_text())
    doc["value"]["__value__"] = "os.system"
    entry.write_text(json.dumps(doc))
    with pytest.warns(UserWarning, match="not a type this cache stores"):
        assert cache.cached(muscle) == Muscle()
