"""Involution conditions for time-reversed flow maps (Lemmas 1-3, eq. (12), (28), Appendix A).

Lemma 2: the time-reversed flow map :math:`S = G\\circ F`, :math:`F(x_0) = f^{t(x_0)}(x_0)`, can
only be an involution if

.. math:: h(G\\circ f^{t(x_0)}(x_0),\\, t(x_0)) = 0 \\quad\\text{whenever}\\quad h(x_0, t(x_0)) = 0. \\qquad (12)

* :func:`lemma2_condition` forms the left side for any flow, symmetry and threshold function;
  :func:`check_lemma2` decides it by eliminating one variable with the threshold equation.
* The stance case (28) is proved *structurally* (:func:`stance_lemma2_proof`): the stance flow
  has no closed form, so the proof rewrites terms with the two facts it rests on, eq. (8)
  (proved from (7) in :mod:`symfactor.symbolic.symmetry`) and :math:`\\zeta\\circ\\hat G = \\zeta`,
  and is confirmed on a stance model whose flow *is* closed-form (a linear spring).
* :func:`check_flight_involution` is Lemma 2 for the flight factor with a leg-angle policy
  :math:`\\phi(t, x_0)` (Appendix A): the threshold equation :math:`z(t) = \\cos\\phi` is used to
  eliminate a variable, with the branch :math:`\\arccos z(t_{TD}) = 2\\pi n - \\phi(t_{TD}, x_0)`
  (the toe ahead of the hip, :math:`\\sin\\phi < 0`; the paper's :math:`\\phi\\in(3\\pi/2, 2\\pi)`
  is the case ``n = 1``).  When the condition does not vanish, a concrete liftoff state is found
  at which the touchdown time, solved numerically with mpmath, does not solve the threshold
  equation at :math:`S_2(x_0)`.
  The outcome is one of four computed statuses (:data:`STATUSES`): ``proved``, ``refuted``,
  ``numerical evidence`` (no closed-form elimination; residual zero at every usable candidate) or
  ``undecided`` (no counterexample, no proof -- e.g. the toe is below the ground at liftoff for
  every candidate; the reasons are counted in ``evidence``).
* :func:`lemma3_check`: :math:`S'=F\\circ G` is an involution when :math:`S=G\\circ F` is.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mpmath
import sympy as sp

from .derivation import Derivation, Equation, identity_holds, register
from .errors import InvalidParameter, InvalidPolicy, NotReal
from .expressions import exact_number
from .models import SlipModel, slip2d, slip3d, t, theta0, thetad0, z0, zd0
from .policy import Policy, alpha, rhex_family
from .zero import is_zero

__all__ = [
    "InvolutionResult",
    "STATUSES",
    "REJECTIONS",
    "lemma2_condition",
    "check_lemma2",
    "stance_lemma2_proof",
    "linear_spring_stance_flow",
    "flight_flow_reduced",
    "check_flight_involution",
    "solve_touchdown",
    "lemma3_check",
    "DEFAULT_ALPHA",
    "T_TD",
    "BRANCH",
]

#: Touchdown time symbol and the integer of the arccos branch.
T_TD = sp.Symbol("t_TD", positive=True)
BRANCH = sp.Symbol("n", integer=True)
#: Concrete profile used for alpha(t) in numerical counterexamples: the paper's (49) clock,
#: omega = 14, alpha_A = pi (Section 3.3.2).
DEFAULT_ALPHA = 14 * t + sp.pi


# ----------------------------------------------------------------------------- Lemma 2, general
def lemma2_condition(flow: sp.Matrix, G, h: Callable, state: Sequence[sp.Symbol], time: sp.Symbol = t,
                     at: sp.Expr | None = None) -> sp.Expr:
    """Left side of eq. (12): :math:`h(G\\circ f^{t}(x_0), t)`.

    Parameters
    ----------
    flow : sympy.Matrix
        Closed-form flow :math:`f^t(x_0)` in the symbols ``state`` (as :math:`x_0`) and ``time``.
    G : sympy.Matrix
        Linear involution (square matrix) acting on the state.
    h : callable
        Threshold function ``h(x, time) -> sympy.Expr`` for a state vector ``x`` (a Matrix).
    at : sympy.Expr, optional
        Value of the time (default: ``time`` itself).

    Returns
    -------
    sympy.Expr
    """
    tau = time if at is None else at
    xt = sp.Matrix(flow).subs(time, tau)
    return h(sp.Matrix(G) * xt, tau)


def check_lemma2(flow, G, h, state, time=t, *, solve_for: sp.Symbol, ranges=None) -> tuple[bool, list]:
    """Decide Lemma 2 by eliminating ``solve_for`` with the threshold equation ``h(x0, t) = 0``.

    Every solution branch of ``h(x0, t) = 0`` for ``solve_for`` (SymPy ``solve``) is substituted
    into :func:`lemma2_condition`; the condition holds when each result is identically zero
    (:func:`~symfactor.symbolic.derivation.identity_holds`).

    Returns
    -------
    (bool, list of sympy.Expr)
        Whether it holds, and the residual on each branch.
    """
    x0 = sp.Matrix(list(state))
    sols = sp.solve(h(x0, time), solve_for, dict=True)
    if not sols:
        raise InvalidParameter("solve_for", solve_for, "a variable the threshold equation can be solved for")
    cond = lemma2_condition(flow, G, h, state, time)
    others = [s for s in list(state) + [time] if s != solve_for]
    ranges = ranges or [(0.1, 0.9)] * len(others)
    residuals = [sp.simplify(cond.subs(sol)) for sol in sols]
    ok = all(identity_holds(r, 0, others, ranges) for r in residuals)
    return ok, residuals


# ----------------------------------------------------------------------------- stance (28)
def _normal(term):
    """Normal form of a flow term under (8), the group law and G o G = id.

    Terms: ``"x0"``, ``("G", w)``, ``("f", s, w)`` with ``s`` a SymPy time.
    """
    if term == "x0":
        return term
    if term[0] == "G":
        inner = _normal(term[1])
        if inner != "x0" and inner[0] == "G":  # G o G = id
            return inner[1]
        return ("G", inner)
    s, inner = term[1], _normal(term[2])
    if sp.expand(s) == 0:
        return inner
    if inner != "x0" and inner[0] == "G":  # (8): f^s o G = G o f^{-s}
        return _normal(("G", ("f", -s, inner[1])))
    if inner != "x0" and inner[0] == "f":  # group law f^s o f^r = f^{s+r}
        return _normal(("f", sp.expand(s + inner[1]), inner[2]))
    return ("f", s, inner)


def _zeta(term) -> sp.Symbol:
    """zeta of a normalised term, using zeta o G = zeta (checked symbolically in the proof)."""
    term = _normal(term)
    while term != "x0" and term[0] == "G":
        term = term[1]
    return sp.Symbol("zeta[" + (sp.sstr(term) if term != "x0" else "x0") + "]", real=True)


def _h1(term, time):
    """Threshold (15): h1(x, t) = zeta(f^t x) - zeta(x)."""
    return _zeta(("f", time, term)) - _zeta(term)


def stance_lemma2_proof() -> tuple[bool, list]:
    """Eq. (28) proved structurally: :math:`h_1(\\hat G f^t x_0, t) = -h_1(x_0, t)`.

    The two facts used are checked here: :math:`\\zeta\\circ\\hat G = \\zeta` (symbolically, on
    the model's :math:`\\hat G`, 2DoF and 3DoF) and eq. (8) for the stance flow, which follows
    from (7) proved for a generic P2 potential by
    :func:`symfactor.symbolic.symmetry.check_time_reversal` (through
    :func:`~symfactor.symbolic.symmetry.generic_stance_reversal`, computed once and shared with the
    derivation of (14)).  The terms are then normalised by
    (8), the group law of a flow and :math:`G\\circ G = \\mathrm{id}`.

    Returns
    -------
    (bool, list)
        Whether (28) holds and the equation chain as ``(lhs, rhs)`` SymPy pairs.
    """
    from .symmetry import generic_stance_model, generic_stance_reversal

    ok = True
    for dof in (2, 3):
        m = generic_stance_model(dof)
        X = sp.Matrix(m.state)
        GX = m.G_hat * X
        zeta = lambda v: sp.sqrt(v[0] ** 2 + v[1] ** 2)  # noqa: E731 - y, z are the first two
        ok &= identity_holds(zeta(GX), zeta(X), list(m.state))
        ok &= bool(generic_stance_reversal(dof))  # (7) for the generic P2 stance field (shared with (14))
    tt = sp.Symbol("t", real=True)
    lhs_term = ("G", ("f", tt, "x0"))
    lemma = _h1(lhs_term, tt)
    original = _h1("x0", tt)
    ok &= sp.simplify(lemma + original) == 0
    chain = [(sp.Symbol(r"h_1(\hat G \hat f_1^{t}(\hat x_0), t)"), lemma),
             (lemma, -original)]
    return ok, chain


def linear_spring_stance_flow(gamma: sp.Expr = sp.Integer(13)):
    """Closed-form stance flow of the 2DoF model with the linear spring :math:`V=\\gamma/2(\\zeta^2-1)`.

    The potential satisfies P2 and P3 (:math:`V_r = \\zeta^2 - 1`); the stance equations (13)
    become :math:`\\ddot y = -\\gamma y`, :math:`\\ddot z = -1 - \\gamma z`.

    Returns
    -------
    (SlipModel, sympy.Matrix)
        The model and its flow :math:`f_1^t(\\hat x_0)` in the model's state symbols.
    """
    gamma = exact_number(gamma, "gamma")
    m = slip2d(potential="gamma/2*(zeta**2 - 1)", gamma=gamma)
    w = sp.sqrt(gamma)
    Y, Z, YD, ZD = m.state
    yt = Y * sp.cos(w * t) + YD / w * sp.sin(w * t)
    zt = -1 / w**2 + (Z + 1 / w**2) * sp.cos(w * t) + ZD / w * sp.sin(w * t)
    flow = sp.Matrix([yt, zt, sp.diff(yt, t), sp.diff(zt, t)])
    return m, flow


# ----------------------------------------------------------------------------- flight (App. A)
def flight_flow_reduced(model: SlipModel, x0=None, time: sp.Expr = t) -> sp.Matrix:
    """Reduced flight flow (17) on :math:`x = (z, \\theta, \\dot z, \\dot\\theta)` or :math:`(z,\\dot z)`."""
    x0 = list(x0) if x0 is not None else list(model.liftoff)
    x = list(x0)
    for ip, iv in model.reduced_pairs:  # positions q0 + qd0 t; gravity on z, whose rate falls
        x[ip] = x0[ip] + x0[iv] * time
    izd = model.reduced_pairs[0][1]
    x[0], x[izd] = x[0] - time**2 / 2, x0[izd] - time
    return sp.Matrix(x)


def _polynomial_normal_form(expr: sp.Expr) -> sp.Expr:
    """``expr`` expanded when that leaves a single symbol or number (which is then also what
    ``simplify`` returns: nothing is simpler), else ``sympy.simplify(expr)``.

    The flight height ``z1(T)`` of the reflected state is a polynomial in ``T`` and the liftoff
    state that collapses to ``z0`` on expansion.
    """
    expanded = sp.expand(expr)
    return expanded if expanded.is_Atom else sp.simplify(expr)


def _phi_at(phi: sp.Expr, model: SlipModel, x, time) -> sp.Expr:
    names = model.liftoff
    subs = dict(zip(names, list(x)))
    subs[t] = time
    return phi.subs(subs, simultaneous=True)


#: Statuses of an :class:`InvolutionResult`, derived from its fields (see ``status``).
STATUSES = ("proved", "refuted", "numerical evidence", "undecided")


@dataclass(frozen=True)
class InvolutionResult:
    """Lemma 2 for the flight factor :math:`S_2 = G\\circ F_2` (and so :math:`R_2 = F_2\\circ G`).

    Attributes
    ----------
    involution : bool
        True when the computation supports that :math:`t_{TD}` solves the threshold equation at
        :math:`S_2(x_0)` for all :math:`x_0` (so that, with the minimality assumption of Lemma 2,
        :math:`S_2` and by Lemma 3 :math:`R_2` are involutions): a symbolic proof, or numerical
        evidence only (then ``proved`` is False).  False when refuted *or undecided*.
    condition : sympy.Expr
        The Lemma-2 residual :math:`h_2(G f^{t_{TD}} x_0, t_{TD})` after using the threshold
        equation (in the remaining liftoff variables, ``t_TD`` and the branch integer ``n``);
        zero when ``involution`` is proved.
    counterexample : dict or None
        Liftoff state (``z0``, ...), ``t_TD``, ``residual`` (decimal strings at ``dps``), the
        touchdown residual and the concrete ``alpha`` used, if any; None unless refuted.
    proof : str
        How the status was reached (or why none was).
    proved : bool
        True when the status is established: a symbolic identity (involution) or a numerical
        counterexample (refutation, residual far above the tolerance).  False for numerical
        evidence only and for an undecided check.
    evidence : dict or None
        The numerical search behind a non-symbolic status: ``tried`` and ``valid`` candidate
        counts, ``rejected`` (reason -> count), ``tolerance`` and ``max_abs_residual`` over the
        valid candidates (decimal strings); None for a symbolic proof.

    Notes
    -----
    ``status`` is computed from the fields, never stored: ``"proved"`` (involution, proved),
    ``"numerical evidence"`` (involution, not proved), ``"refuted"`` (a counterexample) and
    ``"undecided"`` (neither).  Inconsistent combinations are refused when the result is built.
    """

    involution: bool
    condition: sp.Expr
    counterexample: dict | None
    proof: str
    proved: bool = True
    evidence: dict | None = None

    def __post_init__(self):
        if self.involution and self.counterexample is not None:
            raise ValueError("InvolutionResult: involution=True with a counterexample is inconsistent")
        if not self.involution and self.proved and self.counterexample is None:
            raise ValueError("InvolutionResult: a proved refutation needs a counterexample")
        if self.counterexample is not None and not self.proved:
            raise ValueError("InvolutionResult: a counterexample establishes the refutation (proved=True expected)")

    @property
    def status(self) -> str:
        """One of :data:`STATUSES`, derived from ``involution``, ``proved`` and ``counterexample``."""
        if self.involution:
            return "proved" if self.proved else "numerical evidence"
        return "refuted" if self.counterexample is not None else "undecided"

    def to_json(self) -> dict:
        """The ``derive involution`` JSON object: ``involution``, ``condition``, ``counterexample``,
        ``proved``, ``status``, ``proof``, ``evidence``."""
        return {"involution": bool(self.involution), "condition": sp.sstr(self.condition),
                "counterexample": self.counterexample, "proved": bool(self.proved), "status": self.status,
                "proof": self.proof, "evidence": self.evidence}


def _concrete(phi: sp.Expr, alpha_profile) -> tuple[sp.Expr, str | None]:
    apps = [a for a in phi.atoms(sp.core.function.AppliedUndef)]
    if not apps:
        return phi, None
    bad = {a.func for a in apps} - {alpha}
    if bad:
        raise InvalidPolicy(f"policy uses undefined function(s) {sorted(map(str, bad))}; only alpha(t) is supported")
    prof = sp.sympify(alpha_profile if alpha_profile is not None else DEFAULT_ALPHA)
    lam = sp.Lambda(t, prof)
    return phi.replace(alpha, lam), sp.sstr(prof)


#: Why a candidate liftoff state gives no usable touchdown (keys of ``evidence["rejected"]``).
REJECTIONS = {
    "energy": "energy too low for the liftoff state (ydot0^2 <= 0)",
    "toe_below_ground": "toe at or below the ground when the policy takes over (z0 - cos phi <= 0 at liftoff)",
    "toe_below_ground_apex": "toe at or below the ground at apex, where the policy takes over",
    "no_touchdown": "the toe never reaches the ground before the body falls to z = -1",
    "toe_behind_hip": "touchdown with the toe behind the hip (sin phi >= 0), off the section (20)",
    "height": "touchdown height outside 0 < z < 1",
    "not_real": "the leg angle is not real on the flight (e.g. acos of a number beyond [-1, 1])",
}


def _touchdown_search(model: SlipModel, policy_expr: sp.Expr, x0, *, active_after: str, dps: int):
    """:func:`solve_touchdown` with the reason (a key of :data:`REJECTIONS`) when there is none."""
    from symfactor.numeric.first_root import first_root_of_expression  # the one numeric service

    h = model.liftoff[0] + zd0 * t - t**2 / 2 - sp.cos(policy_expr)  # h2 of (19) on the flight flow (17)
    with mpmath.mp.workdps(dps + 10):
        xs = [mpmath.mpf(v) for v in x0]
        zz, zzd = xs[0], xs[model.liftoff.index(zd0)]
        at_apex = active_after == "apex" and zzd > 0
        start = zzd if at_apex else mpmath.mpf(0)
        t_end = zzd + mpmath.sqrt(zzd**2 + 2 * (zz + 1))
        try:
            fr = first_root_of_expression(h, t, start, t_end, dps=dps + 10, params=dict(zip(model.liftoff, xs)),
                                          expect_sign=1)
        except NotReal:
            return None, "not_real"
        if fr.start_sign <= 0:
            return None, ("toe_below_ground_apex" if at_apex else "toe_below_ground")
        if not fr.found:
            return None, "no_touchdown"
        f = sp.lambdify((t,) + tuple(model.liftoff), policy_expr, modules="mpmath")
        return (fr.t, mpmath.re(mpmath.sin(f(fr.t, *xs)))), None


def solve_touchdown(model: SlipModel, policy_expr: sp.Expr, x0, *, active_after: str = "liftoff",
                    dps: int = 30):
    """First touchdown :math:`t_{TD} > 0` of eq. (19), :math:`z(t) = \\cos\\phi(t, x_0)`, in mpmath.

    The toe must be above the ground at the start (liftoff, or apex ``t_A = zd0`` for
    ``active_after="apex"``); the first root of :math:`h_2` up to the time the body would reach
    ``z = -1`` is the one first-root service's
    (:func:`symfactor.numeric.first_root.first_root_of_expression`: interval-certified bracket,
    the root at the start divided out, Newton at ``dps + 10`` digits).

    Returns
    -------
    (mpf, mpf) or None
        ``(t_TD, sin(phi(t_TD)))``, or None when no touchdown exists (toe starts below ground
        or never reaches it).
    """
    found, _ = _touchdown_search(model, policy_expr, x0, active_after=active_after, dps=dps)
    return found


def _candidates(model: SlipModel):
    values = {z0: ["0.9", "0.85", "0.95", "0.8"], zd0: ["0.3", "0.6", "0.1", "1.0"],
              theta0: ("0.05", "-0.1"), thetad0: ("0.2", "-0.3")}
    order = [s for s in values if s in model.liftoff]  # the grid's nesting: z0, zd0, then the pitch
    return [tuple(dict(zip(order, p))[s] for s in model.liftoff)
            for p in itertools.product(*(values[s] for s in order))]


def check_flight_involution(model: SlipModel, policy: Policy, *, dps: int = 30, alpha_profile=None,
                            candidates=None) -> InvolutionResult:
    """Lemma 2 for the flight factor with leg-angle policy :math:`\\phi(t, x_0)` (Appendix A).

    Parameters
    ----------
    model : SlipModel
        2DoF or 3DoF; the reduced flight flow (17) and :math:`G` (reduced) are used.
    policy : Policy
        :math:`\\phi(t, x_0)`; may contain the undefined function :data:`alpha` (eq. (53)),
        which is kept arbitrary in the symbolic condition.
    dps : int
        Precision of the numerical counterexample.
    alpha_profile : sympy.Expr, optional
        Concrete :math:`\\alpha(t)` for the counterexample (default :data:`DEFAULT_ALPHA`).
    candidates : list of tuples, optional
        Liftoff states (in ``model.liftoff`` order) tried for a counterexample (default: a
        small grid with ``z0`` in [0.8, 0.95] and ``zd0`` in [0.1, 1]).

    Returns
    -------
    InvolutionResult
        ``status`` (computed from the outcome): ``"proved"`` when the condition vanishes
        identically (simplify and random rational points); ``"refuted"`` with a counterexample
        whose residual exceeds :math:`10^{-dps/2}`; ``"numerical evidence"`` when
        :math:`\\phi` depends on both :math:`z_0` and :math:`\\dot z_0` (no closed-form
        elimination) and the residual vanishes at every candidate with a touchdown on the section;
        ``"undecided"`` (``involution`` False, ``proved`` False) when no counterexample is found
        although the condition is not shown to vanish, or when no candidate has a touchdown on the
        section (``proof`` and ``evidence["rejected"]`` say why, e.g. the toe is below the ground
        at liftoff).

    Raises
    ------
    InvalidParameter
        For a non-:class:`~symfactor.symbolic.policy.Policy` or malformed ``candidates``.

    Notes
    -----
    With :math:`x_1 = G f^{T}(x_0)` the threshold function at :math:`S_2(x_0)` and time
    :math:`T = t_{TD}(x_0)` is :math:`z_1(T) - \\cos\\phi(T, x_1)`, and :math:`z_1(T) = z_0`
    identically.  On the touchdown manifold :math:`z(T) = \\cos\\phi(T, x_0)`, with the branch
    :math:`\\arccos z(T) = 2\\pi n - \\phi(T, x_0)`; if :math:`\\phi` does not depend on
    :math:`\\dot z_0` the manifold is the graph :math:`\\dot z_0 = (\\cos\\phi - z_0 + T^2/2)/T`
    over the other variables (if it does not depend on :math:`z_0`, the graph
    :math:`z_0 = \\cos\\phi - \\dot z_0 T + T^2/2`), and the condition becomes an expression in
    free variables which must vanish identically.

    References
    ----------
    Lemma 2, eq. (12); Appendix A, eqs. (53)-(55); Lemma 3.
    """
    if not isinstance(policy, Policy):
        raise InvalidParameter("policy", type(policy).__name__, "a symfactor.symbolic.policy.Policy")
    phi = policy.bound(model)
    T, n = T_TD, BRANCH
    ZT = sp.Symbol("Z_T", real=True)
    x0 = list(model.liftoff)
    xT = list(flight_flow_reduced(model, x0, T))
    zT_expr = xT[0]
    xT[0] = ZT
    x1 = list(model.G * sp.Matrix(xT))
    z1_at_T = _polynomial_normal_form(flight_flow_reduced(model, x1, T)[0].subs(ZT, zT_expr))
    phi0 = _phi_at(phi, model, x0, T)
    phi1 = _phi_at(phi, model, x1, T)
    raw = z1_at_T - sp.cos(phi1)  # h2(S2 x0, T), with Z_T = z(T) of the original flight

    free = phi.free_symbols
    condition, symbolic_zero, method = None, False, ""
    symbolic_checked = zd0 not in free or z0 not in free  # the condition was reduced in closed form
    if symbolic_checked:
        elim = {}
        if zd0 not in free:
            method = "threshold equation solved for zd0, as phi does not depend on zd0"
        else:
            method = "threshold equation solved for z0, as phi does not depend on z0"
            elim = {z0: sp.cos(phi0) - zd0 * T + T**2 / 2}
        cond = raw.replace(sp.acos, lambda arg: (2 * sp.pi * n - phi0) if is_zero(arg - ZT) else sp.acos(arg))
        cond = cond.subs(ZT, sp.cos(phi0)).subs(elim)
        condition = sp.simplify(cond)
        symbolic_zero = condition == 0
        if symbolic_zero:
            # Guard against a wrong simplification: the unsimplified condition, alpha made
            # concrete, at random rational points (branch n = 1).
            conc, _ = _concrete(cond.subs(n, 1), alpha_profile)
            syms = sorted(conc.free_symbols, key=str)
            symbolic_zero = identity_holds(conc, 0, syms, [(0.1, 0.9)] * len(syms), simplify=False)
            if not symbolic_zero:
                method += ("; simplify gave 0 but the unsimplified condition is nonzero at random rational "
                           "points, so the simplification is not trusted")
    else:
        condition = raw.subs(ZT, sp.cos(phi0))
        method = "phi depends on both z0 and zd0, so no variable is eliminated in closed form"
    if symbolic_zero:
        proof = (f"proved: the Lemma 2 condition h2(G f^T x0, T) vanishes identically on the touchdown manifold "
                 f"({method}; branch arccos z(T) = 2 pi n - phi(T, x0), sin phi < 0). "
                 "With the minimality assumption of Lemma 2, S2 = G o F2 is an involution and by "
                 "Lemma 3 so is R2 = F2 o G.")
        return InvolutionResult(True, condition, None, proof, True)

    # Numerical counterexample (or evidence) at candidate liftoff states.
    phi_num, alpha_text = _concrete(phi, alpha_profile)
    f_phi = sp.lambdify((t,) + tuple(model.liftoff), phi_num, modules="mpmath")
    tol = mpmath.mpf(10) ** (-(dps // 2))
    cands = list(candidates) if candidates is not None else _candidates(model)
    if not cands:
        raise InvalidParameter("candidates", candidates, "a non-empty list of liftoff states")
    best, valid, rejected, worst = None, 0, {}, mpmath.mpf(0)
    for cand in cands:
        if len(cand) != len(x0):
            raise InvalidParameter("candidates", cand, f"liftoff states of {len(x0)} values {tuple(map(str, x0))}")
        with mpmath.mp.workdps(dps):
            xs = [mpmath.mpf(c) for c in cand]
        ydot2 = model.ydot_squared([sp.Rational(str(c)) for c in _reorder_to_reduced(model, cand)])
        if ydot2 <= 0:
            rejected["energy"] = rejected.get("energy", 0) + 1
            continue
        td, why = _touchdown_search(model, phi_num, cand, active_after=policy.active_after, dps=dps)
        if td is None:
            rejected[why] = rejected.get(why, 0) + 1
            continue
        with mpmath.mp.workdps(dps + 10):
            T_num, s = td
            if s >= 0:
                rejected["toe_behind_hip"] = rejected.get("toe_behind_hip", 0) + 1
                continue
            zT = xs[0] + xs[x0.index(zd0)] * T_num - T_num**2 / 2
            if not (0 < zT < 1):
                rejected["height"] = rejected.get("height", 0) + 1
                continue
            valid += 1
            flowT = [v for v in _flow_numeric(model, xs, T_num)]
            x1n = [g * v for g, v in zip(_G_diag(model), flowT)]
            z1T = x1n[0] + x1n[x0.index(zd0)] * T_num - T_num**2 / 2
            residual = z1T - mpmath.cos(f_phi(T_num, *x1n))
            td_res = zT - mpmath.cos(f_phi(T_num, *xs))
            worst = max(worst, abs(residual))
            if abs(residual) > tol:
                ce = {str(name): mpmath.nstr(v, dps) for name, v in zip(x0, xs)}
                ce.update({"t_TD": mpmath.nstr(T_num, dps), "residual": mpmath.nstr(residual, dps),
                           "touchdown_residual": mpmath.nstr(td_res, 5)})
                td1 = solve_touchdown(model, phi_num, [mpmath.nstr(v, dps + 5) for v in x1n],
                                      active_after=policy.active_after, dps=dps)
                if td1 is not None:
                    ce["t_TD_at_S2"] = mpmath.nstr(td1[0], dps)
                if alpha_text:
                    ce["alpha"] = alpha_text
                best = ce
                break
    evidence = {"tried": len(cands), "valid": valid,
                "rejected": {REJECTIONS[k]: v for k, v in rejected.items()},
                "tolerance": mpmath.nstr(tol, 3), "max_abs_residual": mpmath.nstr(worst, 5) if valid else None}
    if alpha_text:
        evidence["alpha"] = alpha_text
    if best is not None:
        proof = (f"refuted: the Lemma 2 condition does not vanish ({method}); counterexample: at the liftoff "
                 f"state {best} the touchdown time t_TD(x0) (solved numerically, dps={dps}) does not "
                 "solve the threshold equation at S2(x0).")
        return InvolutionResult(False, condition, best, proof, True, evidence)
    if valid == 0:
        why = "; ".join(f"{REJECTIONS[k]}: {v} of {len(cands)}" for k, v in rejected.items())
        hint = ""
        if policy.active_after == "liftoff" and set(rejected) == {"toe_below_ground"}:
            n_apex = sum(1 for c in cands
                         if _touchdown_search(model, phi_num, c, active_after="apex", dps=dps)[0] is not None)
            if n_apex:
                hint = (f" Acting only after apex (active_after='apex', command line --active-after apex) the toe "
                        f"would reach the ground at {n_apex} of them.")
        proof = (f"undecided: {'the Lemma 2 condition is not shown to vanish (' + method + ')' if symbolic_checked else method}, "
                 f"but none of the {len(cands)} candidate liftoff states {_span(model, cands)} has a touchdown "
                 f"on the section (toe ahead of the hip, 0 < z < 1) to test it at ({why}); "
                 f"no counterexample exhibited, nothing proved.{hint}")
        return InvolutionResult(False, condition, None, proof, False, evidence)
    if not symbolic_checked:
        proof = (f"numerical evidence only: {method}; the Lemma 2 residual h2(G f^T x0, T) is below {mpmath.nstr(tol, 3)} "
                 f"(max {mpmath.nstr(worst, 3)}) at all {valid} of {len(cands)} candidate liftoff states with a "
                 "touchdown on the section; not proved.")
        return InvolutionResult(True, condition, None, proof, False, evidence)
    proof = (f"undecided: the Lemma 2 condition does not simplify to zero on the touchdown manifold ({method}), "
             f"yet the residual is below {mpmath.nstr(tol, 3)} (max {mpmath.nstr(worst, 3)}) at all {valid} of "
             f"{len(cands)} candidate liftoff states with a touchdown on the section: no counterexample found, "
             "nothing proved.")
    return InvolutionResult(False, condition, None, proof, False, evidence)


def _span(model: SlipModel, cands) -> str:
    """Ranges of the candidate liftoff values, for messages: ``z0 in [0.8, 0.95], zd0 in [0.1, 1.0]``."""
    cols = list(zip(*cands))
    parts = []
    for name, col in zip(model.liftoff, cols):
        vals = sorted(mpmath.mpf(str(v)) for v in col)
        parts.append(f"{name} in [{mpmath.nstr(vals[0], 6)}, {mpmath.nstr(vals[-1], 6)}]")
    return "(" + ", ".join(parts) + ")"


def _reorder_to_reduced(model, cand):
    """Liftoff tuple (model.liftoff order) -> reduced order (z, theta, zd, thetad)."""
    d = dict(zip(model.liftoff, cand))
    return [d[s] for s in model.liftoff]  # model.liftoff is in the reduced order


def _flow_numeric(model, xs, T):
    L = model.liftoff
    d = dict(zip(L, xs))
    out = dict(d)
    for ip, iv in model.reduced_pairs:  # positions q0 + qd0 T
        out[L[ip]] = d[L[ip]] + d[L[iv]] * T
    out[z0], out[zd0] = out[z0] - T**2 / 2, d[zd0] - T
    return [out[s] for s in L]


def _G_diag(model):
    # G on the liftoff ordering (z0, theta0, zd0, thetad0) / (z0, zd0): z -> z, theta -> -theta,
    # zd -> -zd, thetad -> thetad.
    return model.G_signs


# ----------------------------------------------------------------------------- Lemma 3
def lemma3_check(S: sp.Matrix, G: sp.Matrix, state: Sequence[sp.Symbol]) -> tuple[bool, bool]:
    """Lemma 3 on a concrete pair: ``(S o S == id, S' o S' == id)`` with :math:`F = G\\circ S`.

    Given involutions :math:`G` (linear) and a map :math:`S`, :math:`F := G\\circ S` so that
    :math:`S = G\\circ F`, and :math:`S' = F\\circ G = G\\circ S\\circ G`.

    Returns
    -------
    (bool, bool)
        Whether :math:`S` and :math:`S'` are involutions (identity checks).
    """
    state = list(state)
    X = sp.Matrix(state)
    Gm = sp.Matrix(G)
    Sx = sp.Matrix(S)

    def comp(A, B):  # A o B, A and B columns in state
        return A.subs(dict(zip(state, B)), simultaneous=True)

    F = Gm * Sx
    Sp = comp(F, Gm * X)
    s_inv = identity_holds(comp(Sx, Sx), X, state)
    sp_inv = identity_holds(comp(Sp, Sp), X, state)
    return s_inv, sp_inv


# ----------------------------------------------------------------------------- derivations
@register("lemma2_stance")
def derive_stance_case() -> Derivation:
    """Eq. (28): the stance threshold (15) satisfies Lemma 2."""
    ok, chain = stance_lemma2_proof()
    m, flow = linear_spring_stance_flow()
    # The closed-form flow solves (13) of the model (independent of the proof).
    ode_ok = identity_holds(sp.diff(flow, t), m.stance_field().subs(dict(zip(m.state, flow)), simultaneous=True),
                            list(m.state) + [t], points=4)
    X = sp.Matrix(m.state)
    sq = lambda v: v[0] ** 2 + v[1] ** 2  # noqa: E731 - zeta^2

    def at(x, time):
        return flow.subs(t, time).subs(dict(zip(m.state, x)), simultaneous=True)

    # h1(G f^t x0, t) + h1(x0, t) = [zeta(f^t G f^t x0) - zeta(x0)] + [zeta(f^t x0) - zeta(G f^t x0)];
    # zeta >= 0, so each bracket vanishes iff the squares agree.
    x1 = m.G_hat * at(X, t)
    rng = [(-0.7, 0.7), (0.5, 1.2), (-1, 1), (-1, 1), (-2, 2)]
    syms = list(m.state) + [t]
    w = sp.sqrt(13)
    c, s_ = sp.symbols("c s", real=True)

    def trig_zero(expr):
        """Exact: polynomial in c = cos(wt), s = sin(wt) reduced modulo c^2 + s^2 - 1."""
        e = sp.expand(sp.expand_trig(expr).subs({sp.cos(w * t): c, sp.sin(w * t): s_}))
        return sp.expand(sp.rem(sp.Poly(e, c, s_), sp.Poly(c**2 + s_**2 - 1, c, s_)).as_expr()) == 0

    inst_ok = (trig_zero(sq(at(x1, t)) - sq(X)) and trig_zero(sq(at(X, t)) - sq(x1))
               and identity_holds(sq(at(x1, t)), sq(X), syms, rng, simplify=False, points=4)
               and identity_holds(sq(at(X, t)), sq(x1), syms, rng, simplify=False, points=4))
    steps = [
        "Facts used: $\\zeta\\circ\\hat G = \\zeta$ and eq. (8) for the stance flow (from (7), "
        "proved for a generic P2 potential). Terms normalised by (8), the group law and "
        "$\\hat G\\circ\\hat G = \\mathrm{id}$:",
        Equation(chain[0][0], chain[0][1], "(28)"),
        Equation(chain[1][0], chain[1][1], "(28)", note="= -h_1(x_0, t): t_1 also solves (28)"),
        "Confirmed on a model with closed-form stance flow, $V = \\gamma/2(\\zeta^2-1)$ "
        "(P2, P3 hold): $h_1(\\hat G f_1^t \\hat x_0, t) + h_1(\\hat x_0, t) \\equiv 0$ for all $t$.",
        Equation(r"f_1^t(\hat x_0)", flow, ""),
    ]
    proved = ok and ode_ok and inst_ok
    return Derivation("lemma2_stance", "Lemma 2 for the stance phase", ("Lemma 2", "(12)", "(15)", "(28)"),
                      tuple(steps), chain[1][1], proved)


@register("lemma2_flight_family53")
def derive_family53() -> Derivation:
    """Appendix A: Lemma 2 for the family (53) -- k = 1 with alpha arbitrary; k != 1 fails."""
    m3, m2 = slip3d(), slip2d()
    r1 = check_flight_involution(m3, rhex_family(k=1))
    r1_2d = check_flight_involution(m2, Policy(alpha(t) + sp.acos(z0), {}, "liftoff", "(53) 2DoF, k=1"))
    rk = check_flight_involution(m3, rhex_family(k=sp.Rational(1, 2)))
    # General k: the condition before numerics.
    T, n = T_TD, BRANCH
    phi = rhex_family().expr
    ZT = sp.Symbol("Z_T", real=True)
    x0 = list(m3.liftoff)
    xT = list(flight_flow_reduced(m3, x0, T))
    xT[0] = ZT
    x1 = list(m3.G * sp.Matrix(xT))
    phi0 = _phi_at(phi, m3, x0, T)
    phi1 = _phi_at(phi, m3, x1, T)
    gen = (z0 - sp.cos(phi1)).replace(sp.acos, lambda a: (2 * sp.pi * n - phi0) if a == ZT else sp.acos(a))
    ok = r1.status == "proved" and r1_2d.status == "proved" and rk.status == "refuted"
    # where on one winding the toe is ahead of the hip: sin(phi(t_TD)) < 0
    ph = sp.Symbol("phi_TD", real=True)
    neg = sp.solveset(sp.sin(ph) < 0, ph, sp.Interval(0, 2 * sp.pi))
    steps = [
        Equation(r"\phi(t, x_0)", phi, "(53)"),
        Equation(r"G\circ f_2^{t_{TD}}(x_0)", sp.Matrix(x1).subs(ZT, flight_flow_reduced(m3, x0, T)[0]), "(55)"),
        "Using the threshold equation with the branch $\\arccos z(t_{TD}) = 2\\pi n - \\phi(t_{TD}, x_0)$:",
        Equation(r"h_2(G\circ f_2^{t_{TD}}(x_0), t_{TD})", gen, "", note="general k, alpha arbitrary"),
        Equation(r"h_2(G\circ f_2^{t_{TD}}(x_0), t_{TD})|_{k=1}", r1.condition, "",
                 note="identically zero with alpha(t) an undefined function (3DoF and 2DoF)"),
        f"k = 1/2 counterexample (alpha(t) = {sp.sstr(DEFAULT_ALPHA)}): {rk.counterexample}.",
    ]
    return Derivation("lemma2_flight_family53", "Lemma 2 for the RHex-like family (53)",
                      ("Lemma 2", "(53)", "(54)", "(55)", "Appendix A"), tuple(steps), r1.condition, ok,
                      data={"sin_phi_negative": neg, "k1_proved": r1.status == "proved"})


@register("lemma3")
def derive_lemma3() -> Derivation:
    """Lemma 3 on a concrete nonlinear involution pair, with a negative control."""
    u, v = sp.symbols("u v", real=True)
    S = sp.Matrix([u * sp.exp(2 * v), -v])
    G = sp.Matrix([[0, 1], [1, 0]])
    s_inv, sp_inv = lemma3_check(S, G, (u, v))
    bad = sp.Matrix([u + v, v])
    b1, b2 = lemma3_check(bad, G, (u, v))
    ok = s_inv and sp_inv and not b1 and not b2
    Sp = (G * S).subs({u: v, v: u}, simultaneous=True)
    steps = [
        Equation("S(u, v)", S, "", note="an involution"),
        Equation("G", G, ""),
        Equation(r"S' = F\circ G = G\circ S\circ G", Sp, ""),
        Equation(r"S'\circ S'", sp.Matrix([u, v]), "Lemma 3"),
        "Negative control: for the non-involution $S(u,v) = (u+v, v)$, $S'$ is not an involution either.",
    ]
    return Derivation("lemma3", "Lemma 3: F o G is an involution when G o F is", ("Lemma 3",),
                      tuple(steps), Sp, ok)
