"""Validated flow of one phase to its guard in ball arithmetic (any phase field, any guard).

A phase ``x' = f(x)`` (its Taylor tape run on balls, :class:`~.taylor.BallTape`) is integrated
by validated Taylor steps (:func:`~.taylor.validated_step`: a priori Picard box, Lagrange
remainder) until the guard ``g(x) = 0`` is crossed in its direction ``s`` (+1 from below, -1
from above).  With ``sg = s g`` every event is an upward zero of ``sg``; ``sg'`` is the Lie
derivative ``s grad g . f`` compiled from SymPy (:func:`compile_event`).  Each step's enclosure
``x(tau)`` (polynomial plus remainder) is searched for the event by :func:`scan_step`:

* **Start on the guard: the root at t = 0 is excluded.**  When ``g(x0) = 0`` holds exactly for
  every start the caller means (proved by the caller, e.g. symbolically for a lift Sigma onto the
  guard surface), ``sg(tau) = tau q(tau)`` with ``q`` in the hull of ``sg'`` over ``[0, tau]``
  (mean value theorem).  A ball enclosure ``sg' < 0`` on the first piece ``[0, b]`` proves
  ``sg < 0`` on ``(0, b]``: the ``t = 0`` root is removed, no root in ``(0, b]``.
* **Start before the guard.**  Otherwise ``sg(x0) < 0`` must be proved by the start balls.
* **No earlier root.**  Every piece ``[a, b]`` before the event is certified root-free by
  ``sg(x([a, b])) < 0``, or by ``sg' < 0`` on it with ``sg(a) < 0``, or by ``sg' > 0`` on it with
  ``sg(b) < 0``; undecided pieces are bisected (and the step shortened when that fails).
* **The event.**  On the first piece with ``sg' > 0``, ``sg(a) < 0 < sg(b)`` there is exactly one
  root (strict monotonicity); interval Newton ``N(T) = m - sg(m) / sg'(T)``, intersected with
  ``T``, shrinks it to ``T*`` (every root in ``T`` lies in ``N(T)``).

With the variational equations ``Phi' = Df Phi`` in the same tape the event-corrected derivative
of the phase map is, in balls (``s grad g . f > 0`` proved: a transversal event),

.. math:: DF = \\Phi + f(x_e)\\,\\nabla t, \\qquad \\nabla t = -\\nabla g\\,\\Phi / (\\nabla g \\cdot f).

The SLIP stance (:mod:`.stance`, liftoff ``g = y^2 + z^2 - 1``) is the case ``s = +1`` with the
start on the guard; it runs through :func:`validated_flow` too.

**Step sizes** only decide the cost, never the rigour (every step is validated).  The remainder
over the wide a priori box is dominated by wrapping, so the coefficient-decay rule alone
overshoots (half of its steps used to be rejected and redone); :func:`validated_flow` corrects
the rule by the factor the previous step's remainder asked for, aiming at ``2^-10`` of the
tolerance ``2^-(prec-12)``.  With ``remainder_factor`` (honesty tests) the remainder is not
controlled and steps shrink by the fixed factor 0.6 on a failed certificate only.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from flint import arb

from .arith import BallError, compile_expr, hull

__all__ = ["BallEvent", "BallPhaseFlow", "compile_event", "scan_step", "event_newton", "validated_flow",
           "flow_to_guard", "MAX_STEPS"]

MAX_STEPS = 4000


@dataclass(frozen=True)
class BallEvent:
    """A guard compiled to ball functions of the phase state.

    Attributes
    ----------
    sg, sgd : callable
        ``s g(x)`` and its Lie derivative ``s grad g . f(x)`` (lists of balls -> ball).
    grad : callable
        ``grad g(x)`` (list of balls -> list of balls; unsigned).
    direction : int
    name : str
    """

    sg: object
    sgd: object
    grad: object
    direction: int
    name: str


def compile_event(g: sp.Expr, field, state, direction: int, name: str = "guard") -> BallEvent:
    """Compile the guard ``g`` of the phase ``x' = field(x)`` (bound SymPy expressions in ``state``)."""
    X = list(state)
    s = int(direction)
    grad = [sp.diff(g, v) for v in X]
    lie = sum((gi * fi for gi, fi in zip(grad, field)), sp.Integer(0))
    sg = compile_expr(s * g, X)
    sgd = compile_expr(s * lie, X)
    gr = [compile_expr(e, X) for e in grad]
    return BallEvent(sg=lambda xs: sg(*xs), sgd=lambda xs: sgd(*xs), grad=lambda xs: [f(*xs) for f in gr],
                     direction=s, name=name)


def event_newton(enc, a, b, sg, sgd, comps):
    """Interval Newton on ``sg`` over ``[a, b]`` (``sg' > 0`` there, ``sg(a) < 0 < sg(b)``).

    Returns ``(T*, contracted)``: every root of ``sg`` in ``[a, b]`` lies in ``T*``; ``contracted``
    when a Newton image fell inside the interior of its interval (a unique root).
    """
    T = hull(a, b)
    contracted = False
    for _ in range(80):
        m = arb(T.mid())
        gm = sg(enc.at(m, comps))
        gdT = sgd(enc.at(T, comps))
        if not gdT > 0:
            raise BallError("event Newton", "the guard's derivative not proved positive on the root interval")
        N = m - gm / gdT
        if T.contains_interior(N):
            contracted = True
        if not T.overlaps(N):
            raise BallError("event Newton", "Newton image misses the interval (no root: contradicts the sign change)")
        Tn = T.intersection(N)
        if contracted and Tn.rad() > T.rad() / 2:
            return Tn, contracted
        T = Tn
    return T, contracted


def scan_step(enc, sg, sgd, comps, start_on_guard: bool, depth_max: int = 40):
    """``None`` if ``sg < 0`` is proved on ``(0, h]`` of the step, else ``(T*, contracted)`` of its first root.

    ``start_on_guard``: this step starts the phase and ``sg(x0) = 0`` exactly (see the module
    docstring); otherwise ``sg(x(0)) < 0`` must be provable from the enclosure.

    Raises
    ------
    BallError
        ``what == "ambiguous"``: a piece could not be decided (the caller shortens the step).
    """
    zero = arb(0)
    stack = [(zero, enc.h, 0)]
    while stack:
        a, b, d = stack.pop()
        xs = enc.at(hull(a, b), comps)
        if sg(xs) < 0:
            continue
        gdT = sgd(xs)
        if start_on_guard and a == 0:
            # sg(0) = 0 exactly: sg(tau) = tau q(tau), q in the hull of sg' over [0, tau]
            if gdT < 0:
                continue
        else:
            ga = sg(enc.at(a, comps))
            if gdT < 0 and ga < 0:
                continue
            if gdT > 0 and ga < 0:
                gb = sg(enc.at(b, comps))
                if gb < 0:
                    continue
                if gb > 0:
                    return event_newton(enc, a, b, sg, sgd, comps)
        if d >= depth_max:
            raise BallError("ambiguous", f"guard sign undecided on a piece of width {float((b - a).mid()):.3g}")
        m = (a + b) / 2
        stack.append((m, b, d + 1))
        stack.append((a, m, d + 1))
    return None


def validated_flow(bt, n: int, X, prec: int, order: int, *, event=None, start_on_guard: bool = False,
                   t_end=None, t_max=None, remainder_factor=None, what: str = "phase"):
    """Validated Taylor integration to an event (``event=(sg, sgd)``) or to the exact time ``t_end``.

    Parameters
    ----------
    bt : BallTape
        Tape of the field (the first ``n`` inputs are the state; variational entries may follow).
    X : list of arb
        All tape inputs at ``t = 0``.
    event : (callable, callable), optional
        ``sg`` and ``sgd`` of the guard (see :func:`scan_step`); ``None`` with ``t_end``.
    t_end : arb, optional
        Exact (radius 0, dyadic) end time of a flow without event.
    start_on_guard : bool
        ``sg(x0) = 0`` exactly for the starts meant (the ``t = 0`` root is then divided out).

    Returns
    -------
    (t, state, steps, contracted)
        Event (or end) time ball, all tape inputs there, step count, Newton uniqueness flag.

    Raises
    ------
    BallError
        A step, a sign or the event isolation could not be certified, or ``t_max`` was passed.
    """
    from .stance import _choose_h, _dyadic_step  # noqa: PLC0415 - the SLIP stance's step rule (no cycle at import)
    from .taylor import validated_step  # noqa: PLC0415

    if (event is None) == (t_end is None):
        raise ValueError("validated_flow: give an event or t_end")
    if t_end is not None and not (t_end.is_exact() and t_end > 0):
        raise BallError("flow time", f"t_end = {t_end} must be an exact positive (dyadic) ball")
    comps = list(range(n))
    X = list(X)
    t = arb(0)
    steps = 0
    first = True
    tol = arb(2) ** (-(prec - 12))
    rest = None
    # Step control (speed only: every step is validated whatever its size).  ``fac`` corrects the
    # coefficient-decay rule _choose_h by what the previous step's remainder showed, aiming at
    # ``target``; a rejected remainder shrinks the step by the same power law.  The remainder
    # ``x_p(B) h^p`` over the wide a priori box grows about like ``h^(p+1)`` (B widens with h).
    fac = 1.0
    learn = remainder_factor is None  # honesty tests (an inflated remainder) keep the fixed 0.6 rule
    target = float(tol) * 2.0 ** -10

    def power_step(big) -> float:
        b = float(big)
        return 2.0 if b <= 0 else (target / b) ** (1.0 / (order + 1))

    while True:
        if steps >= MAX_STEPS:
            raise BallError(f"{what} integration", f"{steps} steps without the event")
        c = bt.series(X, order)
        h_rule = _choose_h(c, n, order)
        hf = h_rule * fac
        truncated = False
        if t_end is not None:
            rest = float((t_end - t).mid())
            truncated = hf >= rest
            hf = min(hf, rest)
        h = _dyadic_step(hf)
        if t_end is not None and (t + h > t_end or hf == rest):
            h = t_end - t
        hit = None
        for _attempt in range(30):
            try:
                enc = validated_step(bt, X, h, order, coeffs=c, remainder_factor=remainder_factor)
                big = max((r * h ** order).abs_upper() for r in enc.remainder[:n])
                if big > tol and _attempt < 20 and learn:
                    truncated = False
                    h = _dyadic_step(float(h.mid()) * min(0.9, max(0.25, power_step(big))))
                    if t_end is not None and t + h > t_end:
                        h = t_end - t
                    continue
                if event is not None:
                    hit = scan_step(enc, event[0], event[1], comps, start_on_guard and first)
                break
            except BallError:
                truncated = False
                h = _dyadic_step(float(h.mid()) * 0.6)
                if t_end is not None and t + h > t_end:
                    h = t_end - t
        else:
            raise BallError(f"{what} step", f"no validated step at t = {float(t.mid()):.6g}")
        if learn and not truncated:
            fac = min(4.0, max(1e-3, float(h.mid()) / h_rule * min(1.5, power_step(big))))
        steps += 1
        first = False
        if hit is not None:
            T, contracted = hit
            return t + T, enc.at(T), steps, contracted
        X = enc.end()
        t = t + h
        if t_end is not None and (t_end - t) == 0:
            return t, X, steps, False
        if t_max is not None and t > t_max:
            raise BallError(f"no {what} event", f"the guard was not crossed before t = {t_max}")


@dataclass(frozen=True)
class BallPhaseFlow:
    """Enclosure of one phase map (flow to the guard) over a ball of starts.

    Attributes
    ----------
    t : arb
        Event time (contains it for every start meant).
    x : tuple of arb
        State at the event.
    stm, jacobian, grad_t : list or None
        ``Phi(t_e)``, ``DF = Phi + f grad t`` and ``grad t`` (with ``jacobian=True``).
    steps : int
    newton_contracted : bool
    start_on_guard : bool
        The ``t = 0`` root was divided out (the start lies on the guard surface).
    growth : float
        Largest event-state radius over the largest start radius (``nan`` for a point start).
    """

    t: arb
    x: tuple
    stm: list | None
    jacobian: list | None
    grad_t: list | None
    steps: int
    newton_contracted: bool
    start_on_guard: bool
    growth: float


def flow_to_guard(bt_state, bt_var, event: BallEvent, field, x0, *, prec: int, order: int, jacobian: bool = False,
                  start_on_guard: bool = False, t_max=None, remainder_factor=None, phi0=None) -> BallPhaseFlow:
    """Enclose the flow of one phase from the start balls ``x0`` to its guard.

    Parameters
    ----------
    bt_state, bt_var : BallTape
        Field tape and field+variational tape (``n + n m`` inputs, ``Phi`` row-major, ``n x m``).
    event : BallEvent
    field : callable
        ``f(x)`` on balls (list -> list), for the event-time correction.
    x0 : list of arb
    start_on_guard : bool
        The caller has proved ``g(x0) = 0`` exactly for the starts meant; otherwise ``s g(x0) < 0``
        is required of the balls here.
    phi0 : list of lists of arb, optional
        ``n x m`` initial value ``V`` of the variational equations (default the identity, ``m = n``):
        ``stm``, ``jacobian`` and ``grad_t`` are then ``Phi V``, ``DF V`` and ``grad t V`` (all
        linear in ``Phi``), with ``bt_var`` the tape of ``x' = f``, ``Y' = Df Y`` for ``n x m`` ``Y``.
        A chain rule ``DF(x0(u)) D x0(u)`` needs only the ``m`` columns of ``D x0``.

    Raises
    ------
    BallError
    """
    n = len(x0)
    X = list(x0)
    if not start_on_guard:
        g0 = event.sg(X)
        if not g0 < 0:
            raise BallError(f"{event.name}: start before the guard",
                            f"direction * g(x0) = {g0.str(5)} not proved < 0 (and the start is not proved on the guard)")
    if phi0 is None:
        phi0 = [[arb(1 if i == j else 0) for j in range(n)] for i in range(n)]
    m = len(phi0[0])
    if jacobian:
        X += [phi0[i][j] for i in range(n) for j in range(m)]
    bt = bt_var if jacobian else bt_state
    te, st, steps, contracted = validated_flow(bt, n, X, prec, order, event=(event.sg, event.sgd),
                                               start_on_guard=start_on_guard, t_max=t_max,
                                               remainder_factor=remainder_factor, what=event.name)
    xe = list(st[:n])
    r0 = max(float(v.rad()) for v in x0)
    growth = max(float(v.rad()) for v in xe) / r0 if r0 > 0 else float("nan")
    stm = jac = gt = None
    if jacobian:
        f = field(xe)
        dg = event.grad(xe)
        Phi = [[st[n + i * m + j] for j in range(m)] for i in range(n)]
        den = sum((dg[k] * f[k] for k in range(n)), arb(0))
        if not event.direction * den > 0:
            raise BallError(f"{event.name}: transversality", f"direction * grad g . f = {den.str(5)} not proved > 0")
        gt = [-sum((dg[k] * Phi[k][j] for k in range(n)), arb(0)) / den for j in range(m)]
        jac = [[Phi[i][j] + f[i] * gt[j] for j in range(m)] for i in range(n)]
        stm = Phi
    return BallPhaseFlow(t=te, x=tuple(xe), stm=stm, jacobian=jac, grad_t=gt, steps=steps,
                         newton_contracted=contracted, start_on_guard=start_on_guard, growth=growth)
