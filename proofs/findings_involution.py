"""Findings of the Lemma 2 derivations (:mod:`symfactor.symbolic.involution`): the printed second
line of (28) and Appendix A's interval for the inversion of the cosine, compared with what was
derived."""

from __future__ import annotations

import sympy as sp

from symfactor.symbolic.derivation import Derivation

from . import printed
from .findings import Finding, audit
from .verdict import finding_verdict

__all__: list[str] = []


@audit("lemma2_stance")
def lemma2_stance(d: Derivation) -> tuple[Finding, ...]:
    """The printed second line of (28) (a point composed with a map) vs the chain proved."""
    # the printed second line applies zeta to "f(x0) o G o f(x0)": a point composed with a map, which has
    # no value to compare (an interpretation of the notation, not a computation); the corrected reading
    # zeta(f o G o f (x0)) is the chain proved
    proved = d.proved
    return (Finding("eq. (28), second line", printed.TEX_28_SECOND_LINE,
                    r"\zeta(\hat f_1^{t_1}\circ G\circ \hat f_1^{t_1}(\hat x_0))",
                    finding_verdict(printed.EQ28_SECOND_LINE_EVALUABLE, proved),
                    "Printed form (paper or transcript). Interpretation of the notation: as printed "
                    "the first flow is evaluated at x0 and then composed with G o f, which has no "
                    "value; read as the map f^{t1} applied to G o f^{t1}(x0), the chain is the one "
                    f"proved above (proved: {proved})."),)


@audit("lemma2_flight_family53")
def lemma2_flight_family53(d: Derivation) -> tuple[Finding, ...]:
    """Appendix A's interval for phi(t_TD) vs the derived condition sin(phi) < 0."""
    neg = d.data["sin_phi_negative"]
    interval_ok = printed.INTERVAL_APPENDIX_A.is_subset(neg) is True
    return (Finding("Appendix A, inversion of the cosine", printed.TEX_APPENDIX_A_INVERSION,
                    r"\arccos z(t_{TD}) = 2\pi n - \phi(t_{TD}, x_0),\ \sin\phi(t_{TD}, x_0) < 0",
                    finding_verdict(interval_ok and d.data["k1_proved"]),
                    f"The printed interval lies in {{sin(phi) < 0}} = {sp.sstr(neg)} on [0, 2 pi]: {interval_ok}. "
                    "The k = 1 result needs only sin(phi) < 0 at touchdown (toe ahead of the hip, y < 0 "
                    "on the section (20)); the winding integer n cancels for k = 1. The paper's interval is "
                    "the case n = 1. For non-integer k the residual depends on n."),)
