"""Atomic output: a failed write leaves the old file intact and no temporary behind."""

import json
import math

import numpy as np
import pytest

from pamident.io import outputs


def test_write_text_replaces_whole_file(tmp_path):
    p = tmp_path / "sub" / "out.txt"
    outputs.write_text(p, "first")
    outputs.write_text(p, "second")
    assert p.read_text() == "second"
    assert sorted(x.name for x in p.parent.iterdir()) == ["out.txt"]


def test_failed_write_keeps_old_content(tmp_path):
    p = tmp_path / "out.json"
    outputs.write_json(p, {"a": 1})
    with pytest.raises(TypeError):
        outputs.write_json(p, {"a": object()})
    assert json.loads(p.read_text()) == {"a": 1}
    assert [x.name for x in tmp_path.iterdir()] == ["out.json"]


def test_json_numpy_and_nan():
    text = outputs.to_json_text({"x": np.arange(3), "y": np.float64(math.nan), "z": [np.inf, 1.5]})
    assert json.loads(text) == {"x": [0, 1, 2], "y": None, "z": [None, 1.5]}


def test_save_figure_keeps_format_from_suffix(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1])
    p = outputs.save_figure(tmp_path / "f.png", fig)
    plt.close(fig)
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_output_mode_follows_umask(tmp_path):
    import os

    umask = os.umask(0o022)
    try:
        p = outputs.write_text(tmp_path / "m.txt", "x")
    finally:
        os.umask(umask)
    assert p.stat().st_mode & 0o777 == 0o644


def test_bad_destination_is_one_line_usage_error(tmp_path):
    from pamident.errors import UsageError

    blocker = tmp_path / "afile"
    blocker.write_text("keep")
    with pytest.raises(UsageError, match="afile is a file, not a folder"):
        outputs.write_text(blocker / "sub" / "out.txt", "x")
    folder = tmp_path / "folder"
    folder.mkdir()
    with pytest.raises(UsageError, match="is a folder"):
        outputs.write_json(folder, {"a": 1})
    assert blocker.read_text() == "keep" and list(folder.iterdir()) == []


def test_atomic_paths_all_or_nothing(tmp_path):
    from pamident.errors import UsageError

    good, bad = tmp_path / "good.txt", tmp_path / "afile" / "bad.txt"
    (tmp_path / "afile").write_text("")
    with pytest.raises(UsageError):
        with outputs.atomic_paths(good, None, bad):
            pass  # pragma: no cover - the bad path fails before the block runs
    assert not good.exists()
    with pytest.raises(RuntimeError):
        with outputs.atomic_paths(good, None) as (tmp, nothing):
            assert nothing is None
            tmp.write_text("half")
            raise RuntimeError("failed while writing")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]
    with outputs.atomic_paths(good, tmp_path / "b.txt") as (t1, t2):
        t1.write_text("1")
        t2.write_text("2")
    assert good.read_text() == "1" and (tmp_path / "b.txt").read_text() == "2"


def test_json_text_puts_long_numeric_lists_on_one_line_and_round_trips():
    import json as _json

    from pamident.io.outputs import json_ready, to_json_text

    rng = np.random.default_rng(3)
    x = rng.normal(size=500)
    doc = {"a": {"x": x, "y": [1.0, float("nan"), 2.0] * 10, "short": [1, 2, 3]},
           "rows": [list(range(20)), [True] * 20], "name": "pamident-run-0"}
    text = to_json_text(doc)
    back = _json.loads(text)
    assert back == json_ready(doc)
    assert back["a"]["x"] == x.tolist() and back["a"]["y"][1] is None
    assert back["rows"][1] == [True] * 20 and back["name"] == "pamident-run-0"
    lines = text.splitlines()
    assert any(line.strip().startswith('"x": [') and line.endswith("],") for line in lines)
    assert '"short": [\n' in text          # short lists stay indented
    assert len(lines) < 60


@pytest.mark.parametrize("with_orjson", [True, False])
def test_json_text_of_arrays_is_the_same_document_with_or_without_orjson(with_orjson, monkeypatch):
    """Float, int and bool arrays and long float lists go on one line unscanned; the
    parsed document is the same whichever encoder wrote the lists, and reading it back
    gives every float bit for bit (NaN → null, booleans stay booleans)."""
    import builtins
    import json as _json

    from pamident.io.outputs import json_ready, to_json_text

    if not with_orjson:
        real_import = builtins.__import__

        def no_orjson(name, *args, **kwargs):
            if name == "orjson":
                raise ImportError("no orjson")
            return real_import(name, *args, **kwargs)

        monkeypatch.setattr(builtins, "__import__", no_orjson)
    elif pytest.importorskip("orjson") is None:
        return
    rng = np.random.default_rng(5)
    f = rng.normal(scale=1e-5, size=3000) * 10.0 ** rng.integers(-30, 30, size=3000)
    doc = {"f": f, "i": np.arange(40, dtype=np.int64), "b": rng.normal(size=40) > 0,
           "nan": np.array([1.0, np.nan, np.inf] * 8), "listed": f[:100].tolist()}
    text = to_json_text(doc)
    back = _json.loads(text)
    assert back == json_ready(doc)
    np.testing.assert_array_equal(np.array(back["f"]), f)
    # a short list is the standard library's text with either encoder
    assert _json.dumps(f[:100].tolist()) in text
    assert back["b"] == doc["b"].tolist() and all(type(v) is bool for v in back["b"])
    assert back["nan"][1:3] == [None, None] and back["i"] == list(range(40))
