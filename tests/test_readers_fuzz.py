"""Malformed files for every reader: a DataError line or a table, never another exception.

Hypothesis mutates valid files of each format (bytes flipped, lines dropped or duplicated,
cells replaced, files cut short) and feeds them to load_table and read_timeseries.
"""

import io
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.io
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pamident.errors import PamidentError
from pamident.io.recordings import describe, load_table
from pamident.io.timeseries import COLUMNS, read_timeseries

_N = 60


def _table():
    t = np.arange(_N) / 100.0
    return pd.DataFrame({"time_s": t, "platform_acc_mps2": np.sin(9 * t),
                         "body_acc_mps2": 0.5 * np.cos(9 * t), "force_N": 100 * t})


def _csv_bytes():
    body = _table().to_csv(index=False, float_format="%.6g", lineterminator="\n")
    return ("# source: fuzz\n# d_m_mm: 10\n" + body).encode()


def _lvm_bytes():
    f = _table()
    head = ("LabVIEW Measurement\t\nWriter_Version\t2\nReader_Version\t2\nSeparator\tTab\n"
            "Decimal_Separator\t,\nMulti_Headings\tYes\nX_Columns\tNo\nTime_Pref\tRelative\n"
            "Operator\tJosé\n***End_of_Header***\t\n\t\nChannels\t3\t\t\t\nSamples\t60\t60\t60\t\n"
            "Y_Unit_Label\tm/s^2\tm/s^2\tN\t\nX_Dimension\tTime\tTime\tTime\t\n"
            "X0\t0,0000000000000000E+0\t0,0000000000000000E+0\t0,0000000000000000E+0\t\n"
            "Delta_X\t0,010000\t0,010000\t0,010000\t\n***End_of_Header***\t\t\t\t\n"
            "X_Value\tplatform_acc_mps2\tbody_acc_mps2\tforce_N\tComment\n")
    rows = "".join("\t" + "\t".join(f"{v:.6f}".replace(".", ",") for v in r) + "\n"
                   for r in f[["platform_acc_mps2", "body_acc_mps2", "force_N"]].to_numpy())
    return (head + rows).encode("cp1252")


def _tdms_bytes():
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    f = _table()
    buf = io.BytesIO()
    props = {"wf_increment": 0.01, "wf_start_offset": 0.0, "unit_string": "m/s^2"}
    with TdmsWriter(buf) as w:
        w.write_segment([RootObject({"name": "fuzz"}), GroupObject("g", {}),
                         ChannelObject("g", "platform_acc_mps2", f["platform_acc_mps2"].to_numpy(), props),
                         ChannelObject("g", "body_acc_mps2", f["body_acc_mps2"].to_numpy(), props),
                         ChannelObject("g", "line", (np.arange(_N) % 2).astype(bool), {})])
    return buf.getvalue()


def _mat_bytes():
    f = _table()
    buf = io.BytesIO()
    scipy.io.savemat(buf, {"rec": {c: f[c].to_numpy() for c in f.columns}, "fs": 100.0,
                           "data": f.to_numpy(), "who": "lab"})
    return buf.getvalue()


VALID = {".csv": _csv_bytes(), ".lvm": _lvm_bytes(), ".tdms": _tdms_bytes(), ".mat": _mat_bytes()}


@st.composite
def _mutated(draw, suffix):
    raw = bytearray(VALID[suffix])
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["flip", "cut", "insert", "lines", "cell"]))
        if not raw:
            break
        i = draw(st.integers(0, len(raw) - 1))
        if kind == "flip":
            raw[i] = draw(st.integers(0, 255))
        elif kind == "cut":
            del raw[i:]
        elif kind == "insert":
            raw[i:i] = draw(st.binary(min_size=1, max_size=12))
        elif kind == "lines" and suffix in (".csv", ".lvm"):
            lines = bytes(raw).split(b"\n")
            j = draw(st.integers(0, len(lines) - 1))
            op = draw(st.sampled_from(["drop", "dup", "swap"]))
            if op == "drop":
                del lines[j]
            elif op == "dup":
                lines.insert(j, lines[j])
            else:
                k = draw(st.integers(0, len(lines) - 1))
                lines[j], lines[k] = lines[k], lines[j]
            raw = bytearray(b"\n".join(lines))
        elif kind == "cell" and suffix in (".csv", ".lvm"):
            sep = b"," if suffix == ".csv" else b"\t"
            lines = bytes(raw).split(b"\n")
            j = draw(st.integers(0, len(lines) - 1))
            cells = lines[j].split(sep)
            c = draw(st.integers(0, len(cells) - 1))
            cells[c] = draw(st.sampled_from([b"", b"nan", b"inf", b"-1e400", b"x", b"1e308",
                                             b"\xff\xfe", b"***End_of_Header***", b"0,5", b"#"]))
            lines[j] = sep.join(cells)
            raw = bytearray(b"\n".join(lines))
    return bytes(raw)


def _exercise(suffix, content):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"fuzz{suffix}"
        path.write_bytes(content)
        for call in (lambda: load_table(path, numeric=list(COLUMNS)),
                     lambda: read_timeseries(path, require=["platform_acc_mps2"]),
                     lambda: describe(path)):
            try:
                call()
            except PamidentError as exc:
                text = str(exc)
                assert text and "\n" not in text, text
                assert "Traceback" not in text


@pytest.mark.parametrize("suffix", sorted(VALID))
def test_valid_files_read(suffix, tmp_path):
    path = tmp_path / f"ok{suffix}"
    path.write_bytes(VALID[suffix])
    names = ({"platform_acc_mps2": "data_2", "body_acc_mps2": "data_3"}
             if suffix == ".mat" else None)
    _, frame = read_timeseries(path, require=["platform_acc_mps2"],
                               **({"variable": "rec"} if suffix == ".mat" else {}))
    assert frame.attrs["fs"] == pytest.approx(100.0) and len(frame) == _N
    assert names is None or load_table(path, variable="data", map=names) is not None


@pytest.mark.parametrize("suffix", sorted(VALID))
@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_malformed_files_give_one_line(suffix, data):
    _exercise(suffix, data.draw(_mutated(suffix)))


@settings(max_examples=60, deadline=None)
@given(st.binary(max_size=400), st.sampled_from(sorted(VALID)))
def test_random_bytes_give_one_line(content, suffix):
    _exercise(suffix, content)
