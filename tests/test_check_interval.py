"""Interval proofs inside ``symfactor check`` (proofs/interval_claims.py, registry method ``interval``).

Routes compared: the claim's verdict with the real ball-arithmetic prover against the same claim
with the prover handed a box shifted off the fixed point (Krawczyk must then fail and the claim
fall back to its numeric ``confirmed`` verdict, with the reason, and the run exit 1 because the
declared verdict is ``proved``); the JSON report's ``method`` is the one that decided the verdict.
"""

import json

import mpmath
import pytest

import symfactor.proofs.prove as prove_mod
from symfactor.proofs.interval_claims import upgrade
from symfactor.proofs.registry import METHODS, ClaimResult, clear_cache, get_claim, run_claims
from symfactor.proofs.report import to_json, to_markdown

CID = "appC.def6-symmetric"  # the k = 1 fixed point: one MPFR solve and one (neutral-case) proof


@pytest.fixture
def fresh_proofs():
    clear_cache("interval")
    yield
    clear_cache("interval")


def test_interval_is_a_method_and_a_result_may_name_it():
    assert "interval" in METHODS
    assert ClaimResult("proved", method="interval").method == "interval"
    with pytest.raises(ValueError, match="method"):
        ClaimResult("proved", method="ball")


def test_proved_claim_reports_method_interval_in_json(fresh_proofs):
    assert get_claim(CID).expect == "proved" and get_claim(CID).method == "numeric"
    rep = run_claims(30, claims=[get_claim(CID)])
    (o,) = rep.outcomes
    assert o.result.verdict == "proved", o.result.note
    c = json.loads(to_json(rep))["claims"][0]
    assert c["method"] == "interval" and c["verdict"] == "proved" and c["as_expected"]
    # the theorem and its certificates are in the note; the numeric evidence is kept, marked as such
    assert "Krawczyk K(X) inside X" in c["note"] and "R1(X)" in c["note"]
    assert "Confirmed numerically (evidence, not part of the proof)" in c["note"]
    assert "| interval |" in to_markdown(rep)
    assert rep.exit_status == 0


def test_failed_proof_leaves_claim_confirmed_with_reason(fresh_proofs, monkeypatch):
    real = prove_mod.prove_fixed_point

    def shifted(model, policy, *, center=None, **kw):  # the MPFR centre moved by 1e-18: no fixed point in the box
        with mpmath.mp.workdps(40):
            center = [mpmath.mpf(center[0]) + mpmath.mpf("1e-18"), *center[1:]]
        return real(model, policy, center=center, **kw)

    monkeypatch.setattr(prove_mod, "prove_fixed_point", shifted)
    rep = run_claims(30, claims=[get_claim(CID)])
    (o,) = rep.outcomes
    c = rep.as_dict()["claims"][0]
    assert o.result.verdict == "confirmed" and c["method"] == "numeric"
    assert "Interval proof NOT obtained" in o.result.note and "Krawczyk: K(X) not inside X" in o.result.note
    assert o.unexpected and rep.exit_status == 1  # declared proved: a proof that stops working fails the run


def _proof(verdict="proved", **extra):
    return {"id": "g", "verdict": verdict, "reason": "why", "statement": "S", "seconds": 0.1, **extra}


def test_upgrade_needs_every_proof_and_the_extra_certificate():
    base = ClaimResult("confirmed", "p", "c", None, None, "numeric note")
    up = upgrade(base, [_proof(), _proof()], "the thing")
    assert (up.verdict, up.method) == ("proved", "interval") and "numeric note" in up.note
    one_fails = upgrade(base, [_proof(), _proof("not proved")], "the thing")
    assert (one_fails.verdict, one_fails.method) == ("confirmed", None) and "g: why" in one_fails.note
    cert = upgrade(base, [_proof()], "the thing", require=lambda p: (False, "no pair"))
    assert cert.verdict == "confirmed" and "no pair" in cert.note


def test_upgrade_does_not_overrule_refuted_numerics():
    bad = ClaimResult("refuted", None, None, None, None, "orbit grew")
    r = upgrade(bad, [_proof()], "the thing")
    assert r.verdict == "refuted" and r.method is None and "Interval proofs of the fixed points: proved" in r.note
