"""The claims ledger: every statement of the paper is data, and every one is evaluated.

The tests check that each claim is complete and gets a verdict with its numbers — not that
it passes: whether the simulated seat reproduces the paper is the ledger's finding, shown in
the report (notebook 11), not a property of the code.
"""

import json
from types import SimpleNamespace

import pytest
from result_protocol import assert_result_protocol

from pamident.errors import UsageError
from pamident.paper import claims
from pamident.paper.evidence import Evidence
from pamident.paper.measures import VERDICTS, Measurement


@pytest.fixture(scope="module")
def ledger():
    # short runs: the verdicts may differ from the 120 s ledger; what matters is that every
    # claim is measured; the fit-error claim gets a stand-in fit to spare the identification
    ev = Evidence(duration=12.0, seed=1, fit=SimpleNamespace(max_relative_error=0.042))
    return claims.evaluate(ev)


def test_every_claim_is_complete_data():
    ids = [c.id for c in claims.CLAIMS]
    assert len(ids) == len(set(ids)) >= 25
    for c in claims.CLAIMS:
        for name in ("quote", "where", "quantity", "paper", "tolerance"):
            assert getattr(c, name).strip(), f"{c.id}: empty {name}"
        assert callable(c.measure)
        assert c.quote == c.quote.strip() and "  " not in c.quote
    # the paper's numbers are in the ledger as the paper gives them
    assert claims.get_claim("air_power_em3").tol["target"] == 98.1
    assert claims.get_claim("air_power_em5").tol["target"] == 63.5
    assert claims.get_claim("air_power_em6").tol["target"] == 31.9
    assert "±20 mm" in claims.get_claim("em3_travel").quote
    with pytest.raises(UsageError):
        claims.get_claim("no_such_claim")


def test_every_claim_is_evaluated_with_a_verdict_numbers_and_a_reason(ledger):
    assert [c.id for c, _ in ledger.rows] == [c.id for c in claims.CLAIMS]
    for c, m in ledger.rows:
        assert m.verdict in VERDICTS, c.id
        assert m.values and m.text.strip(), c.id
        if m.verdict != "reproduced":
            assert m.reason.strip(), f"{c.id}: a {m.verdict} verdict needs its reason"
    n = ledger.counts()
    assert sum(n.values()) == len(claims.CLAIMS)
    s = ledger.summary()
    assert s["claims"] == len(claims.CLAIMS) and s["duration_s"] == 12.0


def test_ledger_table_json_and_result_protocol(ledger, tmp_path):
    frame = ledger.to_frame()
    assert list(frame.index) == [c.id for c in claims.CLAIMS]
    for col in ("statement", "where", "paper", "tolerance", "pamident", "verdict", "reason"):
        assert col in frame.columns
    doc = json.loads(json.dumps(ledger.to_dict(), default=float))
    assert doc["kind"] == "claims" and doc["evidence"]["duration_s"] == 12.0
    assert len(doc["claims"]) == len(claims.CLAIMS)
    assert "claims ledger:" in str(ledger)
    assert_result_protocol(ledger, tmp_path=tmp_path)
    back = claims.Ledger.from_dict(ledger.to_dict())
    assert back.to_frame().equals(frame)
    # a claim read back keeps its measure when the ledger knows it
    assert back.rows[0][0].measure is claims.CLAIMS[0].measure


def test_evidence_uses_the_cli_conventions():
    from pamident.signals.iso7096 import horizontal_level

    ev = Evidence(duration=2.0, seed=4)
    exc = ev.excitation("EM5")
    assert exc.seed == 4 and exc.scale == pytest.approx(horizontal_level("EM5"))
    run = ev.run("EM5", "atmega328p")
    assert run is ev.run("EM5", "atmega328p")            # memoised
    assert run.seed == 4 and run.seat.mounting == ev.seat.mounting
    # a gain set to the seat's own value is the unchanged seat: the same run
    assert ev.run("EM5", "atmega328p", ka2=ev.seat.gains.ka2) is run
    assert ev.run("EM5", "atmega328p", ka2=1e4) is not run
    ev2 = Evidence(duration=2.0, seed=4, levels={"EM5": 1.0})
    assert ev2.excitation("EM5").scale == 1.0


def test_measurement_rejects_an_unknown_verdict():
    with pytest.raises(UsageError):
        Measurement({"x": 1.0}, "1", "maybe")
