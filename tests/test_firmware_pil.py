"""The firmware itself: host build and avr-gcc build run in simavr, against the Python twin.

Needs the Debian packages gcc-avr avr-libc simavr libsimavr-dev (README, "Firmware");
without them the module is skipped with one line saying so.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from pamident.firmware.build import DEBIAN_PACKAGES, missing_tools

_MISSING = missing_tools()
if _MISSING:
    pytest.skip(f"firmware toolchain missing ({', '.join(_MISSING)}): apt-get install "
                f"{DEBIAN_PACKAGES}", allow_module_level=True)

from pamident.firmware import timing  # noqa: E402
from pamident.firmware.build import build, run_host  # noqa: E402
from pamident.firmware.measure import closed_loop, variant_report  # noqa: E402
from pamident.firmware.pil import test_vector as make_vector  # noqa: E402
from pamident.firmware.twin import Twin  # noqa: E402

ALL_Z, ALL_V = (a.ravel() for a in np.meshgrid(np.arange(1024), np.arange(1024), indexing="ij"))


@pytest.fixture(scope="module")
def fw(tmp_path_factory):
    return build(tmp_path_factory.mktemp("fw"))


@pytest.fixture(scope="module")
def vector():
    return make_vector(1024, seed=7)


@pytest.fixture(scope="module")
def reports(fw, vector):
    return {v: variant_report(fw, v, *vector) for v in ("expf", "table")}


@pytest.mark.parametrize("variant", ["expf", "table"])
def test_host_build_is_bit_exact_with_the_twin_on_every_input(fw, variant):
    # the same C, built for the host (correctly rounded expf): all 1024 × 1024 readings
    h1, h2 = run_host(fw.host[variant], ALL_Z, ALL_V)
    twin = Twin(variant, table=fw.table_header if variant == "table" else None)
    t1, t2 = twin.step(ALL_Z, ALL_V)
    np.testing.assert_array_equal(h1, t1)
    np.testing.assert_array_equal(h2, t2)


def test_table_firmware_in_simavr_is_bit_exact_with_the_twin(reports):
    r = reports["table"]
    assert r["steps"] == 1024 and r["mismatches"] == 0 and r["max_dac_code_error"] == 0


def test_expf_firmware_differs_only_where_avr_libc_expf_rounds_otherwise(reports):
    r = reports["expf"]
    assert r["max_dac_code_error"] <= 1 and r["mismatches"] <= 3
    for d in r["mismatch_detail"]:
        value = next(u for u in d["twin_unrounded"] if u is not None)
        assert abs(value - round(value)) < 1e-3  # on a rounding boundary, nowhere else
    assert r["model_max_code_error"] <= 2  # and within a code or two of the float64 model


def test_cycle_counts_are_the_firmwares(reports):
    for r in reports.values():
        # two conversions of 13 ADC clocks at F_CPU/128, plus a few instructions
        assert 2 * 13 * 128 <= r["adc_cycles"] <= 2 * 13 * 128 + 100
        assert r["measured_rate_Hz"] == pytest.approx(1000.0)
        assert r["overruns"] == 0 and r["loop_cycles_max"] < 16000
        assert r["cycles_per_step_min"] < 1200 < r["cycles_per_step"]  # set level vs inverse
    # the table saves the expf, not the divisions of its interpolation
    assert reports["table"]["cycles_per_step"] < reports["expf"]["cycles_per_step"]


def test_committed_timing_agrees_with_a_fresh_measurement(fw, reports):
    data = timing.load_timing()
    for v, r in reports.items():
        committed = data["variants"][v]
        # a shorter vector finds a maximum at most as high, and not much lower
        assert 0.9 * committed["cycles_per_step"] <= r["cycles_per_step"] <= committed["cycles_per_step"]
        assert r["adc_cycles"] == committed["adc_cycles"]
        if fw.tools.get("avr-gcc") == data["produced_by"].get("avr-gcc"):
            assert r["flash_bytes"] == committed["flash_bytes"]
    assert data["profile"]["rate_Hz"] <= reports["expf"]["max_loop_rate_Hz"]


def test_flash_budget(fw):
    assert fw.flash_bytes["table"] <= 16 * 1024
    assert fw.flash_bytes["table"] - fw.flash_bytes["expf"] > fw.table.flash_bytes - 1024


def test_closed_loop_on_the_chip_matches_the_twin(fw):
    c = closed_loop(fw, 1.0)
    assert c["samples"] >= 1000
    assert c["max_dac_code_difference"] <= 1 and c["dac_steps_differing"] <= 5
    assert c["body_aw_mps2"]["chip"] == pytest.approx(c["body_aw_mps2"]["twin"], rel=1e-3)


def test_cli_json_contract(run_cli, tmp_path):
    out = tmp_path / "fw.json"
    code, stdout, err = run_cli("firmware", "--steps", "1000", "--json", out)
    assert code == 0, err
    data = json.loads(out.read_text())
    for key in ("steps", "mismatches", "max_dac_code_error", "cycles_per_step", "f_cpu_Hz",
                "max_loop_rate_Hz", "flash_bytes", "ram_bytes", "profile_rate_Hz"):
        assert isinstance(data[key], (int, float)) and not isinstance(data[key], bool), key
    assert data["steps"] == 1000 and data["f_cpu_Hz"] == 16_000_000
    assert set(data["variants"]) == {"table"}
    assert "mismatches" in stdout
