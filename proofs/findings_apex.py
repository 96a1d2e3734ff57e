"""Findings of the Appendix B derivation (:mod:`symfactor.symbolic.apex`): the printed ``y_A`` of
T_A (with the touchdown horizontal speed) and eq. (56), compared with what was derived."""

from __future__ import annotations

import sympy as sp

from symfactor.symbolic.apex import E0, u, z_LO, zd_LO
from symfactor.symbolic.derivation import Derivation
from symfactor.symbolic.models import z, zd

from . import printed
from .findings import Finding, audit
from .verdict import finding_verdict

__all__: list[str] = []


@audit("apex_sections")
def apex_sections(d: Derivation) -> tuple[Finding, ...]:
    """T_A's printed y_A and (56) vs the apex derived from the flight flow."""
    D = d.data
    # the printed y_A equals the derived one identically?
    printed_yA_holds = sp.simplify(d.result["y_A"] - printed.y_a_appendix_b(z, zd, E0, z_LO, zd_LO)) == 0
    printed_56_holds = sp.simplify(D["u_A"] - printed.u_a_56(u, zd_LO)) == 0 and D["flows_agree"]
    return (
        Finding("Appendix B, definition of T_A", printed.TEX_Y_A_APPENDIX_B,
                r"y_A = \sqrt{1 - z_{LO}^2} + \sqrt{2(E_0 - z_{LO}) - \dot z_{LO}^2}\,\dot z_{LO}",
                finding_verdict(printed_yA_holds),
                "The apex is reached from LIFTOFF, so the horizontal speed is ydot_LO, not the touchdown "
                "ydot = sqrt(2(E0 - z) - zdot^2). The two agree (zdot_LO != 0) iff z + zdot^2/2 = "
                "z_LO + zdot_LO^2/2 (3DoF: plus I thetadot^2/2 on each side), which holds for a "
                "symmetric stance (z_LO = z, zdot_LO = -zdot), in particular at a symmetric fixed "
                "point, but not for a general touchdown state (the potential exchanges energy between "
                "the horizontal and vertical motion during stance)."),
        Finding("eq. (56)", printed.TEX_56, r"u_A = u - \dot z_{LO}", finding_verdict(printed_56_holds),
                "Derived from the flight flow (17): the apex time after liftoff is zdot_LO."),
    )
