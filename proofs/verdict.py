"""The one verdict vocabulary of the audit: :class:`Verdict`, for claims and for findings.

A *claim* (:class:`~symfactor.proofs.registry.ClaimResult`) ends in one of
:data:`CLAIM_VERDICTS`; a *finding* (:class:`~symfactor.proofs.findings.Finding`, a printed form
of the paper compared with a derived one) in one of :data:`FINDING_VERDICTS`.  Both are members
of the same :class:`Verdict`, a :class:`enum.StrEnum`: a member *is* its string (``"proved"``),
so JSON, comparisons with literals and dictionary look-ups by string are unchanged.

The mathematics (:mod:`symfactor.symbolic`, :mod:`symfactor.numeric`) has no verdicts: it
returns expressions, identities that hold and conditions; only this layer judges the paper.
"""

from __future__ import annotations

from enum import StrEnum

__all__ = ["Verdict", "CLAIM_VERDICTS", "EXPECTABLE", "FINDING_VERDICTS", "finding_verdict"]


class Verdict(StrEnum):
    """Every verdict of the audit (str-valued: ``Verdict.PROVED == "proved"``).

    Claims
        ``proved`` (a symbolic identity established, or a theorem proved in ball arithmetic),
        ``confirmed`` (numerics agree with the paper to its digits or tolerance),
        ``discrepancy`` (the printed statement, formula or number differs in substance),
        ``refuted`` (the statement is false for the system checked; negative controls),
        ``failed`` (the check itself could not run: a bug).
    Findings
        ``agrees`` (the printed form equals the derived one), ``typo`` (a transcription or
        typesetting slip -- lost overdot, square, sign -- whose intended form is unambiguous),
        ``discrepancy`` (as for claims).
    """

    PROVED = "proved"
    CONFIRMED = "confirmed"
    DISCREPANCY = "discrepancy"
    REFUTED = "refuted"
    FAILED = "failed"
    AGREES = "agrees"
    TYPO = "typo"


#: Verdicts of a claim, in report order.
CLAIM_VERDICTS = (Verdict.PROVED, Verdict.CONFIRMED, Verdict.DISCREPANCY, Verdict.REFUTED, Verdict.FAILED)
#: Verdicts a claim may declare (``failed`` is never expected).
EXPECTABLE = CLAIM_VERDICTS[:-1]
#: Verdicts of a finding.
FINDING_VERDICTS = (Verdict.AGREES, Verdict.TYPO, Verdict.DISCREPANCY)


def finding_verdict(printed_holds: bool, corrected_holds: bool | None = None) -> Verdict:
    """The verdict of a finding, from the checks that were made.

    Parameters
    ----------
    printed_holds : bool
        Whether the printed statement reproduces the derivation (identity check).
    corrected_holds : bool, optional
        Whether the corrected reading (the printed form with a typesetting slip undone, e.g. a
        lost overdot) reproduces it; ``None`` when there is no such reading.

    Returns
    -------
    Verdict
        ``agrees`` if the printed form holds, ``typo`` if only the corrected reading does,
        ``discrepancy`` otherwise.
    """
    if printed_holds:
        return Verdict.AGREES
    return Verdict.TYPO if corrected_holds else Verdict.DISCREPANCY
