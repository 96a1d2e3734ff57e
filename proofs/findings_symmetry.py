"""Findings of the time-reversal derivations (:mod:`symfactor.symbolic.symmetry`): the printed
(14), the hypothesis the text cites for it, and the printed set (18), compared with the derived
solution sets of condition (7)."""

from __future__ import annotations

from symfactor.symbolic.derivation import Derivation
from symfactor.symbolic.symmetry import diag_latex

from . import printed
from .findings import Finding, audit
from .verdict import finding_verdict

__all__: list[str] = []


@audit("time_reversal_stance")
def time_reversal_stance(d: Derivation) -> tuple[Finding, ...]:
    """(14) and its hypothesis as printed vs the symmetry proved for a generic P2 potential."""
    D = d.data
    sols3 = D["solutions_3dof"]
    g1_holds = D["holds_3dof"] and D["holds_2dof"] and D["G1_diagonal"] == printed.G1_14 and not D["holds_broken"]
    as_18 = set(sols3) == printed.PAIR_18
    return (
        Finding("eq. (14)", printed.TEX_14, r"\hat G_1 = " + diag_latex(D["G1_diagonal"]), finding_verdict(g1_holds),
                "Proved for a generic P2 potential (U undefined); fails for V + y z."),
        Finding("Section 2.4.2, text before (14)", printed.TEX_14_HYPOTHESIS, r"\text{(14) follows from P2 alone}",
                # the text cites the wrong hypothesis when P2 alone suffices and P3 alone does not
                finding_verdict(not (D["p2_suffices"] and D["p3_fails"])),
                "The symmetry (14) uses only P2: it holds for the P2 potential (y^2+z^2)(1+theta^2)+z, "
                "which violates P3, and fails for the P3 potential (zeta-1)(1+y), which violates P2. "
                "The text should cite P2."),
        Finding("eqs. (14), (18)", printed.TEX_18_SET,
                r"\{" + r",\ ".join(diag_latex(s) for s in sols3) + r"\}", finding_verdict(as_18),
                "For a generic P2 potential the stance field admits exactly two diagonal involutive "
                "time reversals: (14) and the plain velocity reversal diag(1,1,1,-1,-1,-1) (valid for "
                "every potential). This two-element set is exactly what (18) prints for the FLIGHT field, where the true set has four elements (see the flight derivation). Only (14) maps the liftoff side y > 0 to the touchdown side y < 0 "
                "of the section (20), which is why it is the one used."),
    )


@audit("time_reversal_flight")
def time_reversal_flight(d: Derivation) -> tuple[Finding, ...]:
    """The printed set (18) vs the four derived diagonal time reversals of the flight field."""
    derived = set(d.result)
    return (
        Finding("eq. (18)", printed.TEX_18,
                r"\mathrm{diag}(s_y, 1, s_\theta, -s_y, -1, -s_\theta),\ s_y, s_\theta\in\{\pm1\}",
                finding_verdict(printed.PAIR_18 == derived),
                "Solving (7) for the flight field gives FOUR diagonal involutive time reversals: the "
                "y/ydot and theta/thetadot sign pairs are independent. (18) lists only the two with "
                "s_y = s_theta; it misses diag(-1,1,1,1,-1,-1) and diag(1,1,-1,-1,-1,1). The z sign "
                "must be +1 and the zdot sign -1 (gravity). The choice (14) = G_2^- is among them, so "
                "the paper's later use is unaffected. In 2DoF the two printed ones are all."),
    )
