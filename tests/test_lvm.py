"""LabVIEW .lvm files in every layout real instruments write, read through load_table.

Each file is written here byte for byte in the layout LabVIEW's Write To Measurement File
produces (checked against public sample files): X_Columns No/One/Multi, decimal comma or
no Decimal_Separator tag, cp1252 header text, appended segments, header sample counts
that disagree with the rows, empty channels and the Comment column.
"""

import numpy as np
import pytest

from pamident.errors import DataError
from pamident.io.recordings import describe, load_table
from pamident.io.timeseries import read_timeseries

FILE_HEADER = ("LabVIEW Measurement\t\nWriter_Version\t2\nReader_Version\t2\nSeparator\tTab\n"
               "{decimal}Multi_Headings\t{multi}\nX_Columns\t{xcols}\nTime_Pref\tAbsolute\n"
               "Operator\t{operator}\nDate\t2013/02/19\nTime\t09:51:39{d}1970510124996275989\n"
               "***End_of_Header***\t\n\t\n")


def _file_header(xcols="No", dec=",", operator="JS", decimal_tag=True, multi="Yes"):
    tag = f"Decimal_Separator\t{dec}\n" if decimal_tag else ""
    return FILE_HEADER.format(decimal=tag, multi=multi, xcols=xcols, operator=operator, d=dec)


def _segment_header(n, units, dx, dec=",", multi=False, samples=None):
    """Channels/Samples/.../Delta_X lines, one cell per channel (Multi: under the x columns)."""
    k = len(units)
    samples = samples if samples is not None else [n] * k

    def row(tag, cells):
        if multi:
            cells = [c for cell in cells for c in (cell, "")]
        return tag + "\t" + "\t".join(str(c) for c in cells) + "\t\n"

    x0 = "0.0000000000000000E+0".replace(".", dec)
    return ("Channels\t" + str(k) + "\t" * (k + (k if multi else 0)) + "\n"
            + row("Samples", samples) + row("Date", ["2013/02/19"] * k)
            + row("Time", [f"09:51:40{dec}7271890640258789063"] * k)
            + row("Y_Unit_Label", units) + row("X_Dimension", ["Time"] * k)
            + row("X0", [x0] * k) + row("Delta_X", [dx.replace(".", dec)] * k)
            + "***End_of_Header***" + "\t" * (k + 1 + (k if multi else 0)) + "\n")


def _cells(values, fmt="{:.6f}", dec=","):
    return [fmt.format(v).replace(".", dec) for v in values]


def _signals(n, fs):
    t = np.arange(n) / fs
    return t, np.sin(2 * np.pi * 5 * t), 0.5 * np.cos(2 * np.pi * 5 * t)


def _no_x_file(n=400, dx="9.765625E-4", fs=1024.0, comments=None):
    """X_Columns No, decimal comma: every row starts with an empty cell (short.lvm layout)."""
    t, a, b = _signals(n, fs)
    text = _file_header("No", ",") + _segment_header(n, ["m/s^2", "m/s^2"], dx)
    text += "X_Value\tplatform_acc_mps2\tbody_acc_mps2\tComment\n"
    for i, (x, y) in enumerate(zip(_cells(a), _cells(b))):
        note = f"\t{comments[i]}" if comments and i in comments else ""
        text += f"\t{x}\t{y}{note}\n"
    return text, t, a, b


def test_x_columns_no_with_decimal_comma_reads_with_the_delta_x_rate(tmp_path):
    text, t, a, b = _no_x_file()
    path = tmp_path / "no_x.lvm"
    path.write_bytes(text.encode("cp1252"))
    meta, frame = read_timeseries(path, require=["platform_acc_mps2", "body_acc_mps2"])
    assert frame.attrs["fs"] == 1024.0
    np.testing.assert_allclose(frame["time_s"], t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(frame["platform_acc_mps2"], a, atol=5e-7)
    np.testing.assert_allclose(frame["body_acc_mps2"], b, atol=5e-7)
    assert "Comment" not in frame.columns and meta["Operator"] == "JS"


def test_delta_x_printed_to_six_decimals_gives_the_exact_rate(tmp_path):
    # 1/1024 s printed "0.000977" (as LabVIEW's %.6f does) is 1024 Hz, not 1023.54 Hz
    text, t, a, b = _no_x_file(dx="0.000977")
    path = tmp_path / "rounded_dx.lvm"
    path.write_text(text)
    _, frame = load_table(path)
    assert frame.attrs["fs_Hz"] == 1024.0
    np.testing.assert_allclose(frame["time_s"], t, atol=1e-12)


def test_comments_on_some_rows_become_a_text_column(tmp_path):
    text, *_ = _no_x_file(n=10, comments={2: "hammer impact", 6: "sensor touched"})
    path = tmp_path / "comments.lvm"
    path.write_text(text)
    _, frame = load_table(path, numeric=["platform_acc_mps2"])
    assert frame["Comment"].tolist()[2] == "hammer impact" and frame["Comment"].tolist()[0] == ""
    assert frame["platform_acc_mps2"].dtype.kind == "f"


def test_multi_x_columns_without_decimal_tag(tmp_path):
    # no_decimal_separator.lvm layout: Writer 0.92, no Decimal_Separator, X before each channel
    n, fs = 64, 4000.0
    t = np.arange(n) / fs
    chans = [np.sin(t * k) for k in (1.0, 2.0, 3.0)]
    text = _file_header("Multi", ".", decimal_tag=False).replace("Writer_Version\t2",
                                                                  "Writer_Version\t0.92")
    text += _segment_header(n, ["g", "g", "g"], "0.000250", dec=".", multi=True)
    text += "X_Value\tax\tX_Value\tay\tX_Value\taz\tComment\n"
    for i in range(n):
        cells = []
        for c in chans:
            cells += [f"{t[i]:.6f}", f"{c[i]:.6f}"]
        text += "\t".join(cells) + "\n"
    text += "\n"
    path = tmp_path / "multi.lvm"
    path.write_text(text)
    info = describe(path)
    assert [c["name"] for c in info["channels"]] == ["ax", "ay", "az"]
    assert {c["unit"] for c in info["channels"]} == {"g"} and info["fs_Hz"] == 4000.0
    meta, frame = load_table(path, map={"platform_acc_mps2": "ax", "body_acc_mps2": "az"})
    np.testing.assert_allclose(frame["platform_acc_mps2"], np.round(chans[0], 6) * 9.80665)
    np.testing.assert_allclose(frame["time_s"], np.round(t, 6))
    assert any("g → m/s2" in c for c in frame.attrs["conversions"])


def test_multi_x_columns_that_disagree_are_refused(tmp_path):
    text = _file_header("Multi", ".") + _segment_header(3, ["V", "V"], "0.1", dec=".", multi=True)
    text += "X_Value\ta\tX_Value\tb\tComment\n"
    text += "0.0\t1\t0.0\t1\n0.1\t2\t0.2\t2\n0.2\t3\t0.4\t3\n"
    path = tmp_path / "bad_multi.lvm"
    path.write_text(text)
    with pytest.raises(DataError, match="different X_Value axes"):
        load_table(path)


def test_latin1_header_and_units(tmp_path):
    # with_comments.lvm layout: Portuguese channel names and a °C unit, written in cp1252
    text = _file_header("One", ".", operator="LaGEsc") + _segment_header(
        4, ["MPa", "°C", "ml"], "1.000000", dec=".")
    text += "X_Value\tPressão ABS. (MPa)\tTemperatura (°C)\tVolume (ml)\tComment\n"
    rows = [(0.0, 1.833787, 5.479238, 0.0, "LOST COMMUNICATION"), (0.328878, 1.522167, 5.3, 89.8, "OK"),
            (1.208397, 1.682756, 5.36, 89.82, "OK"), (1.533401, 1.63, 5.41, 89.83, "OK")]
    for r in rows:
        text += "\t".join(f"{v:.6f}" for v in r[:4]) + f"\t{r[4]}\n"
    path = tmp_path / "latin.lvm"
    raw = text.encode("cp1252")
    assert b"\xe3" in raw and b"\xb0" in raw  # ã and ° as single cp1252 bytes
    path.write_bytes(raw)
    meta, frame = load_table(path)
    assert "Pressão ABS. (MPa)" in frame.columns and meta["encoding"] == "cp1252"
    assert frame.attrs["units"]["Temperatura (°C)"] == "°C"
    assert frame["Comment"].tolist()[0] == "LOST COMMUNICATION"
    info = describe(path)
    assert info["channels"][0] == {"name": "Pressão ABS. (MPa)", "unit": "MPa", "fs_Hz": 1.0,
                                   "samples": 4, "group": None}


def test_empty_channels_and_sample_counts_that_disagree(tmp_path):
    # with_empty_fields.lvm layout: Samples says 100, 7 rows follow; 4 channels hold nothing
    names = ["Dev0/Ai0", "Dev0/Ai2", "Untitled", "Untitled 1", "Untitled 2", "Untitled 3", "Dev0/Ai0 1"]
    text = _file_header("One", ".", multi="No").replace("LabVIEW Measurement\t\n", "LabVIEW Measurement\n")
    text += "Notes\tX values guaranteed valid only for Dev0/Ai0\n"
    text += _segment_header(100, [""] * 7, "0.001000", dec=".", samples=[100, 100, 0, 0, 0, 0, 100])
    text += "X_Value\t" + "\t".join(names) + "\tComment\n"
    for i in range(7):
        text += f"{i / 1000:.6f}\t{-0.01 * i:.6f}\t7.254639\t\t\t\t\t{-0.01 * i:.6f}\n"
    path = tmp_path / "empty.lvm"
    path.write_text(text)
    meta, frame = load_table(path)
    assert list(frame.columns) == ["time_s", "Dev0/Ai0", "Dev0/Ai2", "Dev0/Ai0 1"]
    assert "Untitled 3" in meta["lvm.empty_channels"]
    assert "header says 100 samples, the file holds 7" in meta["lvm.samples"]
    assert frame.attrs["fs_Hz"] == 1000.0


def test_appended_segments_with_their_own_headers_are_joined(tmp_path):
    n, fs = 50, 1000.0
    t = np.arange(2 * n) / fs
    a = np.sin(2 * np.pi * 3 * t)
    text = _file_header("One", ".")
    for s in range(2):
        text += _segment_header(n, ["N", "N"], "0.001000", dec=".")
        text += "X_Value\tforce_N\tother\tComment\n"
        for i in range(s * n, (s + 1) * n):
            text += f"{t[i]:.6f}\t{a[i]:.6f}\t{i}\n"
    path = tmp_path / "segments.lvm"
    path.write_text(text)
    meta, frame = load_table(path, numeric=["force_N"])
    assert len(frame) == 2 * n and frame.attrs["segments"] == [0, n]
    np.testing.assert_allclose(frame["time_s"], np.round(t, 6))
    assert "2 segments" in meta["lvm.segments"]
    _, one = load_table(path, group=2)
    assert len(one) == n and one["other"].iloc[0] == n


def test_segments_that_restart_their_time_name_the_segment(tmp_path):
    n = 40
    text = _file_header("One", ".")
    for _s in range(2):
        text += _segment_header(n, ["m/s^2", "m/s^2"], "0.001000", dec=".")
        text += "X_Value\tplatform_acc_mps2\tbody_acc_mps2\tComment\n"
        for i in range(n):
            text += f"{i / 1000:.6f}\t{np.sin(i):.6f}\t{np.cos(i):.6f}\n"
    path = tmp_path / "restart.lvm"
    path.write_text(text)
    with pytest.raises(DataError, match=r"time_s starts again in segment 2.*group=2"):
        read_timeseries(path)
    _, frame = read_timeseries(path, group=1)
    assert frame.attrs["fs"] == 1000.0 and len(frame) == n


def test_segments_with_different_channels_are_chosen_by_the_columns_asked_for(tmp_path):
    text = _file_header("One", ".")
    for names in (["a", "b"], ["force_N", "pressure_bar"]):
        text += _segment_header(5, ["", ""], "0.001000", dec=".")
        text += "X_Value\t" + "\t".join(names) + "\tComment\n"
        text += "".join(f"{i / 1000:.6f}\t{i}\t{2 * i}\n" for i in range(5))
    path = tmp_path / "mixed.lvm"
    path.write_text(text)
    _, frame = load_table(path, numeric=["force_N", "pressure_bar"])
    assert "force_N" in frame.columns and "a" not in frame.columns
    with pytest.raises(DataError, match="segments have different channels.*group"):
        load_table(path)


def test_no_header_end_and_binary(tmp_path):
    path = tmp_path / "t.lvm"
    path.write_text("X_Value\ta\n0\t1\n")
    with pytest.raises(DataError, match="End_of_Header"):
        load_table(path)
    path.write_bytes(b"\x00\x01binary" * 10)
    with pytest.raises(DataError, match="binary"):
        load_table(path)


def test_a_row_longer_than_the_headings_names_its_line(tmp_path):
    text = _file_header("One", ".") + _segment_header(2, ["V"], "0.1", dec=".")
    text += "X_Value\ta\tComment\n0.0\t1\tnote\n0.1\t2\tnote\textra\tmore\n"
    path = tmp_path / "long_row.lvm"
    path.write_text(text)
    with pytest.raises(DataError, match="more values than the 3 column headings"):
        load_table(path)
