"""The touchdown map of any :class:`~symfactor.symbolic.models.hybrid.HybridModel` whose flight
phase has a closed-form flow: its Jacobian determinant for any policy, the PDE of globally
singular policies and the involution condition (Lemma 2), derived from the model's declarations.

This is the model-generic form of what :mod:`symfactor.symbolic.flight_map` (eqs. (30), (31)),
:mod:`symfactor.symbolic.characteristics` (PDE (40)) and :mod:`symfactor.symbolic.involution`
(Lemma 2, Appendix A) derive for the SLIP; it reads everything from the model:

* :func:`flight_phase` finds the transition whose phase declares a closed-form
  :attr:`~symfactor.symbolic.models.hybrid.Phase.flow` ``x(t; x0)`` and whose guard
  ``g(x, phi)`` uses a policy variable ``phi = phi(t, x0)``; ``x0`` (the phase's initial
  state) gets the symbols ``<name>0`` (``z0``, ``zd0``, ...), the names a policy uses.  A model
  without one raises :class:`~symfactor.symbolic.errors.NotApplicable` saying why.
* :func:`general_determinant`: the touchdown map is :math:`F(x_0) = x(t_{TD}(x_0); x_0)` with
  :math:`t_{TD}` defined implicitly by :math:`h(t, x_0) = g(x(t; x_0), \\phi(t, x_0)) = 0`.  By
  the chain rule :math:`DF = \\partial_{x_0}x + \\dot x\\,\\nabla t_{TD}^\\top`; its determinant is
  affine in :math:`\\nabla t_{TD}`, and the implicit function theorem
  :math:`\\nabla t_{TD} = -\\nabla_{x_0}h/\\partial_t h` gives
  :math:`\\det DF = N/\\partial_t h` at :math:`t = t_{TD}`.  ``N`` is linear in the partials of
  the undefined policy: :math:`N = c\\,(L\\phi + b)` with :math:`L = \\partial_t + \\sum_v \\ell_v\\partial_{v}`
  (normalised by the coefficient ``c`` of :math:`\\partial_t\\phi`).
* :func:`det_touchdown_map` inserts a concrete policy; :func:`classify_singular` decides
  :math:`L\\phi + b \\equiv 0` (globally singular, eq. (40)'s sufficient condition) or finds a
  liftoff state whose computed touchdown has :math:`\\det DF \\ne 0`;
  :func:`characteristic_invariants` solves the PDE's characteristics (``dsolve``): for the SLIP
  view the apex coordinates (41)-(42).
* :func:`check_involution`: Lemma 2 for :math:`S = G\\circ F` with the phase's verified reversor
  ``G``: :math:`h(G F(x_0), t_{TD}(x_0)) = 0` whenever :math:`h(x_0, t_{TD}) = 0`, decided
  symbolically when the condition is identically zero (or equals :math:`\\pm h(x_0, t)`) or
  vanishes on every branch of the guard solved for the policy (:func:`guard_branches`: the
  touchdown relation eliminates a function of the touchdown state, as Appendix A does with
  :math:`\\arccos z(t_{TD}) = 2\\pi n - \\phi`), else tested at liftoff states with a computed
  touchdown (counterexample, numerical evidence with the branch of each touchdown, or undecided),
  with :class:`~symfactor.symbolic.involution.InvolutionResult` as the result.

For the SLIP view (:func:`~symfactor.symbolic.models.slip_view.slip_hybrid_view`) the determinant
is taken on the full flight state ``(y, z, [theta,] yd, zd, [thetad])``; the horizontal
coordinates decouple (block-triangular Jacobian), so for a policy of ``t, z0, zd0, theta0,
thetad0`` it equals the reduced determinant of :mod:`symfactor.symbolic.flight_map` (tested).
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field

import mpmath
import sympy as sp

from .errors import InvalidParameter, InvalidPolicy, NotApplicable
from .expressions import safe_sympify
from .models.hybrid import FLOW_TIME, Guard, HybridModel, Phase

__all__ = ["FlightPhase", "flight_phase", "HybridDeterminant", "general_determinant", "insert_policy",
           "det_touchdown_map", "touchdown_map", "HybridSingular", "classify_singular", "check_involution",
           "touchdown_time", "characteristic_invariants", "Branch", "guard_branches", "BRANCH", "SymmetricTouchdown",
           "det_at_symmetric_touchdown"]

t = FLOW_TIME


# ----------------------------------------------------------------------------- structure
@dataclass(frozen=True)
class FlightPhase:
    """The phase and guard a flight-map derivation works on (found by :func:`flight_phase`).

    Attributes
    ----------
    model : str
    phase : Phase
        Declares the closed-form ``flow``.
    guard : Guard
        Ends the phase; uses the policy variable ``guard.policy``.
    t_max : sympy.Expr
        The transition's bound on the phase duration (parameters bound).
    start : tuple of sympy.Symbol
        ``x0``: one symbol ``<name>0`` per state variable.
    flow : sympy.Matrix
        ``x(t; x0)`` in ``t`` and ``start`` (parameters bound).
    threshold : sympy.Expr
        ``g(x(t; x0), phi)`` in ``t``, ``start`` and the policy symbol (parameters bound).
    field_at_start : sympy.Matrix
        The phase field at ``x0`` (parameters bound).
    reversor : sympy.Matrix or None
        A reversor of the phase (kind ``reversal``, verified for the bound parameters) acting on
        ``start``; ``None`` without one.
    reversor_name : str or None
    parameters : dict
        The model's parameter symbols and their bound values (substituted into a policy).
    """

    model: str
    phase: Phase
    guard: Guard
    t_max: sp.Expr
    start: tuple
    flow: sp.Matrix
    threshold: sp.Expr
    field_at_start: sp.Matrix
    reversor: sp.Matrix | None
    reversor_name: str | None
    parameters: dict = field(default_factory=dict, compare=False)

    @property
    def policy_symbol(self) -> sp.Symbol:
        return self.guard.policy_symbol

    @property
    def variables(self) -> dict:
        """Names a policy expression may use: ``t`` and the ``start`` symbols."""
        return {"t": t, **{s.name: s for s in self.start}}

    def apply_reversor(self, vec) -> sp.Matrix:
        """``G(vec)`` for a vector in the order of ``start``."""
        return self.reversor.subs(dict(zip(self.start, list(vec))), simultaneous=True)


def flight_phase(model: HybridModel, *, need_reversor: bool = False) -> FlightPhase:
    """The transition of ``model`` whose phase has a closed-form flow and whose guard has a policy
    variable (the first such one in the cycle).

    Raises
    ------
    NotApplicable
        Saying why in one line: no phase with a closed-form flow, no guard with a policy variable
        at the end of such a phase, a start-state name taken, or (``need_reversor``) no verified
        reversal of that phase.
    """
    if not isinstance(model, HybridModel):
        raise NotApplicable(type(model).__name__, "is not a HybridModel")
    with_flow = [tr for tr in model.cycle if model.phase(tr.phase).flow is not None]
    if not with_flow:
        names = [ph.name for ph in model.phases]
        raise NotApplicable(model.name, f"has no flight phase with a closed-form flow: its phases {names} declare no "
                                        "`flow` (x(t; x0) in closed form), so the touchdown map and its determinant "
                                        "cannot be derived symbolically")
    chosen = [tr for tr in with_flow if tr.guard.policy is not None]
    if not chosen:
        tr = with_flow[0]
        raise NotApplicable(model.name, f"has no policy variable in the guard {tr.guard.name!r} ending its closed-form "
                                        f"phase {tr.phase!r}: declare the guard's policy variable (e.g. policy = "
                                        "\"phi\" with phi(t, x0)) to derive the flight map for a policy")
    tr = chosen[0]
    ph = model.phase(tr.phase)
    start = tuple(sp.Symbol(f"{s.name}0", real=True) for s in ph.state)
    taken = {s.name for s in ph.state} | {p.name for p in model.parameters} | set(model.policy)
    clash = [s.name for s in start if s.name in taken or s.name == "t"]
    if clash:
        raise NotApplicable(model.name, f"phase {ph.name!r}: the start-state name {clash[0]!r} (state name + '0') is "
                                        "already a state, parameter or policy name; rename it")
    subs = model.subs
    to_start = dict(zip(ph.state, start))
    flow = sp.Matrix([model.bind(e).subs(to_start, simultaneous=True) for e in ph.flow])
    threshold = model.bind(tr.guard.function).subs(dict(zip(ph.state, flow)), simultaneous=True)
    field0 = sp.Matrix([model.bind(e).subs(to_start, simultaneous=True) for e in ph.field])
    G, gname = None, None
    for r in model.verified_reversors():
        if r.phase == ph.name and r.kind == "reversal" and r.holds:
            G = sp.Matrix([sp.sympify(e).subs(subs).subs(to_start, simultaneous=True) for e in r.map])
            gname = r.name
            break
    if need_reversor and G is None:
        raise NotApplicable(model.name, f"has no time-reversal symmetry of its phase {ph.name!r} that holds for these "
                                        "parameters (declare a reversor; it is verified), so Lemma 2 has no G to use")
    return FlightPhase(model.name, ph, tr.guard, model.bind(tr.t_max), start, flow, threshold, field0, G, gname,
                       dict(subs))


# ----------------------------------------------------------------------------- determinant
@dataclass(frozen=True)
class HybridDeterminant:
    """:math:`\\det DF` of the touchdown map for an arbitrary policy (:func:`general_determinant`).

    Attributes
    ----------
    flight : FlightPhase
    phi : sympy.Expr
        The undefined policy ``phi(t, *start)``.
    jacobian : sympy.Matrix
        :math:`\\partial_{x_0}x + \\dot x\\,g^\\top` with gradient symbols ``g`` for
        :math:`\\nabla t_{TD}`.
    det_in_grad : sympy.Expr
        Its determinant (affine in ``g``), the analogue of eq. (30).
    grad : tuple of sympy.Symbol
        The gradient symbols ``tTD_<start>``.
    num, den : sympy.Expr
        ``det = num/den`` at ``t = t_TD`` with ``den`` :math:`= \\partial_t h` (eq. (31) combined).
    operator : tuple of (Symbol, Expr)
        :math:`L = \\sum_w \\ell_w\\partial_w` over ``(t,) + start``, normalised so the
        ``t``-coefficient is 1 when it is non-zero.
    factor, inhomogeneous : sympy.Expr
        ``num = factor * (L phi + inhomogeneous)``.
    """

    flight: FlightPhase
    phi: sp.Expr
    jacobian: sp.Matrix
    det_in_grad: sp.Expr
    grad: tuple
    num: sp.Expr
    den: sp.Expr
    operator: tuple
    factor: sp.Expr
    inhomogeneous: sp.Expr

    @property
    def det(self) -> sp.Expr:
        return self.num / self.den

    def apply_operator(self, expr) -> sp.Expr:
        """:math:`L\\,expr` (``expr`` in ``t`` and ``start``)."""
        expr = safe_sympify(expr, "expr")
        return sp.Add(*[c * sp.diff(expr, w) for w, c in self.operator]).doit()

    def pde(self) -> str:
        """The PDE of globally singular policies, ``L phi + b = 0``, as text."""
        terms = [f"({sp.sstr(c)})*d{self.flight.guard.policy}/d{w}" for w, c in self.operator if c != 0]
        if self.inhomogeneous != 0:
            terms.append(f"({sp.sstr(self.inhomogeneous)})")
        return " + ".join(terms) + " = 0"

    def to_dict(self) -> dict:
        return {"phase": self.flight.phase.name, "guard": self.flight.guard.name,
                "policy_variable": self.flight.guard.policy, "start": [s.name for s in self.flight.start],
                "det_in_grad_t_TD": sp.sstr(self.det_in_grad), "num": sp.sstr(self.num), "den": sp.sstr(self.den),
                "operator": {w.name: sp.sstr(c) for w, c in self.operator}, "factor": sp.sstr(self.factor),
                "inhomogeneous": sp.sstr(self.inhomogeneous), "pde": self.pde()}


def _key(fp: FlightPhase):
    return (fp.model, sp.srepr(fp.flow), sp.srepr(fp.threshold), fp.guard.policy)


_DETERMINANTS: dict = {}


def general_determinant(fp: FlightPhase) -> HybridDeterminant:
    """Derive :math:`\\det DF` for an arbitrary policy (cached per flow and threshold).

    Steps (SymPy): the Jacobian :math:`\\partial_{x_0}x(t; x_0) + \\dot x(t; x_0)\\,g^\\top`
    with symbols ``g`` for :math:`\\nabla t_{TD}`; its determinant (Berkowitz) is affine in ``g``
    (a rank-one update); :math:`g_v = -\\partial_v h/\\partial_t h` (implicit function theorem
    on the threshold) gives ``num/den``; the coefficients of the policy's partials in ``num`` are
    the operator of the PDE.

    Raises
    ------
    NotApplicable
        If the numerator is not linear in the policy's partials (it always is for a guard
        ``g(x, phi)``; a failure means the derivation could not be brought to that form).
    """
    key = _key(fp)
    hit = _DETERMINANTS.get(key)
    if hit is not None:
        return hit
    X0 = fp.start
    Phi = sp.Function(fp.guard.policy, real=True)(t, *X0)
    h = fp.threshold.subs(fp.policy_symbol, Phi)
    g = tuple(sp.Symbol(f"tTD_{v.name}", real=True) for v in X0)
    J = fp.flow.jacobian(sp.Matrix(X0)) + sp.diff(fp.flow, t) * sp.Matrix([list(g)])
    d = sp.expand(J.det(method="berkowitz"))
    a0 = d.subs({gv: 0 for gv in g})
    a = [sp.diff(d, gv) for gv in g]
    if any(sp.diff(ai, gv) != 0 for ai in a for gv in g):  # pragma: no cover - rank one: affine in g
        raise NotApplicable(fp.model, "touchdown-map determinant is not affine in grad t_TD")
    den = sp.expand(sp.diff(h, t))
    num = sp.expand(a0 * den - sum(ai * sp.diff(h, v) for ai, v in zip(a, X0)))
    ws = (t,) + X0
    coeffs = [(w, sp.expand(num.coeff(sp.Derivative(Phi, w)))) for w in ws]
    rest = sp.expand(num - sum(c * sp.Derivative(Phi, w) for w, c in coeffs))
    if any(rest.has(sp.Derivative(Phi, w)) for w in ws):
        raise NotApplicable(fp.model, "touchdown-map determinant is not linear in the policy's partials")
    factor = next((c for w, c in coeffs if c != 0), sp.Integer(1))
    operator = tuple((w, sp.simplify(c / factor)) for w, c in coeffs)
    inhom = sp.simplify(rest / factor)
    out = HybridDeterminant(fp, Phi, J, d, g, num, den, operator, sp.factor(factor), inhom)
    _DETERMINANTS[key] = out
    return out


def insert_policy(hd: HybridDeterminant, expr: sp.Expr, form: sp.Expr) -> sp.Expr:
    """``form`` with the undefined policy and its partials replaced by those of ``expr``."""
    reps = {sp.Derivative(hd.phi, w): sp.diff(expr, w) for w in (t,) + hd.flight.start}
    return sp.sympify(form).subs(reps).subs(hd.phi, expr)


def _check_policy(fp: FlightPhase, expr) -> sp.Expr:
    """``expr`` with the model's parameters bound; refused if it uses other names than the policy's."""
    expr = safe_sympify(expr, "policy").subs(fp.parameters)
    extra = expr.free_symbols - set(fp.variables.values())
    if extra:
        raise InvalidPolicy(f"policy {sp.sstr(expr)} uses {sorted(map(str, extra))}; the flight phase "
                            f"{fp.phase.name!r} of {fp.model} gives it {sorted(fp.variables)} (and the model parameters)")
    return expr


def det_touchdown_map(fp: FlightPhase, expr) -> sp.Expr:
    """:math:`\\det DF` for the concrete policy ``expr(t, x0)`` (evaluate at ``t = t_TD(x0)``)."""
    expr = _check_policy(fp, expr)
    hd = general_determinant(fp)
    return insert_policy(hd, expr, hd.num) / insert_policy(hd, expr, hd.den)


def touchdown_map(fp: FlightPhase) -> sp.Matrix:
    """:math:`F(x_0) = x(t_{TD}(x_0); x_0)` with :math:`t_{TD}` an undefined function of ``x0``."""
    T = sp.Function("t_TD", real=True)(*fp.start)
    return fp.flow.subs(t, T)


@dataclass(frozen=True)
class SymmetricTouchdown:
    """:math:`\\det DF` at a start state whose touchdown is its own reversal, ``F(x0) = G x0``.

    Every expression is written in :attr:`coordinates`: by default the touchdown state
    ``x = G x0`` in the phase's declared state names (``z, zd, ...``; the SLIP route's
    :func:`~symfactor.symbolic.flight_map.det_at_symmetric_fixed_point` writes the same value in
    the same names), or (``coordinates="liftoff"``) the start state ``x0`` (``z0, zd0, ...``).

    Attributes
    ----------
    time : sympy.Expr
        The touchdown time there, solved from ``x(T; x0) = G x0`` (the non-zero solution satisfying
        the most components identically; for the SLIP ``T = 2 zd0``, i.e. ``-2 zd`` in the touchdown
        state).
    constraints : tuple of sympy.Expr
        Components of ``x(T; x0) - G x0`` that do not vanish identically at ``time``: conditions
        on ``x0`` (for the SLIP the decoupled horizontal position, ``2 y0 + 2 yd0 zd0``).
    values : tuple of (str, sympy.Expr)
        ``(branch, det)`` for each branch ``phi = B(G x0) (+ 2 pi n)`` of the guard at the
        touchdown state ``G x0`` (the branch is where the policy's angle lies; for the SLIP the
        toe-ahead branch ``2 pi n - acos(z)`` is the paper's (20)).
    coordinates : tuple of sympy.Symbol
        The symbols the expressions are written in.
    state : str
        ``"touchdown"`` (``coordinates`` are the phase's state names, at ``x = G x0``) or
        ``"liftoff"`` (the start symbols ``x0``).
    """

    time: sp.Expr
    constraints: tuple
    values: tuple
    coordinates: tuple = ()
    state: str = "touchdown"

    def to_dict(self) -> dict:
        return {"t_TD": sp.sstr(self.time), "constraints": [sp.sstr(c) for c in self.constraints],
                "det": {b: sp.sstr(v) for b, v in self.values}, "state": self.state,
                "coordinates": [c.name for c in self.coordinates]}


def _start_from_touchdown(fp: FlightPhase) -> dict:
    """``x0`` in terms of the touchdown state ``x = G x0`` (the phase's state symbols):
    ``{start symbol: expression in the state}``, from ``G^{-1}`` (``G`` itself when it is an
    involution, as every reversal of a mechanical system here is)."""
    X = sp.Matrix(fp.phase.state)
    GX = fp.apply_reversor(X)  # G applied to the state symbols
    back = fp.apply_reversor(GX)
    if all(sp.simplify(a - b) == 0 for a, b in zip(back, X)):  # G o G = id: x0 = G x
        return dict(zip(fp.start, list(GX)))
    sol = sp.solve(list(fp.reversor - X), list(fp.start), dict=True)
    if len(sol) != 1 or set(sol[0]) != set(fp.start):
        raise NotApplicable(fp.model, f"its reversor {fp.reversor_name!r} cannot be inverted uniquely, so the "
                                      "symmetric touchdown cannot be written in the touchdown state; use the liftoff "
                                      "coordinates")
    return sol[0]


def det_at_symmetric_touchdown(fp: FlightPhase, expr, *, coordinates: str = "touchdown") -> SymmetricTouchdown:
    """:math:`\\det DF(x_0)` where ``F(x0) = G x0`` (a symmetric fixed point's liftoff state).

    As :func:`symfactor.symbolic.flight_map.det_at_symmetric_fixed_point` does for the SLIP: the
    touchdown time and the undifferentiated policy angle (its value on a branch of the guard at
    the touchdown state ``G x0``) are substituted into the general ``num/den`` before the
    policy's partials are inserted.

    Parameters
    ----------
    fp, expr
    coordinates : {"touchdown", "liftoff"}
        ``"touchdown"`` (default): every result in the touchdown state ``x = G x0``, named by the
        phase's declared state (``z, zd, ...``: for the SLIP view the fixed point's own coordinates,
        as the SLIP route writes eq. (50)); ``"liftoff"``: in the start state ``z0, zd0, ...``.

    Raises
    ------
    NotApplicable
        Without a verified reversor of the flight phase, or when ``x(T; x0) = G x0`` has no
        non-zero solution ``T``.
    InvalidParameter
        ``coordinates`` not one of the two.
    """
    if coordinates not in ("touchdown", "liftoff"):
        raise InvalidParameter("coordinates", coordinates, "'touchdown' or 'liftoff'")
    if fp.reversor is None:
        raise NotApplicable(fp.model, f"has no time-reversal symmetry of its phase {fp.phase.name!r} that holds for "
                                      "these parameters, so there is no symmetric touchdown F(x0) = G x0")
    expr = _check_policy(fp, expr)
    hd = general_determinant(fp)
    X0 = list(fp.start)
    GX = fp.apply_reversor(sp.Matrix(X0))
    eqs = [sp.expand(e) for e in fp.flow - GX]
    cands = []
    for e in eqs:
        if e.has(t):
            for T in sp.solve(e, t):
                if T != 0 and T not in cands:
                    cands.append(T)
    if not cands:
        raise NotApplicable(fp.model, "has no non-zero touchdown time T with x(T; x0) = G x0 (no symmetric touchdown)")
    score = lambda T: (sum(sp.simplify(e.subs(t, T)) == 0 for e in eqs), -sp.count_ops(T))  # noqa: E731
    T = max(cands, key=score)
    constraints = tuple(c for c in (sp.simplify(e.subs(t, T)) for e in eqs) if c != 0)
    psi = fp.policy_symbol
    g_td = fp.threshold.subs(t, 0).subs(dict(zip(X0, list(GX))), simultaneous=True)
    periodic = sp.simplify(g_td.subs(psi, psi + 2 * sp.pi) - g_td) == 0
    reps = {sp.Derivative(hd.phi, w): sp.diff(expr, w) for w in (t,) + fp.start}
    if coordinates == "touchdown":
        back = _start_from_touchdown(fp)
        to = lambda e: sp.sympify(e).subs(back, simultaneous=True)  # noqa: E731
        names = tuple(fp.phase.state)
    else:
        to, names = (lambda e: e), tuple(fp.start)  # noqa: E731
    values = []
    for b in sp.solve(g_td, psi):
        angle = b + (2 * sp.pi * BRANCH if periodic else 0)
        num = sp.sympify(hd.num).subs(reps).subs(hd.phi, angle).subs(t, T)
        den = sp.sympify(hd.den).subs(reps).subs(hd.phi, angle).subs(t, T)
        text = sp.sstr(to(b)) + (" + 2*pi*n" if periodic else "")
        values.append((text, sp.factor(sp.together(to(sp.simplify(num / den))))))
    return SymmetricTouchdown(to(T), tuple(sp.expand(to(c)) for c in constraints), tuple(values), names, coordinates)


# ----------------------------------------------------------------------------- numeric touchdown
def _candidates(fp: FlightPhase, n: int = 16, seed: int = 2004) -> list[dict]:
    """Deterministic rational start states, every coordinate in ``[1/10, 9/10]``."""
    rng = random.Random(seed)
    return [{s: sp.Rational(rng.randint(100, 900), 1000) for s in fp.start} for _ in range(n)]


def touchdown_time(fp: FlightPhase, expr, state: dict, *, dps: int = 30):
    """First crossing ``t > 0`` of the threshold with the concrete policy, in the guard's direction.

    The first root of :math:`h(t) = g(x(t; x_0), \\phi(t, x_0))` on ``(0, min(t_max, 20)]`` by the
    one first-root service (:func:`symfactor.numeric.first_root.first_root_of_expression`:
    interval-certified bracket, Newton at ``dps`` digits, scoped).  A root at ``t = 0`` is divided
    out; ``h`` must have the sign before a crossing just after the start (``h > 0`` for
    direction -1, ``h < 0`` for +1).

    Returns
    -------
    mpf or None
        ``None`` when there is no crossing in the window or ``h`` is not real on it.
    """
    from symfactor.numeric.first_root import first_root_of_expression  # the one numeric service

    h = fp.threshold.subs(fp.policy_symbol, safe_sympify(expr, "policy"))
    end = min(float(fp.t_max), 20.0)
    try:
        return first_root_of_expression(h, t, 0, end, dps=dps, params=state, expect_sign=-fp.guard.direction).t
    except (ValueError, ZeroDivisionError, TypeError):  # NotReal is a ValueError
        return None


# ----------------------------------------------------------------------------- characteristics
_INVARIANTS: dict = {}


def characteristic_invariants(hd: HybridDeterminant) -> dict:
    """Invariants of the homogeneous operator :math:`L` by the method of characteristics.

    The characteristic system :math:`dw/ds = \\ell_w` is solved with ``sympy.dsolve``, equations
    in an order in which each right-hand side depends only on solved components (as
    :func:`symfactor.symbolic.characteristics.characteristic_invariants` does for the SLIP).  The
    parameter ``s`` is eliminated by moving along the characteristic to where a start variable
    with a constant non-zero coefficient vanishes (for the SLIP ``zd0``: the apex), else to
    ``t = 0``.  A policy :math:`\\Phi(\\text{invariants})` solves :math:`L\\phi = 0`.

    Returns
    -------
    dict
        ``{"eliminated": name, "invariants": {name: expr}}`` (each invariant named after the
        variable it is the value of), or ``{}`` when the system is not triangular, the equation
        for ``s`` has no unique solution or the operator is inhomogeneous.
    """
    key = _key(hd.flight)
    if key in _INVARIANTS:
        return _INVARIANTS[key]
    out: dict = {}
    op = {w: c for w, c in hd.operator}
    if hd.inhomogeneous == 0 and all(c.free_symbols <= set(op) for c in op.values()):
        sv = sp.Symbol("s", real=True)
        funcs = {w: sp.Function(f"{w.name}_c", real=True)(sv) for w in op}
        solved: dict = {}
        pending = list(op)
        while pending:
            for w in pending:
                if op[w].free_symbols <= set(solved):
                    sol = sp.dsolve(sp.Eq(funcs[w].diff(sv), op[w].subs(solved)), funcs[w], ics={funcs[w].subs(sv, 0): w})
                    solved[w] = sp.expand(sol.rhs)
                    pending.remove(w)
                    break
            else:
                break
        if not pending:
            pick = next((w for w in hd.flight.start if op[w].is_number and op[w] != 0), t if op[t] != 0 else None)
            if pick is not None:
                roots = sp.solve(sp.Eq(solved[pick], 0), sv)
                if len(roots) == 1:
                    inv = {w.name: sp.expand(solved[w].subs(sv, roots[0])) for w in op if w != pick}
                    out = {"eliminated": pick.name, "invariants": inv}
    _INVARIANTS[key] = out
    return out


# ----------------------------------------------------------------------------- globally singular
@dataclass(frozen=True)
class HybridSingular:
    """Outcome of :func:`classify_singular` (the JSON keys of ``derive singular``)."""

    globally_singular: bool
    residual: sp.Expr
    counterexample: dict | None
    proof: str
    pde: str
    invariants: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        inv = self.invariants
        return {"globally_singular": self.globally_singular, "residual": sp.sstr(self.residual),
                "counterexample": self.counterexample, "proof": self.proof, "pde": self.pde,
                "characteristic_invariants": ({"eliminated": inv["eliminated"],
                                               "invariants": {k: sp.sstr(v) for k, v in inv["invariants"].items()}}
                                              if inv else None)}


def classify_singular(fp: FlightPhase, expr, *, dps: int = 30) -> HybridSingular:
    """Is the touchdown map of the policy ``expr`` globally singular?  (:func:`_classify_singular`,
    with the :func:`characteristic_invariants` of the operator attached.)"""
    from dataclasses import replace

    out = _classify_singular(fp, expr, dps=dps)
    return replace(out, invariants=characteristic_invariants(general_determinant(fp)))


def _classify_singular(fp: FlightPhase, expr, *, dps: int = 30) -> HybridSingular:
    """Is the touchdown map of the policy ``expr`` globally singular (:math:`\\det DF \\equiv 0`)?

    The residual :math:`L\\phi + b` is simplified: identically zero is a proof (the sufficient
    condition of the PDE, as eq. (40) for the SLIP; a vanishing ``factor`` is not used).
    Otherwise, at rational start states (:func:`_candidates`) the touchdown time is computed
    (:func:`touchdown_time`) and :math:`\\det DF` evaluated there: a non-zero value is a
    counterexample.  Without any touchdown, a point where the residual is non-zero is reported
    with ``t_is_touchdown: false``.
    """
    expr = _check_policy(fp, expr)
    hd = general_determinant(fp)
    residual = sp.simplify(hd.apply_operator(expr) + hd.inhomogeneous)
    if residual == 0:
        return HybridSingular(True, sp.Integer(0), None,
                              "L phi + b simplifies to 0 identically, so det DF = factor (L phi + b) / dh/dt = 0 for "
                              "every start state", hd.pde())
    det = det_touchdown_map(fp, expr)
    names = [s.name for s in fp.start]
    with mpmath.mp.workdps(dps):
        for state in _candidates(fp):
            T = touchdown_time(fp, expr, state, dps=dps)
            if T is None:
                continue
            vals = {**state, t: sp.Float(mpmath.nstr(T, dps), dps)}
            d, r = sp.N(det.subs(vals), dps), sp.N(residual.subs(vals), dps)
            if d.is_real and abs(d) > 1e-12:
                return HybridSingular(False, residual, {
                    **{n: str(state[s]) for n, s in zip(names, fp.start)}, "t": mpmath.nstr(T, 20),
                    "t_is_touchdown": True, "residual": sp.sstr(sp.N(r, 15)), "det": sp.sstr(sp.N(d, 15))},
                    "L phi + b is not identically zero; det DF != 0 at the counterexample's computed touchdown",
                    hd.pde())
        for state in _candidates(fp):
            for tt in (sp.Rational(1, 2), sp.Rational(6, 5), sp.Integer(2)):
                r = sp.N(residual.subs({**state, t: tt}), dps)
                if r.is_real and abs(r) > 1e-12:
                    return HybridSingular(False, residual, {
                        **{n: str(state[s]) for n, s in zip(names, fp.start)}, "t": str(tt), "t_is_touchdown": False,
                        "residual": sp.sstr(sp.N(r, 15))},
                        "L phi + b is not identically zero (no touchdown found at the candidate states; the residual "
                        "is non-zero at the point given)", hd.pde())
    return HybridSingular(False, residual, None, "L phi + b is not shown to vanish and no point with a non-zero value "
                                                 "was found: undecided", hd.pde())


# ----------------------------------------------------------------------------- involution (Lemma 2)
#: The integer of a periodic branch ``phi = B(x) + 2 pi n`` of the guard solved for the policy.
BRANCH = sp.Symbol("n", integer=True)


@dataclass(frozen=True)
class Branch:
    """A solution ``phi = expr + 2 pi n`` (``periodic``) of the guard ``g(x, phi) = 0`` and whether
    the Lemma 2 condition vanishes identically on it (``holds``; ``None``: not eliminated)."""

    expr: sp.Expr
    periodic: bool
    holds: bool | None
    condition: sp.Expr | None

    @property
    def text(self) -> str:
        return sp.sstr(self.expr) + (" + 2*pi*n" if self.periodic else "")


def guard_branches(fp: FlightPhase, expr) -> tuple:
    """Lemma 2 on each branch of the guard solved for the policy variable.

    The touchdown state ``X = x(T; x0)`` gets symbols ``<name>_T``; everything is written in
    ``(T, X)`` with ``x0 = x(-T; X)`` (the flow's group law) and ``G F(x0) = G X``.  On a branch
    ``phi = B(X) (+ 2 pi n)`` the touchdown relation ``policy(T, x0) = B(X) + 2 pi n`` is solved
    for a function application of ``X`` shared with the condition
    ``c = g(x(T; G X), policy(T, G X))`` and substituted; ``holds`` when the result simplifies to 0.
    The SLIP's Appendix-A argument is the branch ``2 pi n - acos(z)`` (the toe ahead of the hip).
    """
    expr = safe_sympify(expr, "policy")
    psi = fp.policy_symbol
    X0 = list(fp.start)
    XT = [sp.Symbol(f"{s.name[:-1]}_T", real=True) for s in fp.start]
    g_at = lambda x, ph: fp.threshold.subs(t, 0).subs(dict(zip(X0, list(x))), simultaneous=True).subs(psi, ph)  # noqa: E731
    try:
        sols = sp.solve(g_at(XT, psi), psi)
    except (NotImplementedError, ValueError):
        return ()
    gx = g_at(XT, psi)
    periodic = sp.simplify(gx.subs(psi, psi + 2 * sp.pi) - gx) == 0
    x0_of = fp.flow.subs(t, -t).subs(dict(zip(X0, XT)), simultaneous=True)  # x0 = x(-T; X)
    GX = fp.apply_reversor(XT)
    p0 = expr.subs(dict(zip(X0, x0_of)), simultaneous=True)
    p1 = expr.subs(dict(zip(X0, GX)), simultaneous=True)
    cond = g_at(fp.flow.subs(dict(zip(X0, GX)), simultaneous=True), p1)
    out = []
    D = sp.Dummy("A")
    for b in sols:
        rel = p0 - b - (2 * sp.pi * BRANCH if periodic else 0)
        atoms = [a for a in cond.atoms(sp.Function) if a.free_symbols & set(XT) and rel.has(a)]
        holds, reduced = None, None
        for a in atoms:
            try:
                sol_a = sp.solve(rel.subs(a, D), D)
            except (NotImplementedError, ValueError):
                continue
            for v in sol_a:
                c2 = sp.simplify(cond.subs(a, v))
                reduced = c2
                if c2 == 0:
                    holds = True
                    break
            if holds:
                break
        if holds is None and reduced is not None:
            holds = False
        out.append(Branch(b, periodic, holds, reduced))
    return tuple(out)


def _on_branch(br: Branch, phi_value, x_T) -> bool:
    """Does the computed touchdown angle lie on ``br`` (``phi - B(X)`` a multiple of ``2 pi``)?"""
    b = complex(sp.N(br.expr.subs(x_T), 30))
    k = (phi_value - b.real) / (2 * mpmath.pi)
    close = abs(k - mpmath.nint(k)) < mpmath.mpf(10) ** -12 if br.periodic else abs(k) < mpmath.mpf(10) ** -12
    return bool(close and abs(b.imag) < 1e-20)


def check_involution(fp: FlightPhase, expr, *, dps: int = 30):
    """Lemma 2 for :math:`S = G\\circ F` on the flight phase with the concrete policy ``expr``.

    The condition is :math:`c(x_0, t) = h(G\\,x(t; x_0), t)` (``h`` the threshold with the
    policy, ``G`` the phase's verified reversor), required to vanish at :math:`t = t_{TD}(x_0)`.
    Proved when ``c`` simplifies to 0 or to :math:`\\pm h(x_0, t)` (then it vanishes wherever the
    threshold does), or when it vanishes on every branch of the guard solved for the policy
    (:func:`guard_branches`).  Otherwise it is evaluated at rational start states with a
    computed touchdown: a residual above :math:`10^{-dps/2}` refutes it (counterexample); all
    below is numerical evidence (with the branch each touchdown lies on, and the branches on
    which the condition was shown to vanish symbolically); none usable is undecided.  The generic
    route knows no side condition of a model's section (such as the SLIP's toe ahead of the
    hip, which selects the branch); every start state with a touchdown counts.

    Returns
    -------
    symfactor.symbolic.involution.InvolutionResult
    """
    from .involution import InvolutionResult

    if fp.reversor is None:
        raise NotApplicable(fp.model, f"has no time-reversal symmetry of its phase {fp.phase.name!r} that holds for "
                                      "these parameters, so Lemma 2 has no G to use")
    expr = _check_policy(fp, expr)
    X0 = list(fp.start)
    h0 = fp.threshold.subs(fp.policy_symbol, expr)            # h(x0, t)
    x1 = fp.apply_reversor(fp.flow)                           # G x(t; x0)
    cond = h0.subs(dict(zip(X0, list(x1))), simultaneous=True)
    simple = sp.simplify(cond)
    for sign, how in ((0, "identically"), (1, "as -h(x0, t)"), (-1, "as h(x0, t)")):
        if sp.simplify(simple + sign * h0) == 0:
            return InvolutionResult(True, simple, None,
                                    f"proved: the Lemma 2 condition h(G x(t; x0), t) vanishes {how}, so it is zero "
                                    f"wherever the threshold is (G = {fp.reversor_name}).", True)
    branches = guard_branches(fp, expr)
    branch_info = {br.text: br.holds for br in branches}
    if branches and all(br.holds for br in branches):
        return InvolutionResult(True, simple, None,
                                f"proved: on every branch of the guard solved for {fp.guard.policy} "
                                f"({', '.join(branch_info)}) the touchdown relation makes the Lemma 2 condition "
                                f"vanish identically (G = {fp.reversor_name}).", True, {"branches": branch_info})
    tol = mpmath.mpf(10) ** (-(dps // 2))
    valid, worst, tried = 0, mpmath.mpf(0), 0
    on_branch: dict = {}
    names = [s.name for s in fp.start]
    cond_fn = sp.lambdify([t] + X0, cond, modules="mpmath")
    phi_fn = sp.lambdify([t] + X0, expr, modules="mpmath")
    XT = [sp.Symbol(f"{s.name[:-1]}_T", real=True) for s in fp.start]
    flow_fn = sp.lambdify([t] + X0, list(fp.flow), modules="mpmath")

    def _evidence():
        return {"tried": tried, "valid": valid, "tolerance": mpmath.nstr(tol, 3),
                "max_abs_residual": mpmath.nstr(worst, 5) if valid else None,
                "branches": branch_info, "touchdowns_on_branch": dict(on_branch)}

    with mpmath.mp.workdps(dps):
        for state in _candidates(fp):
            tried += 1
            T = touchdown_time(fp, expr, state, dps=dps)
            if T is None:
                continue
            xs = [mpmath.mpf(state[s].p) / state[s].q for s in X0]
            try:
                r = cond_fn(T, *xs)
                ph = mpmath.re(phi_fn(T, *xs))
                xT = {sym: sp.Float(mpmath.nstr(v, dps), dps) for sym, v in zip(XT, flow_fn(T, *xs))}
            except (ValueError, ZeroDivisionError, TypeError):
                continue
            if isinstance(r, mpmath.mpc):
                if abs(r.imag) > tol:
                    continue
                r = r.real
            valid += 1
            worst = max(worst, abs(r))
            for br in branches:
                if _on_branch(br, ph, xT):
                    on_branch[br.text] = on_branch.get(br.text, 0) + 1
            if abs(r) > tol:
                ce = {**{n: str(state[s]) for n, s in zip(names, fp.start)}, "t_TD": mpmath.nstr(T, dps),
                      "residual": mpmath.nstr(r, dps)}
                return InvolutionResult(False, simple, ce,
                                        f"refuted: at the start state {ce} the computed touchdown time (dps={dps}) does "
                                        f"not solve the threshold at S(x0) = {fp.reversor_name} F(x0).", True,
                                        _evidence())
    if valid == 0:
        return InvolutionResult(False, simple, None,
                                f"undecided: the condition does not simplify to zero and none of the {tried} candidate "
                                "start states has a touchdown in the window; nothing proved.", False, _evidence())
    proving = [b for b, ok in branch_info.items() if ok]
    where = ""
    if proving:
        n_on = sum(on_branch.get(b, 0) for b in proving)
        where = (f" Symbolically, the condition vanishes on the branch(es) {proving} of the guard solved for "
                 f"{fp.guard.policy} (not on {[b for b, ok in branch_info.items() if not ok]}); {n_on} of the {valid} "
                 "computed touchdowns lie on them.")
    return InvolutionResult(True, simple, None,
                            f"numerical evidence only: the condition does not simplify to zero on every branch, and "
                            f"its residual is below {mpmath.nstr(tol, 3)} at all {valid} of {tried} start states with a "
                            f"touchdown; not proved.{where}", False, _evidence())
