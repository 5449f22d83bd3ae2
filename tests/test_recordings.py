"""Recordings in MATLAB, NI TDMS and LabVIEW formats load to the same table as the CSV."""

import struct

import numpy as np
import pandas as pd
import pytest
import scipy.io

from pamident.errors import DataError
from pamident.io import csvio
from pamident.io.recordings import load_table
from pamident.muscle.forcedata import read_pam_forces
from pamident.muscle.models import Muscle
from pamident.units import BAR

NUMERIC = ("pressure_bar", "displacement_mm", "force_N")


@pytest.fixture
def table():
    """A small pam_forces table: pair curves at 2 and 5 bar, 7 displacements each."""
    m = Muscle()
    z_mm = np.tile(np.linspace(-18.0, 18.0, 7), 2)
    p_bar = np.repeat([2.0, 5.0], 7) + np.tile([0.001, -0.002, 0.0, 0.002, -0.001, 0.0, 0.001], 2)
    force = m.pair_force(p_bar * BAR, z_mm * 1e-3)
    return pd.DataFrame({"pressure_bar": p_bar, "displacement_mm": z_mm, "force_N": force})


def _same_columns(a, b):
    for col in NUMERIC:
        np.testing.assert_allclose(a[col].to_numpy(float), b[col].to_numpy(float), rtol=1e-9)


def test_mat_file_loads_like_the_csv(tmp_path, table):
    csv = tmp_path / "t.csv"
    csvio.write_commented_csv(csv, table, {"d_m_mm": 10}, float_format="%.17g")
    mat = tmp_path / "t.mat"
    scipy.io.savemat(mat, {**{c: table[c].to_numpy() for c in table.columns},
                           "d_m_mm": 10.0, "source": "rig 3", "calibration": np.ones((3, 3))})
    _, from_csv = load_table(csv, NUMERIC)
    meta, from_mat = load_table(mat, NUMERIC)
    assert set(from_mat.columns) == set(NUMERIC)
    _same_columns(from_csv, from_mat)
    assert meta["source"] == "rig 3" and float(meta["d_m_mm"]) == 10.0
    assert "calibration" in meta  # a matrix is not a column, and says so
    assert from_mat.attrs["format"] == "mat"


def test_mat_vectors_of_another_length_go_to_the_metadata(tmp_path, table):
    mat = tmp_path / "t.mat"
    scipy.io.savemat(mat, {**{c: table[c].to_numpy() for c in table.columns},
                           "range_bar": np.array([0.0, 8.0])})
    meta, frame = load_table(mat, NUMERIC)
    assert list(frame.columns) == list(NUMERIC)
    assert "range_bar" in meta and "2 values" in meta["range_bar"]


def test_mat_text_column_loads_as_strings(tmp_path, table):
    mat = tmp_path / "t.mat"
    muscle = np.array(["pair"] * len(table), dtype=object)
    scipy.io.savemat(mat, {**{c: table[c].to_numpy() for c in table.columns}, "muscle": muscle})
    data = read_pam_forces(mat)
    assert np.all(data.muscle == 0) and len(data) == len(table)


def test_mat_v73_is_refused_with_the_fix(tmp_path):
    # A v7.3 MAT file is HDF5 behind a 128-byte MATLAB header with version 0x0200.
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jul 22 10:00:00 2024 HDF5 schema 1.00 ."
    header = header.ljust(116, b" ") + b"\x00" * 8 + struct.pack("<H", 0x0200) + b"IM"
    path = tmp_path / "new.mat"
    path.write_bytes(header + b"\x89HDF\r\n\x1a\n" + b"\x00" * 64)
    with pytest.raises(DataError, match=r"v7\.3.*-v7"):
        load_table(path)


def test_not_a_mat_file(tmp_path):
    path = tmp_path / "x.mat"
    path.write_bytes(b"pressure_bar,force_N\n1,2\n" * 20)
    with pytest.raises(DataError, match="not a readable MATLAB"):
        load_table(path)


def test_empty_binary_file(tmp_path):
    path = tmp_path / "x.tdms"
    path.write_bytes(b"")
    with pytest.raises(DataError, match="empty"):
        load_table(path)


def _write_tdms(path, groups, file_props=None):
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    objects = [RootObject(properties=file_props or {})]
    for gname, (gprops, channels) in groups.items():
        objects.append(GroupObject(gname, properties=gprops))
        for cname, (data, cprops) in channels.items():
            objects.append(ChannelObject(gname, cname, np.asarray(data), properties=cprops))
    with TdmsWriter(path) as writer:
        writer.write_segment(objects)


def test_tdms_file_loads_like_the_csv(tmp_path, table):
    path = tmp_path / "t.tdms"
    channels = {c: (table[c].to_numpy(), {"unit_string": c.split("_")[-1]}) for c in table.columns}
    _write_tdms(path, {"empty": ({}, {}), "pam": ({"operator": "lab"}, channels)},
                file_props={"d_m_mm": 10.0, "l_m0_mm": 250.0})
    meta, frame = load_table(path, NUMERIC)
    _same_columns(table, frame)
    assert meta["tdms_group"] == "pam" and meta["operator"] == "lab"
    assert meta["force_N.unit_string"] == "N"
    data = read_pam_forces(path)
    assert data.geometry.l_m0 == pytest.approx(0.25) and len(data.curves()) == 2


def test_tdms_group_choice(tmp_path, table):
    path = tmp_path / "t.tdms"
    a = {c: (table[c].to_numpy(), {}) for c in table.columns}
    b = {"other": (np.arange(3.0), {})}
    _write_tdms(path, {"first": ({}, b), "second": ({}, a)})
    _, frame = load_table(path, NUMERIC, group="second")
    _same_columns(table, frame)
    with pytest.raises(DataError, match=r"no TDMS group 'third'.*'first', 'second'"):
        load_table(path, group="third")


def test_tdms_waveform_gets_a_time_axis(tmp_path):
    path = tmp_path / "w.tdms"
    props = {"wf_increment": 0.001, "wf_start_offset": 0.0}
    _write_tdms(path, {"acc": ({}, {"platform_acc_mps2": (np.sin(np.arange(100.0)), props)})})
    _, frame = load_table(path)
    np.testing.assert_allclose(frame["time_s"].to_numpy(), np.arange(100) * 0.001)


def test_not_a_tdms_file(tmp_path):
    path = tmp_path / "x.tdms"
    path.write_bytes(b"hello, this is text, not TDMS\n" * 10)
    with pytest.raises(DataError, match="not a readable TDMS"):
        load_table(path)


LVM_HEADER = (
    "LabVIEW Measurement\t\nWriter_Version\t2\nReader_Version\t2\nSeparator\tTab\n"
    "Decimal_Separator\t{dec}\nMulti_Headings\tNo\nX_Columns\tOne\nTime_Pref\tRelative\n"
    "Operator\tlab\nDate\t2024/07/22\nTime\t10:00:00.0\n***End_of_Header***\t\n\t\n"
    "Channels\t3\t\nSamples\t{n}\t{n}\t{n}\t\nDate\t2024/07/22\t2024/07/22\t2024/07/22\t\n"
    "X_Dimension\tTime\tTime\tTime\t\nX0\t0.0000000000000000E+0\t0.0000000000000000E+0\t0.0000000000000000E+0\t\n"
    "Delta_X\t1.000000\t1.000000\t1.000000\t\n***End_of_Header***\t\n"
    "X_Value\tpressure_bar\tdisplacement_mm\tforce_N\tComment\n"
)


def _lvm_text(table, dec="."):
    lines = [LVM_HEADER.format(dec=dec, n=len(table))]
    for i, row in enumerate(table.itertuples(index=False)):
        cells = [f"{float(i):.6f}"] + [f"{v:.12g}" for v in row]
        lines.append("\t".join(c.replace(".", dec) for c in cells) + "\t\n")
    return "".join(lines)


@pytest.mark.parametrize("dec", [".", ","])
def test_lvm_file_loads_like_the_csv(tmp_path, table, dec):
    path = tmp_path / "t.lvm"
    path.write_text(_lvm_text(table, dec))
    meta, frame = load_table(path, NUMERIC)
    _same_columns(table, frame)
    np.testing.assert_allclose(frame["time_s"], np.arange(len(table)))  # X_Value → time_s
    assert "Comment" not in frame.columns and meta["Operator"] == "lab"
    assert read_pam_forces(path).pressure_levels_bar == pytest.approx([2.0, 5.0], abs=0.01)


def test_lvm_text_in_a_number_column_names_the_line(tmp_path, table):
    text = _lvm_text(table).splitlines(keepends=True)
    first_data = next(i for i, line in enumerate(text) if line.startswith("X_Value")) + 1
    cells = text[first_data + 2].split("\t")
    cells[3] = "oops"
    text[first_data + 2] = "\t".join(cells)
    path = tmp_path / "t.lvm"
    path.write_text("".join(text))
    with pytest.raises(DataError, match=rf"'force_N'.*'oops'.*line {first_data + 3}\b"):
        load_table(path, NUMERIC)


def test_lvm_without_header_end(tmp_path):
    path = tmp_path / "t.lvm"
    path.write_text("X_Value\ta\n0\t1\n")
    with pytest.raises(DataError, match="End_of_Header"):
        load_table(path)


def test_unknown_suffix_lists_what_is_supported(tmp_path):
    path = tmp_path / "t.xlsx"
    path.write_bytes(b"PK\x03\x04")
    with pytest.raises(DataError, match=r"unknown file type '\.xlsx'.*\.csv.*\.mat.*\.tdms.*\.lvm"):
        load_table(path)


def test_csv_line_numbers_count_the_header(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("# source: x\n# d_m_mm: 10\n\npressure_bar,displacement_mm,force_N\n"
                    "1,0,0\n1,1,1\n")
    _, frame = load_table(path, NUMERIC)
    assert frame.attrs["first_line"] == 5
