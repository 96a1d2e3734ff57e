"""Rigorous stance map in ball arithmetic: validated flow, liftoff time, variational matrix.

From a ball ``X0`` of touchdown states (on the section ``zeta = 1``, lifted by Sigma) the stance
field (13) is integrated by validated Taylor steps (:mod:`.taylor`).  Each step's enclosure
``x(tau)`` (polynomial plus Lagrange remainder) is searched for the liftoff event
``g = y^2 + z^2 - 1 = 0`` crossed upwards:

* **The root at t = 0 is excluded by the same division by tau as the MPFR path.**  On the
  section ``g(0) = 0`` exactly (Sigma lifts onto ``zeta = 1``), so
  ``g(tau) = tau * q(tau)`` with ``q(tau) = int_0^1 g'(s tau) ds`` contained in the hull of
  ``g' = 2 (y yd + z zd)`` over ``[0, tau]``.  A ball enclosure ``g' < 0`` over the first piece
  (compression) proves ``g < 0`` on ``(0, b]``: no root there, the ``t = 0`` root removed.
* **No root before liftoff.**  Every later piece of every step is certified root-free either by
  ``g(x([a, b])) < 0`` or by ``g' < 0`` on the piece with ``g(a) < 0``; undecided pieces are
  bisected.
* **Liftoff.**  On the first piece with ``g' > 0``, ``g(a) < 0 < g(b)`` there is exactly one
  root (monotone); interval Newton ``N(T) = m - g(m) / g'(T)``, intersected with ``T``, shrinks
  it to a tight ball ``T*`` (every root in ``T`` lies in ``N(T)``).

The liftoff state is the step enclosure at ``T*``; with ``jacobian=True`` the variational
equations ``Phi' = D f Phi`` are integrated in the same tape and

.. math:: D\\hat F_1 = \\Phi + f(x_e)\\,\\nabla t, \\qquad
          \\nabla t = -\\nabla g\\,\\Phi / (\\nabla g \\cdot f),

all in balls: for every ``x0`` in ``X0`` the true value lies in the returned ball.

The flow to the guard (scan, Newton isolation, ``D\\hat F_1``) is the generic one of
:func:`.hybrid_flow.flow_to_guard` (any guard of any phase; here ``g = y^2 + z^2 - 1``,
``g' = 2 (y yd + z zd)``, direction ``+1``, start on the guard).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import flint
import sympy as sp
from flint import arb

from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models import SlipModel, y, yd, z, zd

from .arith import cache_key, to_ball, workprec
from .hybrid_flow import BallEvent, BallPhaseFlow, flow_to_guard, validated_flow
from .taylor import BallTape

__all__ = ["BallStance", "ball_stance", "ball_flow", "ball_tapes", "ball_column_tape", "order_for"]


def order_for(prec: int) -> int:
    """Taylor order for ``prec`` bits: the Jorba-Zou rule ``ceil(-ln(eps)/2 + 1)`` with ``eps = 2^-prec``."""
    return int(math.ceil(0.5 * prec * math.log(2) + 1))


_TAPES: dict = {}


def ball_tapes(model: SlipModel):
    """``(state tape, state+variational tape)`` of the stance field on balls (cached per model)."""
    from symfactor.numeric.stance import _stance_tape  # noqa: PLC0415 - the MPFR path's compiled tapes

    key = cache_key(model)
    hit = _TAPES.get(key)
    if hit is None:
        hit = (BallTape(_stance_tape(model, False)), BallTape(_stance_tape(model, True)))
        _TAPES[key] = hit
    return hit


_COLUMN_TAPES: dict = {}


def ball_column_tape(model: SlipModel, m: int) -> BallTape:
    """Tape of ``x' = f``, ``Y' = Df Y`` with ``Y`` of ``n x m`` (the variational flow applied to ``m``
    columns), on balls (cached per model and ``m``).

    ``R1 = Pi G_hat F1_hat Sigma`` needs ``D F1_hat`` only through ``D F1_hat D Sigma``, and
    ``D Sigma`` has ``m = n/2`` columns (the reduced coordinates): integrating ``Y(0) = D Sigma``
    instead of ``Phi(0) = I`` halves the variational part (2DoF: 8 entries instead of 16).
    """
    from symfactor.numeric.stance import LIFTOFF, _field_jacobian  # noqa: PLC0415 - the engine's D f of (13)
    from symfactor.numeric.taylor import cached_tape, compile_tape  # noqa: PLC0415

    key = (cache_key(model), m)
    hit = _COLUMN_TAPES.get(key)
    if hit is None:
        def build():
            f = list(model.stance_field())
            X = list(model.state)
            n = len(X)
            J = _field_jacobian(model)
            Y = [[sp.Symbol(f"_Y_{i}_{j}", real=True) for j in range(m)] for i in range(n)]
            rhs = f + [sum((J[i, k] * Y[k][j] for k in range(n) if J[i, k] != 0), sp.Integer(0))
                       for i in range(n) for j in range(m)]
            return compile_tape(rhs, X + [Y[i][j] for i in range(n) for j in range(m)], mode="ode",
                                aux=[LIFTOFF.function])

        hit = BallTape(cached_tape((repr(model), f"stance+var{m}", str(LIFTOFF.function)), build))
        _COLUMN_TAPES[key] = hit
    return hit


@dataclass(frozen=True)
class BallStance(BallPhaseFlow):
    """Enclosure of the stance map ``F1_hat`` over a ball of touchdown states.

    The :class:`~.hybrid_flow.BallPhaseFlow` of the stance phase to liftoff (``t`` contains
    ``t_LO(x0)`` for every ``x0`` in the input ball, ``jacobian`` is ``D F1_hat = Phi + f grad t``,
    ``start_on_guard`` is True), with the precision it was computed at.

    Attributes
    ----------
    prec : int
        Arb precision in bits.
    """

    prec: int


def _idx(model):
    st = list(model.state)
    return st.index(y), st.index(z), st.index(yd), st.index(zd)


def _g(xs, I):
    return xs[I[0]] ** 2 + xs[I[1]] ** 2 - 1


def _gd(xs, I):
    return 2 * (xs[I[0]] * xs[I[2]] + xs[I[1]] * xs[I[3]])


def _dyadic_step(hf: float) -> arb:
    k = max(int(hf * 2 ** 24), 1)
    return arb(k) * arb(2) ** -24


def _choose_h(coeffs, n, order):
    """Jorba-Zou step from the last two coefficient norms of the state (a heuristic: the step is then validated)."""
    norm0 = max(abs(float(coeffs[i][0].mid())) for i in range(n))
    scale = max(1.0, norm0)
    rhos = []
    for m in (order - 1, order):
        nm = max(abs(float(coeffs[i][m].mid())) for i in range(n))
        if nm > 0:
            rhos.append((scale / nm) ** (1.0 / m))
    if not rhos:
        return 0.1
    return min(rhos) * math.exp(-2.0 - 0.7 / (order - 1))


def _liftoff_event(model) -> BallEvent:
    """The liftoff guard ``g = y^2 + z^2 - 1`` crossed upwards, with ``g'`` and ``grad g``."""
    I = _idx(model)
    n = len(model.state)

    def grad(xs):
        dg = [arb(0)] * n
        dg[I[0]] = 2 * xs[I[0]]
        dg[I[1]] = 2 * xs[I[1]]
        return dg

    return BallEvent(sg=lambda xs: _g(xs, I), sgd=lambda xs: _gd(xs, I), grad=grad, direction=1, name="liftoff")


def ball_stance(model: SlipModel, x0, *, prec: int = 128, order: int | None = None, jacobian: bool = False,
                t_max=100, remainder_factor=None, columns=None) -> BallStance:
    """Enclose the stance map from a ball of touchdown states ``x0`` (full state, on ``zeta = 1``).

    Parameters
    ----------
    model : SlipModel
    x0 : sequence of arb (or exact numbers)
        Full touchdown state balls; the caller guarantees ``zeta = 1`` exactly for the states
        they contain (true for the lift Sigma), which is what excludes the ``t = 0`` root.
    prec : int
        Arb precision in bits.
    order : int, optional
        Taylor order (default :func:`order_for`).
    jacobian : bool
        Integrate the variational equations, return ``stm``, ``grad_t``, ``jacobian``.
    remainder_factor : number, optional
        Honesty tests: inflate every remainder ball by this factor.
    columns : list of lists of arb, optional
        With ``jacobian``: an ``n x m`` ball matrix ``V``; ``stm``, ``jacobian`` and ``grad_t`` are
        then ``Phi V``, ``D F1_hat V`` and ``grad t V`` (:func:`ball_column_tape`), e.g.
        ``V = D Sigma`` for ``D R1``.

    Raises
    ------
    BallError
        A step, the liftoff sign or the Newton isolation could not be certified.
    """
    if not isinstance(model, SlipModel):
        raise InvalidParameter("model", model, "a SlipModel")
    n = len(model.state)
    if len(x0) != n:
        raise InvalidParameter("x0", x0, f"{n} balls in the order {[str(s) for s in model.state]}")
    order = order_for(prec) if order is None else order
    with workprec(prec):
        X0 = [to_ball(v, "x0") for v in x0]
        if not _g(X0, _idx(model)).contains(0):
            raise InvalidParameter("x0", [v.str(10) for v in X0], "touchdown states on the section zeta = 1 "
                                   "(y^2 + z^2 - 1 must contain 0; lift with Sigma)")
        rf = None if remainder_factor is None else to_ball(remainder_factor)
        ts, tv = ball_tapes(model)
        V = None
        if jacobian and columns is not None:
            V = [[to_ball(v, "columns") for v in row] for row in columns]
            if len(V) != n or not V[0] or any(len(row) != len(V[0]) for row in V):
                raise InvalidParameter("columns", columns, f"an {n} x m matrix of balls")
            tv = ball_column_tape(model, len(V[0]))
        pf = flow_to_guard(ts, tv, _liftoff_event(model), ts.field, X0, prec=prec, order=order, jacobian=jacobian,
                           start_on_guard=True, t_max=t_max, remainder_factor=rf, phi0=V)
        return BallStance(**{f.name: getattr(pf, f.name) for f in fields(pf)}, prec=flint.ctx.prec)


def ball_flow(model: SlipModel, x0, time, *, prec: int = 128, order: int | None = None):
    """Enclosure of the stance flow ``f1^time(x0)`` (no event; ``time > 0`` exact)."""
    if not isinstance(model, SlipModel):
        raise InvalidParameter("model", model, "a SlipModel")
    order = order_for(prec) if order is None else order
    with workprec(prec):
        X0 = [to_ball(v, "x0") for v in x0]
        T = to_ball(time, "time")
        if not T > 0:
            raise InvalidParameter("time", time, "a positive time")
        _t, st, _s, _c = validated_flow(ball_tapes(model)[0], len(model.state), X0, prec, order, event=None,
                                        start_on_guard=False, t_end=T, what="liftoff")
        return tuple(st)
