"""The plotting layer: matplotlib only in ``pamident.plotting``, one form for every plot.

* No module outside ``pamident/plotting`` imports matplotlib, at module level or inside a
  function (an AST scan of ``src/pamident``). ``pamident/cli`` may import
  ``matplotlib.figure`` only: it asks matplotlib which figure formats it can write and
  saves the figures it is handed, it draws nothing.
* Every public ``*_plot`` function of the plotting modules has the form
  ``f(data, *, ax=None, **style)``, draws into the axes it is given, and returns a
  :class:`pamident.plotting.PamPlot`; the other public functions decorate an axes they
  take first. (``figures`` composes whole paper figures and returns Figures; ``style``
  holds the look itself.)
"""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
from pathlib import Path
from types import SimpleNamespace

import matplotlib.pyplot as plt
import numpy as np
import pytest

import pamident
import pamident.plotting
from pamident.errors import UsageError
from pamident.plotting import PamPlot

SRC = Path(pamident.__file__).resolve().parent

#: Modules still drawing their own figures, with the reason; remove an entry when the
#: module's figure has moved to pamident.plotting (the scan fails on stale entries).
ALLOWED: dict[str, str] = {}

#: Plotting modules whose plot functions have no example below yet, with the reason.
PENDING: dict[str, str] = {}

#: Plotting modules that are not plot-function modules: ``firmwareplot`` composes whole
#: figures of notebook 09 (Figures, like ``figures``), it has no axes-level plot functions.
NOT_PLOT_MODULES = {"pamident.plotting.style", "pamident.plotting.figures",
                    "pamident.plotting.firmwareplot"}


def _matplotlib_imports(path: Path) -> list[tuple[int, str]]:
    """(line, module) of every import of matplotlib in a file, wherever it stands."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        else:
            continue
        found += [(node.lineno, n) for n in names
                  if n == "matplotlib" or n.startswith("matplotlib.")]
    return found


def _library_files():
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).as_posix()
        if not rel.startswith("plotting/"):
            yield rel, path


def test_scan_finds_imports_in_functions_too(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("import os\n\ndef f():\n    from matplotlib import pyplot as plt\n"
                     "    import matplotlib.ticker, numpy\n")
    assert _matplotlib_imports(probe) == [(4, "matplotlib"), (5, "matplotlib.ticker")]


def test_no_computation_module_imports_matplotlib():
    offenders = []
    for rel, path in _library_files():
        if rel.startswith("cli/") or rel in ALLOWED:
            continue
        offenders += [f"{rel}:{line}: import {name}" for line, name in _matplotlib_imports(path)]
    assert not offenders, "matplotlib outside pamident.plotting:\n" + "\n".join(offenders)


def test_allow_list_is_not_stale():
    stale = [rel for rel in ALLOWED if not _matplotlib_imports(SRC / rel)]
    assert not stale, f"{stale} no longer import matplotlib: remove them from ALLOWED"


def test_cli_only_asks_matplotlib_for_its_file_formats():
    drawing = [f"{rel}:{line}: {name}" for rel, path in _library_files() if rel.startswith("cli/")
               for line, name in _matplotlib_imports(path) if name != "matplotlib.figure"]
    assert not drawing, drawing


# -- the plot functions ------------------------------------------------------------------

def _plot_modules():
    for info in pkgutil.iter_modules(pamident.plotting.__path__, "pamident.plotting."):
        if info.name not in NOT_PLOT_MODULES and not info.name.rsplit(".", 1)[1].startswith("_"):
            yield importlib.import_module(info.name)


def _public_functions():
    for mod in _plot_modules():
        for name in getattr(mod, "__all__", ()):
            obj = getattr(mod, name)
            if inspect.isfunction(obj):
                yield mod.__name__, name, obj


FUNCTIONS = list(_public_functions())
PLOTS = [(m, n, f) for m, n, f in FUNCTIONS if n.endswith("_plot")]


def test_there_are_plot_functions():
    assert {n for _, n, _ in PLOTS} >= {"spectrum_plot", "analysis_plot", "excitation_plot",
                                        "simulation_plot", "pressure_map_plot"}


@pytest.mark.parametrize("module, name, func", PLOTS, ids=[n for _, n, _ in PLOTS])
def test_plot_signature(module, name, func):
    params = list(inspect.signature(func).parameters.values())
    assert params[0].kind == params[0].POSITIONAL_OR_KEYWORD, f"{name}: data comes first"
    ax = inspect.signature(func).parameters.get("ax")
    assert ax is not None and ax.kind == ax.KEYWORD_ONLY and ax.default is None, \
        f"{name} must take ax=None as a keyword"
    assert params[-1].kind == params[-1].VAR_KEYWORD, f"{name} must take **style"


@pytest.mark.parametrize("module, name, func",
                         [f for f in FUNCTIONS if not f[1].endswith("_plot")],
                         ids=[n for _, n, _ in FUNCTIONS if not n.endswith("_plot")])
def test_other_public_functions_decorate_a_given_axes(module, name, func):
    first = next(iter(inspect.signature(func).parameters))
    assert first == "ax", f"{module}.{name}: not a *_plot function, so it must take ax first"


# small data for each plot function, and how many axes it draws on

def _spectral():
    from pamident.signals.spectral import analyze

    rng = np.random.default_rng(0)
    x = rng.standard_normal(2048)
    return analyze(None, x, np.convolve(x, [0.5, 0.3, 0.2], mode="same"), fs=64.0,
                   resolution=1.0)


def _excitation():
    from pamident.signals.excitation import synthesize

    return synthesize("EM5", 10.0, 100.0, seed=1)


def _simulation(gain=0.5, name="atmega328p"):
    from pamident.seat.controller import get_profile
    from pamident.seat.passive import PassiveParams

    t = np.arange(500) / 100.0
    a = np.sin(2 * np.pi * t)
    return SimpleNamespace(time=t, platform_acc=a, body_acc=gain * a, z=0.01 * a,
                           p1=2e5 + 1e5 * a, p2=2e5 - 1e5 * a, u1=2 + a, u2=2 - a, fs=100.0,
                           passive=PassiveParams(), profile=get_profile(name))


def _pressure_map():
    from pamident.seat.pressure_map import pressure_map

    return pressure_map(force=np.linspace(0, 600, 7), z=np.linspace(-0.018, 0.018, 5))


def _report_build():
    ok = SimpleNamespace(name="01_first", elapsed=3.2, ok=True, figures=[1, 2], failure=None)
    bad = SimpleNamespace(name="02_second", elapsed=1.1, ok=False, figures=[],
                          failure=SimpleNamespace(cell=4))
    return SimpleNamespace(runs=[ok, bad], elapsed=3.5, jobs=2, cache=True)


def _force_data():
    from pamident.muscle.forcedata import read_pam_forces

    return read_pam_forces(Path(__file__).resolve().parents[1] / "data" / "pam_forces.csv")


def _muscle_fit():
    from pamident.identification.muscle import fit_muscle

    return fit_muscle(_force_data(), starts=0)


def _passive_fit():
    from pamident.identification.passive import fit_passive
    from pamident.seat.synthetic import synthesize_passive_loop

    loop, _ = synthesize_passive_loop(seed=3, speeds=(0.005, 0.05), fs=25.0)
    return fit_passive(loop)


def _identification():
    t = np.arange(800) / 100.0
    a = np.sin(2 * np.pi * 1.5 * t) + 0.3 * np.sin(2 * np.pi * 4.0 * t)
    series = {"time": t, "platform_acc": a, "body_acc": 0.8 * a, "body_acc_sim": 0.78 * a,
              "z": 0.01 * a, "z_sim": 0.0102 * a}
    return SimpleNamespace(series=series, validation_series=series, values={"zb": 0.012})


def _arithmetic_table():
    import pandas as pd

    return pd.DataFrame({"max_error_mbar": [0.2, 40.0, 0.01], "rms_error_mbar": [0.1, 5.0, 0.005],
                         "flash_bytes": [2828.0, 8126.0, np.nan],
                         "cycles_per_step": [6142.0, 5162.0, np.nan],
                         "max_loop_rate_Hz": [1327.0, 1444.0, 2000.0]},
                        index=["firmware, expf", "firmware, table", "cRIO-9074"])


def _resolution_study():
    import pandas as pd

    return pd.DataFrame({"table_bytes": [1400.0, 5500.0], "max_code_error": [900.0, 274.0],
                         "rms_code_error": [30.0, 8.0], "body_aw_change_pct": [-0.14, -0.03]},
                        index=["11 x 21", "27 x 51"])


def _sweep_rows():
    import pandas as pd

    rng = np.random.default_rng(4)
    n = 12
    return pd.DataFrame({"excitation": ["EM3"] * n + ["EM5"] * n,
                         "ka1": np.tile(np.linspace(0, 2000, n), 2),
                         "seat": rng.uniform(0.4, 1.2, 2 * n),
                         "max_abs_z_mm": rng.uniform(10, 22, 2 * n),
                         "peak_air_power_W": rng.uniform(20, 150, 2 * n)})


def _mc_bands():
    import pandas as pd

    index = pd.MultiIndex.from_tuples([("EM3", "600/900"), ("EM3", "1200/900"),
                                       ("EM5", "600/900"), ("EM5", "1200/900")],
                                      names=["excitation", "gains"])
    cols = {}
    for q, shift in (("q05", -0.05), ("q50", 0.0), ("q95", 0.05)):
        cols[f"seat_{q}"] = np.array([1.0, 0.8, 0.7, 0.6]) + shift
        cols[f"max_abs_z_mm_{q}"] = np.array([20.0, 18.0, 15.0, 14.0]) + 10 * shift
    return pd.DataFrame(cols, index=index)


def _sensitivity():
    import pandas as pd

    m = np.array([55.0, 70.0, 90.0, 110.0])
    return pd.DataFrame({"excitation": ["EM5"] * 4, "m1": m, "ka1": 10 * m, "ka2": 12 * m,
                         "seat": 0.5 + m / 1000})


def _ledger_table():
    import pandas as pd

    return pd.DataFrame({"paper": ["almost ±20 mm", "31.9 W"], "pamident": ["21 mm", "9 W"],
                         "verdict": ["reproduced", "not"]}, index=["em3_travel", "air_power_em6"])


def _calibration_history():
    return [{"stage": "screen", "loss": 20.0}, {"stage": "screen", "loss": 14.0},
            {"stage": "local", "loss": 12.0}, {"stage": "local", "loss": 11.0}]


def _ka2_tables():
    import pandas as pd

    ka2 = [0.0, 900.0, 10000.0]
    lin = {(c, tau): pd.DataFrame({"z_rms_mm": [7.0, 7.2, 8.0 if tau else 6.0]},
                                  index=pd.Index(ka2, name="ka2_N_per_m"))
           for c in ("EM3", "EM5") for tau in (0.03, 0.0)}
    return lin


def _muscle():
    from pamident.muscle.models import Muscle

    return Muscle()


def _buffers():
    from pamident.seat.passive import PassiveParams

    return PassiveParams()


EXAMPLES = {
    "pareto_plot": (_sweep_rows, 2),
    "band_plot": (_mc_bands, 2),
    "sensitivity_plot": (lambda: _sensitivity(), 3),
    "arithmetic_plot": (_arithmetic_table, 4),
    "resolution_plot": (_resolution_study, 2),
    "identification_plot": (_identification, 4),
    "claims_plot": (_ledger_table, 1),
    "calibration_history_plot": (_calibration_history, 1),
    "ka2_plot": (_ka2_tables, 2),
    "mounting_plot": (_muscle, 1),
    "buffer_plot": (_buffers, 1),
    "force_data_plot": (_force_data, 3),
    "muscle_fit_plot": (_muscle_fit, 4),
    "passive_fit_plot": (_passive_fit, 3),
    "timing_plot": (_report_build, 1),
    "spectrum_plot": (lambda: _spectral().transmissibility.psd_body, 1),
    "tp_plot": (lambda: _spectral().transmissibility, 1),
    "transmissibility_plot": (lambda: _spectral().transmissibility, 3),
    "analysis_plot": (_spectral, 4),
    "excitation_history_plot": (_excitation, 1),
    "excitation_psd_plot": (_excitation, 1),
    "excitation_plot": (_excitation, 3),
    "simulation_plot": (_simulation, 4),
    "histories_plot": (lambda: {"atmega328p": _simulation(), "crio9074": _simulation(0.4)}, 2),
    "pressure_map_plot": (_pressure_map, 2),
}


def test_every_plot_function_has_an_example():
    missing = [f"{m}.{n}" for m, n, _ in PLOTS if n not in EXAMPLES and m not in PENDING]
    assert not missing, f"add examples for {missing}"


@pytest.mark.parametrize("module, name, func", PLOTS, ids=[n for _, n, _ in PLOTS])
def test_plot_draws_into_the_given_axes_and_returns_a_pamplot(module, name, func):
    if name not in EXAMPLES:
        pytest.skip(PENDING.get(module, "no example"))
    make, n_axes = EXAMPLES[name]
    data = make()
    fig, grid = plt.subplots(1, n_axes + 1, squeeze=False)   # one axes more than needed
    try:
        axes = list(grid[0, :n_axes])
        handle = func(data, ax=axes if n_axes > 1 else axes[0])
        assert isinstance(handle, PamPlot)
        assert handle.figure is fig
        assert all(ax in handle.axes for ax in axes)
        assert not grid[0, -1].has_data(), f"{name} drew outside the axes it was given"
        assert any(ax.has_data() for ax in axes)
        assert all(isinstance(v, list) for v in handle.lines.values())
        with pytest.raises(UsageError, match=f"needs {n_axes} axes"):
            func(data, ax=list(grid[0]))
    finally:
        plt.close(fig)
    alone = func(data)                                         # and on a figure of its own
    try:
        assert isinstance(alone, PamPlot) and alone.figure is not fig
        assert len([a for a in alone.axes if a.has_data()]) >= min(n_axes, 1)
    finally:
        alone.close()
