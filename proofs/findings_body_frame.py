"""Findings of the body-frame derivation (:mod:`symfactor.symbolic.body_frame`): the printed
coefficient of (51), Section 3.4's rewriting of :math:`\\theta(t)` and the rate in (37), compared
with what was derived."""

from __future__ import annotations

import sympy as sp

from symfactor.symbolic.derivation import Derivation, identity_holds
from symfactor.symbolic.models import t, theta0, thetad0, z0, zd0

from . import printed
from .findings import Finding, audit
from .verdict import finding_verdict

__all__: list[str] = []


@audit("body_frame")
def body_frame(d: Derivation) -> tuple[Finding, ...]:
    """(51), the theta(t) rewriting and (37) as printed vs derived."""
    D = d.data
    coeff, derived_coeff, rng = d.result, D["coefficient_closed_form"], D["ranges"]
    printed_ok = identity_holds(coeff, printed.COEFFICIENT_51, [z0, zd0], rng)
    ratio = (1 + z0) ** sp.Rational(3, 2)
    # both sides positive for |z0| < 1: compare squares (simplify cannot take the 3/2 root)
    ratio_ok = identity_holds((printed.COEFFICIENT_51 / derived_coeff) ** 2, (1 + z0) ** 3, [z0, zd0], rng)
    th_printed = identity_holds(theta0 + thetad0 * t, printed.THETA_REWRITE_34, [theta0, thetad0, z0, t])
    th_apex_printed = identity_holds(printed.THETA_APEX_34, D["theta_A"], [theta0, thetad0, z0, zd0])
    rate_is_37 = D["rate_is_37"]
    return (
        Finding("eq. (51), coefficient", sp.latex(printed.COEFFICIENT_51),
                sp.latex(derived_coeff), finding_verdict(printed_ok, D["coefficient_ok"] and ratio_ok),
                "Derived coefficient L(phid_B0) has denominator (1 - z0^2)^{3/2}; the printed "
                "(1 - z0)^{3/2} lost the square (printed/derived = "
                + sp.sstr(ratio) + "). The conclusion (phi_CB constant) is unaffected."),
        Finding("Section 3.4, rewriting of theta(t)", printed.TEX_THETA_REWRITE_34,
                r"\theta_0 + \dot\theta_0 \dot z_0 + \dot\theta_0 (t - \dot z_0) = \theta_A + \dot\theta_A (t - t_A)",
                finding_verdict(th_printed and th_apex_printed, D["theta_rewrite_ok"] and D["theta_apex_ok"]),
                "Lost overdots: t_A = zd0 (42). Both lines are identities in t, but only the dotted "
                "form equals theta_A + thetadot_A (t - t_A)."),
        Finding("eq. (37), second component", printed.TEX_37_RATE,
                r"\dot\psi_0 + \dot\theta_0 = -\frac{\dot z_0}{\sqrt{1-z_0^2}} + \dot\theta_0 + \frac{z_0\dot\zeta_0}{\sqrt{1-z_0^2}}",
                finding_verdict(rate_is_37),
                "The text defines phidot_B0 as 'the leg's angular velocity at liftoff measured in the body "
                "frame'; the verdict is computed by comparing (37) with that kinematic rate (their difference "
                "simplifies to 0: " + str(rate_is_37) + "). "
                "(37) is the rate of arccos z(t), i.e. the leg's angular velocity only while the leg "
                "length is stationary. At SLIP liftoff the leg is extending (zetadot0 = y0 ydot0 + z0 zdot0 "
                "> 0 in general), so the angular velocity of the leg about the toe at liftoff differs by "
                "z0 zetadot0 / sqrt(1 - z0^2). (51) is derived for the output map (37) as defined; with the "
                "kinematic rate K = z0 ydot0 - y0 zdot0 + thetadot0 instead, the conclusion (phi_CB "
                "constant) still holds: at three liftoff states with equal (phi_B0, K) the rows "
                f"(1, L phi_B0, L K) have determinant {float(D['kinematic_det']):.6g} != 0."),
    )
