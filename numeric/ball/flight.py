"""Rigorous flight map F2 in ball arithmetic: touchdown time, first-root certificate, D F2.

The flight flow (17) is closed form; the touchdown is the first root after liftoff (or after
the apex time ``t_A = zd0`` for apex-activated policies) of

.. math:: h_2(t, x_0) = z_0 + \\dot z_0 t - t^2/2 - \\cos\\phi(t, x_0)      \\qquad (19)

with the policy compiled from SymPy into ball code (:func:`~.arith.compile_expr`).  For a
ball ``X0`` of liftoff states:

1. ``h2(t_start, X0) > 0`` is proved (toe above the ground when the search starts).  If instead
   ``h2(0, x0) = 0`` identically (SymPy simplifies it to 0, e.g. (49) with ``k = 1, alpha_A = 0``:
   the toe on the ground at liftoff), the ``t = 0`` root is divided out as in the MPFR path:
   ``h2(t) = t q(t)`` with ``q`` in the hull of ``dh2/dt`` over ``[0, t]``, so a ball
   ``dh2/dt > 0`` on ``[0, d]`` proves ``h2 > 0`` on ``(0, d]``.
2. **Existence and uniqueness of a root.**  Around the MPFR root of the midpoint (a guess only)
   an interval ``T0`` is grown until the interval Newton image
   ``N(T0) = m - h2(m) / h2'(T0)`` lies in ``T0`` (with ``0`` not in ``h2'(T0)``): every
   ``x0`` in ``X0`` then has exactly one root in ``T0``.  Newton is iterated to a tight ``T*``.
3. **It is the first root.**  ``[t_start, inf T0]`` is covered by cells on which ``h2 > 0`` is
   proved by the natural ball enclosure or the mean-value form
   ``h2(mid) + h2'(C) (C - mid)``; undecided cells are bisected.  So ``h2 > 0`` on
   ``[t_start, inf T0)`` and the root in ``T0`` is the first.

The Jacobian follows from the implicit-function theorem (Section 3.1.2),
``D F2 = d_x0 x(t) + x'(t) grad t`` with ``grad t = -d_x0 h2 / d_t h2``, in balls.
"""

from __future__ import annotations

from dataclasses import dataclass

import mpmath
import sympy as sp
from flint import arb

from symfactor.symbolic.errors import InvalidParameter, InvalidPolicy
from symfactor.symbolic.models import SlipModel, t as T_SYM
from symfactor.symbolic.policy import Policy

from .arith import BallError, cache_key, compile_expr, hull, to_ball

__all__ = ["BallFlight", "BallPolicy", "ball_policy", "ball_touchdown"]

MAX_CELLS = 20000


@dataclass(frozen=True)
class BallPolicy:
    """A policy bound to a model, compiled to ball functions of ``(t, *x0)``."""

    h2: object
    dh2_dt: object
    dh2_dx0: tuple
    phi: object
    flow: tuple
    dflow_dx0: tuple
    dflow_dt: tuple
    active_after: str
    n: int
    name: str
    expr: sp.Expr
    zero_at_liftoff: bool = False


_CACHE: dict = {}


def _identically_zero(expr: sp.Expr, syms) -> bool:
    """``expr == 0`` identically: ``False`` at once when it is clearly non-zero at a sample liftoff
    state (evaluated to 30 digits; a non-zero value refutes the identity), otherwise ``simplify``."""
    sample = dict(zip(syms, (sp.Rational(7, 8), sp.Rational(-1, 10), sp.Rational(1, 100), sp.Rational(-1, 50))))
    try:
        v = sp.N(expr.subs(sample), 30)
        if v.is_number and v.is_finite and abs(complex(v)) > 1e-15:
            return False
    except (TypeError, ValueError, ArithmeticError):
        pass
    return bool(sp.simplify(expr) == 0)


def ball_policy(model: SlipModel, policy) -> BallPolicy:
    """Compile ``policy`` (a SymPy :class:`Policy`) for ``model`` into ball functions (cached).

    Raises
    ------
    InvalidPolicy
        A callable policy (no expression to enclose) or an expression without a ball extension.
    """
    if not isinstance(policy, Policy):
        raise InvalidPolicy(f"policy {getattr(policy, 'name', policy)}: ball arithmetic needs a SymPy Policy "
                            "(a callable policy has no expression to enclose)")
    key = (cache_key(model), cache_key(policy))
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    from symfactor.numeric.flight import flight_flow  # noqa: PLC0415 - one closed form (17) for every arithmetic

    phi = policy.bound(model)
    X0 = tuple(model.liftoff)
    args = (T_SYM, *X0)
    flow = [sp.sympify(v) for v in flight_flow(X0, T_SYM)]
    h2 = flow[0] - sp.cos(phi)
    try:
        bp = BallPolicy(
            h2=compile_expr(h2, args),
            dh2_dt=compile_expr(sp.diff(h2, T_SYM), args),
            dh2_dx0=tuple(compile_expr(sp.diff(h2, s), args) for s in X0),
            phi=compile_expr(phi, args),
            flow=tuple(compile_expr(v, args) for v in flow),
            dflow_dx0=tuple(tuple(compile_expr(sp.diff(v, s), args) for s in X0) for v in flow),
            dflow_dt=tuple(compile_expr(sp.diff(v, T_SYM), args) for v in flow),
            active_after=policy.active_after, n=len(X0), name=policy.name or str(policy.expr), expr=phi,
            zero_at_liftoff=_identically_zero(h2.subs(T_SYM, 0), X0),
        )
    except InvalidParameter as exc:
        raise InvalidPolicy(f"policy {policy.name or policy.expr}: {exc}") from None
    if len(_CACHE) > 128:
        _CACHE.clear()
    _CACHE[key] = bp
    return bp


@dataclass(frozen=True)
class BallFlight:
    """Enclosure of one flight phase over a ball of liftoff states.

    Attributes
    ----------
    t : arb
        Touchdown time (the first root of h2 for every ``x0`` in the ball).
    x : tuple of arb
        Reduced touchdown state.
    jacobian : list of lists of arb or None
    phi : arb
        Leg angle at touchdown (``sin(phi) < 0`` is proved: COM behind the new toe).
    cells : int
        Cells of the first-root certificate.
    newton_contracted : bool
    """

    t: arb
    x: tuple
    jacobian: list | None
    phi: arb
    cells: int
    newton_contracted: bool


_GUESSES: dict = {}


def _mpf_guess(model, policy, X0):
    """The MPFR first touchdown root of the midpoint state: a starting guess for the interval Newton
    only (existence, uniqueness and first-root are certified in balls).  Boxes whose midpoints agree
    to 14 digits (the centre and the box of one proof, at two precisions) share one search."""
    from symfactor.numeric.flight import touchdown  # noqa: PLC0415 - the MPFR root is only a starting guess

    key = (cache_key(model), cache_key(policy), tuple(v.mid().str(14, radius=False) for v in X0))
    hit = _GUESSES.get(key)
    if hit is not None:
        return hit
    with mpmath.mp.workdps(30):
        mids = [mpmath.mpf(v.mid().str(40, radius=False)) for v in X0]
    tg = touchdown(model, policy, mids, dps=25).t
    if len(_GUESSES) > 256:
        _GUESSES.clear()
    _GUESSES[key] = tg
    return tg


def _newton_interval(bp, X0, tg: arb):
    """Grow ``T0`` around ``tg`` until ``N(T0)`` is inside ``T0``; then iterate Newton on it."""
    w = arb(2) ** -30
    for _ in range(25):
        T0 = arb(tg, w)
        d = bp.dh2_dt(T0, *X0)
        if d > 0 or d < 0:
            m = arb(T0.mid())
            N = m - bp.h2(m, *X0) / d
            if T0.contains_interior(N):
                T = T0.intersection(N)
                for _ in range(80):
                    m = arb(T.mid())
                    Nn = m - bp.h2(m, *X0) / bp.dh2_dt(T, *X0)
                    Tn = T.intersection(Nn)
                    if Tn.rad() > T.rad() / 2:
                        return T0, Tn
                    T = Tn
                return T0, T
        w = w * 4 if (d > 0 or d < 0) else w / 4
    raise BallError("touchdown Newton", f"no interval around t = {tg.mid()} with N(T) inside T")


def _positive_on(bp, X0, lo: arb, hi: arb):
    """Prove ``h2 > 0`` on ``[lo, hi]``; returns the number of cells."""
    stack = [(lo, hi)]
    cells = 0
    while stack:
        a, b = stack.pop()
        cells += 1
        if cells > MAX_CELLS:
            raise BallError("first touchdown root", f"h2 > 0 not proved on [{a.mid()}, {b.mid()}] within {MAX_CELLS} cells")
        C = hull(a, b)
        if bp.h2(C, *X0) > 0:
            continue
        m = arb(C.mid())
        if bp.h2(m, *X0) + bp.dh2_dt(C, *X0) * (C - m) > 0:
            continue
        if (b - a) < arb(2) ** -90:
            raise BallError("first touchdown root", f"h2 not proved positive near t = {a.mid()} (an earlier root?)")
        stack.append((m, b))
        stack.append((a, m))
    return cells


def ball_touchdown(model: SlipModel, policy, x0, *, jacobian: bool = False) -> BallFlight:
    """Enclose the flight map ``F2`` over a ball of reduced liftoff states ``x0``.

    Raises
    ------
    BallError
        A certificate failed (toe not above ground at the start, no Newton interval, h2 > 0 not
        proved before the root, COM not behind the new toe, grazing touchdown).
    """
    bp = ball_policy(model, policy)
    X0 = [to_ball(v, "x0") for v in x0]
    if len(X0) != bp.n:
        raise InvalidParameter("x0", x0, f"{bp.n} balls (reduced liftoff state)")
    zd0 = X0[model.reduced_pairs[0][1]]
    start = arb(0)
    if bp.active_after == "apex":
        if zd0 > 0:
            start = zd0
        elif not zd0 < 0:
            raise BallError("apex time", "sign of zd0 undecided (apex at liftoff)")
    at_zero = False
    if not bp.h2(start, *X0) > 0:
        if not (bp.zero_at_liftoff and start == 0):
            raise BallError("toe above ground", f"h2(t_start) = {bp.h2(start, *X0)} not proved > 0")
        at_zero = True  # h2(0, x0) = 0 identically (SymPy): the t = 0 root is divided out below
    tg = to_ball(_mpf_guess(model, policy, X0))
    T0, T = _newton_interval(bp, X0, tg)
    lo0 = arb(T0.lower())
    s_lo = arb(start.lower()) if start.rad() > 0 else start
    if not lo0 > s_lo:
        raise BallError("first touchdown root", "the Newton interval reaches back to the start instant")
    if at_zero:
        # h2(t) = t q(t), q(t) in the hull of dh2/dt over [0, t]: dh2/dt > 0 on [0, d] proves h2 > 0 on (0, d]
        d = lo0
        for _ in range(200):
            if bp.dh2_dt(arb(0).union(d), *X0) > 0:
                break
            d = d / 2
        else:
            raise BallError("touchdown at liftoff", "h2(0) = 0 and dh2/dt > 0 near t = 0 not proved (toe moving down?)")
        s_lo = d
    cells = _positive_on(bp, X0, s_lo, lo0) if lo0 > s_lo else 0
    ph = bp.phi(T, *X0)
    if not ph.sin() < 0:
        raise BallError("touchdown on the section", f"sin(phi_TD) = {ph.sin()} not proved < 0 (COM behind the toe)")
    xt = tuple(f(T, *X0) for f in bp.flow)
    if not xt[0] > 0:
        raise BallError("touchdown height", f"z_TD = {xt[0]} not proved > 0")
    jac = None
    if jacobian:
        dh = bp.dh2_dt(T, *X0)
        if not (dh > 0 or dh < 0):
            raise BallError("grazing touchdown", "dh2/dt at touchdown contains 0")
        grad = [-g(T, *X0) / dh for g in bp.dh2_dx0]
        jac = [[bp.dflow_dx0[i][j](T, *X0) + bp.dflow_dt[i](T, *X0) * grad[j] for j in range(bp.n)]
               for i in range(bp.n)]
    return BallFlight(t=T, x=xt, jacobian=jac, phi=ph, cells=cells, newton_contracted=True)
