"""The one verdict vocabulary (proofs/verdict.py): claims and findings share it, JSON is unchanged."""

import json

import pytest

from symfactor.proofs.findings import Finding
from symfactor.proofs.registry import VERDICTS, Claim, ClaimResult
from symfactor.proofs.verdict import CLAIM_VERDICTS, EXPECTABLE, FINDING_VERDICTS, Verdict, finding_verdict


def test_members_are_their_strings():
    assert [str(v) for v in CLAIM_VERDICTS] == ["proved", "confirmed", "discrepancy", "refuted", "failed"]
    assert [str(v) for v in FINDING_VERDICTS] == ["agrees", "typo", "discrepancy"]
    assert VERDICTS == CLAIM_VERDICTS and Verdict.FAILED not in EXPECTABLE
    assert json.dumps({"verdict": Verdict.PROVED, Verdict.TYPO: 1}) == '{"verdict": "proved", "typo": 1}'
    assert {"proved": 1}[Verdict.PROVED] == 1 and f"{Verdict.REFUTED}" == "refuted"


def test_claims_and_findings_hold_members_and_refuse_the_other_vocabulary():
    r = ClaimResult("confirmed")
    assert r.verdict is Verdict.CONFIRMED
    with pytest.raises(ValueError, match="ClaimResult.verdict"):
        ClaimResult("agrees")  # a finding's verdict is not a claim's
    with pytest.raises(ValueError, match="Finding.verdict"):
        Finding("eq. (1)", "a", "b", "refuted")
    assert Finding("eq. (1)", "a", "b", "typo").verdict is Verdict.TYPO
    c = Claim("x.y", "eq. (1)", "s", "numeric", lambda ctx: r, expect="refuted")
    assert c.expect is Verdict.REFUTED and c.expected_refuted
    with pytest.raises(ValueError, match="expect"):
        Claim("x.z", "eq. (1)", "s", "numeric", lambda ctx: r, expect="failed")


def test_finding_verdict_from_the_checks():
    assert finding_verdict(True) is Verdict.AGREES
    assert finding_verdict(False, True) is Verdict.TYPO
    assert finding_verdict(False, False) is finding_verdict(False) is Verdict.DISCREPANCY
