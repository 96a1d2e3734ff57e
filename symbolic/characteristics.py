"""Globally singular policies: the PDE (40), its characteristics (41)-(43), a classifier.

From :func:`~symfactor.symbolic.flight_map.general_determinant`,
:math:`\\det D_xF_2 = \\sin\\phi\\,L\\phi / \\partial_t h_2` at :math:`t = t_{TD}`, so
:math:`\\det D_xF_2 \\equiv 0` (a *globally singular* flight map) when :math:`L\\phi = 0`.
:func:`pde_operator` reads the first-order operator :math:`L` off that numerator (the PDE (40),
derived, not typed in); :func:`characteristic_invariants` solves its characteristic ODEs with
``dsolve`` and eliminates the parameter, giving the apex coordinates (41)-(42);
:func:`touchdown_time_solution` does the same for the condition on :math:`t_{TD}` (43).

:func:`classify_singular` decides whether a concrete policy is globally singular: a proof
(:math:`L\\phi` simplifies to zero identically) or a counterexample (a rational liftoff state and
its computed touchdown time where :math:`\\det D_xF_2 \\ne 0`), with the sensing it implies
(Sections 3.2.1, 3.3.1).

Registered derivations: ``singular_pde`` ((40)), ``characteristics`` ((41), (42)),
``singular_touchdown`` ((43)), ``singular_catalogue`` ((44)-(49), (52), (53)).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import mpmath
import sympy as sp
from sympy.core.function import AppliedUndef

from .derivation import Derivation, Equation, identity_holds, register
from .flight_map import display, general_determinant, liftoff_symbols, policy_expression, reduced_flow
from .latex import latex_of
from .models import SlipModel, slip2d, slip3d, t, theta0, thetad0, z0, zd0
from .zero import simplify_residual
from .policy import (Policy, apex_clock, body_constant, constant_angle, leg_retraction, raibert, rhex,
                     rhex_family)

__all__ = [
    "PdeOperator", "pde_operator", "apply_operator", "characteristic_invariants", "apex_form",
    "touchdown_time_solution", "SingularResult", "classify_singular", "catalogue",
]

_ORDER = (t, z0, zd0, theta0, thetad0)


@dataclass(frozen=True)
class PdeOperator:
    """The first-order operator :math:`L = \\sum_v c_v \\partial_v` of the PDE (40).

    Attributes
    ----------
    dof : int
    coefficients : tuple of (Symbol, Expr)
        ``(variable, coefficient)`` in the order ``t, z0, zd0, theta0, thetad0``.
    """

    dof: int
    coefficients: tuple

    def as_dict(self) -> dict:
        return dict(self.coefficients)

    def __call__(self, expr) -> sp.Expr:
        """Apply :math:`L` to ``expr`` (a SymPy expression in ``t`` and the liftoff state)."""
        expr = sp.sympify(expr)
        return sp.Add(*[c * sp.diff(expr, v) for v, c in self.coefficients]).doit()

    def latex(self) -> str:
        terms = []
        for v, c in self.coefficients:
            if c == 0:
                continue
            d = r"\partial_{" + latex_of(v) + "}"
            terms.append(d if c == 1 else (r"-" + d if c == -1 else f"({latex_of(c)})" + d))
        return " + ".join(terms).replace("+ -", "- ")


@lru_cache(maxsize=None)
def pde_operator(dof: int) -> PdeOperator:
    """Derive the operator of the PDE (40) from :math:`\\det D_xF_2 = 0`.

    The combined numerator of (31) is :math:`\\sin\\phi\\cdot\\sum_v c_v\\partial_v\\phi`; the
    coefficients :math:`c_v` are read off as the coefficients of the derivatives of the
    undefined :data:`~symfactor.symbolic.flight_map.phi` after dividing by :math:`\\sin\\phi`.

    Parameters
    ----------
    dof : {2, 3}
        The SLIP's degrees of freedom, ``model.dof`` of a
        :class:`~symfactor.symbolic.models.SlipModel` (the operator depends on nothing else of the
        model: :func:`apply_operator` takes the model); one cached derivation per value.

    Returns
    -------
    PdeOperator
        For 3DoF: :math:`\\partial_t - \\dot z_0\\partial_{z_0} + \\partial_{\\dot z_0}
        - \\dot\\theta_0\\partial_{\\theta_0}` (no :math:`\\partial_{\\dot\\theta_0}` term).
    """
    gd = general_determinant(dof)
    reduced = sp.expand(gd.combined_num / sp.sin(gd.phi))
    coeffs = []
    rest = reduced
    for v in _ORDER:
        if v not in (t,) + gd.variables:
            continue
        d = sp.Derivative(gd.phi, v)
        c = sp.expand(reduced).coeff(d)
        coeffs.append((v, sp.expand(c)))
        rest = sp.expand(rest - c * d)
    if rest != 0:  # the numerator must be exactly sin(phi) * (linear in the partials)
        raise AssertionError(f"det numerator is not sin(phi) * L phi: remainder {rest}")
    return PdeOperator(dof, tuple(coeffs))


def apply_operator(model: SlipModel, expr) -> sp.Expr:
    """:math:`L\\,expr` with :math:`L` the operator of (40) for ``model`` (see :func:`pde_operator`)."""
    return pde_operator(model.dof)(expr)


@lru_cache(maxsize=None)
def characteristic_invariants(dof: int) -> dict:
    """Solve the characteristic ODEs of (40) and eliminate the parameter: eqs. (41), (42).

    The characteristic system :math:`dv/ds = c_v(\\cdot)` of the operator from
    :func:`pde_operator` is solved with ``sympy.dsolve`` (equations taken in an order in which
    each right-hand side depends only on already-solved components), started at
    ``s = 0`` from the point :math:`(\\tau, a, b, c, d)`.  The parameter is eliminated by moving
    along the characteristic to where :math:`\\dot z_0 = 0` (solving for ``s``); the values there
    are the invariants.

    Returns
    -------
    dict
        ``{"t - t_A": ..., "z_A": ..., "theta_A": ..., "thetad_A": ...}`` (pitch entries for 3DoF)
        in ``t, z0, zd0[, theta0, thetad0]``, plus ``"solution"`` (the characteristic curves) and
        ``"s_elim"``.
    """
    op = pde_operator(dof).as_dict()
    s = sp.Symbol("s", real=True)
    start = {v: sp.Symbol(f"{v.name}_s0", real=True) for v in op}
    funcs = {v: sp.Function(f"{v.name}_c", real=True)(s) for v in op}
    solved: dict = {}
    pending = list(op)
    while pending:
        for v in list(pending):
            rhs = sp.sympify(op[v])
            deps = rhs.free_symbols & set(op)
            if deps <= set(solved):
                rhs_s = rhs.subs(solved)
                sol = sp.dsolve(sp.Eq(funcs[v].diff(s), rhs_s), funcs[v], ics={funcs[v].subs(s, 0): start[v]})
                solved[v] = sp.expand(sol.rhs)
                pending.remove(v)
                break
        else:  # pragma: no cover - would mean a coupled system
            raise AssertionError("characteristic system is not triangular")
    # eliminate s: the point of the characteristic through (t, x0) with zd0 = 0 (apex)
    pt = {v: v for v in op}
    # characteristic through pt at s = 0, then go to s* with zd0(s*) = 0
    curve = {v: solved[v].subs({start[w]: pt[w] for w in op}) for v in op}
    s_star = sp.solve(sp.Eq(curve[zd0], 0), s)[0]
    at_apex = {v: sp.expand(curve[v].subs(s, s_star)) for v in op}
    out = {"t - t_A": at_apex[t], "z_A": at_apex[z0]}
    for v in _pitch_symbols(dof):  # theta_A, thetad_A (3DoF)
        out[_apex_key(v)] = at_apex[v]
    out["solution"] = solved
    out["s_elim"] = s_star
    return out


def _pitch_symbols(dof: int) -> list:
    """The liftoff symbols besides ``z0, zd0`` (``theta0, thetad0`` in 3DoF)."""
    return [v for v in liftoff_symbols(dof) if v not in (z0, zd0)]


def _apex_key(v) -> str:
    """``theta0 -> "theta_A"``: the apex value of a liftoff coordinate."""
    return f"{v.name[:-1]}_A"


def _invariants(dof: int) -> list:
    inv = characteristic_invariants(dof)
    keys = ["t - t_A", "z_A"] + [_apex_key(v) for v in _pitch_symbols(dof)]
    return [inv[k] for k in keys]


def apex_form(model: SlipModel, expr) -> sp.Expr | None:
    """Write a globally singular ``expr`` as :math:`\\Phi(t - t_A, z_A[, \\theta_A, \\dot\\theta_A])`, eq. (41).

    Substitutes :math:`t = u + \\dot z_0`, :math:`z_0 = z_A - \\dot z_0^2/2`,
    :math:`\\theta_0 = \\theta_A - \\dot\\theta_A\\dot z_0`, :math:`\\dot\\theta_0 = \\dot\\theta_A`
    and returns the result in the symbols ``u, z_A, theta_A, thetad_A`` if it no longer depends
    on :math:`\\dot z_0` (else ``None``).
    """
    u, zA, thA, thdA = sp.symbols("u z_A theta_A thetad_A", real=True)
    sub = {t: u + zd0, z0: zA - zd0**2 / 2, theta0: thA - thdA * zd0, thetad0: thdA}
    out = sp.simplify(sp.sympify(expr).subs(sub, simultaneous=True))
    if zd0 in out.free_symbols:
        return None
    return out


@lru_cache(maxsize=None)
def touchdown_time_solution(dof: int) -> dict:
    """The singularity condition on :math:`t_{TD}` (eq. (30) = 0) and its solution (43).

    Setting the derived (30) to zero gives :math:`M t_{TD} = 1` with
    :math:`M = \\partial_{\\dot z_0} - \\dot z_0\\partial_{z_0} - \\dot\\theta_0\\partial_{\\theta_0}`
    (read off from (30)).  Along the characteristics of :math:`M`, :math:`dt_{TD}/ds = 1` --
    the same system as (40) with ``t`` in the role of :math:`t_{TD}` -- so
    :math:`t_{TD} - t_A` is constant on them: :math:`t_{TD} = t_A + \\tau(z_A, \\theta_A, \\dot\\theta_A)`.

    Returns
    -------
    dict
        ``{"M": coefficients, "particular": t_A, "invariants": [...], "general": expr}`` where
        ``general`` uses an undefined function ``tau``.
    """
    gd = general_determinant(dof)
    X = gd.variables
    from .flight_map import t_TD

    T = t_TD(*X)
    eq = sp.expand(gd.det_in_t)
    M = {v: sp.expand(eq).coeff(sp.Derivative(T, v)) for v in X}
    const = sp.expand(eq - sum(M[v] * sp.Derivative(T, v) for v in X))
    # det = const + M T; det = 0  <=>  (-M) T = const
    Mneg = {v: -M[v] for v in X}
    inv = _invariants(dof)
    t_A = sp.expand(t - inv[0])  # t - (t - t_A)
    apply_M = lambda e: sp.expand(sum(Mneg[v] * sp.diff(e, v) for v in X))  # noqa: E731
    tau = sp.Function("tau", real=True)
    others = [e for e in inv[1:]]
    general = t_A + tau(*others)
    return {"M": Mneg, "rhs": const, "particular": t_A, "M_of_particular": apply_M(t_A),
            "M_of_invariants": [apply_M(e) for e in others], "invariants": others, "general": general}


# ------------------------------------------------------------------------------ classifier
@dataclass(frozen=True)
class SingularResult:
    """Outcome of :func:`classify_singular`.

    Attributes
    ----------
    globally_singular : bool
        ``True`` with a proof (``residual`` is identically zero, so :math:`\\det D_xF_2 \\equiv 0`).
    residual : sympy.Expr
        :math:`L\\phi` (simplified), the left side of (40).
    counterexample : dict or None
        A rational liftoff state, a time ``t`` (the computed touchdown time when
        ``"t_is_touchdown"``), the residual and :math:`\\det D_xF_2` there (decimal strings).
    proof : str
        How the classification was reached.
    sensing : dict
        Liftoff variables used, explicit/implicit velocity sensing (Sections 3.2.1, 3.3.1).
    apex_form : sympy.Expr or None
        :math:`\\Phi(u = t - t_A, z_A, \\ldots)` for a globally singular policy, eq. (41).
    """

    globally_singular: bool
    residual: sp.Expr
    counterexample: dict | None
    proof: str
    sensing: dict
    apex_form: Any = None
    policy: str = field(default="", compare=False)

    def to_json(self) -> dict:
        return {"globally_singular": self.globally_singular, "residual": sp.sstr(self.residual),
                "counterexample": self.counterexample}


def _undefined_placeholders(expr: sp.Expr) -> dict:
    """Replace undefined functions and their derivatives by fresh symbols (generic values)."""
    reps = {}
    derivs = sorted(expr.atoms(sp.Derivative), key=lambda d: -len(d.variables))
    for i, d in enumerate(derivs):
        if d.expr.atoms(AppliedUndef):
            reps[d] = sp.Symbol(f"{d.expr.func.__name__}_d{len(d.variables)}_{i}", real=True)
    e2 = expr.subs(reps)
    for i, f in enumerate(e2.atoms(AppliedUndef)):
        reps[f] = sp.Symbol(f"{f.func.__name__}_v{i}", real=True)
    return reps


_STATES_2D = [(sp.Rational(9, 10), sp.Rational(1, 2)), (sp.Rational(4, 5), sp.Rational(3, 10)),
              (sp.Rational(19, 20), sp.Rational(7, 10)), (sp.Rational(17, 20), sp.Rational(1, 5))]


_PITCH_STATE = {theta0: sp.Rational(1, 20), thetad0: sp.Rational(1, 10)}


def _candidate_states(dof: int):
    for zz, vv in _STATES_2D:
        yield {z0: zz, zd0: vv, **{v: _PITCH_STATE[v] for v in _pitch_symbols(dof)}}


def _touchdown(h2, state, t_start, *, dps, t_max=6):
    """First root of ``h2`` (the state substituted) on ``(t_start, t_max]``, or None: the one
    first-root service (:func:`symfactor.numeric.first_root.first_root_of_expression`)."""
    from symfactor.numeric.first_root import first_root_of_expression  # the one numeric service

    return first_root_of_expression(h2, t, t_start, t_max, dps=dps, params=state).t


def classify_singular(model: SlipModel, policy: Policy, *, dps: int = 30) -> SingularResult:
    """Is the flight map of ``policy`` globally singular (:math:`\\det D_xF_2 \\equiv 0`)?

    The residual :math:`L\\phi` of the PDE (40) is simplified; if it is identically zero the
    answer is *yes* with a proof.  (Strictly, :math:`\\det = 0` needs :math:`\\sin\\phi\\,L\\phi = 0`
    only on the touchdown set :math:`t = t_{TD}(x_0)`, eq. (43); :math:`L\\phi \\equiv 0` is the
    sufficient condition of (40).  A vanishing factor :math:`\\sin\\phi` is not accepted: it would put
    the touchdown at :math:`z = \\cos\\phi = \\pm 1`, the leg vertical, outside the section ``y < 0``.)
    Otherwise a counterexample is sought: for rational liftoff
    states the touchdown time is computed (toe-ground equation (19), after apex for
    ``active_after="apex"``) and :math:`\\det D_xF_2` evaluated there; a nonzero value proves the
    policy is *not* globally singular.  If no touchdown is found, a point where the residual is
    nonzero is reported with ``t_is_touchdown = False`` (undefined functions such as
    :math:`\\alpha` are then given generic placeholder values).

    Parameters
    ----------
    model : SlipModel
    policy : Policy
        All parameters must have values (undefined functions such as :math:`\\alpha` are allowed).
    dps : int
        Precision of the touchdown computation (scoped).

    Returns
    -------
    SingularResult
    """
    expr = policy_expression(model, policy)
    op = pde_operator(model.dof)
    residual = simplify_residual(op(expr))  # 0 by expand/cancel when they suffice, else simplify
    sensing = _sensing(model, policy, expr)
    if residual == 0:
        return SingularResult(True, sp.Integer(0), None,
                              "L phi simplifies to 0 identically, so det D_xF_2 = sin(phi) L phi / dh2/dt = 0 "
                              "for every liftoff state (eq. (40))", sensing, apex_form(model, expr), policy.name)
    return SingularResult(False, residual, _counterexample(model, policy, expr, residual, dps),
                          "L phi is not identically zero; det D_xF_2 != 0 at the counterexample", sensing,
                          None, policy.name)


def _counterexample(model, policy, expr, residual, dps):
    X = liftoff_symbols(model.dof)
    from .flight_map import det_flight_map

    has_undef = bool(expr.atoms(AppliedUndef))
    with mpmath.mp.workdps(dps):
        if not has_undef:
            det = det_flight_map(model, policy)
            h2 = reduced_flow(model.dof, t)[0] - sp.cos(expr)
            for state in _candidate_states(model.dof):
                hs = h2.subs(state)
                h_fn = sp.lambdify(t, hs, modules="mpmath")
                t_start = state[zd0] if policy.active_after == "apex" else 0
                try:
                    T = _touchdown(h2, state, t_start, dps=dps)
                except (ValueError, ZeroDivisionError, TypeError):
                    T = None
                if T is None:
                    continue
                vals = {**state, t: T}
                r = sp.N(residual.subs(vals), dps)
                d = sp.N(det.subs(vals), dps)
                if r.is_real and abs(r) > 1e-12 and d.is_real and abs(d) > 1e-12:
                    return {**{v.name: str(state[v]) for v in X}, "t": mpmath.nstr(T, 20), "t_is_touchdown": True,
                            "touchdown_residual": mpmath.nstr(abs(h_fn(T)), 3),
                            "residual": sp.sstr(sp.N(r, 15)), "det": sp.sstr(sp.N(d, 15))}
        # no touchdown found (or undefined functions): a point where the residual is nonzero
        reps = _undefined_placeholders(residual)
        r2 = residual.subs(reps)
        for state in _candidate_states(model.dof):
            for tt in (sp.Rational(1, 2), sp.Rational(6, 5), sp.Rational(2)):
                vals = {**state, t: tt}
                vals.update({s: sp.Rational(1, 3) if "_d" in s.name else sp.Rational(3, 2) for s in reps.values()})
                r = sp.N(r2.subs(vals), dps)
                if r.is_real and abs(r) > 1e-12:
                    out = {**{v.name: str(state[v]) for v in X}, "t": str(tt), "t_is_touchdown": False,
                           "residual": sp.sstr(sp.N(r, 15))}
                    if reps:
                        out["placeholders"] = {sp.sstr(k): str(vals[s]) for k, s in reps.items()}
                    return out
    return None


def _sensing(model: SlipModel, policy: Policy, expr) -> dict:
    """Sensing implied by a policy (Section 3.2.1 S1-S3, Section 3.3.1)."""
    used = [v.name for v in liftoff_symbols(model.dof) if v in expr.free_symbols]
    velocity = [n for n in used if n in ("zd0", "thetad0")]
    apex = policy.active_after == "apex"
    return {
        "uses": used,
        "uses_time": t in expr.free_symbols or bool(expr.atoms(AppliedUndef)),
        "explicit_velocity": velocity,
        "apex_detection": apex,
        "velocity_sensing": bool(velocity) or apex,
        "note": ("apex detection needs t_A = zd0 (S1(ii))" if apex else "feedback taken at liftoff (S1(i))")
        + ("; zd0 is sensed explicitly (S3(ii): a velocity)" if velocity else "")
        + _singular_form_note(model),
    }


def _singular_form_note(model: SlipModel) -> str:
    """Section 3.3.1: a globally singular policy is a function of the apex invariants (41), (42) of
    the model's layout; where every one of them involves ``zd0`` (the 2DoF layout: ``t - t_A``,
    ``z_A``; not the 3DoF one, whose ``thetad_A = thetad0``), such a policy needs ``zd0``."""
    inv = {k: v for k, v in characteristic_invariants(model.dof).items() if k not in ("solution", "s_elim")}
    if not all(zd0 in v.free_symbols for v in inv.values()):
        return ""
    return (f"; a globally singular {model.dof}DoF policy is Phi({', '.join(inv)}), and each argument needs zd0 "
            "unless Phi is constant (Section 3.3.1)")


# ------------------------------------------------------------------------------ catalogue
def catalogue() -> list[tuple[str, SlipModel, Policy]]:
    """The paper's policies with the parameter values used for classification."""
    m2, m3 = slip2d(), slip3d()
    items = [
        ("(44)", m2, constant_angle(sp.Rational(6, 5))),
        ("(45)", m2, raibert(sp.Rational(1, 5), sp.Rational(1, 10), sp.Rational(3, 2))),
        ("(46)", m2, leg_retraction(sp.Rational(3, 2) * sp.pi, 3)),
        ("(47)", m2, apex_clock()),
    ]
    for k in (sp.Rational(1, 6), sp.Rational(1, 2), 1, 2, sp.Rational(33, 10)):
        items.append((f"(49) k={k}", m2, rhex(14, k, sp.pi)))
    items.append(("(52)", m3, body_constant(sp.Rational(5281, 5000))))
    for k in (0, 1, 2):
        items.append((f"(53) k={k}", m3, rhex_family(k)))
    return items


# ------------------------------------------------------------------------------ derivations
def _apex_coordinates() -> dict:
    """The apex of the flight flow (17): ``t_A`` solves ``zd(t) = 0``; ``z, theta, thetad`` there.

    Keys as in :func:`characteristic_invariants` (``"t - t_A"`` is ``t`` minus the apex time)."""
    s = sp.Symbol("s", real=True)
    flow = {z0: z0 + zd0 * s - s**2 / 2, theta0: theta0 + thetad0 * s}
    t_A = sp.solve(sp.diff(flow[z0], s), s)[0]
    return {"t - t_A": t - t_A, "z_A": flow[z0].subs(s, t_A), "theta_A": flow[theta0].subs(s, t_A), "thetad_A": thetad0}


@lru_cache(maxsize=None)
def _singular_but_not_pde_example(beta=sp.Rational(6, 5)):
    """A 2DoF policy with :math:`L\\phi \\ne 0` but :math:`L\\phi = 0` on :math:`t = t_{TD}(x_0)`.

    :math:`\\phi = 2\\pi - \\beta + (t - t_{TD}^{(44)}(x_0))\\,z_0` has the touchdown time of the
    constant angle (44), :math:`t_{TD} = \\dot z_0 + \\sqrt{2(z_A - \\cos\\beta)}`, so it is globally
    singular although it does not solve (40) off the touchdown set.

    Returns
    -------
    (phi, L phi, L phi at t = t_TD, t_TD)
    """
    zA = z0 + zd0**2 / 2
    TD = zd0 + sp.sqrt(2 * (zA - sp.cos(beta)))
    odd = 2 * sp.pi - beta + (t - TD) * z0
    res = sp.expand(apply_operator(slip2d(), odd))
    return odd, res, sp.simplify(res.subs(t, TD)), TD


@register("singular_pde")
def derive_pde() -> Derivation:
    """Eq. (40) from :math:`\\det D_xF_2 = 0`."""
    steps, ok = [], True
    for dof, label in ((3, "(40)"), (2, "")):  # the paper numbers the 3DoF operator (40)
        gd = general_determinant(dof)
        op = pde_operator(dof)
        Lphi = op(gd.phi)
        ok = ok and identity_holds((gd.combined_num - sp.sin(gd.phi) * Lphi).subs(gd.placeholders()), 0,
                                   [t, *gd.variables, *gd.placeholders().values()])
        steps += [f"{dof}DoF: $\\det D_xF_2 = (\\Delta^{{num}} + \\Delta^{{den}})/\\Delta^{{den}}$ with numerator",
                  Equation(r"\Delta^{num} + \Delta^{den}", display(gd.combined_num)),
                  Equation(r"\sin\phi\cdot L\phi,\quad L", op.latex(), label)]
    odd, res_odd, on_td, _ = _singular_but_not_pde_example()
    not_necessary = res_odd != 0 and on_td == 0  # singular, yet (40) fails off the touchdown set
    steps.append("Hence $\\det D_xF_2 = 0$ with $\\sin\\phi \\neq 0$ at touchdown iff $L\\phi = 0$ at $t = t_{TD}$; "
                 "requiring it for all $(t, x_0)$ gives the PDE (40).")
    steps += ["(40) is sufficient, not necessary: a globally singular policy with $L\\phi \\ne 0$ ($\\beta = 6/5$):",
              Equation(r"\phi", odd), Equation(r"L\phi", res_odd), Equation(r"L\phi|_{t = t_{TD}}", on_td)]
    return Derivation("singular_pde", "PDE of globally singular policies", ("(40)",), tuple(steps),
                      pde_operator(3), ok, data={"singular_off_pde": not_necessary})


@register("characteristics")
def derive_characteristics() -> Derivation:
    """Eqs. (41), (42): invariants of (40) by the method of characteristics."""
    steps, ok = [], True
    inv3 = characteristic_invariants(3)
    op = pde_operator(3)
    steps.append("Characteristic curves of $L$ (dsolve, start $(t, z_0, \\dot z_0, \\theta_0, \\dot\\theta_0)$ at $s = 0$):")
    for v, sol in inv3["solution"].items():
        steps.append(Equation(latex_of(v) + "(s)", sol))
    steps.append(Equation("s^*", inv3["s_elim"], note="parameter eliminated at the apex, zd0(s*) = 0"))
    names = {"t - t_A": "t - t_A", "z_A": "z_A", "theta_A": r"\theta_A", "thetad_A": r"\dot\theta_A"}
    invs = [inv3[k] for k in names]
    for k, e in zip(names, invs):
        annihilated = sp.simplify(op(e)) == 0
        ok = ok and annihilated
        steps.append(Equation(names[k], e, "(42)" if k == "z_A" else "", note=f"L applied: 0 ({annihilated})"))
    J = sp.Matrix(invs).jacobian(sp.Matrix([t, z0, zd0, theta0, thetad0]))
    minor = sp.simplify(J[:, [0, 1, 3, 4]].det())  # columns t, z0, theta0, thetad0
    rank = 4 if minor != 0 else J.rank(simplify=True)
    ok = ok and rank == 4
    steps.append(Equation(r"\operatorname{rank}\,\partial(\mathrm{invariants})/\partial(t, x_0)", sp.Integer(rank),
                          note=f"functionally independent (minor w.r.t. t, z0, theta0, thetad0 = {minor}); 4 = 5 - 1"))
    steps.append(Equation(r"\phi(t, x_0)", sp.Function("Phi")(*[sp.Symbol(names[k]) for k in names]), "(41)"))
    apex = _apex_coordinates()
    ok = ok and all(sp.simplify(inv3[k] - apex[k]) == 0 for k in apex)
    inv2 = characteristic_invariants(2)
    ok = ok and sp.simplify(inv2["z_A"] - apex["z_A"]) == 0 and sp.simplify(inv2["t - t_A"] - apex["t - t_A"]) == 0
    return Derivation("characteristics", "Method of characteristics for (40)", ("(41)", "(42)"), tuple(steps),
                      {k: inv3[k] for k in names}, ok, data={"names": names})


@register("singular_touchdown")
def derive_touchdown() -> Derivation:
    """Eq. (43): the singularity condition on :math:`t_{TD}` and its general solution."""
    sol = touchdown_time_solution(3)
    ok = sp.simplify(sol["M_of_particular"] - sol["rhs"]) == 0 and all(sp.simplify(e) == 0 for e in sol["M_of_invariants"])
    Mtex = " + ".join(f"({latex_of(c)})\\partial_{{{latex_of(v)}}}" for v, c in sol["M"].items() if c != 0)
    steps = ["Setting the derived (30) to zero: $M t_{TD} = " + latex_of(sol["rhs"]) + "$ with $M = " + Mtex + "$.",
             Equation("M t_A", sol["M_of_particular"], note="particular solution t_A"),
             Equation(r"M(z_A, \theta_A, \dot\theta_A)", sp.Matrix(sol["M_of_invariants"]).T),
             Equation(r"t_{TD}(x_0)", sol["general"], "(43)")]
    return Derivation("singular_touchdown", "Touchdown time of globally singular policies", ("(43)",), tuple(steps),
                      sol["general"], ok)


@register("singular_catalogue")
def derive_catalogue() -> Derivation:
    """Classification of the paper's policies (44)-(49), (52), (53)."""
    steps, rows, ok = [], {}, True
    for label, model, pol in catalogue():
        res = classify_singular(model, pol)
        rows[label] = res
        status = "globally singular" if res.globally_singular else "not globally singular"
        extra = ""
        if res.counterexample:
            ce = res.counterexample
            extra = (f" Counterexample: det = {ce.get('det', '?')} at touchdown t = {ce['t']}" if ce.get("t_is_touchdown")
                     else f" Residual {ce['residual']} at t = {ce['t']} (placeholders {ce.get('placeholders', {})})")
        sens = res.sensing
        steps.append(f"{label} {pol.name}: {status}; uses {sens['uses'] or 'no liftoff variable'}"
                     f"{', apex detection' if sens['apex_detection'] else ''}; velocity sensing: "
                     f"{sens['velocity_sensing']}.{extra}")
        steps.append(Equation(r"L\phi", res.residual))
        if res.apex_form is not None:
            steps.append(Equation(r"\Phi(u = t - t_A, z_A, \ldots)", res.apex_form, "(41)"))
    # (49) with symbolic k, omega: L phi = 0 identically only for k = omega = 0
    r49 = sp.expand(apply_operator(slip2d(), policy_expression(slip2d(), rhex(), keep_symbolic=True)))
    kk, om = sp.Symbol("k", real=True), sp.Symbol("omega", real=True)
    coeffs = sp.Poly(r49, zd0).all_coeffs()
    sol49 = sp.solve(coeffs, [kk, om], dict=True)
    ok = ok and sol49 == [{kk: 0, om: 0}]
    steps.append("Policy (49) with symbolic gains: $L\\phi$ is a polynomial in $\\dot z_0$ whose coefficients all vanish only for")
    steps.append(Equation(r"L\phi", r49))
    steps.append(Equation(r"\{k, \omega\}", sp.FiniteSet(*[sp.Tuple(d[kk], d[om]) for d in sol49]),
                          note="(49) is globally singular only in the trivial case phi = alpha_A"))
    # the "sufficient, not necessary" example: same touchdown time as (44)
    odd, res_odd, on_td, _ = _singular_but_not_pde_example()
    ok = ok and res_odd != 0 and on_td == 0
    steps.append("A policy with $L\\phi \\ne 0$ that is still globally singular (same $t_{TD}$ as (44), $\\beta = 6/5$):")
    steps.append(Equation(r"\phi", odd))
    steps.append(Equation(r"L\phi", res_odd))
    steps.append(Equation(r"L\phi|_{t = t_{TD}}", on_td))
    singular: dict[str, list[str]] = {}  # the globally singular policies per model label
    for lab, m, _ in catalogue():
        if rows[lab].globally_singular:
            singular.setdefault(m.label, []).append(lab)
    return Derivation("singular_catalogue", "Which of the paper's policies are globally singular",
                      ("(44)", "(45)", "(46)", "(47)", "(49)", "(52)", "(53)"), tuple(steps), rows, ok,
                      data={"singular_by_model": singular})
