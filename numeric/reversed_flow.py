"""The time-reversed flow map of one phase of any HybridModel (Section 2.3), with its Jacobian.

For leg ``i`` of a model's cycle (phase ``alpha`` with field ``f``, guard ``g`` crossed in its
direction) and a time reversal ``G`` of the phase field (eq. (7), declared and verified):

* ``F(x0) = f^{t(x0)}(x0)``, the flow to the guard (:func:`symfactor.numeric.events.flow_to_guard`);
* ``S(x0) = R(G(F(x0)))`` on the phase's starts and ``S'(y) = F(R(G(y)))`` on its ends (Lemma 3);
* ``h(x0, t) = g(f^t(x0))``, the paper's threshold function, by integration to a fixed time.

``R`` is the **restart** of the phase's memory variables.  A guard may depend on the time since
the phase began and on its initial state (the SLIP clock policy ``z - cos(omega s + k acos z0 +
alpha_A)``, the oscillator's ``q + k q0 - c0 - c1 s``); a model carries them as *memory
variables*: state variables with a constant field component (a clock ``s' = 1``, a stored value
``z0' = 0``) that occur in the guard.  The paper's ``S_alpha`` maps an initial condition to an
initial condition, so after ``G`` the memory variables are set as the phase's entry sets them:
the reset of the transition into the phase (``s = 0, z0 = z``), or for the first phase the
section lift ``Sigma`` (each coordinate carried by the state variable that equals it).
:func:`restart_exprs` derives ``R`` from the model, or says why it cannot.

The start states of the leg are reached from section coordinates through the model's own chain
(``Sigma``, the legs before ``i``, their resets); :meth:`ReversedFlow.start` also returns the
chain's Jacobian, whose columns span the tangent space of the section's starts.
"""

from __future__ import annotations

from dataclasses import dataclass

import gmpy2
import mpmath
import sympy as sp

from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models.hybrid import HybridModel

from .events import flow_to_guard
from .hybrid_map import HybridMap, _jac_exprs, _legs, _mat, _matmul, leg_step
from .taylor import cached_tape, compile_tape, mpfr_context, prec_bits, to_mpf, to_mpfr

__all__ = ["memory_variables", "restart_exprs", "observed_variables", "ReversedFlow", "FlowResult"]


def observed_variables(model: HybridModel, i: int) -> tuple:
    """State symbols of leg ``i``'s phase that influence its event or its exit, in state order.

    The closure under the field's dependencies of the guard's symbols and of the exit's: the leg's
    reset, or (without one) the next phase's state or, for the last leg, the projection ``Pi``.
    The others are *ignorable* (e.g. the SLIP's horizontal position in flight, which no later
    quantity reads): no statement about the phase is decided on them.
    """
    tr = model.cycle[i]
    ph = model.phase(tr.phase)
    X = list(ph.state)
    need = set(model.bind(tr.guard.function).free_symbols)
    if tr.reset is not None:
        need |= set().union(*(model.bind(e).free_symbols for e in tr.reset))
    elif i + 1 < len(model.cycle):
        need |= set(model.phase(model.cycle[i + 1].phase).state)
    else:
        need |= set().union(*(model.bind(e).free_symbols for e in model.section().pi))
    field = dict(zip(X, (model.bind(e) for e in ph.field)))
    while True:
        more = need | set().union(*(field[s].free_symbols for s in need if s in field))
        if more == need:
            return tuple(s for s in X if s in need)
        need = more


def memory_variables(model: HybridModel, i: int) -> tuple:
    """State symbols of leg ``i``'s phase with a constant field component that occur in its guard."""
    tr = model.cycle[i]
    ph = model.phase(tr.phase)
    g = model.bind(tr.guard.function)
    return tuple(s for s, e in zip(ph.state, ph.field) if model.bind(e).is_number and s in g.free_symbols)


def restart_exprs(model: HybridModel, i: int) -> tuple[tuple | None, str]:
    """``(R, source)``: the restart of leg ``i``'s phase as expressions in its state, or ``(None, reason)``.

    ``R`` is the identity on every variable but the memory variables (:func:`memory_variables`),
    which get the entry's expressions: the reset of ``cycle[i-1]`` (its inputs are the previous
    phase's state symbols, which must be symbols of this phase too), or, for ``i = 0``, the
    section lift ``Sigma`` with each coordinate replaced by the state variable that ``Sigma``
    sets equal to it.
    """
    ph = model.phase(model.cycle[i].phase)
    X = list(ph.state)
    mem = memory_variables(model, i)
    if not mem:
        return tuple(X), "no memory variables (identity)"
    if i > 0:
        prev = model.cycle[i - 1]
        if prev.reset is None:
            return None, (f"phase {ph.name!r} is entered without a reset, so its memory variables "
                          f"{[str(s) for s in mem]} have no start values")
        entry = [model.bind(e) for e in prev.reset]
        carried = {s: s for s in model.phase(prev.phase).state}
        source = f"the reset of cycle[{i - 1}]"
    else:
        sec = model.section()
        entry = [model.bind(e) for e in sec.sigma]
        carried = {}
        for c in sec.coordinates:
            hits = [X[j] for j, e in enumerate(entry) if e == c]
            if hits:
                carried[c] = hits[0]
        source = f"the section lift of {sec.name!r}"
    out = list(X)
    for j, s in enumerate(X):
        if s in mem:
            e = entry[j]
            missing = e.free_symbols - set(carried)
            if missing or not set(carried[c] for c in e.free_symbols) <= set(X):
                return None, (f"the start value of memory variable {s} ({sp.sstr(e)}, from {source}) is not a "
                              f"function of the state of phase {ph.name!r}")
            out[j] = e.subs({c: carried[c] for c in e.free_symbols}, simultaneous=True)
    return tuple(out), f"memory variables {[str(s) for s in mem]} restarted as {source} sets them"


@dataclass(frozen=True)
class FlowResult:
    """One flow of the phase to its guard: ``t(x0)``, ``F(x0)`` and optionally ``DF(x0)`` (mpf, dps)."""

    time: object
    end: tuple
    jacobian: object
    dps: int


class ReversedFlow:
    """``F``, ``S = R o G o F``, ``S' = F o R o G`` and ``h(x0, t)`` of leg ``leg`` of ``model``.

    Parameters
    ----------
    model : HybridModel
        Runnable (policy variables bound).
    leg : int
        Index into ``model.cycle``.
    reversor : Reversor
        A reversal of the leg's phase (verified by the caller).
    restart : tuple of sympy.Expr
        From :func:`restart_exprs`.
    section : str, optional
    dps : int
    """

    def __init__(self, model: HybridModel, leg: int, reversor, restart, section: str | None = None, dps: int = 30):
        tr = model.cycle[leg]
        if reversor.phase != tr.phase:
            raise InvalidParameter("reversor", reversor.name, f"a reversor of phase {tr.phase!r}")
        self.model, self.index, self.dps = model, leg, dps
        self.hmap = HybridMap(model, section, dps)
        self.legs = _legs(model)
        self.leg = self.legs[leg]
        if self.leg.tape is None:
            raise InvalidParameter("leg", leg, f"a leg with a state guard (guard {tr.guard.name!r} depends on a policy "
                                               "phi(t, x0), not on the state alone)")
        ph = model.phase(tr.phase)
        X = list(ph.state)
        self.n = len(X)
        key = (model.key, "reversed-flow", leg, reversor.name, tuple(map(sp.srepr, reversor.map)),
               tuple(map(sp.srepr, restart)))
        G = [model.bind(e) for e in reversor.map]
        R = list(restart)
        self._G = cached_tape(key + ("G",), lambda: compile_tape(G, X, mode="map"))
        self._DG = cached_tape(key + ("DG",), lambda: compile_tape(_jac_exprs(G, X), X, mode="map"))
        self._R = cached_tape(key + ("R",), lambda: compile_tape(R, X, mode="map"))
        self._DR = cached_tape(key + ("DR",), lambda: compile_tape(_jac_exprs(R, X), X, mode="map"))
        tau, T = sp.Symbol("_tau", real=True), sp.Symbol("_T", real=True)
        f = [model.bind(e) for e in ph.field]
        g = model.bind(tr.guard.function)
        # a fixed time T as an event: the clock tau (tau' = 1) reaches the constant T (T' = 0)
        self._fixed = cached_tape((model.key, "fixed-time", leg), lambda: compile_tape(
            f + [sp.Integer(1), sp.Integer(0)], X + [tau, T], mode="ode", aux=[tau - T]))
        self._g = cached_tape((model.key, "guard-of-leg", leg), lambda: compile_tape([g], X, mode="map"))

    # ---------------------------------------------------------------- internals on mpfr
    def _ctx(self):
        return mpfr_context(prec_bits(self.dps))

    def _flow(self, x, jacobian):
        step = leg_step(self.leg, x, self.dps, jacobian)
        return step.t, step.x, step.D

    def _RG(self, y, jacobian):
        gy = list(self._G(y))
        out = list(self._R(gy))
        if not jacobian:
            return out, None
        n = self.n
        return out, _matmul(_mat(self._DR(gy), n, n), _mat(self._DG(y), n, n))

    def _S(self, x, jacobian):
        t, y, DF = self._flow(x, jacobian)
        sx, DRG = self._RG(y, jacobian)
        return t, sx, (_matmul(DRG, DF) if jacobian else None)

    def _h(self, x, time):
        t, st, _ = flow_to_guard(self._fixed, self.n + 2, list(x) + [gmpy2.mpfr(0), +time], +1, self.dps,
                                 t_max=float(time) * 2 + 1, what="fixed time")
        (g,) = self._g(st[:self.n])
        return g

    def _out(self, v):
        return tuple(to_mpf(a) for a in v)

    def _in(self, x):
        return [to_mpfr(a, "x") for a in x]

    def _matrix(self, M):
        return None if M is None else mpmath.matrix([[to_mpf(a) for a in row] for row in M])

    # ---------------------------------------------------------------- public (mpf in, mpf out)
    def start(self, coords) -> tuple[tuple, object]:
        """The leg's start state reached from section ``coords``, and the chain's Jacobian (``n x m``)."""
        hm = self.hmap
        with self._ctx():
            c = self._in(coords)
            state = list(hm._sigma(c))
            J = _mat(hm._sigma_jac(c), len(state), hm.n)
            for leg in self.legs[:self.index]:
                state, J = leg_step(leg, state, self.dps, True).after_reset(leg, J)
            with mpmath.mp.workdps(self.dps):
                return self._out(state), self._matrix(J)

    def flow(self, x, *, jacobian: bool = False) -> FlowResult:
        """``t(x)``, ``F(x)`` (and ``DF(x)`` with the event-time correction)."""
        with self._ctx():
            t, y, D = self._flow(self._in(x), jacobian)
            with mpmath.mp.workdps(self.dps):
                return FlowResult(to_mpf(t), self._out(y), self._matrix(D), self.dps)

    def S(self, x, *, jacobian: bool = False) -> FlowResult:
        """``t(x)``, ``S(x) = R(G(F(x)))`` (and ``DS(x)``) -- ``end`` holds ``S(x)``."""
        with self._ctx():
            t, sx, D = self._S(self._in(x), jacobian)
            with mpmath.mp.workdps(self.dps):
                return FlowResult(to_mpf(t), self._out(sx), self._matrix(D), self.dps)

    def S_prime(self, y) -> FlowResult:
        """``S'(y) = F(R(G(y)))`` on the phase's end states (Lemma 3); ``end`` holds ``S'(y)``."""
        with self._ctx():
            gy, _ = self._RG(self._in(y), False)
            t, out, _ = self._flow(gy, False)
            with mpmath.mp.workdps(self.dps):
                return FlowResult(to_mpf(t), self._out(out), None, self.dps)

    def guard(self, x):
        """The leg's guard ``g(x)`` (``h(x, 0)``)."""
        with self._ctx():
            (g,) = self._g(self._in(x))
            with mpmath.mp.workdps(self.dps):
                return to_mpf(g)

    def h(self, x, time):
        """The threshold function ``h(x, time) = g(f^time(x))`` (integration to the fixed time)."""
        with self._ctx():
            g = self._h(self._in(x), to_mpfr(time, "time"))
            with mpmath.mp.workdps(self.dps):
                return to_mpf(g)
