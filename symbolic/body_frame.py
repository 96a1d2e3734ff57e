"""Body-frame sensing and globally singular policies, Section 3.4 (eqs. (36)-(38), (40), (51)).

* :func:`body_output_map` derives the output map :math:`C_B` of eq. (37) from the leg geometry:
  at liftoff the COM sits at :math:`(y_0, z_0) = (\\sin\\psi_0, \\cos\\psi_0)` about the toe with
  :math:`y_0 > 0`, so the inertial leg angle is :math:`\\arccos z_0`; the body-frame angle adds
  the pitch (eq. (36)); its rate is the time derivative of :math:`\\arccos z(t)` (the leg angle
  read from the height on :math:`\\zeta = 1`) plus :math:`\\dot\\theta_0`.
* :func:`singularity_operator` derives the first-order operator :math:`L` of the PDE (40) from
  :math:`\\det D_xF_2 = 0` (implicit differentiation of (19) with an undefined :math:`\\phi`).
* :func:`body_frame_pde` rewrites :math:`L` in the coordinates :math:`(t, \\phi_{B_0},
  \\dot\\phi_{B_0})` (eq. (51)), and :func:`coefficient_counterexample` shows that its
  :math:`\\partial_{\\dot\\phi_{B_0}}` coefficient is not a function of those coordinates, which
  forces a globally singular body-frame policy to be constant.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from types import MappingProxyType

import sympy as sp

from .derivation import Derivation, Equation, identity_holds, register
from .errors import InvalidParameter
from .models import SlipModel, slip3d, t, theta, theta0, thetad0, z0, zd0

__all__ = [
    "LinearOperator",
    "body_output_map",
    "singularity_operator",
    "body_frame_pde",
    "coefficient_counterexample",
    "kinematic_rate_variant",
    "phi_B0", "phid_B0",
]

#: Body-frame coordinates at liftoff (eq. (37)).
phi_B0 = sp.Symbol("phi_B0", real=True)
phid_B0 = sp.Symbol("phid_B0", real=True)

_VARS = (t, z0, theta0, zd0, thetad0)
_RANGES = [(0.1, 1.5), (0.1, 0.95), (-0.5, 0.5), (-1, 1), (-1, 1)]


@dataclass(frozen=True)
class LinearOperator:
    """A first-order linear differential operator :math:`L = \\sum_v c_v \\partial_v`.

    Attributes
    ----------
    coefficients : mapping Symbol -> sympy.Expr
    """

    coefficients: MappingProxyType

    def __post_init__(self):
        object.__setattr__(self, "coefficients", MappingProxyType(dict(self.coefficients)))

    def __call__(self, expr) -> sp.Expr:
        """Apply :math:`L` to ``expr``."""
        expr = sp.sympify(expr)
        return sum((c * sp.diff(expr, v) for v, c in self.coefficients.items()), sp.Integer(0))

    def latex(self) -> str:
        parts = []
        for v, c in self.coefficients.items():
            if c == 0:
                continue
            coef = "" if c == 1 else ("-" if c == -1 else f"({sp.latex(c)})")
            parts.append(f"{coef}\\partial_{{{sp.latex(v)}}}")
        return " + ".join(parts).replace("+ -", "- ")


def body_output_map(model: SlipModel | None = None):
    if model is not None and theta not in model.state:
        raise InvalidParameter("model", f"slip{model.dof}d", "the 3DoF model (body frame needs pitch)")
    return dict(_body_output_map())


@functools.lru_cache(maxsize=1)
def _body_output_map():
    """Derive the body-frame output map :math:`C_B` of eq. (37) from the leg geometry.

    Returns
    -------
    dict
        ``"C_B"``: Matrix :math:`(\\phi_{B_0}, \\dot\\phi_{B_0})` in the liftoff variables;
        ``"psi_rate"``: the kinematic rate :math:`\\dot\\psi_0 = \\dot y_0 z_0 - y_0\\dot z_0` of the
        COM polar angle about the toe at liftoff (:math:`\\zeta_0 = 1`) in ``y0, yd0, z0, zd0``;
        ``"rate_difference"``: :math:`\\dot\\psi_0 - (-\\dot z_0/\\sqrt{1-z_0^2})`, which equals
        :math:`z_0\\dot\\zeta_0/y_0`; ``"geometry_ok"``: whether the identities used hold.

    Notes
    -----
    Eq. (36): the inertial leg angle is :math:`\\phi = \\phi_C - \\theta`, so the body-frame angle
    is :math:`\\phi + \\theta`.  On the section the leg angle :math:`a` satisfies
    :math:`(y, z) = (\\sin a, \\cos a)` with :math:`y_0 = +\\sqrt{1-z_0^2}` at liftoff, whence
    :math:`a_0 = \\arccos z_0`; differentiating :math:`z = \\cos a` gives
    :math:`\\dot a = -\\dot z/\\sqrt{1-z^2}` (valid while :math:`\\zeta \\equiv 1`).
    """
    zt = sp.Function("z")(t)
    geometry_ok = identity_holds(sp.sin(sp.acos(z0)), sp.sqrt(1 - z0**2), [z0], [(-0.95, 0.95)])
    # Leg angle read from the height: a(t) = acos(z(t)); its rate at t = 0.
    rate = sp.diff(sp.acos(zt), t).subs(sp.Derivative(zt, t), zd0).subs(zt, z0)
    C_B = sp.Matrix([sp.acos(z0) + theta0, rate + thetad0])
    y0, yd0 = sp.symbols("y0 yd0", real=True)
    psi_rate = yd0 * z0 - y0 * zd0  # (yd z - y zd)/zeta^2 with zeta = 1
    zeta_rate = y0 * yd0 + z0 * zd0
    diff = (psi_rate - rate).subs(y0, sp.sqrt(1 - z0**2))
    geometry_ok &= identity_holds(diff, z0 * zeta_rate.subs(y0, sp.sqrt(1 - z0**2)) / sp.sqrt(1 - z0**2),
                                  [z0, zd0, yd0], [(-0.95, 0.95), (-1, 1), (0.1, 2)])
    return {"C_B": C_B, "psi_rate": psi_rate, "rate_difference": sp.simplify(diff), "geometry_ok": geometry_ok}


body_output_map.__doc__ = _body_output_map.__doc__


def singularity_operator(model: SlipModel | None = None) -> tuple[LinearOperator, sp.Expr]:
    """Derive the operator :math:`L` of eq. (40) from :math:`\\det D_xF_2 = 0`.

    With an undefined policy :math:`\\Phi(t, x_0)`, the flight map :math:`F_2(x_0) =
    f_2^{T(x_0)}(x_0)` (flow (17)) has Jacobian :math:`D_x f^T + \\partial_t f^T\\,\\nabla T` and
    :math:`\\nabla T = -\\nabla_{x_0} h_2/\\partial_t h_2` by the implicit-function theorem on
    (19).  The numerator of :math:`\\det D_xF_2` factors as :math:`\\sin\\Phi\\cdot L\\Phi`; the
    coefficients of :math:`L` are read off the first derivatives of :math:`\\Phi`.

    Returns
    -------
    (LinearOperator, sympy.Expr)
        :math:`L` in the variables ``(t, z0, theta0, zd0, thetad0)`` (3DoF) or ``(t, z0, zd0)``,
        and the determinant as derived (a function of the derivatives of :math:`\\Phi`).
    """
    model = model or slip3d()
    key = repr(model)  # derived once per model and run: (51) and the kinematic-rate variant both need it
    if key in _OPERATORS:
        return _OPERATORS[key]
    x0 = list(model.liftoff)
    Phi = sp.Function("Phi")(t, *x0)
    from .involution import flight_flow_reduced

    flow = flight_flow_reduced(model, x0, t)
    h = flow[0] - sp.cos(Phi)
    grad_T = sp.Matrix([[-sp.diff(h, v) / sp.diff(h, t) for v in x0]])
    DF = flow.jacobian(x0) + sp.diff(flow, t) * grad_T
    det = sp.together(sp.expand(DF.det(method="berkowitz")))
    num, _ = sp.fraction(det)
    num = sp.expand(num)
    coeffs = {}
    derivs = {v: sp.Derivative(Phi, v) for v in [t] + x0}
    L_of_Phi = sp.expand(sp.cancel(num / sp.sin(Phi)))  # exact: sin(Phi) divides every term of num
    for v, d in derivs.items():
        coeffs[v] = sp.simplify(L_of_Phi.coeff(d))
    rest = sp.simplify(L_of_Phi - sum(c * derivs[v] for v, c in coeffs.items()))
    if rest != 0:
        raise ArithmeticError(f"det D_xF_2 numerator is not sin(Phi) times a linear operator: rest {rest}")
    # Normalise so that the coefficient of d/dt is 1.
    ct = coeffs[t]
    coeffs = {v: sp.simplify(c / ct) for v, c in coeffs.items()}
    _OPERATORS[key] = (LinearOperator(coeffs), det)
    return _OPERATORS[key]


_OPERATORS: dict[str, tuple] = {}


def body_frame_pde(model: SlipModel | None = None) -> dict:
    """Rewrite :math:`L` of (40) in body coordinates :math:`(t, \\phi_{B_0}, \\dot\\phi_{B_0})`, eq. (51).

    A first-order operator transforms as :math:`L = (Lt)\\partial_t + (L\\phi_{B_0})
    \\partial_{\\phi_{B_0}} + (L\\dot\\phi_{B_0})\\partial_{\\dot\\phi_{B_0}}` on functions of the new
    coordinates (chain rule).

    Returns
    -------
    dict
        ``"operator"`` (:class:`LinearOperator` of (40)), ``"L_t"``, ``"L_phiB"`` (equals
        :math:`-\\dot\\phi_{B_0}`), ``"coefficient"`` (:math:`L\\dot\\phi_{B_0}`, the coefficient of
        (51)), ``"L_theta"`` (:math:`L\\theta(t) = 0`), ``"C_B"``.
    """
    L, _ = singularity_operator(model)
    CB = body_output_map()["C_B"]
    theta_t = theta0 + thetad0 * t
    coeff = sp.simplify(L(CB[1]))
    return {
        "operator": L,
        "L_t": sp.simplify(L(t)),
        "L_phiB": sp.simplify(L(CB[0])),
        "coefficient": sp.factor(coeff),
        "L_theta": sp.simplify(L(theta_t)),
        "C_B": CB,
    }


def coefficient_counterexample(coefficient: sp.Expr | None = None) -> dict:
    """Two liftoff states with equal :math:`(\\phi_{B_0}, \\dot\\phi_{B_0})` and different coefficient.

    Both states have :math:`z_0 = 1/2`, :math:`\\phi_{B_0} = 1`, :math:`\\dot\\phi_{B_0} = 0`; they
    differ in :math:`\\dot z_0` (0 and 1/2), with :math:`\\theta_0, \\dot\\theta_0` solved from (37).
    Hence the coefficient of (51) is not a function of :math:`(t, \\phi_{B_0}, \\dot\\phi_{B_0})`.

    Returns
    -------
    dict
        ``"states"`` (two dicts of exact values), ``"C_B"`` (equal), ``"values"`` (different).
    """
    coefficient = body_frame_pde()["coefficient"] if coefficient is None else coefficient
    CB = body_output_map()["C_B"]
    B, Bd, zz = sp.Integer(1), sp.Integer(0), sp.Rational(1, 2)
    states = []
    for zdv in (sp.Integer(0), sp.Rational(1, 2)):
        states.append({z0: zz, zd0: zdv, theta0: B - sp.acos(zz), thetad0: Bd + zdv / sp.sqrt(1 - zz**2)})
    cbs = [sp.simplify(CB.subs(s)) for s in states]
    vals = [sp.nsimplify(sp.simplify(coefficient.subs(s))) for s in states]
    return {"states": states, "C_B": cbs, "values": vals}


def kinematic_rate_variant(model: SlipModel | None = None, *, dps: int = 30) -> dict:
    r"""Section 3.4 with the *kinematic* leg rate instead of (37): the conclusion persists.

    Replaces :math:`\dot\phi_{B_0}` by :math:`K = z_0\dot y_0 - y_0\dot z_0 + \dot\theta_0`
    (the COM polar-angle rate about the toe at liftoff, :math:`\dot y_0` from energy).  A
    policy :math:`\Phi(t, \phi_{B_0}, K)` is globally singular iff
    :math:`\partial_t\Phi + (L\phi_{B_0})\partial_{\phi_{B_0}}\Phi + (LK)\partial_K\Phi = 0`.
    At three liftoff states sharing :math:`(\phi_{B_0}, K) = (1, 0.9)` the rows
    :math:`(1, L\phi_{B_0}, LK)` are linearly independent, so the gradient of :math:`\Phi`
    vanishes there: :math:`\Phi` is constant.

    Returns
    -------
    dict
        ``"L_phiB"``, ``"L_K"`` (symbolic, as :math:`L` gives them, not simplified), ``"states"``
        (decimal strings), ``"det"`` (mpf).
    """
    import mpmath

    model = model or slip3d()
    L, _ = singularity_operator(model)
    E0, I = model.E0, model.I
    y0 = sp.sqrt(1 - z0**2)
    yd0 = sp.sqrt(2 * (E0 - z0) - zd0**2 - I * thetad0**2)
    B = sp.acos(z0) + theta0
    K = z0 * yd0 - y0 * zd0 + thetad0
    LB, LK = L(B), L(K)  # evaluated numerically below: simplify would only change their printed form
    f = sp.lambdify((z0, theta0, zd0, thetad0), [B, K, LB, LK], "mpmath")
    rows, states = [], []
    with mpmath.workdps(dps):
        Bt, Kt = mpmath.mpf(1), mpmath.mpf("0.9")
        for zz, zzd in (("0.9", "0.3"), ("0.8", "0.1"), ("0.85", "-0.4")):
            zz, zzd = mpmath.mpf(zz), mpmath.mpf(zzd)
            th = Bt - mpmath.acos(zz)
            thd = mpmath.findroot(lambda w: f(zz, th, zzd, w)[1] - Kt, mpmath.mpf("0.1"))
            v = f(zz, th, zzd, thd)
            rows.append([1, v[2], v[3]])
            states.append({"z0": mpmath.nstr(zz, dps), "theta0": mpmath.nstr(th, dps),
                           "zd0": mpmath.nstr(zzd, dps), "thetad0": mpmath.nstr(thd, dps),
                           "phi_B0": mpmath.nstr(v[0], 10), "K": mpmath.nstr(v[1], 10)})
        det = mpmath.det(mpmath.matrix(rows))
    return {"L_phiB": LB, "L_K": LK, "states": states, "det": det}


@register("body_frame")
def derive_body_frame() -> Derivation:
    """Section 3.4: (37) from geometry, (40) -> (51), and constant body-frame policies."""
    geo = body_output_map()
    pde = body_frame_pde()
    L = pde["operator"]
    coeff = pde["coefficient"]
    derived_coeff = (z0**2 - 1 + zd0**2 * z0) / (1 - z0**2) ** sp.Rational(3, 2)
    rng = [(0.1, 0.95), (-1, 1)]
    coeff_ok = identity_holds(coeff, derived_coeff, [z0, zd0], rng)
    expected_L = {t: 1, zd0: 1, z0: -zd0, theta0: -thetad0, thetad0: 0}
    L_ok = all(sp.simplify(L.coefficients[v] - c) == 0 for v, c in expected_L.items())
    ce = coefficient_counterexample(coeff)
    ce_ok = ce["C_B"][0] == ce["C_B"][1] and ce["values"][0] != ce["values"][1]
    # Chain rule check on a concrete body-frame policy (independent route).
    Phi_c = phi_B0 * phid_B0 + t * phid_B0**2
    CB = pde["C_B"]
    policy = Phi_c.subs({phi_B0: CB[0], phid_B0: CB[1]}, simultaneous=True) - (theta0 + thetad0 * t)
    transformed = (sp.diff(Phi_c, t) - phid_B0 * sp.diff(Phi_c, phi_B0) + derived_coeff * sp.diff(Phi_c, phid_B0))
    chain_ok = identity_holds(L(policy), transformed.subs({phi_B0: CB[0], phid_B0: CB[1]}, simultaneous=True),
                              list(_VARS), _RANGES)
    # Consequence: d/dphid Phi = 0, then Phi_t - phid Phi_B = 0 for all phid -> Phi_B = 0 = Phi_t.
    P2 = sp.Function("Phi_CB")(t, phi_B0)
    rest = sp.diff(P2, t) - phid_B0 * sp.diff(P2, phi_B0)
    consequence = sp.diff(rest, phid_B0)
    # theta(t) about the apex: theta_A + thetadot_A (t - t_A) with (42): t_A = zd0, theta_A = theta0 + thetad0 zd0
    th_ok = identity_holds(theta0 + thetad0 * t, (theta0 + thetad0 * zd0) + thetad0 * (t - zd0), [theta0, thetad0, zd0, t])
    theta_A = theta0 + thetad0 * zd0
    th_apex_dotted = identity_holds(theta0 + thetad0 * zd0, theta_A, [theta0, thetad0, zd0])
    rate_is_37 = sp.simplify(geo["rate_difference"]) == 0
    kin = kinematic_rate_variant()
    kin_ok = abs(kin["det"]) > 1e-3
    proved = (kin_ok and geo["geometry_ok"] and L_ok and coeff_ok and ce_ok and chain_ok
              and pde["L_theta"] == 0 and sp.simplify(pde["L_phiB"] + CB[1]) == 0 and th_ok)
    steps = [
        "Leg geometry at liftoff: $(y_0, z_0) = (\\sin a_0, \\cos a_0)$ with $y_0 = +\\sqrt{1-z_0^2}$, so "
        "$a_0 = \\arccos z_0$; body frame adds the pitch, eq. (36); the rate is $d/dt\\,\\arccos z(t)$.",
        Equation(r"C_B(x_0)", geo["C_B"], "(37)"),
        Equation(r"\dot\psi_0 - \left(-\tfrac{\dot z_0}{\sqrt{1-z_0^2}}\right)", geo["rate_difference"], "",
                 note="kinematic rate of the COM polar angle about the toe minus the rate in (37); "
                      "equals z0*zetadot0/y0"),
        "From $\\det D_xF_2 = 0$ (implicit differentiation of (19), $\\phi$ undefined): numerator "
        "$= \\sin\\phi\\cdot L\\phi$ with",
        Equation("L", L.latex(), "(40)"),
        Equation(r"L\,\theta(t)", pde["L_theta"], ""),
        Equation(r"L\,\phi_{B_0}", pde["L_phiB"], "", note="= -phid_B0"),
        Equation(r"L\,\dot\phi_{B_0}", coeff, "(51)"),
        Equation(r"L\,\phi", (r"\partial_t\phi_{C_B} - \dot\phi_{B_0}\partial_{\phi_{B_0}}\phi_{C_B}"
                                       r" + \frac{z_0^2-1+\dot z_0^2 z_0}{(1-z_0^2)^{3/2}}\partial_{\dot\phi_{B_0}}\phi_{C_B}"),
                 "(51)"),
        f"Two states with equal $(\\phi_{{B_0}}, \\dot\\phi_{{B_0}}) = (1, 0)$: $z_0 = 1/2$, $\\dot z_0 = 0$ "
        f"and $\\dot z_0 = 1/2$; coefficient values ${sp.latex(ce['values'][0])}$ and "
        f"${sp.latex(ce['values'][1])}$. So $\\partial_{{\\dot\\phi_{{B_0}}}}\\phi_{{C_B}} = 0$; then "
        "$\\partial_t\\phi_{C_B} = \\dot\\phi_{B_0}\\partial_{\\phi_{B_0}}\\phi_{C_B}$ for all "
        "$\\dot\\phi_{B_0}$ and differentiating in $\\dot\\phi_{B_0}$:",
        Equation(r"\partial_{\dot\phi_{B_0}}\left(\partial_t\phi_{C_B} - \dot\phi_{B_0}\partial_{\phi_{B_0}}\phi_{C_B}\right)",
                 consequence, "", note="hence d/dphi_B0 Phi_CB = 0 = d/dt Phi_CB: phi_CB is constant"),
    ]
    return Derivation("body_frame", "Body-frame sensing (Section 3.4)", ("(36)", "(37)", "(38)", "(40)", "(51)"),
                      tuple(steps), coeff, proved,
                      data={"coefficient_closed_form": derived_coeff, "ranges": rng, "coefficient_ok": coeff_ok,
                            "theta_A": theta_A, "theta_rewrite_ok": th_ok, "theta_apex_ok": th_apex_dotted,
                            "rate_is_37": rate_is_37, "kinematic_det": kin["det"]})
