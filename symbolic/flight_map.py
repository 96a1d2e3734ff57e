"""The flight-map Jacobian determinant, eqs. (30)-(35) and (50) of the paper.

The flight map on the reduced liftoff coordinates is :math:`F_2(x_0) = f_2^{t_{TD}(x_0)}(x_0)`
with the closed-form flow (17) and the touchdown time defined implicitly by the threshold
equation (19), :math:`h_2(x_0, t) = z(t) - \\cos\\phi(t, x_0) = 0`.  Everything here is
*derived* with SymPy from those two definitions:

* :func:`general_determinant` -- :math:`\\det D_xF_2` for an arbitrary policy (an undefined
  function :data:`phi`), first in terms of :math:`\\partial t_{TD}` (30), then, by implicit
  differentiation of (19), as :math:`1 + \\Delta^{num}/\\Delta^{den}` (31), (33);
* :func:`det_flight_map` -- the same for a concrete :class:`~symfactor.symbolic.policy.Policy`;
* :func:`det_at_symmetric_fixed_point` -- its value at a symmetric fixed point
  (:math:`t_{TD} = 2\\dot z_0`, :math:`\\sin\\phi = -\\sqrt{1 - z_0^2}`), written in the
  touchdown coordinates of the fixed point :math:`\\bar x` (liftoff state :math:`G\\bar x`);
* :func:`eq50` and :func:`k_intervals` -- the RHex-like policy (49): eq. (50) and the exact
  sets of ``k`` with :math:`|\\det| <, =, > 1`.

Registered derivations: ``flight_det`` ((30), (31)), ``flight_det_2d`` ((33)),
``flight_det_relations`` ((32), (34), eigenvalues of :math:`DR_2`), ``det_factorisation``
((35)) and ``rhex_det`` ((49), (50)).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import mpmath
import sympy as sp

from .derivation import Derivation, Equation, identity_holds, register
from .errors import InvalidParameter, InvalidPolicy
from .expressions import exact_number
from .latex import latex_of
from .models import SlipModel, slip2d, slip3d, slip_of_dof, t, theta, theta0, thetad, thetad0, z, z0, zd, zd0
from .policy import POLICY_VARIABLES, Policy, rhex

__all__ = [
    "phi", "t_TD", "liftoff_symbols", "reduced_flow", "general_determinant", "GeneralDeterminant", "form_31",
    "det_flight_map", "det_flight_map_direct", "det_at_symmetric_fixed_point", "policy_expression",
    "to_touchdown_coordinates", "eq50", "eq50_expression", "k_intervals", "k_intervals_at",
    "eigenvalues_at_fixed_point", "display",
]

#: An arbitrary leg-angle policy phi(t, z0, theta0, zd0, thetad0) (undefined SymPy function).
phi = sp.Function("phi", real=True)
#: The touchdown time t_TD(x0) as an undefined function of the liftoff state.
t_TD = sp.Function("t_TD", real=True)


def liftoff_symbols(dof: int) -> tuple[sp.Symbol, ...]:
    """Liftoff-state symbols in reduced-coordinate order: ``(z0, theta0, zd0, thetad0)`` or ``(z0, zd0)``."""
    return _default_model(dof).liftoff


@lru_cache(maxsize=None)
def _default_model(dof: int) -> SlipModel:
    return slip_of_dof(dof)


def reduced_flow(dof: int, time) -> sp.Matrix:
    """Flight flow (17) restricted to the reduced coordinates, started at the liftoff symbols.

    .. math:: f_2^t(x_0) = (z_0 + \\dot z_0 t - t^2/2,\\ \\theta_0 + \\dot\\theta_0 t,\\
              \\dot z_0 - t,\\ \\dot\\theta_0)

    obtained from :meth:`SlipModel.flight_flow` by dropping ``y, yd`` (they decouple, eq. (24)).
    """
    model = _default_model(dof)
    start = {v: v for v in model.state}
    start.update({z: z0, zd: zd0, theta: theta0, thetad: thetad0})
    full = model.flight_flow(time, [start[v] for v in model.state])
    keep = [model.state.index(v) for v in model.reduced]
    return sp.Matrix([full[i] for i in keep])


# ------------------------------------------------------------------------------ general form
@dataclass(frozen=True)
class GeneralDeterminant:
    """:math:`\\det D_xF_2` for an arbitrary policy, as derived by :func:`general_determinant`.

    Attributes
    ----------
    dof : int
    phi : sympy.Expr
        ``phi(t, z0, theta0, zd0, thetad0)`` (or ``phi(t, z0, zd0)``), undefined.
    jacobian : sympy.Matrix
        :math:`D_xF_2` with the derivatives of the undefined :data:`t_TD`.
    det_in_t : sympy.Expr
        Eq. (30): the determinant in terms of :math:`\\partial t_{TD}`.
    grad_t : dict
        :math:`\\partial_v t_{TD} = -\\partial_v h_2 / \\partial_t h_2` at ``t = t_TD``.
    num, den : sympy.Expr
        :math:`\\Delta^{num}`, :math:`\\Delta^{den}` of eq. (31) (at ``t = t_TD``).
    det : sympy.Expr
        ``1 + num/den``.
    combined_num : sympy.Expr
        ``num + den``: ``det = combined_num / den``; equals ``sin(phi) * L phi``.
    """

    dof: int
    phi: sp.Expr
    jacobian: sp.Matrix
    det_in_t: sp.Expr
    grad_t: dict
    num: sp.Expr
    den: sp.Expr
    det: sp.Expr
    combined_num: sp.Expr

    @property
    def variables(self) -> tuple[sp.Symbol, ...]:
        return liftoff_symbols(self.dof)

    def partial(self, var) -> sp.Expr:
        """:math:`\\partial_{var}\\phi` as it appears in the formulas."""
        return sp.Derivative(self.phi, var)

    def placeholders(self) -> dict:
        """Map ``phi`` and its first partials to plain symbols (for identity checks)."""
        m = {sp.sin(self.phi): sp.Symbol("S_phi", real=True), sp.cos(self.phi): sp.Symbol("C_phi", real=True)}
        for v in (t,) + self.variables:
            m[self.partial(v)] = sp.Symbol(f"phi_{v.name}", real=True)
        return m


def _phi_of(dof: int) -> sp.Expr:
    return phi(t, *liftoff_symbols(dof))


@lru_cache(maxsize=None)
def general_determinant(dof: int) -> GeneralDeterminant:
    """Derive :math:`\\det D_xF_2` for an arbitrary policy, eqs. (30) and (31)/(33).

    Steps (all by SymPy): (i) differentiate :math:`F_2(x_0) = f_2^{t_{TD}(x_0)}(x_0)` with
    :math:`t_{TD}` an undefined function (chain rule) and take the determinant -> eq. (30);
    (ii) differentiate the threshold identity :math:`h_2(t_{TD}(x_0), x_0) \\equiv 0` and solve
    the resulting linear equation for :math:`\\partial_v t_{TD}`; (iii) substitute and split the
    result as ``1 + num/den`` with ``den`` :math:`= \\partial_t h_2` -> eq. (31), (33) for 2DoF.

    Parameters
    ----------
    dof : {2, 3}

    Returns
    -------
    GeneralDeterminant
    """
    X = liftoff_symbols(dof)
    T = t_TD(*X)
    F = reduced_flow(dof, T)
    J = F.jacobian(sp.Matrix(X))
    det_in_t = sp.expand(J.det(method="laplace"))  # cofactor expansion, then the canonical expanded form
    # (ii) implicit differentiation of h2(t_TD(x0), x0) = 0
    P = _phi_of(dof)
    h2 = reduced_flow(dof, t)[0] - sp.cos(P)
    dT = sp.Symbol("dT")
    grad = {}
    for v in X:
        # d/dv h2(T(x0), x0) = h_t * dT/dv + h_v = 0
        eq = sp.diff(h2, t) * dT + sp.diff(h2, v)
        a, b = sp.expand(eq).coeff(dT), eq.subs(dT, 0)   # linear in dT: a dT + b = 0
        grad[v] = -b / a
    subs = {sp.Derivative(T, v): grad[v] for v in X}
    det_t = sp.expand(det_in_t.subs(subs).subs(T, t))
    # (iii) split as 1 + num/den with den = dh2/dt
    den = sp.expand(sp.diff(h2, t))
    num = sp.expand(sp.together(det_t - 1) * den)
    num = sp.expand(sp.cancel(num))
    det = 1 + num / den
    combined = sp.expand(num + den)
    return GeneralDeterminant(dof, P, J, det_in_t, grad, num, den, det, combined)


# ------------------------------------------------------------------------------ concrete policies
def policy_expression(model: SlipModel, policy: Policy, *, keep_symbolic: bool = False) -> sp.Expr:
    """The policy's angle with its parameters (and the model's ``E0``) substituted.

    With ``keep_symbolic=True`` parameters without a value stay symbolic (for closed forms in
    ``k``, ``omega``...); otherwise a missing value raises :class:`InvalidPolicy`.
    """
    if not isinstance(policy, Policy):
        raise InvalidParameter("policy", type(policy).__name__, "a symfactor Policy")
    if not keep_symbolic:
        return policy.bound(model)
    values = dict(policy.params)
    values.setdefault("E0", model.E0)
    expr = policy.expr.subs({s: values[s.name] for s in policy.parameter_symbols if s.name in values})
    absent = set(POLICY_VARIABLES.values()) - {t, *model.liftoff}  # liftoff coordinates the model lacks
    if expr.free_symbols & absent:
        raise InvalidPolicy(f"policy {policy.name or policy.expr} uses {'/'.join(sorted(map(str, absent)))} but the "
                            f"{model.dof}DoF model has no pitch")
    return expr


def _insert_policy(gd: GeneralDeterminant, expr: sp.Expr, form: sp.Expr) -> sp.Expr:
    """Replace phi and its partials in ``form`` by those of the concrete ``expr``."""
    reps = {gd.partial(v): sp.diff(expr, v) for v in (t,) + gd.variables}
    out = form.subs(reps)
    return out.subs(gd.phi, expr)


def det_flight_map(model: SlipModel, policy: Policy, *, keep_symbolic: bool = False,
                   form: str = "combined") -> sp.Expr:
    """:math:`\\det D_xF_2(x_0)` for a concrete policy, eq. (31) (eq. (33) for 2DoF).

    Parameters
    ----------
    model : SlipModel
    policy : Policy
    keep_symbolic : bool
        Keep parameters without a value symbolic (default: refuse them).
    form : {"combined", "paper"}
        ``"combined"``: :math:`\\sin\\phi\\,L\\phi / (\\sin\\phi\\,\\partial_t\\phi + \\dot z_0 - t)`
        with :math:`L` the operator of eq. (40) (a single fraction); ``"paper"``:
        ``1 + num/den`` as in (31).

    Returns
    -------
    sympy.Expr
        In ``t, z0, zd0[, theta0, thetad0]``; evaluate at ``t = t_TD(x0)``.

    Examples
    --------
    >>> from symfactor.symbolic.policy import rhex
    >>> d = det_flight_map(slip2d(), rhex(14, 1, sp.pi))
    >>> sp.simplify(d.subs({t: 1, z0: sp.Rational(9, 10), zd0: sp.Rational(1, 2)})).is_number
    True
    """
    gd = general_determinant(model.dof)
    expr = policy_expression(model, policy, keep_symbolic=keep_symbolic)
    if form == "combined":
        return _insert_policy(gd, expr, gd.combined_num) / _insert_policy(gd, expr, gd.den)
    if form == "paper":
        return 1 + _insert_policy(gd, expr, gd.num) / _insert_policy(gd, expr, gd.den)
    raise InvalidParameter("form", form, "'combined' or 'paper'")


def det_flight_map_direct(model: SlipModel, policy: Policy) -> sp.Expr:
    """Independent route to :math:`\\det D_xF_2`: Jacobian of the concrete flow map.

    Builds :math:`\\partial_{x_0} f_2^t + f_2(f_2^t(x_0))\\,\\nabla t_{TD}^\\top` with
    :math:`\\nabla t_{TD} = -\\nabla_{x_0} h_2/\\partial_t h_2` for the concrete policy and takes
    its determinant (no use of the general formula).  Used to test :func:`det_flight_map`.
    """
    X = liftoff_symbols(model.dof)
    expr = policy_expression(model, policy)
    flow = reduced_flow(model.dof, t)
    h2 = flow[0] - sp.cos(expr)
    grad = sp.Matrix([[-sp.diff(h2, v) / sp.diff(h2, t) for v in X]])
    J = flow.jacobian(sp.Matrix(X)) + sp.diff(flow, t) * grad
    return J.det(method="berkowitz")


def to_touchdown_coordinates(model: SlipModel, expr: sp.Expr) -> sp.Expr:
    """Rewrite an expression in the liftoff state ``x0 = G xbar`` in the touchdown state ``xbar``.

    ``z0 -> z``, ``zd0 -> -zd``, ``theta0 -> -theta``, ``thetad0 -> thetad`` (``G`` of (14)).
    """
    return sp.sympify(expr).subs({z0: z, zd0: -zd, theta0: -theta, thetad0: thetad}, simultaneous=True)


def det_at_symmetric_fixed_point(model: SlipModel, policy: Policy, *, keep_symbolic: bool = False,
                                 coordinates: str = "touchdown") -> sp.Expr:
    """:math:`\\det D_xF_2(G\\bar x)` at a symmetric fixed point :math:`\\bar x` (Section 3.1.2).

    At a fixed point of :math:`F_2\\circ G` liftoff and touchdown heights agree, so
    :math:`t_{TD} = 2\\dot z_0` and :math:`\\sin\\phi(t_{TD}, x_0) = -\\sqrt{1 - z_0^2}` (the toe
    ahead of the hip, eq. (20)).  These are substituted into the general formula (31) *before*
    the concrete policy is inserted (so only the explicit :math:`\\sin\\phi` factor is replaced).

    Parameters
    ----------
    model, policy
    keep_symbolic : bool
        Keep unset policy parameters symbolic.
    coordinates : {"touchdown", "liftoff"}
        ``"touchdown"`` (default): in the fixed point's own coordinates ``z, zd[, theta, thetad]``
        (liftoff state ``G xbar``: ``zd0 = -zd``...), the form of eq. (50); ``"liftoff"``: in
        ``z0, zd0[, theta0, thetad0]``.

    Returns
    -------
    sympy.Expr
        By (32)/(34) and (35), :math:`|\\det D_xR(\\bar x)|` equals its absolute value.
    """
    gd = general_determinant(model.dof)
    expr = policy_expression(model, policy, keep_symbolic=keep_symbolic)
    at = {sp.sin(gd.phi): -sp.sqrt(1 - z0**2)}
    num = _insert_policy(gd, expr, gd.num.subs(at)).subs(t, 2 * zd0)
    den = _insert_policy(gd, expr, gd.den.subs(at)).subs(t, 2 * zd0)
    value = 1 + num / den
    if coordinates == "liftoff":
        return value
    if coordinates == "touchdown":
        return to_touchdown_coordinates(model, value)
    raise InvalidParameter("coordinates", coordinates, "'touchdown' or 'liftoff'")


# ------------------------------------------------------------------------------ eigenvalues
def eigenvalues_at_fixed_point(dof: int):
    """Characteristic polynomial of :math:`D_xR_2(\\bar x)` at a fixed point, factored.

    Uses :math:`D_xF_2 = \\partial_{x_0}f_2^{t} + f_2 \\nabla t_{TD}^\\top` with generic gradient
    symbols and :math:`t_{TD} = 2\\dot z_0`; returns ``(lam, factored charpoly, det DF2 at G xbar)``.
    """
    X = liftoff_symbols(dof)
    g = sp.symbols(" ".join(f"g_{v.name}" for v in X), real=True)
    T = sp.Symbol("T", real=True)
    flow = reduced_flow(dof, T)
    grad = sp.Matrix([list(g)])
    DF = flow.jacobian(sp.Matrix(X)) + sp.diff(flow, T) * grad
    G = _default_model(dof).G
    DR = (DF * G).subs(T, 2 * zd0)
    lam = sp.Symbol("lambda")
    cp = sp.factor((DR - lam * sp.eye(dof * 2 - 2)).det(method="laplace"))
    return lam, cp, sp.expand(DF.det(method="laplace").subs(T, 2 * zd0)), DR


# ------------------------------------------------------------------------------ eq. (50)
_K, _OMEGA, _ALPHA_A = sp.symbols("k omega alpha_A", real=True)


@lru_cache(maxsize=None)
def eq50_expression() -> sp.Expr:
    """The derived closed form of eq. (50): :math:`\\det D_xF_2(G\\bar x)` for policy (49).

    In the touchdown fixed point ``z, zd`` and the symbols ``k, omega`` (``alpha_A`` drops out).
    Derived by :func:`det_at_symmetric_fixed_point`; returned over a common denominator
    (``together`` and ``factor``, exact rational rewriting in ``sqrt(1 - z^2)``; a prior
    ``simplify`` gave the identical expression at ten times the cost).
    """
    raw = det_at_symmetric_fixed_point(slip2d(), rhex(), keep_symbolic=True)
    return sp.factor(sp.together(raw))


@lru_cache(maxsize=None)
def _eq50_callable():
    return sp.lambdify((z, zd, _K, _OMEGA), eq50_expression(), modules="mpmath")


def eq50(z_bar, zd_bar, k, omega, *, dps: int = 30):
    """Evaluate the derived eq. (50), :math:`\\det D_xF_2(G\\bar x)`, for policy (49).

    Parameters
    ----------
    z_bar, zd_bar : number or str
        Touchdown fixed point :math:`\\bar x = (\\bar z, \\dot{\\bar z})` with ``-1 < z_bar < 1``,
        ``zd_bar < 0`` (descending at touchdown).
    k, omega : number or str
        Policy (49) gains.
    dps : int
        Working precision (decimal digits), scoped.

    Returns
    -------
    mpmath.mpf
        The signed determinant; :math:`|\\det D_xR(\\bar x)|` is its absolute value (eqs. (34), (35)).

    Raises
    ------
    InvalidParameter
        For ``|z_bar| >= 1``, ``zd_bar >= 0``, or a vanishing denominator
        :math:`\\omega\\sqrt{1-\\bar z^2} - \\dot{\\bar z} = 0` (touchdown tangency).
    """
    with mpmath.mp.workdps(dps):
        try:
            zb, zdb, kk, om = (mpmath.mpf(v) for v in (z_bar, zd_bar, k, omega))
        except (TypeError, ValueError) as exc:
            raise InvalidParameter("eq50 arguments", (z_bar, zd_bar, k, omega), f"real numbers ({exc})") from None
        if not abs(zb) < 1:
            raise InvalidParameter("z_bar", z_bar, "a touchdown height with -1 < z_bar < 1")
        if not zdb < 0:
            raise InvalidParameter("zd_bar", zd_bar, "a negative touchdown vertical velocity")
        den = om * mpmath.sqrt(1 - zb**2) - zdb
        if abs(den) < mpmath.mpf(10) ** (-dps + 5):
            raise InvalidParameter("omega", omega, "omega*sqrt(1 - z_bar^2) != zd_bar (the touchdown is tangential)")
        return +_eq50_callable()(zb, zdb, kk, om)


@lru_cache(maxsize=None)
def k_intervals():
    """Exact sets of ``k`` with :math:`|\\det D_xF_2(G\\bar x)| <, =, > 1` for policy (49).

    Derivation: with :math:`N/D` the reduced eq. (50), :math:`|N/D| < 1 \\iff N^2 - D^2 < 0`;
    :math:`N^2 - D^2` is a quadratic in ``k`` with leading coefficient :math:`\\dot{\\bar z}^2 > 0`
    and roots found by ``sympy.solve``: ``k = 1`` and
    :math:`k^* = 2\\omega\\sqrt{1-\\bar z^2}/\\dot{\\bar z} - 1`.  Hence ``< 1`` strictly between
    the roots, ``= 1`` at the roots, ``> 1`` outside (any sign of ``omega``; needs
    :math:`\\dot{\\bar z} \\ne 0` and :math:`D \\ne 0`).

    Returns
    -------
    dict
        ``{"k_star": expr, "roots": [...], "quadratic": N^2 - D^2 (factored), "leading": coeff}``.
    """
    e = eq50_expression()
    N, D = sp.fraction(sp.together(e))
    quad = sp.expand(N**2 - D**2)
    roots = sp.solve(quad, _K)
    lead = sp.Poly(quad, _K).LC()
    k_star = [r for r in roots if sp.simplify(r - 1) != 0]
    return {"k_star": sp.simplify(k_star[0]) if k_star else sp.Integer(1), "roots": roots,
            "quadratic": sp.factor(quad), "leading": sp.factor(lead), "N": N, "D": D}


def k_intervals_at(z_bar, zd_bar, omega) -> dict:
    """The three sets of ``k`` for a concrete (exact or decimal) fixed point and ``omega``.

    Solves ``|det| < 1`` with ``sympy.solve_univariate_inequality`` and ``= 1`` with
    ``sympy.solve`` on the derived eq. (50) (independent of :func:`k_intervals`, which it is
    tested against); ``> 1`` is the rest of the real line (exact set algebra).

    Parameters
    ----------
    z_bar, zd_bar, omega : int, float, str or exact SymPy number
        Kept exact: a string is parsed by the whitelist parser (``"0.8772"`` -> ``2193/2500``,
        ``"pi"``), a float becomes its exact decimal, never ``sympify``.

    Returns
    -------
    dict of sympy.Set
        keys ``"<1"``, ``"=1"``, ``">1"``.

    Raises
    ------
    InvalidParameter
        For a value that is not a real constant, or unless ``-1 < z_bar < 1`` and ``zd_bar < 0``.
    """
    vals = {z: exact_number(z_bar, "z_bar"), zd: exact_number(zd_bar, "zd_bar"), _OMEGA: exact_number(omega, "omega")}
    if not (abs(vals[z]) < 1) or not (vals[zd] < 0):
        raise InvalidParameter("fixed point", (z_bar, zd_bar), "-1 < z_bar < 1 and zd_bar < 0")
    N, D = sp.fraction(sp.together(eq50_expression().subs(vals)))
    kk = sp.Symbol("k", real=True)
    N, D = N.subs(_K, kk), D.subs(_K, kk)
    lt = sp.solve_univariate_inequality(N**2 - D**2 < 0, kk, relational=False)
    eq = sp.FiniteSet(*sp.solve(N**2 - D**2, kk))
    # N^2 - D^2 is a real polynomial in k, defined on all of R: its positive set is the rest
    gt = sp.Complement(sp.Reals, sp.Union(lt, eq))
    return {"<1": lt, "=1": eq, ">1": gt}


# ------------------------------------------------------------------------------ derivations
_TEX_NAMES = {"t": "t", "z0": r"z_0", "zd0": r"\dot z_0", "theta0": r"\theta_0", "thetad0": r"\dot\theta_0"}


def display(expr):
    """Compact form for LaTeX: ``phi(t, x0) -> \\phi``, its partials -> ``\\partial_v\\phi``, same for ``t_TD``."""
    expr = sp.sympify(expr)
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(display)
    reps = {}
    for d in expr.atoms(sp.Derivative):
        f = d.expr
        if isinstance(f, sp.core.function.AppliedUndef) and f.func in (phi, t_TD) and len(d.variables) == 1:
            name = r"\phi" if f.func == phi else "t_{TD}"
            reps[d] = sp.Symbol(r"\partial_{" + _TEX_NAMES.get(d.variables[0].name, d.variables[0].name) + "}" + name)
    out = expr.subs(reps)
    reps2 = {f: sp.Symbol(r"\phi" if f.func == phi else "t_{TD}") for f in out.atoms(sp.core.function.AppliedUndef)
             if f.func in (phi, t_TD)}
    return out.subs(reps2)


def _placeholder_symbols(gd: GeneralDeterminant):
    ph = gd.placeholders()
    return ph, [t, *gd.variables, *ph.values()]


def _form_30(dof: int) -> sp.Expr:
    """Eq. (30) as derived: ``1 - d_{zd0} t_TD + zd0 d_{z0} t_TD (+ thetad0 d_{theta0} t_TD)``."""
    X = liftoff_symbols(dof)
    d = {v: sp.Derivative(t_TD(*X), v) for v in X}
    out = 1 - d[zd0]
    for ip, iv in _default_model(dof).reduced_pairs:  # + qd0 d_{q0} t_TD for each position q
        out += X[iv] * d[X[ip]]
    return out


def _grad_placeholders(dof: int):
    X = liftoff_symbols(dof)
    T = t_TD(*X)
    return {sp.Derivative(T, v): sp.Symbol(f"tTD_{v.name}", real=True) for v in X}


def form_31(gd: GeneralDeterminant, first=zd0):
    """``(Delta num, Delta den)`` of eq. (31) in the policy's partials.

    As derived, the first partial is with respect to ``first = zd0``; the proofs layer passes
    ``first=z0`` for the form as printed (its overdot lost)."""
    S = sp.sin(gd.phi)
    p = gd.partial
    X = liftoff_symbols(gd.dof)
    inner = p(first)
    for ip, iv in _default_model(gd.dof).reduced_pairs:  # - qd0 d_{q0} phi for each position q
        inner -= X[iv] * p(X[ip])
    return S * inner + t - zd0, S * p(t) - t + zd0


def _general_derivation(dof: int, key: str, title: str, refs: tuple[str, str]) -> Derivation:
    """The derivation ``key`` of det D_xF2 for the ``dof`` layout; ``refs`` are the equations it
    reproduces (the paper numbers the Delta form (31) for 3DoF and (33) for 2DoF)."""
    gd = general_determinant(dof)
    X = gd.variables
    gp = _grad_placeholders(dof)
    gsyms = list(gp.values())
    # (30): the det in dt equals the closed form _form_30
    d30 = gd.det_in_t.subs(gp)
    ok_30 = identity_holds(d30, _form_30(dof).subs(gp), gsyms + list(X))
    # (31)
    ph, syms = _placeholder_symbols(gd)
    num_c, den_c = form_31(gd)
    ok_31 = (identity_holds(gd.num.subs(ph), num_c.subs(ph), syms)
             and identity_holds(gd.den.subs(ph), den_c.subs(ph), syms))
    # combined numerator = sin(phi) * L phi
    L_phi = sp.expand(gd.combined_num / sp.sin(gd.phi))
    ok_comb = identity_holds((gd.combined_num - sp.sin(gd.phi) * L_phi).subs(ph), 0, syms)
    steps = [
        "The flight map on reduced liftoff coordinates is $F_2(x_0) = f_2^{t_{TD}(x_0)}(x_0)$ with the "
        "closed-form flow (17). Its Jacobian by the chain rule, with $t_{TD}$ an undefined function:",
        Equation(r"D_xF_2(x_0)", display(gd.jacobian)),
        "Its determinant (derived, eq. (30)):",
        Equation(r"\det D_xF_2(x_0)", display(gd.det_in_t), "(30)"),
        "Implicit differentiation of $h_2(t_{TD}(x_0), x_0) = z(t_{TD}) - \\cos\\phi(t_{TD}, x_0) \\equiv 0$ "
        "(eq. (19)) gives $\\partial_v t_{TD} = -\\partial_v h_2/\\partial_t h_2$:",
    ]
    for v in X:
        steps.append(Equation(latex_of(display(sp.Derivative(t_TD(*X), v))), display(gd.grad_t[v])))
    steps += [
        "Substituting and writing the result as $1 + \\Delta^{num}/\\Delta^{den}$ with "
        f"$\\Delta^{{den}} = \\partial_t h_2$ (eq. {refs[1]}), evaluated at $t = t_{{TD}}$:",
        Equation(r"\Delta_2^{1\,\mathrm{num}}", display(gd.num), refs[1]),
        Equation(r"\Delta_2^{1\,\mathrm{den}}", display(gd.den)),
        "Over a common denominator the determinant is $\\sin\\phi\\,L\\phi/\\Delta^{den}$ with",
        Equation(r"L\phi", display(L_phi), note="the operator of the PDE (40), see the characteristics section"),
    ]
    proved = ok_30 and ok_31 and ok_comb
    data = {"general": gd, "grad_placeholders": gp, "placeholders": ph, "symbols": syms, "det_30": d30,
            "form_30": _form_30(dof), "num_31": num_c, "den_31": den_c, "ok_30": ok_30, "ok_31": ok_31}
    return Derivation(key, title, refs, tuple(steps), gd.det, proved, data=data)


@register("flight_det")
def derive_flight_det() -> Derivation:
    """Eqs. (30), (31): :math:`\\det D_xF_2` for an arbitrary policy, 3DoF SLIP."""
    return _general_derivation(3, "flight_det", "Flight-map Jacobian determinant for an arbitrary policy (3DoF)",
                               ("(30)", "(31)"))


@register("flight_det_2d")
def derive_flight_det_2d() -> Derivation:
    """Eq. (33): the 2DoF form of :math:`\\det D_xF_2`."""
    return _general_derivation(2, "flight_det_2d", "Flight-map Jacobian determinant, 2DoF form", ("(30)", "(33)"))


@register("flight_det_relations")
def derive_relations() -> Derivation:
    """Eqs. (32), (34) from :math:`\\det G`, and the eigenvalues of :math:`D_xR_2(\\bar x)`.

    :math:`R_2 = F_2\\circ G` so :math:`D R_2(x) = DF_2(Gx)\\,G` and
    :math:`\\det DR_2(x) = \\det G \\cdot \\det DF_2(Gx)`; :math:`\\det G` is computed from the
    models' reduced :math:`G` and the relation is checked against a generic
    :math:`DF_2(Gx)` (a matrix of independent symbols).  The eigenvalues are the roots of the
    factored characteristic polynomial at a fixed point.
    """
    steps, ok, det_G, data = [], True, {}, {}
    for dof, label, model in ((3, "(32)", slip3d()), (2, "(34)", slip2d())):
        n = 2 * dof - 2
        detG = model.G.det()
        det_G[dof] = detG
        A = sp.Matrix(n, n, lambda i, j: sp.Symbol(f"a_{i}{j}"))  # generic D_xF_2(Gx)
        det_R2 = (A * model.G).det(method="laplace")
        rel_ok = sp.expand(det_R2 - detG * A.det(method="laplace")) == 0  # det(A G) = det G det A
        ok = ok and rel_ok
        steps.append(Equation(rf"\det G_{{{dof}\mathrm{{DoF}}}}", detG))
        sign = "" if detG == 1 else ("-" if detG == -1 else latex_of(detG) + r"\,")
        steps.append(Equation(r"\det D_xR_2(x)", sign + r"\det D_xF_2(G x)", label,
                              note=f"det(A G) - det(G) det(A) expands to zero for a generic {n}x{n} A: {rel_ok}"))
        lam, cp, detF, DR = eigenvalues_at_fixed_point(dof)
        roots = sp.roots(sp.Poly(sp.expand(cp), lam))
        got = []
        for r, m in roots.items():
            got += [r] * m
        # the eigenvalues must multiply to det D_xR2 = det G det DF2(G xbar) (consistency of the factorisation)
        ok = ok and len(got) == n and sp.expand(sp.Mul(*got) - detG * detF) == 0
        steps.append(f"At a fixed point ($t_{{TD}} = 2\\dot z_0$) the characteristic polynomial of $D_xR_2(\\bar x)$ "
                     f"({dof}DoF, generic gradient $g$ of $t_{{TD}}$) factors as")
        steps.append(Equation(r"\chi(\lambda)", cp))
        steps.append(Equation(r"\det D_xF_2(G\bar x)", detF))
        steps.append(Equation(r"\operatorname{spec} D_xR_2(\bar x)", sp.Tuple(*got)))
        data[dof] = {"A": A, "det_G": detG, "det_R2": det_R2, "eigenvalues": got, "det_F": detF,
                     "G_diagonal": tuple(model.G.diagonal())}
    return Derivation("flight_det_relations", "Determinants of R2 and F2; eigenvalues at a fixed point",
                      ("(32)", "(34)"), tuple(steps), {"det_G_3d": det_G[3], "det_G_2d": det_G[2]},
                      ok, data=data)


@register("det_factorisation")
def derive_factorisation() -> Derivation:
    """Eq. (35): :math:`|\\det DR(\\bar x)| = |\\det DR_2(\\bar x)|\\,|\\det DR_1(\\bar x)|`.

    Chain rule :math:`DR(\\bar x) = DR_2(R_1\\bar x)\\,DR_1(\\bar x)`, multiplicativity of det
    (proved for generic symbolic matrices), :math:`R_1\\bar x = \\bar x` at a symmetric fixed
    point, and :math:`\\det DR_1(\\bar x)^2 = 1` for an involution (:math:`R_1\\circ R_1 = id`
    differentiated at its fixed point).
    """
    steps, ok = [], True
    for n in (2, 3):
        A = sp.Matrix(n, n, lambda i, j: sp.Symbol(f"a_{i}{j}"))
        B = sp.Matrix(n, n, lambda i, j: sp.Symbol(f"b_{i}{j}"))
        holds = sp.expand((A * B).det(method="laplace") - A.det(method="laplace") * B.det(method="laplace")) == 0
        ok = ok and holds
        steps.append(f"Generic {n}x{n} matrices: $\\det(AB) - \\det A\\det B$ expands to zero: {holds}.")
    J = sp.Symbol("J1")
    det_R1 = sp.FiniteSet(*sp.solve(J**2 - 1, J))
    ok = ok and all(abs(v) == 1 for v in det_R1)
    steps += [
        "$R = R_2\\circ R_1 \\Rightarrow D_xR(\\bar x) = D_xR_2(R_1(\\bar x))\\,D_xR_1(\\bar x)$; "
        "$R_1\\circ R_1 = \\mathrm{id}$ and $R_1(\\bar x) = \\bar x$ give $D_xR_1(\\bar x)^2 = I$, so",
        Equation(r"\det D_xR_1(\bar x)", det_R1),
        Equation(r"|\det D_xR(\bar x)|", r"|\det D_xR_2(\bar x)|", "(35)"),
    ]
    return Derivation("det_factorisation", "Factorisation of the return-map determinant", ("(35)",),
                      tuple(steps), sp.Symbol(r"|\det D_xR_2(\bar x)|"), ok)


@register("rhex_det")
def derive_rhex_det() -> Derivation:
    """Eq. (50) for policy (49) and the exact k-sets with :math:`|\\det| <, =, > 1`."""
    model, pol = slip2d(), rhex()
    expr = policy_expression(model, pol, keep_symbolic=True)
    raw = det_at_symmetric_fixed_point(model, pol, keep_symbolic=True)
    closed = eq50_expression()
    rng = [(-0.95, 0.95), (-1.5, -0.05), (-3, 3), (-20, 20)]
    closed_ok = identity_holds(raw, closed, [z, zd, _K, _OMEGA], rng)
    ki = k_intervals()
    k_star = ki["k_star"]
    k_star_expected_form = 2 * _OMEGA * sp.sqrt(1 - z**2) / zd - 1
    kstar_ok = identity_holds(k_star, k_star_expected_form, [z, zd, _OMEGA], rng[:2] + rng[3:])
    # det at the lower root equals -1, at k = 1 equals +1
    at_kstar = identity_holds(closed.subs(_K, k_star), -1, [z, zd, _OMEGA], rng[:2] + rng[3:])
    at_one = identity_holds(closed.subs(_K, 1), 1, [z, zd, _OMEGA], rng[:2] + rng[3:])
    # illustration at the paper's k = 1 fixed point (Appendix C), omega = 14
    zb, zdb = sp.Rational(8772, 10000), sp.Rational(-764, 10000)
    sets = k_intervals_at(zb, zdb, 14)
    kstar_num = sp.N(k_star.subs({z: zb, zd: zdb, _OMEGA: 14}), 8)
    steps = [
        "Policy (49):", Equation(r"\phi(t, x_0)", expr, "(49)"),
        "At a symmetric fixed point $\\bar x = (\\bar z, \\dot{\\bar z})$ (touchdown state) the liftoff state is "
        "$G\\bar x = (\\bar z, -\\dot{\\bar z})$, $t_{TD} = 2\\dot z_0 = -2\\dot{\\bar z}$, "
        "$\\sin\\phi(t_{TD}) = -\\sqrt{1-\\bar z^2}$. Inserting into (33):",
        Equation(r"\det D_xF_2(G\bar x)", raw),
        Equation(r"\det D_xF_2(G\bar x)", closed, "(50)",
                 note="z, \\dot z denote the touchdown fixed point; |det D_xR| is its modulus by (34), (35)"),
        "$|N/D| < 1 \\iff N^2 - D^2 < 0$, a quadratic in $k$:",
        Equation(r"N^2 - D^2", ki["quadratic"]),
        Equation(r"k \in", sp.FiniteSet(*ki["roots"]), note="roots of N^2 - D^2 (sympy.solve)"),
        Equation(r"k^*", k_star),
        "The leading coefficient is $\\dot{\\bar z}^2 > 0$, hence $|\\det| < 1$ exactly for $k$ strictly between "
        "$k^*$ and 1, $|\\det| = 1$ for $k \\in \\{k^*, 1\\}$ ($\\det = -1$ at $k^*$, $+1$ at $k = 1$), and "
        "$|\\det| > 1$ otherwise. For $\\omega > 0$ and $\\dot{\\bar z} < 0$: $k^* < 1$, so $|\\det| < 1 \\iff k^* < k < 1$.",
        f"Example at the $k = 1$ fixed point $(0.8772, -0.0764)$ of Appendix C, $\\omega = 14$: $k^* = {kstar_num}$. "
        "Exact sets (solve\\_univariate\\_inequality):",
        Equation(r"\{k : |\det| < 1\}", sets["<1"]),
        Equation(r"\{k : |\det| = 1\}", sets["=1"]),
        Equation(r"\{k : |\det| > 1\}", sets[">1"]),
    ]
    proved = closed_ok and kstar_ok and at_kstar and at_one
    result = {"det": closed, "k_star": k_star, "sets_at_paper_point": sets}
    data = {"raw": raw, "k": _K, "omega": _OMEGA, "ranges": rng, "paper_point": (zb, zdb),
            "det_at_k_star_is_minus_one": at_kstar}
    return Derivation("rhex_det", "RHex-like policy (49): eq. (50) and its k-intervals", ("(49)", "(50)"),
                      tuple(steps), result, proved, data=data)


@register("rhex_family_det")
def derive_rhex_family_det() -> Derivation:
    """Family (53) (3DoF): :math:`\\det D_xF_2(G\\bar x)` at a symmetric fixed point, any :math:`\\alpha(t)`.

    Appendix A concludes :math:`|\\det D_xF_2| = 1` at a fixed point for ``k = 1`` (via Lemma 2,
    Lemma 3 and Theorem 3); here it is computed directly from (31), with :math:`\\alpha` an
    undefined function, for symbolic ``k``.
    """
    from .policy import rhex_family

    model, pol = slip3d(), rhex_family()
    value = sp.factor(sp.together(det_at_symmetric_fixed_point(model, pol, keep_symbolic=True).doit()))
    at_one = sp.simplify(value.subs(_K, 1))
    a1 = sp.Symbol("a_1", real=True)  # generic value of alpha'(t_TD)
    generic = value.replace(lambda e: isinstance(e, (sp.Subs, sp.Derivative)), lambda e: a1)
    minus_one = sp.factor(sp.together(generic - 1))
    k_two_is_one = identity_holds(generic.subs(_K, 2), 1, [z, zd, thetad, a1],
                                      [(0.5, 0.95), (-1, -0.1), (-0.5, 0.5), (-3, 3)], simplify=False)
    steps = [
        "Policy (53) with $\\alpha$ undefined, at a symmetric fixed point $\\bar x = (\\bar z, \\bar\\theta, "
        "\\dot{\\bar z}, \\dot{\\bar\\theta})$ (liftoff state $G\\bar x$, $t_{TD} = -2\\dot{\\bar z}$); $a_1 = \\alpha'(t_{TD})$:",
        Equation(r"\det D_xF_2(G\bar x)", generic, "(53)"),
        Equation(r"\det D_xF_2(G\bar x) - 1", minus_one, note="proportional to k - 1"),
        Equation(r"\det D_xF_2(G\bar x)|_{k=1}", at_one),
    ]
    proved = at_one == 1 and not k_two_is_one
    return Derivation("rhex_family_det", "Family (53): determinant at a symmetric fixed point", ("(53)",),
                      tuple(steps), {"det": generic, "k=1": at_one}, proved, data={"k_two_is_one": k_two_is_one})
