"""The result-protocol contract, asserted on any result (see ``pamident.results``).

Each test module that makes results calls :func:`assert_result_protocol` on them, and
records the kind in :data:`COVERED`; ``tests/test_results.py`` checks that every registered
result kind was covered (as python-control's ``trdata_test.py`` does for its responses).
"""

from __future__ import annotations

import json
import math

from pamident.results import Provenance, Result

#: Result kinds checked so far in this test session.
COVERED: set[str] = set()


def _is_scalar(value) -> bool:
    return value is None or isinstance(value, (bool, int, float, str))


def _same(a, b) -> bool:
    """Equality of JSON trees, NaN equal to NaN."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


def assert_result_protocol(result: Result, *, tmp_path=None, plot: bool = True) -> None:
    """Assert the whole protocol on ``result``.

    summary() is a flat dict of JSON scalars; str() and report() agree and are non-empty;
    _repr_html_ gives HTML; to_dict() is tagged and JSON-serialisable; from_dict()
    round-trips it exactly; to_json/from_json (and results.load) round-trip through a file;
    provenance is a Provenance; plot() returns a PamPlot with a figure.
    """
    assert isinstance(result, Result)
    assert result.kind, f"{type(result).__name__} has no kind"
    summary = result.summary()
    assert isinstance(summary, dict) and summary
    bad = {k: v for k, v in summary.items() if not (isinstance(k, str) and _is_scalar(v))}
    assert not bad, f"summary values must be JSON scalars: {bad}"
    text = result.report()
    assert isinstance(text, str) and text.strip()
    assert str(result) == text
    assert "<" in result._repr_html_()
    assert isinstance(result.provenance, Provenance)
    d = result.to_dict()
    assert d["kind"] == result.kind and isinstance(d["version"], int)
    assert "provenance" in d
    json.dumps(d, allow_nan=True)
    again = type(result).from_dict(d)
    assert type(again) is type(result)
    assert _same(again.to_dict(), d), "from_dict(to_dict()) must round-trip"
    assert _same(Result.from_dict(d).to_dict(), d)
    if tmp_path is not None:
        from pamident.results import load

        path = tmp_path / f"{result.kind}.json"
        result.to_json(path)
        assert _same(load(path).to_dict(), d)
        assert _same(type(result).from_json(path).to_dict(), d)
    if plot:
        import matplotlib.pyplot as plt

        from pamident.plotting import PamPlot

        handle = result.plot()
        try:
            assert isinstance(handle, PamPlot)
            assert handle.figure.axes
        finally:
            plt.close(handle.figure)
    COVERED.add(result.kind)
