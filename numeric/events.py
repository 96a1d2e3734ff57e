"""Guard events of any phase: Taylor integration to the first crossing, with the root at t = 0 skipped.

Two entry points: :func:`flow_to_guard` for an integrated phase and :func:`closed_form_to_guard`
for a phase with a declared closed-form flow (the guard composed with the flow and the policy is
a scalar function of the elapsed time; its first root is the certified one of
:func:`symfactor.numeric.first_root.first_root`).

:func:`flow_to_guard` integrates an ODE tape (compiled by
:func:`symfactor.numeric.taylor.compile_tape` with the guard as auxiliary output) from ``x0``
until the guard ``g`` crosses zero in ``direction`` (+1: from below; -1: from above).  It uses
the machinery of :mod:`symfactor.numeric.stance` (Jorba-Zou order and step, Descartes bound on
the roots of the step polynomial, bisection isolation and safeguarded Newton polish), applied to
``direction * g`` so that every event becomes an upward crossing.

Sign rule and the root at ``t = 0``: ``direction * g(x0)`` must be negative, or zero to working
precision (``|g(x0)| <= 10^-(dps-3)``: the start lies on the guard surface, e.g. a touchdown state
on the liftoff surface); then the first step uses ``P(tau)/tau`` (the factor ``tau`` divided out
exactly; once more for a grazing start) whose value at 0 must be negative.

Domain: a phase may declare expressions that stay positive along it (:attr:`Phase.domain`, e.g. the
SLIP's COM height ``z``); they are the tape's further auxiliary outputs (``aux[1:]``), and a phase
that reaches ``domain_i = 0`` before its event is refused with :class:`InvalidState` -- the same
positivity test of each step's Taylor polynomial as the SLIP stance's ``z > 0``
(:func:`symfactor.numeric.stance._positive_on`).
"""

from __future__ import annotations

import math

import gmpy2

from symfactor.symbolic.errors import InvalidState, NoLiftoff

from .stance import (_PROBE_ORDER, MAX_STEPS, _advance, _finite, _positive_on, _step_size, event_in_step, event_polynomial,
                     taylor_order)

__all__ = ["flow_to_guard", "closed_form_to_guard"]


def flow_to_guard(tape, n: int, x0, direction: int, dps: int, *, t_max: float, what: str = "guard"):
    """Integrate to the first ``direction``-crossing of the tape's auxiliary guard.

    Parameters
    ----------
    tape : Tape
        ``"ode"`` tape; inputs are the state (first ``n``) and possibly variational entries;
        ``aux[0]`` is the guard, ``aux[1:]`` the phase's domain functions (kept positive).
    n : int
        Size of the state whose series control the step (variational entries follow it).
    x0 : list of mpfr
        Initial values of all tape inputs (inside an :func:`~symfactor.numeric.taylor.mpfr_context`).
    direction : {+1, -1}
    dps : int
    t_max : float
        Largest time; :class:`NoLiftoff` beyond it.

    Returns
    -------
    (t, state, steps)
        Event time, all tape inputs at the event, number of Taylor steps.

    Raises
    ------
    InvalidState
        ``direction * g(x0) > 0`` (already past the guard), a non-finite field, a start on the
        surface moving the wrong way, or a domain function not positive before the event.
    NoLiftoff
        No crossing before ``t_max`` (or the step size collapsed).
    """
    order = taylor_order(dps)
    state = list(x0)
    t = gmpy2.mpfr(0)
    tol_surface = gmpy2.mpfr(10) ** (-(dps - 3))
    g0 = direction * tape.series_aux(state, 1)[1][0][0]
    if g0 > tol_surface:
        raise InvalidState(f"{what}: the start {[float(v) for v in x0[:n]]} is already past the guard "
                           f"(direction*g = {float(g0):.3e} > 0); expected a state before the event surface")
    on_surface = abs(g0) <= tol_surface
    bound = _first_step_bound(tape, state, n, t_max, order)
    first = True
    steps = 0
    while True:
        if steps >= MAX_STEPS:
            raise NoLiftoff(t_max, [float(v) for v in state[:n]], f"{what}: step size collapsed after {steps} steps")
        # scaled fixed-point coefficients for steps up to 2^bound (Tape.series_aux), redone in
        # mpfr when the step control asks for a longer step -- the rule of stance._run
        series, (gser, *domain) = tape.series_aux(state, order, step_bound_log2=bound)
        if not _finite(series):
            raise InvalidState(f"{what}: the field is not finite at state {[float(v) for v in state[:n]]}")
        hmax = max(t_max - float(t), 1e-300)
        hf = _step_size(series[:n], order, hmax)
        if bound is not None and hf > math.ldexp(1.0, bound):
            series, (gser, *domain) = tape.series_aux(state, order)
            hf = _step_size(series[:n], order, hmax)
        if bound is not None:
            bound = math.frexp(hf)[1] + 1
        h = gmpy2.mpfr(hf)
        steps += 1
        poly = event_polynomial(
            [direction * c for c in gser], first and on_surface, tol_surface,
            wrong_way=lambda divided, d: (f"{what}: the start is on the guard surface but moves away from it the wrong "
                                          f"way (first non-vanishing derivative of direction*g, order {divided}: "
                                          f"{d:.3e} >= 0)"),
            crossed=lambda: f"{what}: guard crossed without detection at t = {float(t)}")
        first = False
        h, tau = event_in_step(poly, h, t)
        for k, c in enumerate(domain):
            if not _positive_on(c, h if tau is None else tau):
                raise InvalidState(f"{what}: the phase leaves its domain (domain function {k} reaches 0) near "
                                   f"t = {float(t)} from state {[float(v) for v in state[:n]]}")
        if tau is not None:
            return t + tau, _advance(series, tau), steps
        state = _advance(series, h)
        t = t + h
        if t >= t_max:
            raise NoLiftoff(t_max, [float(v) for v in state[:n]], f"{what}: no crossing")


def _first_step_bound(tape, state, n, t_max, order):
    """``b`` with ``2^b`` twice the step an order-``_PROBE_ORDER`` probe series suggests (the first
    step's fixed-point bound, as in :func:`symfactor.numeric.stance._run`), or None when the tape
    has no fixed-point code at ``order``."""
    if not tape.uses_fixed_point(order):
        return None
    probe = tape.series_aux(state, _PROBE_ORDER)
    h_probe = _step_size(probe[0][:n], _PROBE_ORDER, float(t_max))
    return math.frexp(h_probe)[1] + 1 if math.isfinite(h_probe) else None


def closed_form_to_guard(h_expr, time, state, x0, direction: int, dps: int, *, t_max: float, what: str = "guard",
                         domain=()):
    """First ``direction``-crossing of ``h(t; x0)`` for a phase with a closed-form flow.

    ``h_expr`` is the guard composed with the flow and the bound policy,
    ``g(flow(t, x0), phi(t, x0))``, a SymPy expression in ``time`` and the ``state`` symbols
    (standing for the phase's initial state ``x0``).  Its first root on ``(0, t_max]`` is found by
    :func:`symfactor.numeric.first_root.first_root_of_expression` (interval-certified where the
    expression has an interval extension; the root at ``t = 0`` of a start on the surface divided
    out), with the sign rule of :func:`flow_to_guard`: ``direction * h(0)`` must be negative, or
    zero to working precision with ``h`` moving towards the event.  Since ``h`` keeps the sign
    ``-direction`` up to its first root, that root is a crossing in ``direction``.

    Parameters
    ----------
    h_expr : sympy.Expr
    time : sympy.Symbol
    state : sequence of sympy.Symbol
    x0 : sequence of mpf
        The initial state (at least ``dps`` digits).
    direction : {+1, -1}
    dps : int
        Working digits of the root.
    t_max : float
        End of the search window; :class:`NoLiftoff` without a crossing before it.
    domain : sequence of sympy.Expr
        The phase's domain functions composed with the flow, ``d_i(t; x0)``: positive at the start
        and without a root before the event (each checked by the same first-root search).

    Returns
    -------
    FirstRoot
        ``t`` the event time, ``residual`` and ``slope`` (``h`` and ``dh/dt`` there).

    Raises
    ------
    InvalidState
        ``direction * h(0) > 0`` (already past the guard), a start on the surface moving the wrong
        way, a tangential event (``dh/dt = 0``) or a domain function that is not positive up to the
        event.
    NoLiftoff
        No crossing in ``(0, t_max]``.
    """
    import mpmath

    from .first_root import first_root_of_expression

    with mpmath.mp.workdps(dps):
        fr = first_root_of_expression(h_expr, time, 0, t_max, dps=dps, params=dict(zip(state, x0)))
        surface = mpmath.mpf(10) ** (-(dps - 4))  # first_root's rule for a root at the start
        g0 = direction * fr.start_value
        if g0 > surface:
            raise InvalidState(f"{what}: the start {[float(v) for v in x0]} is already past the guard "
                               f"(direction*g = {float(g0):.3e} > 0); expected a state before the event surface")
        if abs(g0) <= surface and fr.start_sign != -direction:
            raise InvalidState(f"{what}: the start is on the guard surface but does not move towards the event "
                               f"(sign of d/dt direction*g just after it: {direction * fr.start_sign})")
        if not fr.found:
            raise NoLiftoff(t_max, [float(v) for v in x0], f"{what}: no crossing")
        if fr.slope == 0:
            raise InvalidState(f"{what}: tangential event (dh/dt = 0) at t = {float(fr.t)}")
        for k, d in enumerate(domain):
            dr = first_root_of_expression(d, time, 0, fr.t, dps=dps, params=dict(zip(state, x0)))
            if not dr.start_value > surface or (dr.found and dr.t < fr.t):
                where = "at the start" if not dr.start_value > surface else f"at t = {float(dr.t)}"
                raise InvalidState(f"{what}: the phase leaves its domain (domain function {k}, {d}, reaches 0 {where}, "
                                   f"before the event at t = {float(fr.t)}) from state {[float(v) for v in x0]}")
        return fr
