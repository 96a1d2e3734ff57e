"""The return map of any :class:`~symfactor.symbolic.models.hybrid.HybridModel`, with its Jacobian.

``P = post o Pi o (reset_k o F_k) o ... o (reset_1 o F_1) o Sigma`` on a section of the model.
Each ``F_i`` integrates a phase field to its guard (:func:`symfactor.numeric.events.flow_to_guard`)
on gmpy2 ``mpfr`` numbers; fields, variational equations ``Phi' = D f Phi``, guards, resets and
section maps are compiled once per model and parameter values into Taylor tapes
(:func:`symfactor.numeric.taylor.compile_tape`, cached).  The Jacobian is the chain

.. math:: DP = D\\mathrm{post}\\; D\\Pi \\prod_i D\\mathrm{reset}_i \\,
          \\big(\\Phi_i + f_i(x_i(t_i))\\,\\nabla t_i\\big)\\; D\\Sigma, \\qquad
          \\nabla t_i = -\\frac{\\nabla g_i\\,\\Phi_i}{\\nabla g_i \\cdot f_i}.

Every event is verified by re-evaluating the guard at the returned state.

**Closed-form phases and policies.**  A phase with a declared :attr:`Phase.flow` is not
integrated: its guard is composed with the flow, ``h(t; x0) = g(flow(t, x0), phi(t, x0))``, and
its first root found by :func:`symfactor.numeric.events.closed_form_to_guard` (the certified
first root of :mod:`symfactor.numeric.first_root`).  A guard's policy variable ``phi(t, x0)``
(:attr:`Guard.policy`; the time since the phase began and its initial state) is bound by
``HybridMap(..., policy=...)``: a :class:`symfactor.symbolic.policy.Policy` (or the
:class:`~symfactor.numeric.flight.CompiledPolicy` of ``compile_policy``, whose bound expression
is used) in ``t`` and the initial-state symbols ``<name>0`` of the phase's state (the SLIP's
``z0, zd0, theta0, thetad0``).  The event time's gradient then carries the policy's dependence on
``x0`` (implicit-function theorem on ``h(t, x0) = 0``):

.. math:: \\nabla t = -\\frac{\\partial_{x_0} h}{\\partial_t h}, \\qquad
          D x(t(x_0); x_0) = \\partial_{x_0}\\mathrm{flow} + \\partial_t\\mathrm{flow}\\,\\nabla t .
"""

from __future__ import annotations

from dataclasses import dataclass

import gmpy2
import mpmath
import sympy as sp

from symfactor.symbolic.errors import InvalidModel, InvalidParameter, InvalidPolicy, InvalidState, NoConvergence
from symfactor.symbolic.models.hybrid import FLOW_TIME, HybridModel

from .precision import INTEGRATOR_GUARD_BITS, Precision, check_dps
from .events import closed_form_to_guard, flow_to_guard
from .taylor import cached_tape, compile_tape, mpfr_context, prec_bits, to_mpf, to_mpfr

__all__ = ["HybridMap", "MapEvaluation"]


@dataclass(frozen=True)
class MapEvaluation:
    """One evaluation of the return map.

    Attributes
    ----------
    x : tuple of mpf
        ``P(x0)`` in the section coordinates.
    jacobian : mpmath.matrix or None
        ``DP(x0)`` (variational equations with event-time corrections).
    times : tuple of mpf
        Duration of each phase of the cycle.
    event_residuals : tuple of mpf
        The guard re-evaluated at each event state.
    states : tuple of tuple of mpf
        The full state at each event (before its reset); ``states[0]`` feeds the section's
        symmetry test.
    dps : int
    """

    x: tuple
    jacobian: object
    times: tuple
    event_residuals: tuple
    states: tuple
    dps: int

    def to_dict(self) -> dict:
        d = self.dps
        return {"x": [mpmath.nstr(v, d) for v in self.x], "times": [mpmath.nstr(v, d) for v in self.times],
                "event_residuals": [mpmath.nstr(v, 5) for v in self.event_residuals], "dps": d}


def _jac_exprs(exprs, inputs):
    return [sp.diff(e, s) for e in exprs for s in inputs]


@dataclass(frozen=True)
class _Leg:
    n: int
    tape: object
    tape_var: object
    field: object
    grad: object
    guard: object
    reset: object
    reset_jac: object
    direction: int
    t_max: float
    name: str
    #: closed-form phase: the guard composed with the flow and the policy, ``h(t; x0)``, and the
    #: tapes on ``(t, *x0)`` of ``(flow, h)`` and ``(flow, d flow/dt, d flow/dx0, h, dh/dt, dh/dx0)``
    h_expr: object = None
    closed: object = None
    closed_jac: object = None
    state: tuple = ()
    #: closed-form phase: its domain functions composed with the flow, ``d_i(t; x0)``
    domain: tuple = ()


def _policy_expr(model: HybridModel, name: str, policy) -> sp.Expr:
    """The bound expression ``phi(t, x0)`` of a policy for the model's policy variable ``name``.

    A :class:`symfactor.symbolic.policy.Policy` is bound by
    :func:`symfactor.numeric.flight.bound_expression`, the binding step of ``compile_policy``
    (its parameters, then the model's parameter values for those it leaves open, e.g. ``E0``; the
    variables are ``t`` and the start state ``<name>0`` of the guard's phase); a
    ``CompiledPolicy`` brings the expression ``compile_policy`` bound.
    """
    from symfactor.symbolic.policy import Policy

    from .flight import CompiledPolicy, bound_expression

    where = f"policy[{name}]"
    if not isinstance(policy, (CompiledPolicy, Policy)):
        raise InvalidParameter(where, policy, "a symfactor Policy or CompiledPolicy")
    if policy.active_after != "liftoff":
        raise InvalidParameter(where, f"{policy.name} (active after {policy.active_after})",
                               "a policy active from the start of its phase (active_after='liftoff')")
    if isinstance(policy, CompiledPolicy):
        if policy.expr is None:
            raise InvalidParameter(where, policy.name, "a policy given by an expression (the generic engine composes "
                                   "it with the guard); a CallablePolicy has none")
        return policy.expr
    starts = {sp.Symbol(f"{s}0", real=True) for tr in model.cycle if tr.guard.policy == name
              for s in model.phase(tr.phase).state}  # the start state of the guard's phase: variables
    open_ = {s.name: model.values[s.name] for s in policy.parameter_symbols
             if s.name not in policy.params and s.name in model.values and s not in starts}
    return bound_expression(policy.with_params(**open_) if open_ else policy, starts)


def _bind_policies(model: HybridModel, policy) -> tuple:
    """``((name, expr), ...)``: each of the model's policy variables with its bound expression."""
    if policy is None:
        given = {}
    elif isinstance(policy, dict) or hasattr(policy, "keys"):
        given = dict(policy)
    elif len(model.policy) == 1:
        given = {model.policy[0]: policy}
    else:
        raise InvalidParameter("policy", policy, f"a mapping from the policy variables {list(model.policy)} of "
                               f"model {model.name} to policies")
    unknown = sorted(set(given) - set(model.policy))
    if unknown:
        raise InvalidParameter("policy", unknown[0], f"a policy variable of model {model.name}: {list(model.policy)}")
    missing = [p for p in model.policy if p not in given]
    if missing:
        raise InvalidParameter("model", model.name, f"a model with its policy variables {list(model.policy)} bound "
                               f"(policy=...); unbound: {missing}")
    return tuple((p, _policy_expr(model, p, given[p])) for p in model.policy)


def _composed_guard(model: HybridModel, i: int, policies: tuple) -> sp.Expr:
    """``h(t; x0) = g(flow(t, x0), phi(t, x0))`` of leg ``i``, in :data:`FLOW_TIME` and the phase's
    state symbols (standing for the initial state)."""
    tr = model.cycle[i]
    ph = model.phase(tr.phase)
    X = list(ph.state)
    g = model.bind(tr.guard.function)
    if ph.flow is None:
        raise InvalidModel(f"phases.{ph.name}.flow", f"the guard {tr.guard.name!r} uses the policy variable "
                           f"{tr.guard.policy!r}; the generic engine needs the phase's closed-form flow for it")
    h = g.subs(dict(zip(X, [model.bind(e) for e in ph.flow])), simultaneous=True)
    if tr.guard.policy is not None:
        bound = dict(policies)
        if tr.guard.policy not in bound:
            raise InvalidParameter("policy", None, f"a policy for the variable {tr.guard.policy!r} of guard "
                                   f"{tr.guard.name!r} (HybridMap(..., policy=...))")
        expr = bound[tr.guard.policy]
        start = {sp.Symbol(f"{s}0", real=True): s for s in X}
        extra = expr.free_symbols - set(start) - {FLOW_TIME}
        if extra:
            raise InvalidPolicy(f"policy for {tr.guard.policy!r}: unknown variables {sorted(map(str, extra))}; expected "
                                f"t and the start state of phase {ph.name!r}: {sorted(map(str, start))}")
        h = h.subs(tr.guard.policy_symbol, expr.subs(start, simultaneous=True))
    return h


def _compile_leg(model: HybridModel, i: int, policies: tuple = ()) -> _Leg:
    tr = model.cycle[i]
    ph = model.phase(tr.phase)
    X = list(ph.state)
    n = len(X)
    f = [model.bind(e) for e in ph.field]
    g = model.bind(tr.guard.function)
    dom = [model.bind(e) for e in ph.domain]
    key = (model.key, "leg", i)

    def var():
        J = sp.Matrix(f).jacobian(X)
        P = [[sp.Symbol(f"_Phi_{a}_{b}", real=True) for b in range(n)] for a in range(n)]
        rhs = list(f)
        for a in range(n):
            for b in range(n):
                rhs.append(sum((J[a, c] * P[c][b] for c in range(n) if J[a, c] != 0), sp.Integer(0)))
        return compile_tape(rhs, X + [P[a][b] for a in range(n) for b in range(n)], mode="ode", aux=[g, *dom])

    closed = {}
    if ph.flow is not None or tr.guard.policy is not None:
        h = _composed_guard(model, i, policies)
        flow = [model.bind(e) for e in ph.flow]
        T = FLOW_TIME
        ckey = key + ("closed", sp.srepr(h))

        def closed_jac():
            outs = flow + [sp.diff(e, T) for e in flow] + _jac_exprs(flow, X) + [h, sp.diff(h, T)]
            return compile_tape(outs + [sp.diff(h, s) for s in X], [T] + X, mode="map")

        at_flow = dict(zip(X, flow))
        closed = dict(h_expr=h, state=tuple(X), domain=tuple(d.subs(at_flow, simultaneous=True) for d in dom),
                      closed=cached_tape(ckey, lambda: compile_tape(flow + [h], [T] + X, mode="map")),
                      closed_jac=cached_tape(ckey + ("jac",), closed_jac))
    reset = reset_jac = None
    if tr.reset is not None:
        r = [model.bind(e) for e in tr.reset]
        reset = cached_tape(key + ("reset",), lambda: compile_tape(r, X, mode="map"))
        reset_jac = cached_tape(key + ("reset-jac",), lambda: compile_tape(_jac_exprs(r, X), X, mode="map"))
    t_max = float(sp.N(model.bind(sp.sympify(tr.t_max)), 20))
    state_guard = tr.guard.policy is None  # a policy guard is a function of (t, x0), not of the state: no ODE tape
    return _Leg(
        n=n,
        tape=cached_tape(key + ("ode",), lambda: compile_tape(f, X, mode="ode", aux=[g, *dom])) if state_guard else None,
        tape_var=cached_tape(key + ("ode+var",), var) if state_guard else None,
        field=cached_tape(key + ("field",), lambda: compile_tape(f, X, mode="map")),
        grad=cached_tape(key + ("grad",), lambda: compile_tape([sp.diff(g, s) for s in X], X, mode="map"))
        if state_guard else None,
        guard=cached_tape(key + ("guard",), lambda: compile_tape([g], X, mode="map")) if state_guard else None,
        reset=reset, reset_jac=reset_jac, direction=tr.guard.direction, t_max=t_max, name=tr.guard.name, **closed,
    )


def _mat(flat, rows, cols):
    return [[flat[r * cols + c] for c in range(cols)] for r in range(rows)]


def _matmul(A, B):
    return [[gmpy2.fsum(A[i][k] * B[k][j] for k in range(len(B))) for j in range(len(B[0]))] for i in range(len(A))]


class HybridMap:
    """``P`` on a section of a runnable :class:`HybridModel`, at ``dps`` digits.

    Parameters
    ----------
    model : HybridModel
    section : str, optional
        Name of the section (default: the model's first).
    dps : int
    policy : Policy or CompiledPolicy or mapping, optional
        Binds the model's policy variables (required when it has any): one policy for a model with
        one policy variable, else ``{name: policy}``.  The policy is an expression in ``t`` (the
        time since its phase began) and ``<name>0`` for the phase's initial state (see the module
        docstring); it must hold from the phase's start (``active_after="liftoff"``).
    """

    def __init__(self, model: HybridModel, section: str | None = None, dps: int = 30, policy=None):
        if not isinstance(model, HybridModel):
            raise InvalidParameter("model", model, "a HybridModel")
        if not model.policy and policy is not None:
            raise InvalidParameter("policy", policy, f"None: model {model.name} has no policy variables")
        check_dps(dps)
        #: the policies as given (for :meth:`at`) and ``((name, bound expression), ...)``
        self.policy = policy
        self.policies = _bind_policies(model, policy)
        self.model = model
        self.dps = dps
        #: its precisions: the integrator asked for ``dps`` digits, Newton at ``dps + MAP_GUARD_DIGITS``
        self.precision = Precision(dps, map_guard=0)
        self.section = model.section(section)
        sec = self.section
        C = list(sec.coordinates)
        self.n = len(C)
        key = (model.key, "section", sec.name)
        sig = [model.bind(e) for e in sec.sigma]
        last = list(model.final_phase.state)
        pi = [model.bind(e) for e in sec.pi]
        post = [model.bind(e) for e in (sec.post or C)]
        self._sigma = cached_tape(key + ("sigma",), lambda: compile_tape(sig, C, mode="map"))
        self._sigma_jac = cached_tape(key + ("sigma-jac",), lambda: compile_tape(_jac_exprs(sig, C), C, mode="map"))
        self._pi = cached_tape(key + ("pi",), lambda: compile_tape(pi, last, mode="map"))
        self._pi_jac = cached_tape(key + ("pi-jac",), lambda: compile_tape(_jac_exprs(pi, last), last, mode="map"))
        self._post = cached_tape(key + ("post",), lambda: compile_tape(post, C, mode="map"))
        self._post_jac = cached_tape(key + ("post-jac",), lambda: compile_tape(_jac_exprs(post, C), C, mode="map"))
        self._legs = _legs(model, self.policies)
        self.coordinates = sec.coordinate_names

    def at(self, dps: int) -> "HybridMap":
        """The same map at another precision (tapes are shared)."""
        return HybridMap(self.model, self.section.name, dps, policy=self.policy)

    def __call__(self, x0, *, jacobian: bool = False) -> MapEvaluation:
        """Evaluate ``P(x0)`` (and ``DP(x0)``)."""
        try:
            vals = list(x0)
        except TypeError:
            raise InvalidParameter("x0", x0, f"{self.n} numbers {self.coordinates}") from None
        if len(vals) != self.n:
            raise InvalidParameter("x0", x0, f"{self.n} numbers in the order {self.coordinates}")
        dps = self.dps
        # the map's integrator is asked for dps digits (no digit guard: Precision(dps, map_guard=0));
        # it carries INTEGRATOR_GUARD_BITS above them for the rounding over its steps
        with mpfr_context(prec_bits(dps, INTEGRATOR_GUARD_BITS)):
            c = [to_mpfr(v, f"x0[{nm}]") for v, nm in zip(vals, self.coordinates)]
            state = list(self._sigma(c))
            if not all(gmpy2.is_finite(s) for s in state):
                raise InvalidState(f"section lift Sigma({[float(v) for v in c]}) is not real "
                                   f"(coordinates {self.coordinates} outside the section's domain)")
            J = _mat(self._sigma_jac(c), len(state), self.n) if jacobian else None
            times, residuals, states = [], [], []
            for leg in self._legs:
                step = leg_step(leg, state, dps, jacobian)
                times.append(step.t)
                residuals.append(step.residual)
                states.append(tuple(step.x))
                state, J = step.after_reset(leg, J)
            y = list(self._pi(state))
            if jacobian:
                J = _matmul(_mat(self._pi_jac(state), self.n, len(state)), J)
            out = list(self._post(y))
            if jacobian:
                J = _matmul(_mat(self._post_jac(y), self.n, self.n), J)
            if not all(gmpy2.is_finite(v) for v in out):
                raise InvalidState(f"section projection Pi is not finite at {[float(v) for v in state]}")
        with mpmath.mp.workdps(dps):
            tol = mpmath.mpf(10) ** (-(dps - 1))
            res_mp = tuple(to_mpf(r) for r in residuals)
            for r, leg in zip(res_mp, self._legs):
                if abs(r) > tol:
                    raise NoConvergence(f"event verification of {leg.name!r}", mpmath.nstr(r, 5), mpmath.nstr(tol, 5))
            return MapEvaluation(
                x=tuple(to_mpf(v) for v in out),
                jacobian=mpmath.matrix([[to_mpf(v) for v in row] for row in J]) if jacobian else None,
                times=tuple(to_mpf(v) for v in times), event_residuals=res_mp,
                states=tuple(tuple(to_mpf(v) for v in s) for s in states), dps=dps)


def _closed_leg(leg: _Leg, state, dps: int, jacobian: bool):
    """A closed-form phase from ``state``: ``(t, x(t), D, h(t))`` with ``D = d x(t(x0); x0) / d x0``
    (``None`` without ``jacobian``); inside the map's gmpy2 context."""
    n = leg.n
    wd = int(gmpy2.get_context().precision * 0.30103)  # the context's digits: dps + the integrator's guard
    with mpmath.mp.workdps(wd):
        fr = closed_form_to_guard(leg.h_expr, FLOW_TIME, leg.state, [to_mpf(v) for v in state], leg.direction, wd,
                                  t_max=leg.t_max, what=leg.name, domain=leg.domain)
        te = to_mpfr(fr.t)
    args = [te] + list(state)
    if not jacobian:
        out = leg.closed(args)
        return te, list(out[:n]), None, out[n]
    out = leg.closed_jac(args)
    xe, ft, Fx = out[:n], out[n:2 * n], _mat(out[2 * n:2 * n + n * n], n, n)
    k = 2 * n + n * n
    h, ht, hx = out[k], out[k + 1], out[k + 2:k + 2 + n]
    if ht == 0:
        raise InvalidState(f"{leg.name}: tangential event (dh/dt = 0)")
    grad_t = [-v / ht for v in hx]  # implicit-function theorem on h(t, x0) = 0, the policy's x0 included
    D = [[Fx[a][b] + ft[a] * grad_t[b] for b in range(n)] for a in range(n)]
    return te, list(xe), D, h


@dataclass(frozen=True)
class LegStep:
    """One leg of the cycle from a state: the event time ``t``, the event state ``x`` (before the
    reset), the guard re-evaluated there, the state-transition matrix ``Phi`` at the event (an
    integrated leg with ``jacobian``) and the event-corrected derivative ``D`` of the leg's map
    (``Phi + f grad t``, or the closed form's), both ``None`` without ``jacobian``."""

    t: object
    x: list
    residual: object
    Phi: list | None
    D: list | None

    def after_reset(self, leg: "_Leg", J):
        """``(state, J)`` after the leg's reset: the event state mapped, ``J`` chained through ``D``
        and the reset's Jacobian (``J`` stays ``None`` without a Jacobian)."""
        state = self.x
        if J is not None:
            J = _matmul(self.D, J)
        if leg.reset is not None:
            if J is not None:
                J = _matmul(_mat(leg.reset_jac(state), len(leg.reset.outputs), leg.n), J)
            state = list(leg.reset(state))
        return state, J


def leg_step(leg: "_Leg", state, dps: int, jacobian: bool) -> LegStep:
    """Run one leg from ``state`` to its event (closed-form flow or Taylor integration with the
    variational equations), inside the caller's gmpy2 context."""
    if leg.closed is not None:
        te, xe, D, res = _closed_leg(leg, state, dps, jacobian)
        return LegStep(te, xe, res, None, D)
    n = leg.n
    if jacobian:
        start = list(state) + [gmpy2.mpfr(1 if a == b else 0) for a in range(n) for b in range(n)]
        te, st, _ = flow_to_guard(leg.tape_var, n, start, leg.direction, dps, t_max=leg.t_max, what=leg.name)
    else:
        te, st, _ = flow_to_guard(leg.tape, n, list(state), leg.direction, dps, t_max=leg.t_max, what=leg.name)
    xe = list(st[:n])
    (res,) = leg.guard(xe)
    if not jacobian:
        return LegStep(te, xe, res, None, None)
    Phi = _mat(st[n:], n, n)
    f, dg = leg.field(xe), leg.grad(xe)
    den = gmpy2.fsum(a * b for a, b in zip(dg, f))
    if den == 0:
        raise InvalidState(f"{leg.name}: tangential event (grad g . f = 0)")
    gPhi = [gmpy2.fsum(dg[k] * Phi[k][j] for k in range(n)) for j in range(n)]
    D = [[Phi[a][b] - f[a] * gPhi[b] / den for b in range(n)] for a in range(n)]
    return LegStep(te, xe, res, Phi, D)


_LEGS: dict = {}


def _legs(model: HybridModel, policies: tuple = ()):
    key = (model.key, tuple((p, sp.srepr(e)) for p, e in policies))
    hit = _LEGS.get(key)
    if hit is None:
        hit = tuple(_compile_leg(model, i, policies) for i in range(len(model.cycle)))
        if len(_LEGS) > 64:
            _LEGS.clear()
        _LEGS[key] = hit
    return hit
