"""The paper's printed forms, transcribed: formulas, sets and statements as Altendorfer,
Koditschek and Holmes (2004) print them (read from the OCR transcript, slips included).

Each form is given twice where it is compared by computation: as a SymPy object built from the
symbols of :mod:`symfactor.symbolic` (what the ``findings_*`` modules test against a derivation)
and as LaTeX (what the report and the derivation document show).  Nothing here is derived: the
derived forms live in :mod:`symfactor.symbolic`, and the comparison in
:mod:`symfactor.proofs.findings` and its ``findings_*`` modules.
"""

from __future__ import annotations

import sympy as sp

from symfactor.symbolic.flight_map import form_31, liftoff_symbols, t_TD
from symfactor.symbolic.models import slip_of_dof, t, theta0, thetad0, z, z0, zd, zd0

__all__ = [
    "eq30", "eq31", "TEX_30", "TEX_30_2DOF", "TEX_31", "TEX_33", "RELATION", "TEX_RELATION",
    "tex_relation", "EIGENVALUES_DR2", "eigenvalues_dr2", "TEX_EIGENVALUES", "TEX_35", "eq50", "eq50_lower_bound", "TEX_50", "TEX_50_K",
    "TEX_APPENDIX_A_K1", "OPERATOR_40", "OPERATOR_40_OVERDOT", "TEX_40", "TEX_40_NECESSITY", "INVARIANTS_41_42",
    "TEX_41_42", "TEX_43", "CATALOGUE_SINGULAR", "TEX_331", "G1_14", "TEX_14", "TEX_14_HYPOTHESIS", "PAIR_18",
    "TEX_18_SET", "TEX_18", "TEX_28_SECOND_LINE", "EQ28_SECOND_LINE_EVALUABLE", "INTERVAL_APPENDIX_A",
    "TEX_APPENDIX_A_INVERSION", "COEFFICIENT_51", "THETA_APEX_34", "THETA_REWRITE_34", "TEX_THETA_REWRITE_34",
    "TEX_37_RATE", "y_a_appendix_b", "y_a_appendix_b_speed", "TEX_Y_A_APPENDIX_B", "TEX_56", "u_a_56",
]


# ------------------------------------------------------------------ Section 3.1: eqs. (30)-(35)
def eq30(dof: int) -> sp.Expr:
    """Eq. (30) as printed: ``1 - d_{z0} t_TD + zd0 d_{z0} t_TD (+ thetad0 d_{theta0} t_TD)``
    (the first partial is with respect to ``z0``: the overdot is lost)."""
    X = liftoff_symbols(dof)
    T = t_TD(*X)
    out = 1 - sp.Derivative(T, z0)
    for ip, iv in slip_of_dof(dof).reduced_pairs:  # + qd0 d_{q0} t_TD for each position q
        out += X[iv] * sp.Derivative(T, X[ip])
    return out


def eq31(gd) -> tuple[sp.Expr, sp.Expr]:
    """``(Delta num, Delta den)`` of eq. (31) (and (33)) as printed, for the
    :class:`~symfactor.symbolic.flight_map.GeneralDeterminant` ``gd``: the derived form with the
    first partial taken with respect to ``z0`` instead of ``zd0``."""
    return form_31(gd, first=z0)


TEX_30 = (r"\det(D_xF_2(x_0)) = 1 - \partial_{z_0} t_{TD}(x_0) + \dot z_0\,\partial_{z_0} t_{TD}(x_0)"
          r" + \dot\theta_0\,\partial_{\theta_0} t_{TD}(x_0)")
TEX_30_2DOF = TEX_30.replace(r" + \dot\theta_0\,\partial_{\theta_0} t_{TD}(x_0)", "")
TEX_31 = (r"\Delta_2^{1\,\mathrm{num}} = \sin\phi\,(\partial_{z_0}\phi - \dot z_0\partial_{z_0}\phi"
          r" - \dot\theta_0\partial_{\theta_0}\phi) + t - \dot z_0,\quad"
          r" \Delta_2^{1\,\mathrm{den}} = \sin\phi\,\partial_t\phi - t + \dot z_0")
TEX_33 = (r"\det(D_xF_2(x_0)) = 1 + \frac{\sin\phi\,(\partial_{z_0}\phi - \dot z_0\partial_{z_0}\phi)"
          r" + t - \dot z_0}{\sin\phi\,\partial_t\phi - t + \dot z_0}\Big|_{t=t_{TD}}")

#: What the paper prints per model (keyed by the model's label): the relation of ``det D_xR_2`` to
#: ``det D_xF_2(Gx)`` (eq. (32) for 3DoF, (34) for 2DoF) as ``(equation, sign)``.
RELATION = {"slip3d": ("(32)", 1), "slip2d": ("(34)", -1)}
TEX_RELATION = {"slip3d": r"\det(D_xR_2(x)) = \det(D_xF_2(G(x)))", "slip2d": r"\det(D_xR_2(x)) = -\det(D_xF_2(G(x)))"}


def tex_relation(label: str) -> str:
    """Eq. (32) (``slip3d``) or (34) (``slip2d``) as printed."""
    return TEX_RELATION[label]


#: Section 3.1.2: the printed eigenvalues of ``D_xR_2`` at a fixed point per model, as a function of
#: ``det(D_x(F_2 o G(xbar)))`` read as ``det D_xF_2(G xbar) = det_f``.
EIGENVALUES_DR2 = {"slip3d": lambda det_f: [1, 1, -1, -det_f], "slip2d": lambda det_f: [1, -det_f]}


def eigenvalues_dr2(label: str, det_f) -> list:
    """Section 3.1.2: the printed eigenvalues of ``D_xR_2`` at a fixed point of the model ``label``,
    with ``det(D_x(F_2 o G(xbar)))`` read as ``det D_xF_2(G xbar) = det_f``."""
    return EIGENVALUES_DR2[label](det_f)


TEX_EIGENVALUES = {"slip3d": r"\{1, 1, -1, -\det(D_x(F_2\circ G(\bar x)))\}",
                   "slip2d": r"\{1, -\det(D_x(F_2\circ G(\bar x)))\}"}
TEX_35 = r"|\det(D_xR(\bar x))| = |\det(D_xR_2(R_1(\bar x)))|\,|\det(D_xR_1(\bar x))| = |\det(D_xR_2(\bar x))|"


# ------------------------------------------------------------------ Section 3.3.2: eq. (50)
def eq50(k, omega) -> sp.Expr:
    """Eq. (50) as printed, ``1 + (-zd (k - 1))/(-zd + omega sqrt(1 - z^2))`` (``z, zd``: the fixed point)."""
    return 1 + (-zd * (k - 1)) / (-zd + omega * sp.sqrt(1 - z**2))


def eq50_lower_bound(omega) -> sp.Expr:
    """The printed lower end of the stable k-interval, ``omega sqrt(1 - z^2)/zd``."""
    return omega * sp.sqrt(1 - z**2) / zd


TEX_50 = r"|\det(D_xR(\bar x))| = \left|1 + \frac{-\dot z(k-1)}{-\dot z + \omega\sqrt{1-\bar z^2}}\right|"
TEX_50_K = (r"\begin{cases} <1: & \frac{\omega\sqrt{1-\bar z^2}}{\dot z} < k < 1\\ =1: & k = 1\\"
            r" >1: & k > 1\end{cases}")
TEX_APPENDIX_A_K1 = r"|\det(D_xF_2(\bar x))| = 1 \text{ at a fixed point}"


# ------------------------------------------------------------------ Section 3.3.1: eqs. (40)-(47)
#: The operator of eq. (40) as printed, ``d_t + d_{z0} - zd0 d_{z0} - thetad0 d_{theta0}`` (the second
#: term lost its overdot), as ``{variable: coefficient}``.
OPERATOR_40 = {t: sp.Integer(1), z0: 1 - zd0, zd0: sp.Integer(0), theta0: -thetad0, thetad0: sp.Integer(0)}
#: The overdot restored in the second term: ``d_t + d_{zd0} - zd0 d_{z0} - thetad0 d_{theta0}``.
OPERATOR_40_OVERDOT = {t: sp.Integer(1), z0: -zd0, zd0: sp.Integer(1), theta0: -thetad0, thetad0: sp.Integer(0)}
TEX_40 = r"\partial_t\phi + \partial_{z_0}\phi - \dot z_0\partial_{z_0}\phi - \dot\theta_0\partial_{\theta_0}\phi = 0"
TEX_40_NECESSITY = r"\det(DF_2(x_0)) = 0 \;\Rightarrow\; \text{PDE (40) for all } (t, x_0)"
#: The apex coordinates of eqs. (41), (42) as printed (keys as in ``characteristic_invariants``).
INVARIANTS_41_42 = {"t - t_A": t - zd0, "z_A": z0 + zd0**2 / 2, "theta_A": theta0 + thetad0 * zd0, "thetad_A": thetad0}
TEX_41_42 = r"t_A = \dot z_0,\ \dot\theta_A = \dot\theta_0,\ z_A = z_0 + \dot z_0^2/2,\ \theta_A = \theta_0 + \dot\theta_0\dot z_0"
TEX_43 = r"t_{TD} = t_A + \tau(z_A, \theta_A, \dot\theta_A)"
#: Section 3.3.1's classification of the catalogue: globally singular (True) or not.
CATALOGUE_SINGULAR = {"(44)": True, "(45)": True, "(46)": True, "(47)": True, "(52)": True}
TEX_331 = r"\phi = \Phi(t - t_A, z_A)\ \text{requires}\ \dot z_0\ \text{unless}\ \phi = \text{const}"


# ------------------------------------------------------------------ Section 2.4.2: eqs. (14), (18)
#: The diagonal of (14), the stance time reversal G_1.
G1_14 = (-1, 1, -1, 1, -1, 1)
TEX_14 = r"\hat G_1 = \mathrm{diag}(-1, 1, -1, 1, -1, 1)"
#: The text before (14) cites P3 for the symmetry.
TEX_14_HYPOTHESIS = r"\text{``Using P3, } \hat f_1 \text{ admits (14)''}"
#: (18) as printed, diag(-+1, 1, -+1, +-1, -1, +-1): the two sign patterns.
PAIR_18 = frozenset({(-1, 1, -1, 1, -1, 1), (1, 1, 1, -1, -1, -1)})
TEX_18_SET = r"\{\mathrm{diag}(\mp 1, 1, \mp 1, \pm 1, -1, \pm 1)\}"
TEX_18 = r"\hat G_2^\mp = \mathrm{diag}(\mp 1, 1, \mp 1, \pm 1, -1, \pm 1)"


# ------------------------------------------------------------------ Lemma 2, Appendix A
TEX_28_SECOND_LINE = r"\zeta(\hat f_1^{t_1}(\hat x_0)\circ G\circ \hat f_1^{t_1}(\hat x_0))"
#: Whether the printed second line of (28) has a value: it composes a point with a map, so no.
EQ28_SECOND_LINE_EVALUABLE = False
#: Appendix A: the interval in which the printed inversion of the cosine places phi(t_TD, x0).
INTERVAL_APPENDIX_A = sp.Interval.open(3 * sp.pi / 2, 2 * sp.pi)
TEX_APPENDIX_A_INVERSION = r"\phi(t_{TD}, x_0)\in((3/2)\pi, 2\pi)"


# ------------------------------------------------------------------ Section 3.4: eqs. (37), (51)
#: The coefficient of eq. (51) as printed: denominator (1 - z0)^(3/2) (the square is lost).
COEFFICIENT_51 = (z0**2 - 1 + zd0**2 * z0) / (1 - z0) ** sp.Rational(3, 2)
#: Section 3.4's rewriting of theta(t) as printed: theta0 + thetad0 z0 + thetad0 (t - z0) (overdots lost),
#: as (apex value, its rewriting) -- the printed apex pitch theta0 + thetad0 z0.
THETA_APEX_34 = theta0 + thetad0 * z0
THETA_REWRITE_34 = THETA_APEX_34 + thetad0 * (t - z0)
TEX_THETA_REWRITE_34 = r"\theta_0 + \dot\theta_0 z_0 + \dot\theta_0 (t - z_0)"
TEX_37_RATE = r"\dot\phi_{B_0} = -\frac{\dot z_0}{\sqrt{1-z_0^2}} + \dot\theta_0"


# ------------------------------------------------------------------ Appendix B: T_A and (56)
def y_a_appendix_b(z_td, zd_td, E, z_lo, zd_lo, sqrt=sp.sqrt):
    """Appendix B's ``y_A = sqrt(1 - z_LO^2) + sqrt(2 (E0 - z) - zd^2) zd_LO`` as printed: with the
    TOUCHDOWN ``(z, zd)`` (the argument of T_A) in the horizontal speed.  SymPy by default; pass
    ``sqrt=mpmath.sqrt`` for numbers."""
    return y_a_appendix_b_speed(sqrt(2 * (E - z_td) - zd_td**2), z_lo, zd_lo, sqrt)


def y_a_appendix_b_speed(yd_td, z_lo, zd_lo, sqrt=sp.sqrt):
    """The printed ``y_A`` of Appendix B given the touchdown fore-aft speed ``yd_td`` (any model:
    ``ApexResult.yd_touchdown``)."""
    return sqrt(1 - z_lo**2) + yd_td * zd_lo


TEX_Y_A_APPENDIX_B = r"y_A = \sqrt{1 - z_{LO}^2} + \sqrt{2(E_0 - z) - \dot z^2}\,\dot z_{LO}"
TEX_56 = r"u_A(k) = u(k) - \dot z_{LO}(k)"


def u_a_56(u, zd_lo):
    """Eq. (56) as printed: ``u_A = u - zd_LO``."""
    return u - zd_lo
