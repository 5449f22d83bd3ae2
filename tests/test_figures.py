"""Figure functions: the right axes and curves on small inputs, and the shared style."""

from __future__ import annotations

from types import SimpleNamespace

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest

from pamident.errors import UsageError
from pamident.muscle.models import Muscle
from pamident.paper import PAPER_TABLE1
from pamident.plotting import figures
from pamident.seat.controller import PROFILES, get_profile
from pamident.seat.passive import PassiveParams
from pamident.units import BAR


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def test_styled_restores_only_its_keys_and_keeps_interactive_mode():
    before = matplotlib.rcParams["font.size"]
    was = matplotlib.is_interactive()
    try:
        matplotlib.interactive(False)
        with figures.styled():
            assert matplotlib.rcParams["font.size"] == figures.STYLE["font.size"]
            matplotlib.interactive(True)   # what the inline backend does when it loads
        assert matplotlib.is_interactive()
        assert matplotlib.rcParams["font.size"] == before
    finally:
        matplotlib.interactive(was)


def test_controller_colours_fixed_and_distinct():
    cols = [figures.controller_style(n)["color"] for n in ("atmega328p", "crio9074", "passive")]
    assert len(set(cols)) == 3
    assert figures.controller_style("atmega328p") == figures.controller_style("atmega328p", 5)
    assert figures.controller_style("my_board", 3)["color"] == "C3"


def test_table1_reads_the_profiles_the_simulator_uses():
    table = figures.table1_controllers()
    assert list(table.columns) == ["Atmega328p", "CompactRIO-9074", "source"]
    assert set(PAPER_TABLE1) <= set(table.index)
    a, c = PROFILES["atmega328p"], PROFILES["crio9074"]
    assert table.loc["loop rate", "Atmega328p"] == f"{a.rate:g} Hz"
    assert table.loc["loop rate", "CompactRIO-9074"] == f"{c.rate:g} Hz"
    assert table.loc["processor", "source"] == "paper Table 1"
    assert table.loc["loop rate", "source"] == "simulator (assumed)"
    assert f"{a.adc_bits}-bit ADC" in table.loc["input chain", "Atmega328p"]
    # a what-if profile changes the table: the values are read, not typed in
    what_if = figures.table1_controllers(atmega=get_profile("atmega328p", rate=500.0, adc_bits=12))
    assert what_if.loc["loop rate", "Atmega328p"] == "500 Hz"
    assert "12-bit ADC" in what_if.loc["input chain", "Atmega328p"]
    assert what_if.loc["mean input-to-output delay", "Atmega328p"] == "3 ms"


def test_fig2_passive_reuses_the_fit_plot():
    from pamident.identification.passive import fit_passive
    from pamident.seat.synthetic import synthesize_passive_loop

    loop, _ = synthesize_passive_loop(seed=3, speeds=(0.005, 0.05), fs=25.0)
    fit = fit_passive(loop)
    fig = figures.fig2_passive(fit)
    assert isinstance(fig, matplotlib.figure.Figure)
    assert len([ax for ax in fig.axes if ax.get_label() != "<colorbar>"]) == 3
    assert "kN/m" in fig._suptitle.get_text()
    with pytest.raises(UsageError):
        figures.fig2_passive(object())


def _force_data(pressures_bar=(2.0, 5.0, 8.0), isobars=True):
    from pamident.muscle.forcedata import ForceData

    m = Muscle()
    z = np.linspace(-0.015, 0.015, 13)
    p_all, z_all, f_all, mus = [], [], [], []
    for p in pressures_bar:
        pg = np.full_like(z, p * BAR)
        p_all.append(pg)
        z_all.append(z)
        f_all.append(m.pair_force(pg, z))
        mus.append(np.zeros(z.size))
        if isobars:
            for k in (1, 2):
                p_all.append(pg)
                z_all.append(z)
                f_all.append(m.single_force(k, pg, z))
                mus.append(np.full(z.size, k))
    rng = np.random.default_rng(0)
    f = np.concatenate(f_all)
    return ForceData.from_arrays(np.concatenate(p_all), np.concatenate(z_all),
                                 f + rng.normal(0, 0.5, f.size), muscle=np.concatenate(mus))


@pytest.mark.parametrize("isobars", [True, False])
def test_fig3_active_bars_per_pressure(isobars):
    from pamident.identification.muscle import fit_muscle

    fit = fit_muscle(_force_data(isobars=isobars), starts=1)
    fig = figures.fig3_active(fit)
    left, right = fig.subfigs
    assert len([ax for ax in left.axes]) == (4 if isobars else 2)
    ax_err, ax_rms = right.axes
    assert len(ax_err.patches) == 3 and len(ax_rms.patches) == 3
    heights = sorted(100 * r["max_relative_error"] for r in fit.per_pressure)
    assert sorted(p.get_height() for p in ax_err.patches) == pytest.approx(heights)
    assert any(np.allclose(line.get_ydata(), 10.0) for line in ax_err.lines)   # the paper's bound


def test_model_errors_one_line_per_model():
    from pamident.identification.muscle import compare_models

    table = compare_models(_force_data(), models=["exponential", "tondu_lopez"], starts=1)
    fig = figures.model_errors(table.attrs["fits"])
    ax = fig.axes[0]
    assert len(ax.lines) == 3 and ax.get_yscale() == "log"
    with pytest.raises(UsageError):
        figures.model_errors({})


def test_fig4_pressure_maps_from_muscle_or_map():
    from pamident.seat.pressure_map import pressure_map

    small = pressure_map(Muscle(), force=np.linspace(0, 400, 9), z=np.linspace(-0.018, 0.018, 7))
    fig = figures.fig4_pressure_maps(small)
    mains = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(mains) == 2
    assert all(ax.collections for ax in mains)                          # filled contours
    assert len(figures.fig4_pressure_maps(Muscle()).axes) == len(fig.axes)
    with pytest.raises(UsageError):
        figures.fig4_pressure_maps("EM3")


def test_fig13_rows_per_class_with_target_and_tolerance():
    from pamident.signals.excitation import synthesize

    recs = [synthesize(n, duration=30.0, fs=100.0, seed=1) for n in ("EM3", "EM6")]
    fig = figures.fig13_excitations(recs, resolution=0.5)
    assert len(fig.axes) == 4
    for row, rec in enumerate(recs):
        ax_t, ax_f = fig.axes[2 * row], fig.axes[2 * row + 1]
        assert rec.name in ax_t.get_title(loc="left")
        target = ax_f.lines[0]
        f = target.get_xdata()
        assert np.allclose(target.get_ydata(), rec.target(f))          # the target G(f) itself
        assert len(ax_f.collections) == 1                               # the tolerance band
        assert ax_f.get_xlim()[1] > rec.band[1]
    with pytest.raises(UsageError):
        figures.fig13_excitations([])


def _fake_results(classes=("EM3", "EM6"), controllers=("atmega328p", "crio9074", "passive"),
                  fs=200.0, duration=60.0):
    """Stand-in simulation results: body = gain × platform, so Tp = gain exactly."""
    t = np.arange(int(duration * fs)) / fs
    rng = np.random.default_rng(1)
    out = {}
    gains = {"atmega328p": 0.5, "crio9074": 0.4, "passive": 1.5}
    for cls in classes:
        plat = rng.normal(size=t.size)
        out[cls] = {c: SimpleNamespace(time=t, platform_acc=plat, body_acc=gains[c] * plat,
                                       z=0.01 * np.sin(t) * gains[c], fs=fs,
                                       passive=PassiveParams(), source={"band": (1.0, 20.0)})
                    for c in controllers}
    return out, gains


def test_fig14_overlays_controllers_per_class():
    results, gains = _fake_results()
    fig = figures.fig14_time_histories(results, window=(5.0, 10.0))
    assert len(fig.axes) == 4
    ax_a, ax_z = fig.axes[0], fig.axes[1]
    assert len(ax_a.lines) == 2                                # Atmega328p and cRIO only
    # the cRIO is drawn first, solid and wide; the Atmega on top, dashed: both stay visible
    assert [ln.get_label() for ln in ax_a.lines] == [figures.CONTROLLERS["crio9074"]["label"],
                                                     figures.CONTROLLERS["atmega328p"]["label"]]
    crio, atm = ax_a.lines
    assert atm.get_color() == figures.CONTROLLERS["atmega328p"]["color"]
    assert atm.get_zorder() > crio.get_zorder() and atm.get_linestyle() == "--"
    assert crio.get_linewidth() > atm.get_linewidth()
    assert not any(ax.get_legend() for ax in fig.axes) and fig.legends   # legend below the panels
    x = ax_a.lines[0].get_xdata()
    assert x.min() >= 5.0 and x.max() <= 10.0
    zb_lines = [ln for ln in ax_z.lines if np.allclose(np.abs(ln.get_ydata()), 18.0)]
    assert len(zb_lines) == 2                                  # ± bumper onset in mm
    with pytest.raises(UsageError):
        figures.fig14_time_histories({"EM3": {"ideal": results["EM3"]["passive"]}})
    with pytest.raises(UsageError):
        figures.fig14_time_histories([])


def test_fig15_tp_equals_the_body_to_platform_gain():
    results, gains = _fake_results()
    fig = figures.fig15_spectra(results, resolution=1.0)
    assert len(fig.axes) == 4
    ax_p, ax_t = fig.axes[0], fig.axes[1]
    assert len(ax_t.lines) == 4                                 # 3 controllers + Tp = 1 line
    by_label = {v["label"]: k for k, v in figures.CONTROLLERS.items()}
    # drawn bottom to top: passive, cRIO, Atmega (draw_order)
    assert [by_label[ln.get_label()] for ln in ax_t.lines[:3]] == ["passive", "crio9074",
                                                                    "atmega328p"]
    assert not any(ax.get_legend() for ax in fig.axes) and fig.legends   # no curve under a legend
    for line in ax_t.lines[:3]:
        name = by_label[line.get_label()]
        y = np.asarray(line.get_ydata(), float)
        f = np.asarray(line.get_xdata(), float)
        inside = np.isfinite(y)
        assert inside.any() and np.all((f[inside] >= 1.0) & (f[inside] <= 20.0))
        assert np.allclose(y[inside], gains[name], rtol=1e-6)
        assert line.get_color() == figures.CONTROLLERS[name]["color"]
    assert len(ax_p.lines) == 4                                 # platform + 3 bodies
    spectra = figures.spectra_of(results, resolution=1.0)
    again = figures.fig15_spectra(spectra)                      # precomputed Transmissibility
    assert len(again.axes) == 4


def test_gain_map_marks_the_minimum_and_needs_a_full_grid():
    import pandas as pd

    ka1, ka2 = [0.0, 600.0, 1200.0], [0.0, 900.0]
    rows = [{"ka1": a, "ka2": b, "seat": (a - 600.0) ** 2 + b, "max_abs_z_mm": a / 100}
            for a in ka1 for b in ka2]
    fig = figures.gain_map(pd.DataFrame(rows))
    mains = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(mains) == 2
    ring = next(ln for ln in mains[0].lines if ln.get_marker() == "o")
    assert (ring.get_xdata()[0], ring.get_ydata()[0]) == (1, 0)   # grid index of the minimum
    assert [t.get_text() for t in mains[0].get_xticklabels()] == ["0", "600", "1200"]
    with pytest.raises(UsageError):
        figures.gain_map(pd.DataFrame(rows[:-1]))                     # a hole in the grid
    with pytest.raises(UsageError):
        figures.gain_map(pd.DataFrame(rows).drop(columns="seat"))


def test_what_if_one_panel_per_change():
    import pandas as pd

    table = pd.DataFrame({"change": ["ADC bits"] * 3 + ["latency"] * 2,
                          "value": [8, 10, 12, 1, 2], "seat": [1.1, 1.0, 1.0, 1.0, 1.2]})
    fig = figures.what_if(table, baseline=1.0)
    assert len(fig.axes) == 2
    assert list(fig.axes[0].lines[0].get_ydata()) == [1.1, 1.0, 1.0]
    with pytest.raises(UsageError):
        figures.what_if(table.drop(columns="value"))
