"""Tests of the claim registry: verdict validation, selection, the runner and exit status."""

import mpmath
import pytest

from symfactor.proofs import registry as reg
from symfactor.proofs.registry import (CheckContext, Claim, ClaimResult, Outcome, Report, all_claims, compare_printed,
                                       run_claim, run_claims, select)


def _claim(func, expect="confirmed", id="test.claim"):
    return Claim(id, "Test ref (1)", "a test statement", "numeric", func, expect)


def test_claim_result_refuses_unknown_verdict():
    with pytest.raises(ValueError, match="verdict"):
        ClaimResult("maybe")


def test_claim_refuses_unknown_method():
    with pytest.raises(ValueError, match="method"):
        Claim("x", "ref", "st", "guess", lambda ctx: None, "proved")


@pytest.mark.parametrize("expect", ["failed", "", "maybe", None])
def test_claim_refuses_an_undeclared_or_unexpectable_verdict(expect):
    with pytest.raises(ValueError, match="expect"):
        Claim("x", "ref", "st", "numeric", lambda ctx: None, expect)


def test_registration_requires_a_declared_verdict():
    with pytest.raises(TypeError, match="expect"):
        reg.claim("zz.no-expect", "ref", "st", "numeric")


def test_every_registered_claim_declares_its_verdict():
    claims = all_claims()
    assert claims and all(c.expect in reg.EXPECTABLE for c in claims)
    assert {c.expect for c in claims} == {"proved", "confirmed", "discrepancy", "refuted"}


def test_claim_result_stringifies_numbers_at_full_precision():
    with mpmath.mp.workdps(30):
        r = ClaimResult("confirmed", computed_value=mpmath.mpf(1) / 3)
    assert r.computed_value.startswith("0.33333333333333333333333333")


def test_exception_in_a_check_becomes_failed_with_the_error_named():
    def boom(ctx):
        raise ZeroDivisionError("division by zero in the check")

    o = run_claim(_claim(boom), CheckContext(30))
    assert o.result.verdict == "failed"
    assert "ZeroDivisionError" in o.result.note and o.unexpected


def test_a_check_returning_the_wrong_type_fails():
    o = run_claim(_claim(lambda ctx: 42), CheckContext(30))
    assert o.result.verdict == "failed" and "ClaimResult" in o.result.note


@pytest.mark.parametrize("verdict, expect, unexpected", [
    ("proved", "proved", False), ("confirmed", "confirmed", False), ("discrepancy", "discrepancy", False),
    ("refuted", "refuted", False),
    # a printed number no longer reproduced (confirmed -> discrepancy) and a discrepancy that vanished both fail
    ("discrepancy", "confirmed", True), ("confirmed", "discrepancy", True),
    ("refuted", "confirmed", True), ("confirmed", "refuted", True), ("proved", "confirmed", True),
    ("failed", "refuted", True), ("failed", "confirmed", True),
])
def test_unexpected_outcomes_decide_the_exit_status(verdict, expect, unexpected):
    o = Outcome(_claim(lambda ctx: None, expect), ClaimResult(verdict), 0.0)
    assert o.unexpected is unexpected
    rep = Report(30, (o,), 0.1)
    assert rep.exit_status == (1 if unexpected else 0)
    d = rep.as_dict()
    assert d["claims"][0]["expected"] == expect and d["claims"][0]["verdict"] == verdict
    assert d["claims"][0]["as_expected"] is (not unexpected)
    assert d["unexpected"] == (["test.claim"] if unexpected else [])


def test_context_runs_checks_at_the_requested_precision_and_restores_it():
    seen = []
    run_claim(_claim(lambda ctx: seen.append(mpmath.mp.dps) or ClaimResult("proved")), CheckContext(47))
    assert seen == [47] and mpmath.mp.dps == 15


def test_context_refuses_low_precision():
    with pytest.raises(ValueError, match="dps"):
        CheckContext(8)


def test_cached_computes_once_per_precision():
    calls = []
    ctx = CheckContext(30)
    f = lambda a: calls.append(a) or a * 2  # noqa: E731
    assert ctx.cached("test-cache", f, 3) == 6 and ctx.cached("test-cache", f, 3) == 6
    assert CheckContext(31).cached("test-cache", f, 3) == 6
    assert calls == [3, 3]


def test_every_claim_has_ref_statement_and_a_known_method_and_unique_id():
    claims = all_claims()
    assert len(claims) >= 80
    ids = [c.id for c in claims]
    assert len(ids) == len(set(ids))
    for c in claims:
        assert c.ref and c.statement and c.method in reg.METHODS


def test_coverage_of_the_paper():
    """No claim class of issue 4 is missing from the registry."""
    refs = " ".join(c.ref for c in all_claims())
    for label in ["Theorem 1", "Theorem 2", "Theorem 3", "Theorem 4", "Theorem 5", "Lemma 1", "Lemma 2", "Lemma 3",
                  "Lemma 4", "Definition 1", "Definition 2", "Definition 3", "Definition 4", "Definition 5",
                  "Definition 6", "(7)", "(8)", "(11)", "(12)", "(14)", "(18)", "(28)", "(30)", "(31)", "(32)", "(33)",
                  "(34)", "(35)", "(40)", "(41)", "(42)", "(43)", "(50)", "(51)", "(53)", "(56)", "Fig. 2(a)", "Fig. 2(b)",
                  "Fig. 2(c)", "Fig. 2(d)", "Fig. 3(a)", "Fig. 3(b)", "Fig. 3(c)", "Fig. 3(d)", "Fig. 4", "Fig. 5",
                  "Sec. 3.2.2", "Sec. 3.3.2", "Appendix A", "Appendix B", "Appendix C", "0.8772", "0.6829", "6.6551",
                  "0.6956", "1e−7", "1.0562", "0.92, 1.8", "[0.8, 0.99]"]:
        assert label in refs, label


def test_theorem_level_claims_have_negative_controls():
    claims = all_claims()
    for thm in ("Theorem 3", "Theorem 4", "Lemma 1", "Lemma 2", "Definition 2", "eq. (14)", "Sec. 3.1.1", "Appendix A",
                "Lemma 4"):
        assert any(thm in c.ref and c.expected_refuted for c in claims), thm


def test_select_matches_ids_refs_globs_and_lists():
    assert {c.id for c in select("thm4*")} >= {"thm4.point-liouville.toy", "thm4.point-liouville.toy-k"}
    assert all("(50)" in c.ref for c in select("(50)"))
    both = select("lemma1.toy,fig4*")
    assert {c.id for c in both} >= {"lemma1.toy", "fig4.det-contour"}
    assert select("no-such-claim-anywhere") == []


def test_run_claims_report_and_json_schema():
    rep = run_claims(30, only="lemma2.toy,lemma3.toy")
    d = rep.as_dict()
    assert set(d) == {"dps", "claims", "summary", "unexpected", "elapsed_s"} and d["dps"] == 30
    assert set(d["summary"]) == set(reg.VERDICTS) and sum(d["summary"].values()) == len(d["claims"]) >= 2
    for c in d["claims"]:
        assert set(c) == {"id", "ref", "statement", "method", "verdict", "expected", "as_expected", "paper_value", "computed_value",
                          "abs_difference", "tolerance", "note"}


def test_compare_printed_rounds_to_printed_digits():
    assert compare_printed("0.8772", "0.87716").verdict == "confirmed"
    assert compare_printed("0.8772", "0.87726").verdict == "discrepancy"
    r = compare_printed("-0.0764", "-0.07642247")
    assert r.verdict == "confirmed" and r.paper_value == "-0.0764"


@pytest.mark.parametrize("printed, decimals", [("0.8772", 4), ("-0.0764", 4), ("12", 0), ("1e-7", 7), ("1E-7", 7),
                                               ("2.5e-3", 4), ("1.5e2", -1), ("+3.3", 1)])
def test_decimals_of_printed_numbers_including_exponent_notation(printed, decimals):
    assert reg._decimals(printed) == decimals


def test_compare_printed_in_exponent_notation_uses_the_last_printed_digit():
    assert compare_printed("1e-7", "1.4e-7").verdict == "confirmed"
    assert compare_printed("1e-7", "1.6e-7").verdict == "discrepancy"


def test_duplicate_claim_id_is_refused_explicitly():
    existing = all_claims()[0]

    def other(ctx):
        return ClaimResult("proved")

    with pytest.raises(ValueError, match="unique id"):
        reg.claim(existing.id, "ref", "statement", "numeric", expect="proved")(other)
    assert reg.get_claim(existing.id).func is existing.func
