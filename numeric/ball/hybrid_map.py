"""Enclosures of the return map ``P`` of any HybridModel and of ``DP`` over a box, in ball arithmetic.

The same chain as the MPFR engine :class:`symfactor.numeric.hybrid_map.HybridMap`,

.. math:: P = \\mathrm{post}\\circ\\Pi\\circ(\\mathrm{reset}_k\\circ F_k)\\circ\\dots\\circ
          (\\mathrm{reset}_1\\circ F_1)\\circ\\Sigma, \\qquad
          DP = D\\mathrm{post}\\, D\\Pi \\prod_i D\\mathrm{reset}_i\\,(\\Phi_i + f_i\\nabla t_i)\\, D\\Sigma,

built from the model's own SymPy data: the phase fields and their variational equations run the
engine's Taylor tapes on balls (:class:`~.taylor.BallTape` of the tapes cached by
:mod:`symfactor.numeric.hybrid_map`), the guards, their Lie derivatives and gradients, the
resets, ``Sigma``, ``Pi`` and ``post`` (and their Jacobians, differentiated by SymPy) are
compiled by :func:`~.arith.compile_expr`.  Each phase is flowed to its guard by
:func:`~.hybrid_flow.flow_to_guard`.

**Which starts lie on the guard (the t = 0 root).**  For the first phase, ``g_1(Sigma(c)) = 0``
for all section coordinates ``c`` is decided symbolically when the map is built
(``simplify(g_1 o Sigma) == 0``, with the parameter values bound, then unbound); for a later
phase ``g_{i+1}(reset_i(x)) = 0`` likewise.  A start proved on its guard has the ``t = 0`` root
divided out; any other start must be proved strictly before its guard by its balls.  A start
that is on the guard numerically but not symbolically is refused (:class:`~.arith.BallError`).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from flint import arb

from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models.hybrid import HybridModel

from .arith import BallError, compile_matrix, to_ball, workprec
from .hybrid_flow import compile_event, flow_to_guard
from .stance import order_for
from .taylor import BallTape

__all__ = ["BallHybridMap", "HybridBallMap", "vanishes_identically"]


def vanishes_identically(expr) -> bool:
    """``expr == 0`` for every value of its symbols, decided symbolically (never numerically)."""
    e = sp.sympify(expr)
    for simp in (sp.expand, sp.simplify, lambda v: sp.simplify(sp.expand_trig(v)), sp.trigsimp):
        try:
            if simp(e) == 0:
                return True
        except (TypeError, ValueError, NotImplementedError):
            continue
    return False


@dataclass(frozen=True)
class HybridBallMap:
    """Image balls of ``P`` (and ``DP``) over a box.

    Attributes
    ----------
    x : tuple of arb
    jacobian : list of lists of arb or None
    flows : tuple of BallPhaseFlow
        One per transition of the cycle.
    """

    x: tuple
    jacobian: list | None
    flows: tuple


def _matmul(A, B):
    return [[sum((A[i][k] * B[k][j] for k in range(len(B))), arb(0)) for j in range(len(B[0]))] for i in range(len(A))]


@dataclass(frozen=True)
class _BallLeg:
    n: int
    bt: object
    bt_var: object
    event: object
    field: object
    reset: object
    reset_jac: object
    start_on_guard: bool
    t_max: arb
    name: str


class BallHybridMap:
    """``P`` on a section of a runnable :class:`HybridModel`, on balls.

    Parameters
    ----------
    model : HybridModel
    section : str, optional
    prec : int
        Arb precision in bits.
    order : int, optional
        Taylor order (default :func:`~.stance.order_for`).
    remainder_factor : number, optional
        Honesty tests only: inflate every Taylor remainder ball.

    Raises
    ------
    InvalidParameter
        Not a runnable HybridModel, or an expression without a ball extension (one line, naming it).
    """

    def __init__(self, model: HybridModel, section: str | None = None, *, prec: int = 140, order: int | None = None,
                 remainder_factor=None):
        if not isinstance(model, HybridModel):
            raise InvalidParameter("model", model, "a HybridModel")
        if not model.runnable:
            raise InvalidParameter("model", model.name, f"a model with its policy variables {list(model.policy)} bound")
        self.model = model
        self.section = model.section(section)
        self.prec = prec
        self.order = order_for(prec) if order is None else order
        self.remainder_factor = None if remainder_factor is None else to_ball(remainder_factor, "remainder_factor")
        self.n = len(self.section.coordinates)
        self.coordinates = self.section.coordinate_names
        (self._sigma, self._sigma_jac, self._pi, self._pi_jac, self._post, self._post_jac,
         self._legs) = _compiled(model, self.section)

    @property
    def starts_on_guard(self) -> tuple:
        """Per transition: the ``t = 0`` root divided out (start proved on the guard symbolically)."""
        return tuple(leg.start_on_guard for leg in self._legs)

    def _box(self, x):
        if len(x) != self.n:
            raise InvalidParameter("x", x, f"{self.n} balls {self.coordinates}")
        return [to_ball(v, "x") for v in x]

    def __call__(self, x, jacobian: bool = False) -> HybridBallMap:
        """Enclose ``P`` (and ``DP`` with ``jacobian``) over the box ``x`` (balls or exact numbers)."""
        with workprec(self.prec):
            X = self._box(x)
            state = [row[0] for row in self._sigma(*X)]
            if not all(v.is_finite() for v in state):
                raise BallError("section lift", f"Sigma not finite on the box (coordinates {self.coordinates} outside "
                                "the section's domain?)")
            J = self._sigma_jac(*X) if jacobian else None
            flows = []
            for leg in self._legs:
                fl = flow_to_guard(leg.bt, leg.bt_var, leg.event, leg.field, state, prec=self.prec, order=self.order,
                                   jacobian=jacobian, start_on_guard=leg.start_on_guard, t_max=leg.t_max,
                                   remainder_factor=self.remainder_factor)
                flows.append(fl)
                state = list(fl.x)
                if jacobian:
                    J = _matmul(fl.jacobian, J)
                if leg.reset is not None:
                    if jacobian:
                        J = _matmul(leg.reset_jac(*state), J)
                    state = [row[0] for row in leg.reset(*state)]
            y = [row[0] for row in self._pi(*state)]
            if jacobian:
                J = _matmul(self._pi_jac(*state), J)
            out = [row[0] for row in self._post(*y)]
            if jacobian:
                J = _matmul(self._post_jac(*y), J)
            if not all(v.is_finite() for v in out):
                raise BallError("section projection", "Pi not finite at the last state")
            return HybridBallMap(x=tuple(out), jacobian=J, flows=tuple(flows))


_COMPILED: dict = {}


def _compiled(model: HybridModel, sec):
    """The ball functions of ``model`` on section ``sec`` (precision-independent closures; cached)."""
    from symfactor.numeric.hybrid_map import _legs  # noqa: PLC0415 - the engine's compiled tapes

    key = (model.key, sec.name)
    hit = _COMPILED.get(key)
    if hit is not None:
        return hit
    C = list(sec.coordinates)
    sig = [model.bind(e) for e in sec.sigma]
    last = list(model.final_phase.state)
    pi_e = [model.bind(e) for e in sec.pi]
    post_e = [model.bind(e) for e in (sec.post or C)]
    sigma = compile_matrix([[e] for e in sig], C)
    sigma_jac = compile_matrix(sp.Matrix(sig).jacobian(C), C)
    pi_ = compile_matrix([[e] for e in pi_e], last)
    pi_jac = compile_matrix(sp.Matrix(pi_e).jacobian(last), last)
    post_ = compile_matrix([[e] for e in post_e], C)
    post_jac = compile_matrix(sp.Matrix(post_e).jacobian(C), C)
    tapes = _legs(model)
    legs = []
    start_map, start_map_raw = dict(zip(model.first_phase.state, sig)), dict(zip(model.first_phase.state, sec.sigma))
    for i, tr in enumerate(model.cycle):
        ph = model.phase(tr.phase)
        X = list(ph.state)
        f = [model.bind(e) for e in ph.field]
        g = model.bind(tr.guard.function)
        # the start of this phase in terms of the previous data: Sigma(c) for the first, reset(x) after
        on = vanishes_identically(g.subs(start_map, simultaneous=True)) or vanishes_identically(
            sp.sympify(tr.guard.function).subs(start_map_raw, simultaneous=True))
        reset = reset_jac = None
        if tr.reset is not None:
            r = [model.bind(e) for e in tr.reset]
            reset = compile_matrix([[e] for e in r], X)
            reset_jac = compile_matrix(sp.Matrix(r).jacobian(X), X)
            start_map = dict(zip(model.phase(tr.target or model.cycle[i + 1].phase).state, r)) if (
                tr.target or i + 1 < len(model.cycle)) else {}
            start_map_raw = dict(zip(start_map, tr.reset))
        else:
            start_map, start_map_raw = {s: s for s in X}, {s: s for s in X}
        fc = compile_matrix([[e] for e in f], X)
        legs.append(_BallLeg(
            n=len(X), bt=BallTape(tapes[i].tape), bt_var=BallTape(tapes[i].tape_var),
            event=compile_event(g, f, X, tr.guard.direction, tr.guard.name),
            field=lambda xs, fc=fc: [row[0] for row in fc(*xs)], reset=reset, reset_jac=reset_jac,
            start_on_guard=bool(on), t_max=arb(str(sp.N(model.bind(sp.sympify(tr.t_max)), 20))),
            name=tr.guard.name))
    hit = (sigma, sigma_jac, pi_, pi_jac, post_, post_jac, tuple(legs))
    if len(_COMPILED) > 32:
        _COMPILED.clear()
    _COMPILED[key] = hit
    return hit
