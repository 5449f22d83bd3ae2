"""MATLAB files as lab scripts save them: 2-D arrays, structs, rate scalars, v7.3, tables.

v5/v7 files are written with scipy.io.savemat; v7.3 files are written the way MATLAB does
(HDF5 behind a 512-byte user block holding the 128-byte MATLAB header, MATLAB_class
attributes, arrays stored transposed); a MATLAB table object is written as the MCOS
opaque element MATLAB puts in a v7 file (class 17 holding name, "MCOS", "table").
"""

import io
import struct

import numpy as np
import pytest
import scipy.io

from pamident.errors import DataError
from pamident.io.recordings import describe, load_table
from pamident.io.timeseries import read_timeseries


def _signals(n=2000, fs=500.0):
    t = np.arange(n) / fs
    return t, np.sin(2 * np.pi * 3 * t), 0.4 * np.sin(2 * np.pi * 3 * t + 1)


def test_2d_array_samples_by_channels_named_by_columns(tmp_path):
    t, a, b = _signals()
    path = tmp_path / "data.mat"
    scipy.io.savemat(path, {"data": np.column_stack([t, a, b]), "operator": "lab"})
    with pytest.raises(DataError, match="missing column"):
        read_timeseries(path, require=["platform_acc_mps2"])  # data_1.. mean nothing yet
    names = ["time_s", "platform_acc_mps2", "body_acc_mps2"]
    meta, frame = read_timeseries(path, require=names[1:], columns=names)
    np.testing.assert_allclose(frame["body_acc_mps2"], b)
    assert frame.attrs["fs"] == 500.0 and meta["operator"] == "lab"


def test_2d_array_transposed_and_a_rate_scalar(tmp_path):
    t, a, b = _signals()
    path = tmp_path / "rows.mat"
    scipy.io.savemat(path, {"acc": np.vstack([a, b]), "Fs": 500.0})  # channels × samples
    _, frame = read_timeseries(path, map={"platform_acc_mps2": "acc_1", "body_acc_mps2": "acc_2"},
                               require=["platform_acc_mps2", "body_acc_mps2"])
    np.testing.assert_allclose(frame["time_s"], t)
    np.testing.assert_allclose(frame["platform_acc_mps2"], a)


@pytest.mark.parametrize("rate", [{"fs": 500.0}, {"sample_rate": 500}, {"dt": 0.002},
                                  {"dt_ms": 2.0}, {"Ts": 0.002}])
def test_rate_scalar_without_time_vector(tmp_path, rate):
    t, a, b = _signals()
    path = tmp_path / "rate.mat"
    scipy.io.savemat(path, {"platform_acc_mps2": a, "body_acc_mps2": b, **rate})
    _, frame = read_timeseries(path, require=["platform_acc_mps2", "body_acc_mps2"])
    np.testing.assert_allclose(frame["time_s"], t, atol=1e-12)
    assert frame.attrs["fs"] == pytest.approx(500.0)


def test_struct_nested_and_unit_suffix(tmp_path):
    t, a, b = _signals()
    rec = {"time": t, "sensors": {"platform_acc_g": a / 9.80665, "body_acc_mps2": b},
           "fs": 500.0, "note": "run 3"}
    path = tmp_path / "rec.mat"
    scipy.io.savemat(path, {"rec": rec})
    meta, frame = read_timeseries(path, require=["platform_acc_mps2", "body_acc_mps2"])
    np.testing.assert_allclose(frame["platform_acc_mps2"], a, rtol=1e-12)  # _g suffix → m/s²
    np.testing.assert_allclose(frame["time_s"], t)
    assert meta["rec.note"] == "run 3"


def test_struct_as_record_loaded_either_way_and_struct_arrays(tmp_path):
    t, a, b = _signals(200)
    runs = np.empty((1, 2), dtype=[("t", object), ("force", object)])
    runs[0, 0] = (t, a)
    runs[0, 1] = (t, 2 * a)
    path = tmp_path / "runs.mat"
    scipy.io.savemat(path, {"runs": runs})
    with pytest.raises(DataError, match=r"several tables.*runs\(1\).*runs\(2\).*variable"):
        load_table(path)
    _, second = load_table(path, variable="runs(2)", map={"force_N": "force"})
    np.testing.assert_allclose(second["force_N"], 2 * a)


def test_several_tables_chosen_by_the_columns_needed(tmp_path):
    t, a, b = _signals(300)
    path = tmp_path / "two.mat"
    scipy.io.savemat(path, {"cal": {"x": np.arange(5.0), "y": np.arange(5.0)},
                            "run": {"time_s": t, "platform_acc_mps2": a, "body_acc_mps2": b}})
    _, frame = read_timeseries(path, require=["platform_acc_mps2", "body_acc_mps2"])
    assert len(frame) == 300
    _, cal = load_table(path, variable="cal")
    assert list(cal.columns) == ["x", "y"]
    with pytest.raises(DataError, match=r"no table 'nope'.*cal.*run"):
        load_table(path, variable="nope")


def test_wrong_number_of_column_names(tmp_path):
    path = tmp_path / "d.mat"
    scipy.io.savemat(path, {"data": np.zeros((50, 3))})
    with pytest.raises(DataError, match="names 2 columns but .* has 3"):
        load_table(path, columns=["a", "b"])


def test_only_scalars_holds_no_table(tmp_path):
    path = tmp_path / "s.mat"
    scipy.io.savemat(path, {"fs": 1000.0, "name": "x"})
    with pytest.raises(DataError, match="holds no table.*fs"):
        load_table(path)


def _with_table_object(path, extra):
    """A v7 MAT file holding ``extra`` and a MATLAB table T (MCOS opaque, as MATLAB saves it)."""
    def elem(mtype, payload):
        return struct.pack("<II", mtype, len(payload)) + payload + b"\x00" * ((-len(payload)) % 8)

    buf = io.BytesIO()
    scipy.io.savemat(buf, extra)
    ref = io.BytesIO()
    scipy.io.savemat(ref, {"r": np.array([[0xDD000000, 2, 1, 1, 1, 1]], dtype=np.uint32)})
    content = (elem(6, struct.pack("<II", 17, 0)) + elem(1, b"T") + elem(1, b"MCOS")
               + elem(1, b"table") + ref.getvalue()[128:])
    path.write_bytes(buf.getvalue() + struct.pack("<II", 14, len(content)) + content)


def test_matlab_table_object_is_named_unreadable_with_what_can_be_read(tmp_path):
    path = tmp_path / "tbl.mat"
    _with_table_object(path, {"fs": 1000.0, "comment": "rig"})
    with pytest.raises(DataError, match=r"T \(table\) cannot be read.*MCOS.*readable variables: "
                                        r"fs, comment.*table2struct"):
        load_table(path)
    t, a, b = _signals(100)
    _with_table_object(path, {"force_N": a, "pressure_bar": b + 3, "displacement_mm": t})
    meta, frame = load_table(path)
    assert "force_N" in frame.columns and "T (table)" in meta["unreadable"]


# -- MATLAB v7.3 -----------------------------------------------------------------------
def _v73(path, variables):
    """Write ``variables`` as MATLAB's save(..., '-v7.3') does."""
    import h5py

    def put(group, name, value):
        if isinstance(value, dict):
            sub = group.create_group(name)
            sub.attrs["MATLAB_class"] = np.bytes_("struct")
            for k, v in value.items():
                put(sub, k, v)
        elif isinstance(value, str):
            codes = np.array([[ord(c)] for c in value], dtype=np.uint16)  # 1×n char, stored n×1
            ds = group.create_dataset(name, data=codes)
            ds.attrs["MATLAB_class"] = np.bytes_("char")
            ds.attrs["MATLAB_int_decode"] = np.int32(2)
        elif isinstance(value, tuple) and value[0] == "table":
            ds = group.create_dataset(name, data=np.array([[0xDD000000, 2, 1, 1, 1, 1]],
                                                          dtype=np.uint32).T)
            ds.attrs["MATLAB_class"] = np.bytes_("table")
            ds.attrs["MATLAB_object_decode"] = np.int32(3)
        else:
            arr = np.atleast_2d(np.asarray(value, dtype=float))
            if arr.shape[0] == 1 and np.ndim(value) == 1:
                arr = arr.T  # a MATLAB column vector n×1
            ds = group.create_dataset(name, data=arr.T)  # HDF5 holds the transpose
            ds.attrs["MATLAB_class"] = np.bytes_("double")

    with h5py.File(path, "w", userblock_size=512) as f:
        for k, v in variables.items():
            put(f, k, v)
    text = (b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jul 22 10:00:00 2024 "
            b"HDF5 schema 1.00 .").ljust(116, b" ")
    header = text + b"\x00" * 8 + struct.pack("<H", 0x0200) + b"IM"
    with open(path, "r+b") as fh:
        fh.write(header.ljust(512, b"\x00"))


def test_v73_file_with_matrix_struct_and_text(tmp_path):
    t, a, b = _signals(1000)
    path = tmp_path / "new.mat"
    _v73(path, {"data": np.column_stack([a, b]), "fs": 500.0, "who": "operator A",
                "info": {"rig": "seat 2", "gain": 2.0}})
    assert path.read_bytes()[:10] == b"MATLAB 7.3" and path.read_bytes()[512:516] == b"\x89HDF"
    meta, frame = read_timeseries(path, map={"platform_acc_mps2": "data_1", "body_acc_mps2": "data_2"},
                                  require=["platform_acc_mps2", "body_acc_mps2"])
    np.testing.assert_allclose(frame["platform_acc_mps2"], a)
    np.testing.assert_allclose(frame["time_s"], t)
    assert meta["who"] == "operator A" and frame.attrs["fs"] == 500.0
    info = describe(path)
    assert info["fs_Hz"] == 500.0 and [c["name"] for c in info["channels"]][:3] == ["time_s", "data_1", "data_2"]


def test_v73_struct_of_vectors_and_table_object(tmp_path):
    t, a, b = _signals(400)
    path = tmp_path / "s73.mat"
    _v73(path, {"run": {"t": t, "force_N": a, "pressure_bar": b + 3, "displacement_mm": t},
                "T": ("table",)})
    meta, frame = load_table(path, numeric=["force_N"])
    np.testing.assert_allclose(frame["force_N"], a)
    assert "time_s" in frame.columns and "T (table)" in meta["unreadable"]


def test_v73_broken_hdf5_is_refused_with_the_fix(tmp_path):
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64".ljust(116, b" ") + b"\x00" * 8 \
        + struct.pack("<H", 0x0200) + b"IM"
    path = tmp_path / "broken.mat"
    path.write_bytes(header.ljust(512, b"\x00") + b"\x89HDF\r\n\x1a\n" + b"\x00" * 64)
    with pytest.raises(DataError, match=r"v7\.3.*-v7"):
        load_table(path)


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="needs fork")
def test_a_reader_that_crashes_gives_one_line_and_this_process_survives(tmp_path, monkeypatch):
    """SciPy's v5 reader runs in a forked child: a segmentation fault there (seen on a
    fuzzed file) is a one-line DataError here, and a reader's own error keeps its text."""
    import os
    import signal

    def crash(path, **kwargs):
        os.kill(os.getpid(), signal.SIGSEGV)

    def refuse(path, **kwargs):
        raise ValueError("Unknown mat file type, version 9, 9")

    path = tmp_path / "rec.mat"
    scipy.io.savemat(path, {"data": np.ones((10, 3)), "fs": 100.0})
    monkeypatch.setattr(scipy.io, "loadmat", crash)
    with pytest.raises(DataError, match=r"rec.mat: not a readable MATLAB .mat file "
                                        r"\(the MAT reader crashed on it \(signal 11\)\)") as err:
        load_table(path)
    assert "\n" not in str(err.value)
    monkeypatch.setattr(scipy.io, "loadmat", refuse)
    with pytest.raises(DataError, match="Unknown mat file type"):
        load_table(path)
