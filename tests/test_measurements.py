"""The pam_forces reader: shipped file, pressure levels, every error case, round trips."""

import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pamident.errors import DataError, DataWarning
from pamident.io import csvio
from pamident.muscle.forcedata import (
    LEVEL_TOLERANCE_BAR,
    ForceData,
    pressure_levels,
    read_pam_forces,
)
from pamident.muscle.models import Muscle, MuscleGeometry
from pamident.units import BAR

SHIPPED = Path(__file__).resolve().parents[1] / "data" / "pam_forces.csv"
HEADER = "# source: test\n# d_m_mm: 10\n# l_m0_mm: 250\n"


def pair_table(levels=(2.0, 4.0), n=9, stroke=18.0, wander=0.0, seed=0):
    """A clean pair table (model forces) as a DataFrame in §5.1 columns."""
    rng = np.random.default_rng(seed)
    z = np.tile(np.linspace(-stroke, stroke, n), len(levels))
    p = np.repeat(levels, n) + rng.uniform(-wander, wander, n * len(levels))
    f = Muscle().pair_force(p * BAR, z * 1e-3)
    return pd.DataFrame({"pressure_bar": p, "displacement_mm": z, "force_N": f})


def write(tmp_path, frame, header=HEADER, name="f.csv"):
    path = tmp_path / name
    path.write_text(header + frame.to_csv(index=False, lineterminator="\n"))
    return path


# -- the shipped file ----------------------------------------------------------------------
def test_shipped_file_reads_cleanly():
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        data = read_pam_forces(SHIPPED)
    assert len(data) == 1616 and data.notes == ()
    np.testing.assert_allclose(data.pressure_levels_bar, np.arange(1, 9), atol=0.002)
    kinds = [(m, round(p / BAR)) for m, p, _ in data.curves()]
    assert kinds == [(0, p) for p in range(1, 9)] + [(m, p) for m in (1, 2) for p in (2, 4, 6, 8)]
    masks = np.array([mask for *_, mask in data.curves()])
    assert np.all(masks.sum(axis=0) == 1)  # the curves partition the rows
    assert data.geometry == MuscleGeometry(d_m=0.010, l_m0=0.250)
    assert set(data.branch.tolist()) == {"loading", "unloading"}
    assert "1616 rows" in data.report()


def test_levels_cluster_a_wandering_pressure(tmp_path):
    frame = pair_table(levels=(1.0, 1.5, 6.0), wander=0.01, seed=3)
    data = read_pam_forces(write(tmp_path, frame))
    np.testing.assert_allclose(data.pressure_levels_bar, [1.0, 1.5, 6.0], atol=0.01)
    assert len(data.curves()) == 3
    # rows keep their own recorded pressure; the level is the median
    np.testing.assert_allclose(data.pressure / BAR, frame["pressure_bar"])


def test_pressure_levels_split_at_the_tolerance():
    p = np.array([2.0, 2.0 + 0.9 * LEVEL_TOLERANCE_BAR, 2.0 + 2.0 * LEVEL_TOLERANCE_BAR + 0.01])
    levels, index = pressure_levels(p, LEVEL_TOLERANCE_BAR)
    assert index.tolist() == [0, 0, 1] and len(levels) == 2


def test_a_level_that_was_not_held_is_reported(tmp_path):
    frame = pair_table(levels=(3.0,), n=40)
    frame["pressure_bar"] = np.linspace(2.5, 3.5, 40)  # a slow ramp: chained into one level
    with pytest.warns(DataWarning) as record:
        data = read_pam_forces(write(tmp_path, frame))
    assert any("not held constant" in str(w.message) for w in record)
    assert any("not held constant" in n for n in data.notes)


def test_subset_and_to_frame():
    data = read_pam_forces(SHIPPED)
    m, p, mask = data.curves()[3]
    one = data.subset(mask)
    assert len(one) == mask.sum() and one.pressure_levels_bar == pytest.approx([p / BAR], abs=0.005)
    frame = one.to_frame()
    assert list(frame.columns) == ["pressure_bar", "displacement_mm", "force_N", "muscle", "branch"]
    assert set(frame["muscle"]) == {"pair"}


def test_geometry_from_header_and_override(tmp_path):
    frame = pair_table()
    path = write(tmp_path, frame, "# d_m_mm: 20\n# l_m0_mm: 300\n# p0_bar: 1.0\n")
    data = read_pam_forces(path)
    assert data.geometry == MuscleGeometry(d_m=0.020, l_m0=0.300, p0=1.0e5)
    custom = MuscleGeometry(d_m=0.012)
    over = read_pam_forces(path, geometry=custom)
    assert over.geometry == custom and any("overrides" in n for n in over.notes)
    plain = read_pam_forces(write(tmp_path, frame, "", "plain.csv"))
    assert plain.geometry == MuscleGeometry() and any("assumed" in n for n in plain.notes)


# -- every error case, in the reader and through `pamident check` ----------------------------
def _csv(body: str, header: str = HEADER) -> str:
    return header + body


GOOD = pair_table().to_csv(index=False, lineterminator="\n")


def _edit(column, row, value, base=None):
    frame = pair_table() if base is None else base
    frame = frame.astype({column: object})
    frame.loc[row, column] = value
    return frame.to_csv(index=False, lineterminator="\n")


def _with(**cols):
    frame = pair_table()
    for k, v in cols.items():
        frame[k] = v
    return frame.to_csv(index=False, lineterminator="\n")


def _pa():
    f = pair_table()
    f["pressure_bar"] *= 1e5
    return f.to_csv(index=False, lineterminator="\n")


def _kpa():
    f = pair_table()
    f["pressure_bar"] *= 100
    return f.to_csv(index=False, lineterminator="\n")


def _metres():
    f = pair_table()
    f["displacement_mm"] /= 1000
    return f.to_csv(index=False, lineterminator="\n")


def _far():
    f = pair_table(stroke=120.0)
    return f.to_csv(index=False, lineterminator="\n")


def _flipped():
    f = pair_table()
    f["force_N"] *= -1
    return f.to_csv(index=False, lineterminator="\n")


def _negative_tension():
    f = pair_table(levels=(4.0,))
    f["muscle"] = "1"
    f["force_N"] = -np.abs(f["force_N"]) - 10
    return f.to_csv(index=False, lineterminator="\n")


def _stray_level():
    f = pair_table()
    return f.to_csv(index=False, lineterminator="\n") + "3.0,1.0,20.0\n3.0,2.0,40.0\n"


def _many_nan():
    f = pair_table()
    f.loc[[1, 3, 5], "force_N"] = np.nan
    return f.to_csv(index=False, lineterminator="\n")


def _scaled(column, factor=None, value=None):
    f = pair_table()
    f[column] = f[column] * factor if value is None else value
    return f.to_csv(index=False, lineterminator="\n")


# (id, file text or bytes, pattern the one-line message must match)
ERROR_CASES = [
    ("empty", b"", "empty"),
    ("binary", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" * 20, "binary"),
    ("header-only", HEADER, "no table"),
    ("missing-column", _csv("pressure_bar,displacement_mm,force\n1,0,0\n"),
     r"missing column\(s\) force_N \(has: pressure_bar, displacement_mm, force\)"),
    ("duplicated-column", _csv("pressure_bar,displacement_mm,force_N,force_N\n1,0,0,0\n"),
     r"duplicated column\(s\) force_N"),
    ("text-in-number", _csv(_edit("force_N", 4, "12,5N".replace(",", ";"))),
     r"column 'force_N' has text '12;5N' on line 9\b"),
    ("many-nan", _csv(_many_nan()), r"3 of 18 rows \(16\.7%\).*force_N.*line 6\b"),
    ("pressure-in-Pa", _csv(_pa()), r"pressure_bar values up to 400000 \(at line 14\) look like Pa, not bar; divide.*1e5"),
    ("pressure-in-kPa", _csv(_kpa()), r"look like kPa.*divide the column by 100"),
    ("negative-pressure", _csv(_edit("pressure_bar", 2, -0.5)),
     r"negative gauge pressure -0\.5 bar in pressure_bar at line 7\b"),
    ("metres-under-mm", _csv(_metres()), r"all displacement_mm values are within.*look like metres — multiply by 1000"),
    ("beyond-muscle-range", _csv(_far()), r"\|displacement_mm\| = 120 mm.*beyond the range.*l_m0 = 250 mm"),
    ("bad-muscle", _csv(_with(muscle=["pair"] * 17 + ["left"])),
     r"column muscle has 'left' at line 22\b.*pair, 1 or 2"),
    ("bad-branch", _csv(_with(branch=["loading"] * 5 + ["up"] + ["loading"] * 12)),
     r"column branch has 'up' at line 10\b.*loading, unloading"),
    ("negative-tension", _csv(_negative_tension()), r"muscle 1 tension .* is negative"),
    ("too-few-rows", _csv(_stray_level()), r"the 3 bar curve \(pair, from line 23\) has only 2 row"),
    ("pair-sign-flipped", _csv(_flipped()), r"pair force_N falls as displacement_mm grows.*negate"),
    ("bad-geometry", "# d_m_mm: ten\n" + GOOD, r"header d_m_mm: 'ten' is not a number"),
    ("zero-geometry", "# l_m0_mm: 0\n" + GOOD, r"bad muscle geometry"),
    ("vented-only", _csv(_scaled("pressure_bar", value=0.0)),
     r"every gauge pressure in pressure_bar is within 50 mbar of 0.*nothing to fit"),
    ("absurd-force", _csv(_scaled("force_N", 1e300)),
     r"\|force_N\| = \S+ N at line \d+ is beyond any pneumatic muscle.*units"),
    ("no-force-recorded", _csv(_scaled("force_N", value=0.0)),
     r"force_N is 0 N in every row.*nothing to fit"),
]


@pytest.mark.parametrize("case, content, pattern", ERROR_CASES, ids=[c[0] for c in ERROR_CASES])
def test_reader_refuses_with_one_clear_line(tmp_path, run_cli, case, content, pattern):
    path = tmp_path / "bad.csv"
    (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    before = path.read_bytes()
    with pytest.raises(DataError, match=pattern) as info:
        read_pam_forces(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(path))
    code, out, err = run_cli("check", path)
    assert code == 2
    assert "Traceback" not in err and err.count("\n") == 1
    assert err.startswith("pamident check: error: ")
    assert path.read_bytes() == before  # inputs are never touched


def test_few_nans_are_dropped_with_a_warning(tmp_path, run_cli):
    frame = pd.concat([pair_table(n=30)], ignore_index=True)
    frame.loc[7, "displacement_mm"] = np.nan
    path = write(tmp_path, frame)
    with pytest.warns(DataWarning, match=r"dropped 1 of 60 rows .*displacement_mm .*line 12\b"):
        data = read_pam_forces(path)
    assert len(data) == 59 and any("dropped 1 of 60" in n for n in data.notes)
    with pytest.raises(DataError, match="more than 1%"):
        read_pam_forces(path, max_nan_fraction=0.01)
    code, out, err = run_cli("check", path)
    assert code == 0 and "dropped 1 of 60" in out and "Traceback" not in err


def test_single_level_is_accepted_with_a_note(tmp_path, run_cli):
    path = write(tmp_path, pair_table(levels=(5.0,)))
    with pytest.warns(DataWarning, match="pressure dependence .* cannot be checked"):
        data = read_pam_forces(path)
    assert len(data.curves()) == 1
    code, out, _ = run_cli("check", path)
    assert code == 0 and "cannot be checked" in out


def test_slightly_negative_tension_is_kept_as_an_offset(tmp_path):
    rng = np.random.default_rng(1)
    z = np.linspace(-40, 10, 20)
    f = Muscle().single_force(1, 4 * BAR, z * 1e-3)
    f[np.argmin(f)] = -0.01 * f.max()
    frame = pd.DataFrame({"pressure_bar": 4.0 + rng.normal(0, 1e-3, z.size),
                          "displacement_mm": z, "force_N": f, "muscle": 1})
    with pytest.warns(DataWarning, match="only one pressure level"):
        data = read_pam_forces(write(tmp_path, frame))
    assert data.force.min() < 0 and any("slightly below zero" in n for n in data.notes)


def test_pressure_above_rating_is_noted(tmp_path):
    with pytest.warns(DataWarning, match="exceed the muscle's rated 8 bar"):
        read_pam_forces(write(tmp_path, pair_table(levels=(4.0, 10.0))))


# -- from_arrays ---------------------------------------------------------------------------
def test_from_arrays_catches_unit_slips():
    z = np.linspace(-0.018, 0.018, 9)
    f = Muscle().pair_force(4 * BAR, z)
    with pytest.raises(DataError, match="look like bar; from_arrays takes Pa"):
        ForceData.from_arrays(np.full(9, 4.0), z, f)
    with pytest.raises(DataError, match="look like mm; from_arrays takes metres"):
        ForceData.from_arrays(np.full(9, 4 * BAR), z * 1e3, f)
    with pytest.raises(DataError, match="different lengths"):
        ForceData.from_arrays(np.full(8, 4 * BAR), z, f)


@st.composite
def force_sets(draw):
    """Random valid force tests: 2–4 levels, pair or single curves, ≥ 5 rows at ≥ 3 z each."""
    tenths = draw(st.lists(st.integers(2, 79), min_size=2, max_size=4, unique=True))
    levels = sorted(t / 10.0 for t in tenths)
    p, z, f, m, b = [], [], [], [], []
    for level in levels:
        muscle = draw(st.sampled_from([0, 1, 2]))
        zs = draw(st.lists(st.integers(-400, 400), min_size=5, max_size=12, unique=True))
        for zi in zs:
            z_m = zi * 1e-4
            wander = draw(st.floats(-0.004, 0.004))
            p.append((level + wander) * BAR)
            z.append(z_m)
            if muscle == 0:
                f.append(1e4 * level * z_m + draw(st.floats(-1.0, 1.0)))
            else:
                f.append(draw(st.floats(0.0, 2000.0)))
            m.append(muscle)
            b.append(draw(st.sampled_from(["", "loading", "unloading"])))
    return [np.array(v) for v in (p, z, f)] + [np.array(m), np.array(b, dtype=object)]


@given(force_sets())
def test_from_arrays_to_frame_round_trip(arrays):
    p, z, f, m, b = arrays
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        data = ForceData.from_arrays(p, z, f, muscle=m, branch=b)
        back = ForceData.from_frame(data.to_frame())
    np.testing.assert_allclose(back.pressure, p, rtol=1e-12)
    np.testing.assert_allclose(back.z, z, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(back.force, f)
    np.testing.assert_array_equal(back.muscle, m)
    assert back.branch.tolist() == b.tolist()
    # curves partition the rows, one per (muscle, level), and levels sit on the drawn ones
    masks = [mask for *_, mask in back.curves()]
    assert np.all(np.sum(masks, axis=0) == 1)
    assert len(back.pressure_levels_bar) == len({round(v / BAR, 1) for v in p})


def test_csv_round_trip_through_the_file(tmp_path):
    data = read_pam_forces(SHIPPED)
    path = tmp_path / "copy.csv"
    csvio.write_commented_csv(path, data.to_frame(), data.geometry_meta(), float_format="%.17g")
    again = read_pam_forces(path)
    for name in ("pressure", "z", "force", "muscle"):
        np.testing.assert_array_equal(getattr(again, name), getattr(data, name))
    assert again.branch.tolist() == data.branch.tolist() and again.geometry == data.geometry


def test_plot_returns_a_figure():
    import matplotlib.pyplot as plt

    fig = read_pam_forces(SHIPPED).plot()
    assert len(fig.axes) == 3
    plt.close(fig.figure)
