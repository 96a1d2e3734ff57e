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
"""

from __future__ import annotations

from dataclasses import dataclass

import gmpy2
import mpmath
import sympy as sp

from symfactor.symbolic.errors import InvalidParameter, InvalidState, NoConvergence
from symfactor.symbolic.models.hybrid import HybridModel

from .precision import INTEGRATOR_GUARD_BITS, Precision, check_dps
from .events import flow_to_guard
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


def _compile_leg(model: HybridModel, i: int) -> _Leg:
    tr = model.cycle[i]
    ph = model.phase(tr.phase)
    X = list(ph.state)
    n = len(X)
    f = [model.bind(e) for e in ph.field]
    g = model.bind(tr.guard.function)
    key = (model.key, "leg", i)

    def var():
        J = sp.Matrix(f).jacobian(X)
        P = [[sp.Symbol(f"_Phi_{a}_{b}", real=True) for b in range(n)] for a in range(n)]
        rhs = list(f)
        for a in range(n):
            for b in range(n):
                rhs.append(sum((J[a, c] * P[c][b] for c in range(n) if J[a, c] != 0), sp.Integer(0)))
        return compile_tape(rhs, X + [P[a][b] for a in range(n) for b in range(n)], mode="ode", aux=[g])

    reset = reset_jac = None
    if tr.reset is not None:
        r = [model.bind(e) for e in tr.reset]
        reset = cached_tape(key + ("reset",), lambda: compile_tape(r, X, mode="map"))
        reset_jac = cached_tape(key + ("reset-jac",), lambda: compile_tape(_jac_exprs(r, X), X, mode="map"))
    t_max = float(sp.N(model.bind(sp.sympify(tr.t_max)), 20))
    return _Leg(
        n=n,
        tape=cached_tape(key + ("ode",), lambda: compile_tape(f, X, mode="ode", aux=[g])),
        tape_var=cached_tape(key + ("ode+var",), var),
        field=cached_tape(key + ("field",), lambda: compile_tape(f, X, mode="map")),
        grad=cached_tape(key + ("grad",), lambda: compile_tape([sp.diff(g, s) for s in X], X, mode="map")),
        guard=cached_tape(key + ("guard",), lambda: compile_tape([g], X, mode="map")),
        reset=reset, reset_jac=reset_jac, direction=tr.guard.direction, t_max=t_max, name=tr.guard.name,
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
        With every policy variable bound (``model.runnable``).
    section : str, optional
        Name of the section (default: the model's first).
    dps : int
    """

    def __init__(self, model: HybridModel, section: str | None = None, dps: int = 30):
        if not isinstance(model, HybridModel):
            raise InvalidParameter("model", model, "a HybridModel")
        if not model.runnable:
            raise InvalidParameter("model", model.name, f"a model with its policy variables {list(model.policy)} bound")
        check_dps(dps)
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
        self._legs = _legs(model)
        self.coordinates = sec.coordinate_names

    def at(self, dps: int) -> "HybridMap":
        """The same map at another precision (tapes are shared)."""
        return HybridMap(self.model, self.section.name, dps)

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
                n = leg.n
                if jacobian:
                    start = state + [gmpy2.mpfr(1 if a == b else 0) for a in range(n) for b in range(n)]
                    te, st, _ = flow_to_guard(leg.tape_var, n, start, leg.direction, dps, t_max=leg.t_max, what=leg.name)
                else:
                    te, st, _ = flow_to_guard(leg.tape, n, state, leg.direction, dps, t_max=leg.t_max, what=leg.name)
                xe = st[:n]
                (res,) = leg.guard(xe)
                times.append(te)
                residuals.append(res)
                states.append(tuple(xe))
                if jacobian:
                    Phi = _mat(st[n:], n, n)
                    f = leg.field(xe)
                    dg = leg.grad(xe)
                    den = gmpy2.fsum(a * b for a, b in zip(dg, f))
                    if den == 0:
                        raise InvalidState(f"{leg.name}: tangential event (grad g . f = 0)")
                    gPhi = [gmpy2.fsum(dg[k] * Phi[k][j] for k in range(n)) for j in range(n)]
                    D = [[Phi[a][b] - f[a] * gPhi[b] / den for b in range(n)] for a in range(n)]
                    J = _matmul(D, J)
                state = xe
                if leg.reset is not None:
                    if jacobian:
                        R = _mat(leg.reset_jac(state), len(leg.reset.outputs), n)
                        J = _matmul(R, J)
                    state = list(leg.reset(state))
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


_LEGS: dict = {}


def _legs(model: HybridModel):
    key = model.key
    hit = _LEGS.get(key)
    if hit is None:
        hit = tuple(_compile_leg(model, i) for i in range(len(model.cycle)))
        if len(_LEGS) > 64:
            _LEGS.clear()
        _LEGS[key] = hit
    return hit
