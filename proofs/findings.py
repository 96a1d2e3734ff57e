"""Findings: the paper's printed forms compared with the derivations of :mod:`symfactor.symbolic`.

A :class:`Finding` is one comparison of a statement as the paper prints it (transcribed in
:mod:`symfactor.proofs.printed`) with what was derived, with a :class:`~symfactor.proofs.verdict.Verdict`
(``agrees``, ``typo`` or ``discrepancy``) and a note saying how and why they differ.

The derivations (:func:`symfactor.symbolic.derivation.get`) are mathematics only: steps, a
result, the identities that were established and, in ``Derivation.data``, the derived pieces an
audit needs.  The audit functions of the ``findings_*`` modules (listed in
:data:`AUDIT_MODULES`, registered with :func:`audit` under the derivation's key) take a
derivation and return its findings; :func:`findings` runs them once per key (cached).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

from symfactor.symbolic.derivation import Derivation, get
from symfactor.symbolic.errors import InvalidParameter

from .verdict import FINDING_VERDICTS, Verdict

__all__ = ["Finding", "AUDIT_MODULES", "audit", "findings", "all_findings", "checked_sentence"]

#: Modules whose import registers audit functions.
AUDIT_MODULES = (
    "symfactor.proofs.findings_model",
    "symfactor.proofs.findings_symmetry",
    "symfactor.proofs.findings_flight",
    "symfactor.proofs.findings_characteristics",
    "symfactor.proofs.findings_involution",
    "symfactor.proofs.findings_body_frame",
    "symfactor.proofs.findings_apex",
)


@dataclass(frozen=True)
class Finding:
    """A comparison of a printed statement with the derived one.

    Parameters
    ----------
    ref : str
        Where in the paper, e.g. ``"eq. (30)"``.
    printed : str
        The statement as printed (LaTeX), read from the transcript.
    derived : str
        What symfactor derived (LaTeX).
    verdict : Verdict
        ``agrees``, ``typo`` or ``discrepancy`` (a string is converted).
    note : str
        How and why they differ, and which reading the paper's figures and numbers support.
    """

    ref: str
    printed: str
    derived: str
    verdict: Verdict
    note: str = ""

    def __post_init__(self):
        if self.verdict not in FINDING_VERDICTS:
            raise InvalidParameter("Finding.verdict", self.verdict, f"one of {tuple(map(str, FINDING_VERDICTS))}")
        object.__setattr__(self, "verdict", Verdict(self.verdict))

    def to_dict(self) -> dict:
        return {"ref": self.ref, "printed": self.printed, "derived": self.derived, "verdict": self.verdict.value,
                "note": self.note}


_AUDITS: dict[str, Callable[[Derivation], tuple[Finding, ...]]] = {}
_CACHE: dict[str, tuple[Finding, ...]] = {}


def audit(key: str):
    """Decorator registering ``fn(derivation) -> tuple of Finding`` for the derivation ``key``."""

    def deco(fn):
        _AUDITS[key] = fn
        return fn

    return deco


def _load() -> None:
    for mod in AUDIT_MODULES:
        importlib.import_module(mod)


def findings(key: str) -> tuple[Finding, ...]:
    """The findings of the derivation ``key`` (run once; ``()`` for a derivation with no audit)."""
    _load()
    if key not in _CACHE:
        d = get(key)
        fn = _AUDITS.get(key)
        _CACHE[key] = tuple(fn(d)) if fn is not None else ()
    return _CACHE[key]


def all_findings() -> list[tuple[str, Finding]]:
    """``(derivation key, finding)`` for every finding of every derivation, in document order."""
    from symfactor.symbolic.derivation import all_derivations

    return [(d.key, f) for d in all_derivations() for f in findings(d.key)]


def checked_sentence(printed_equal: bool, corrected_equal: bool) -> str:
    """Sentence stating the outcome of the printed-vs-corrected identity checks."""
    p = "reproduces" if printed_equal else "does not reproduce"
    c = "reproduces" if corrected_equal else "does NOT reproduce"
    return (f"The printed form {p} the derivation (random rational points); the corrected form {c} it "
            "(simplify and random rational points).")
