"""The commented-CSV reader: header metadata and the errors every reader shares."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pamident.errors import DataError
from pamident.io.csvio import read_commented_csv, write_commented_csv


def test_header_and_table(tmp_path):
    p = tmp_path / "a.csv"
    p.write_text("# source: bench\n# d_m_mm: 10\n#free comment\na,b\n1,2\n3,4\n")
    meta, frame = read_commented_csv(p, numeric=["a", "b"])
    assert meta == {"source": "bench", "d_m_mm": "10"}
    assert frame["b"].tolist() == [2.0, 4.0]


@pytest.mark.parametrize(
    "content, message",
    [
        (b"", "empty"),
        (b"   \n\n", "empty"),
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00", "binary"),
        (b"# only: header\n", "no table"),
        (b"a,b\n", "no data rows"),
        (b"a,a\n1,2\n", "duplicated column(s) a"),
        (b"a,b\n1,2\n3,x\n", "column 'b' has text 'x' on line 3"),
    ],
)
def test_errors_are_one_line_and_specific(tmp_path, content, message):
    p = tmp_path / "bad.csv"
    p.write_bytes(content)
    with pytest.raises(DataError) as exc:
        read_commented_csv(p, numeric=["a", "b"])
    assert message in str(exc.value)
    assert "\n" not in str(exc.value)


def test_missing_file(tmp_path):
    with pytest.raises(DataError, match="no such file"):
        read_commented_csv(tmp_path / "nope.csv")


@given(st.lists(st.floats(-1e6, 1e6, allow_nan=False, width=32), min_size=1, max_size=30))
def test_round_trip(tmp_path_factory, values):
    p = tmp_path_factory.mktemp("rt") / "x.csv"
    frame = pd.DataFrame({"x": values})
    write_commented_csv(p, frame, {"k": "v w"}, float_format="%.9g")
    meta, back = read_commented_csv(p, numeric=["x"])
    assert meta == {"k": "v w"}
    np.testing.assert_allclose(back["x"], np.asarray(values, dtype=float), rtol=1e-8, atol=1e-30)
