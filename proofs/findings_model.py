"""Findings of the SLIP model derivation (:mod:`symfactor.symbolic.model_derivation`): the
dimensionless variables of Section 2.4.1 as printed, checked by dimension and geometry."""

from __future__ import annotations

import sympy as sp

from symfactor.symbolic.derivation import Derivation

from .findings import Finding, audit
from .verdict import finding_verdict

__all__ = ["scaling_checks"]

TEX_SCALINGS = r"z = \frac{\zeta}{\cos(\psi)},\ \dot{\theta} = \dot{\tilde\theta}\sqrt{\frac{\zeta}{\zeta_0}}"


def scaling_checks() -> dict:
    """Dimension and geometry checks of the printed and the derived scalings of Sec. 2.4.1.

    Dimensions as monomials in positive symbols ``L`` (length), ``T`` (time), ``g = L/T^2``
    (dimensionless iff the monomial is 1): ``printed_thetad_dimensionless`` for
    ``thetadot~ sqrt(zeta/zeta0)``, ``printed_zd_dimensionless`` for ``zdot~/sqrt(zeta0 g)``;
    ``printed_z_geometric``: ``zeta/cos(psi)`` equals the polar ``z`` (``zeta = sqrt(y^2+z^2)``,
    ``psi = arctan(y/z)``); ``derived_ok``: ``z~/zeta0`` and ``thetadot~ sqrt(zeta0/g)`` are
    dimensionless.
    """
    length, time = sp.symbols("L T", positive=True)

    def dimensionless(d):
        return sp.simplify(d) == 1

    g = length / time**2
    half = sp.Rational(1, 2)
    pr_thd = (1 / time) * (length / length) ** half
    pr_zd = (length / time) / (length * g) ** half
    de_z, de_thd = length / length, (1 / time) * (length / g) ** half
    yy, zz = sp.symbols("y_c z_c", positive=True)
    zeta, psi = sp.sqrt(yy**2 + zz**2), sp.atan(yy / zz)
    z_geom = sp.simplify(zeta / sp.cos(psi) - zz) == 0
    out = {"printed_thetad_dimensionless": dimensionless(pr_thd), "printed_zd_dimensionless": dimensionless(pr_zd),
           "printed_thetad_dimension": str(pr_thd), "printed_z_geometric": z_geom,
           "derived_ok": dimensionless(de_z) and dimensionless(de_thd) and dimensionless(pr_zd)}
    out["printed_ok"] = out["printed_thetad_dimensionless"] and out["printed_z_geometric"]
    return out


@audit("slip_model")
def slip_model(d: Derivation) -> tuple[Finding, ...]:
    """Section 2.4.1's printed scalings vs dimensionless ones."""
    scal = scaling_checks()
    return (Finding(
        "Sec. 2.4.1 (dimensionless variables)", TEX_SCALINGS,
        r"z = \frac{\tilde z}{\tilde\zeta_0},\ \dot\theta = \dot{\tilde\theta}\sqrt{\tilde\zeta_0/\tilde g}",
        finding_verdict(scal["printed_ok"], scal["derived_ok"]),
        "Printed form (paper or transcript): the scalings of z and thetadot as read are "
        f"inconsistent -- z = zeta/cos(psi) against the polar parametrisation z = zeta cos(psi) of the same "
        f"paragraph: {scal['printed_z_geometric']}; thetadot~ sqrt(zeta/zeta0) dimensionless: "
        f"{scal['printed_thetad_dimensionless']} (dimension {scal['printed_thetad_dimension']}); the zdot "
        f"scaling zdot~/sqrt(zeta0 g) is dimensionless: {scal['printed_zd_dimensionless']}. Interpretation: the "
        "intended scalings are the ones making every variable dimensionless with t = t~ sqrt(g/zeta0) "
        f"(z~/zeta0, thetadot~ sqrt(zeta0/g); dimensionless: {scal['derived_ok']}), which is what the fields "
        "(13), (16) above use (gravity = 1)."),)
