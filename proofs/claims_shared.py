"""Shared pieces of the claim modules: the paper's example models and policies, memoised fixed
points, derivation lookups and small numeric helpers.  Registers no claims.

Expensive results (fixed points per ``(k, dps)``, orbits) go through
:meth:`~symfactor.proofs.registry.CheckContext.cached`, so every claim about the ``k = 1`` fixed
point uses the same Newton solve.
"""

from __future__ import annotations

import random

import mpmath
import sympy as sp

from symfactor.symbolic.models import slip2d, slip3d
from symfactor.symbolic.policy import rhex

from .registry import ClaimResult, nstr
from .verdict import Verdict

__all__ = ["K_VALUES", "K_PRINTED", "OMEGA", "ALPHA_A", "model2", "model3", "rhex_policy", "fixed_point",
           "return_map", "from_derivation", "points_near", "maxabs", "tol"]

#: The five k of Section 3.3.2 (exact) and as printed.
K_VALUES = ("1/6", "1/2", "1", "2", "33/10")
K_PRINTED = {"1/6": "1/6", "1/2": "0.5", "1": "1", "2": "2", "33/10": "3.3"}
OMEGA = sp.Integer(14)
ALPHA_A = sp.pi

_MODELS: dict = {}


def model2():
    """The 2DoF SLIP of Section 3.3.2: E0 = 2.1, gamma = 13, V = gamma/2 (zeta - 1)^2."""
    if "2" not in _MODELS:
        _MODELS["2"] = slip2d()
    return _MODELS["2"]


def model3():
    """The 3DoF SLIP of the Fig. 5 caption."""
    if "3" not in _MODELS:
        _MODELS["3"] = slip3d()
    return _MODELS["3"]


def rhex_policy(k: str):
    """Policy (49) with omega = 14, alpha_A = pi and the given k."""
    return rhex(OMEGA, sp.Rational(k), ALPHA_A)


def _fp(k: str):
    from symfactor.numeric.fixed_point import find_fixed_point

    return find_fixed_point(model2(), rhex_policy(k), dps=mpmath.mp.dps)


def fixed_point(ctx, k: str):
    """The symmetric fixed point of R for policy (49) with this k at ``ctx.dps`` (memoised)."""
    return ctx.cached("fixed-point-49", _fp, k)


def return_map(ctx, k: str):
    from symfactor.numeric.return_map import ReturnMap

    return ctx.cached("return-map-49", lambda kk: ReturnMap(model2(), rhex_policy(kk), dps=ctx.dps), k)


def from_derivation(key: str, statement_value: str | None = None, *, extra_note: str = "",
                    refs: tuple[str, ...] | None = None, exact: bool = False) -> ClaimResult:
    """A claim result from a registered symbolic derivation and its findings.

    ``proved`` when the derivation established its identities and every finding ``agrees``;
    ``discrepancy`` when a finding is a typo or a discrepancy (the printed form differs; both
    forms are in the note); ``refuted`` if the derivation could not establish its identity.
    ``refs`` restricts the findings to those whose ref mentions one of the given labels (with
    ``exact=True``: whose ref equals one of them).
    """
    from symfactor.symbolic.derivation import get

    from .findings import findings as audit

    d = get(key)
    findings = [f for f in audit(key)
                if refs is None or any((r == f.ref) if exact else (r in f.ref) for r in refs)]
    # "typo" findings are slips in the printed form as we read it -- the paper's typesetting or
    # the OCR transcript's, which cannot be told apart from the transcript alone (lost overdots,
    # squares, garbled scalings) -- whose intended form is unambiguous: reported in the note, not
    # counted as discrepancies of the paper.  "discrepancy" findings are substantive.
    bad = [f for f in findings if f.verdict == Verdict.DISCREPANCY]
    slips = [f for f in findings if f.verdict == Verdict.TYPO]
    parts = [f"symbolic derivation '{d.key}' ({d.title}; {', '.join(d.refs)}): "
             f"{'identities established' if d.proved else 'identities NOT established'} in {d.seconds:.2f} s."]
    if slips:
        parts.append("Slips in the printed form (paper or transcript; the derived form is proved and the intended "
                     "reading is unambiguous): " + "; ".join(f.ref for f in slips) + ".")
    for f in findings:
        parts.append(f"[{f.ref}: {f.verdict}] printed {f.printed} — derived {f.derived}. {f.note}")
    if extra_note:
        parts.append(extra_note)
    note = " ".join(parts)
    shown = bad or slips
    printed = "; ".join(f.printed for f in shown) if shown else (statement_value or (findings[0].printed if findings else None))
    derived = "; ".join(f.derived for f in shown) if shown else (findings[0].derived if findings else "identity proved")
    if not d.proved:
        return ClaimResult(Verdict.REFUTED, printed, derived, None, None, note)
    if bad:
        return ClaimResult(Verdict.DISCREPANCY, printed, derived, None, None, note)
    return ClaimResult(Verdict.PROVED, printed, derived, None, None, note)


def points_near(center, radius, n, seed=2004):
    """``n`` deterministic points in a box of half-width ``radius`` (per coordinate) around ``center``."""
    rng = random.Random(seed)
    out = []
    radius = radius if isinstance(radius, (list, tuple)) else [radius] * len(center)
    for _ in range(n):
        out.append(tuple(mpmath.mpf(c) + mpmath.mpf(rng.randint(-1000, 1000)) / 1000 * mpmath.mpf(r)
                         for c, r in zip(center, radius)))
    return out


def maxabs(a, b=None):
    if b is None:
        return max(abs(v) for v in a)
    return max(abs(x - y) for x, y in zip(a, b))


def tol(ctx, spare: int = 5):
    return mpmath.mpf(10) ** (-(ctx.dps - spare))


def fmt_vec(x, digits=None):
    return nstr(tuple(x), digits)
