"""The model protocol: a reversible hybrid system as a frozen, checked value object.

A :class:`HybridModel` declares everything the generic engine (:mod:`symfactor.numeric.hybrid_map`)
needs and nothing about how it is integrated:

* its **parameters** (:class:`Parameter`: exact default, range, unit; validated when set);
* its **phases** (:class:`Phase`): a state (names) and a vector field, given directly or derived
  from a Lagrangian by the Euler-Lagrange equations (:meth:`Phase.from_lagrangian`), with the
  phase's energy and further invariants, and optionally a **closed-form flow**
  ``x(t; x0)`` (:attr:`Phase.flow`, in the elapsed time :data:`FLOW_TIME` and the phase's state
  symbols standing for its initial state), verified when the phase is built
  (``flow(0) = x0`` and ``d/dt flow = field(flow)``); phases without one are integrated;
* one **cycle** of :class:`Transition` s: integrate a phase until its :class:`Guard` (an event
  ``g(x) = 0`` crossed in a stated direction; a start on the guard surface is not an event,
  the root at ``t = 0`` is divided out) and apply the reset (a map to the next phase's state;
  identity when omitted); a guard may depend on a **policy variable** (:attr:`Guard.policy`,
  e.g. the SLIP leg angle in ``z - cos(phi)``), a function ``phi(t, x0)`` of the time since the
  phase began and of the phase's initial state, bound by a control law;
* its **sections** (:class:`Section`): the coordinates of the return map, the lift
  :math:`\\Sigma` (section coordinates -> state of the first phase), the projection
  :math:`\\Pi` (state after the last transition -> section coordinates) and an optional final
  map ``post`` (e.g. the left-right mirror of a step map), so that the return map is
  ``P = post o Pi o (cycle) o Sigma``;
* its **reversors** (:class:`Reversor`): time-reversal involutions ``D G f = -f o G`` (eq. (7)) or
  equivariances ``D G f = f o G`` of a phase field, declared, then decided by
  :meth:`HybridModel.verified_reversors` with :func:`symfactor.symbolic.symmetry.check_time_reversal`
  (the verdict is computed for the bound parameter values, never typed in);
* its **policy variables** (names a control law binds; the engine runs the model once they are
  bound, ``HybridMap(model, policy=...)``);
* per phase, a **domain** (:attr:`Phase.domain`): expressions kept positive along it (the SLIP's
  ``z > 0``); reaching 0 before the event is a fall, refused by the engine.

Expressions are SymPy expressions in the declared state and parameter symbols (user text goes
through :func:`symfactor.symbolic.expressions.parse_expression`).  Nothing here is numeric.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import sympy as sp

from ..errors import InvalidModel, InvalidParameter
from ..expressions import exact_number

__all__ = ["Parameter", "Guard", "Phase", "Transition", "Section", "Reversor", "HybridModel",
           "euler_lagrange_field", "real_symbols", "FLOW_TIME", "check_flow"]

#: The elapsed time of a phase: the time argument of a closed-form :attr:`Phase.flow` and of a
#: policy variable ``phi(t, x0)`` (the same symbol as the SLIP's ``t``).
FLOW_TIME = sp.Symbol("t", real=True)


def real_symbols(names: Sequence[str]) -> tuple[sp.Symbol, ...]:
    """Real SymPy symbols for ``names`` (the symbols every model file uses)."""
    return tuple(sp.Symbol(n, real=True) for n in names)


def _tuple_expr(exprs, what: str) -> tuple:
    out = []
    for i, e in enumerate(exprs):
        if isinstance(e, str):
            raise InvalidModel(what, f"entry {i} is text {e!r}; parse it with parse_expression first")
        out.append(sp.sympify(e))
    return tuple(out)


class _ByValue:
    """Pickling by value: an instance is rebuilt from its constructor arguments.

    The frozen dataclasses here hold :class:`types.MappingProxyType` views (read-only mappings),
    which do not pickle; :meth:`__reduce__` hands the ``init`` fields (mapping proxies as plain
    dicts; SymPy expressions pickle as themselves) to the constructor, so the copy is validated
    again by ``__post_init__`` and equal to the original.  This is what lets a HybridModel built in
    Python travel to dask workers.
    """

    __slots__ = ()

    def __reduce__(self):
        import dataclasses

        args = tuple(dict(v) if isinstance(v, MappingProxyType) else v
                     for v in (getattr(self, f.name) for f in dataclasses.fields(self) if f.init))
        return (type(self), args)


# ----------------------------------------------------------------------------- parameters
@dataclass(frozen=True)
class Parameter(_ByValue):
    """A named model parameter with an exact default, an allowed range and a unit.

    ``lo``/``hi`` are inclusive bounds (``None``: unbounded); ``positive=True`` excludes 0.
    """

    name: str
    default: sp.Expr
    lo: sp.Expr | None = None
    hi: sp.Expr | None = None
    unit: str = ""
    doc: str = ""
    positive: bool = False

    def __post_init__(self):
        if not self.name.isidentifier() or self.name.startswith("_"):
            raise InvalidModel(f"parameters.{self.name}", "a parameter name must be a plain identifier")
        for attr in ("default", "lo", "hi"):
            v = getattr(self, attr)
            if v is not None:
                object.__setattr__(self, attr, exact_number(v, f"{self.name}.{attr}"))
        self.validate(self.default)

    @property
    def symbol(self) -> sp.Symbol:
        return sp.Symbol(self.name, real=True)

    def validate(self, value) -> sp.Expr:
        """The exact value, or :class:`InvalidParameter` naming the range."""
        v = exact_number(value, self.name)
        if self.positive and not v > 0:
            raise InvalidParameter(self.name, str(value), f"a positive value ({self.unit or 'no unit'})")
        if (self.lo is not None and v < self.lo) or (self.hi is not None and v > self.hi):
            lo = "-inf" if self.lo is None else sp.sstr(self.lo)
            hi = "inf" if self.hi is None else sp.sstr(self.hi)
            raise InvalidParameter(self.name, str(value), f"a value in [{lo}, {hi}] {self.unit}".rstrip())
        return v

    def to_dict(self) -> dict:
        s = lambda v: None if v is None else sp.sstr(v)  # noqa: E731
        return {"name": self.name, "default": s(self.default), "lo": s(self.lo), "hi": s(self.hi),
                "unit": self.unit, "doc": self.doc, "positive": self.positive}


# ----------------------------------------------------------------------------- guards and phases
@dataclass(frozen=True)
class Guard(_ByValue):
    """An event ``function(x) = 0`` crossed in ``direction`` (+1: from below, -1: from above).

    The root at ``t = 0`` of a state that starts on the surface is skipped (divided out); the
    first crossing after it in ``direction`` ends the phase.

    ``policy`` names a policy variable the function uses (a symbol of that name, e.g. ``phi`` in
    the SLIP touchdown ``z - cos(phi)``): it stands for ``policy(t, x0)``, a function of the time
    since the phase began (:data:`FLOW_TIME`) and of the phase's initial state, bound by a control
    law.  The model lists it among its policy variables (so the model is not runnable until bound).
    """

    name: str
    function: sp.Expr
    direction: int = +1
    policy: str | None = None

    def __post_init__(self):
        if self.direction not in (+1, -1):
            raise InvalidModel(f"guards.{self.name}.direction", f"received {self.direction!r}, expected +1 or -1")
        if self.policy is not None and (not isinstance(self.policy, str) or not self.policy.isidentifier()
                                        or self.policy.startswith("_") or self.policy == FLOW_TIME.name):
            raise InvalidModel(f"guards.{self.name}.policy", f"received {self.policy!r}, expected a plain identifier "
                                                             f"other than {FLOW_TIME.name!r} (the policy's time argument)")
        (f,) = _tuple_expr([self.function], f"guards.{self.name}.function")
        object.__setattr__(self, "function", f)

    @property
    def policy_symbol(self) -> sp.Symbol | None:
        """The symbol of the policy variable in :attr:`function` (``None`` without one)."""
        return None if self.policy is None else sp.Symbol(self.policy, real=True)


def _singular(M: sp.Matrix, points: int = 6, seed: int = 2004) -> bool:
    """``det M`` vanishes identically, decided numerically (never by a symbolic determinant, which
    grows factorially for a dense trigonometric ``M``).

    ``M`` is evaluated at ``points`` random rational points (every free symbol in ``(1/10, 9/10)``)
    at 30 digits and its determinant compared with Hadamard's bound (product of the row norms):
    nonzero at one point means regular (a determinant that is not identically zero is nonzero
    almost everywhere); below ``1e-20`` of the bound at every evaluable point means singular.  When
    no point can be evaluated (out of the domain), ``simplify(det M) == 0`` decides.
    """
    import random

    import mpmath

    syms = sorted(M.free_symbols, key=str)
    rng = random.Random(seed)
    seen = 0
    with mpmath.workdps(30):
        for _ in range(points):
            subs = {s: sp.Rational(rng.randint(100, 900), 1000) for s in syms}
            vals = [v.as_real_imag() for v in M.evalf(30, subs=subs)]
            if not all(c.is_Number and c.is_finite for v in vals for c in v):
                continue
            A = mpmath.matrix([[mpmath.mpc(str(re), str(im)) for re, im in vals[i * M.cols:(i + 1) * M.cols]]
                               for i in range(M.rows)])
            bound = mpmath.fprod(mpmath.norm(A[i, :], 2) for i in range(M.rows))
            seen += 1
            if bound > 0 and abs(mpmath.det(A)) > mpmath.mpf(10) ** -20 * bound:
                return False
    if seen:
        return True
    return sp.simplify(M.det()) == 0


def euler_lagrange_field(L: sp.Expr, q: Sequence[sp.Symbol], qd: Sequence[sp.Symbol]) -> tuple:
    """First-order field ``(qd, qdd)`` of the Euler-Lagrange equations of ``L(q, qd)``.

    ``d/dt dL/dqd - dL/dq = 0`` is written as ``M(q) qdd = b(q, qd)`` with the mass matrix
    ``M = d^2 L / dqd^2`` (must be invertible) and solved for ``qdd``.
    """
    q, qd = list(q), list(qd)
    n = len(q)
    M = sp.Matrix(n, n, lambda i, j: sp.diff(L, qd[i], qd[j]))
    if M.free_symbols & set(qd):
        raise InvalidModel("lagrangian", "the kinetic energy must be quadratic in the velocities")
    p = [sp.diff(L, v) for v in qd]
    # d/dt p_i = sum_j dp_i/dq_j qd_j + sum_j dp_i/dqd_j qdd_j;  b_i = dL/dq_i - sum_j dp_i/dq_j qd_j
    b = sp.Matrix([sp.diff(L, q[i]) - sum(sp.diff(p[i], q[j]) * qd[j] for j in range(n)) for i in range(n)])
    if _singular(M):
        raise InvalidModel("lagrangian", "the mass matrix d^2L/dqd^2 is singular (det M = 0 at random rational points)")
    qdd = M.LUsolve(b) if not M.is_diagonal() else sp.Matrix([b[i] / M[i, i] for i in range(n)])
    return tuple(qd) + tuple(qdd)


_FLOWS_CHECKED: set = set()


def check_flow(state: Sequence[sp.Symbol], field: Sequence[sp.Expr], flow: Sequence[sp.Expr], where: str) -> None:
    """Verify a closed-form flow: ``flow(0) = x0`` and ``d/dt flow = field(flow)`` identically.

    ``flow`` is in :data:`FLOW_TIME` and the ``state`` symbols (the initial state); the field is
    composed with it by simultaneous substitution.  Each residual is decided by expansion (exact
    zero) or, failing that, by :func:`symfactor.symbolic.derivation.identity_holds` (simplify and
    random rational points for every free symbol, parameters included, so the flow must hold for
    all parameter values).  Decided triples are remembered (a model copy or an unpickled model is
    not verified again).

    Raises
    ------
    InvalidModel
        Naming ``where`` (the phase) and the first component that fails.
    """
    from ..derivation import identity_holds

    key = (tuple(map(sp.srepr, state)), tuple(map(sp.srepr, field)), tuple(map(sp.srepr, flow)))
    if key in _FLOWS_CHECKED:
        return
    X = list(state)
    at_flow = dict(zip(X, flow))
    for i, (x, fi, e) in enumerate(zip(X, field, flow)):
        start = e.subs(FLOW_TIME, 0) - x
        ode = sp.diff(e, FLOW_TIME) - sp.sympify(fi).subs(at_flow, simultaneous=True)
        for what, residual in (("flow(0) = x0", start), ("d/dt flow = field(flow)", ode)):
            if sp.expand(residual) == 0:
                continue
            syms = sorted(residual.free_symbols, key=str)
            if not syms or not identity_holds(residual, 0, syms, [(-0.9, 0.9)] * len(syms)):
                raise InvalidModel(where, f"the declared flow fails {what} in component {i} ({x}): "
                                          f"residual {sp.sstr(sp.simplify(residual))}")
    _FLOWS_CHECKED.add(key)


@dataclass(frozen=True)
class Phase(_ByValue):
    """A continuous phase: state symbols and the vector field ``x' = field(x)``.

    Attributes
    ----------
    energy : sympy.Expr or None
        The phase's energy (for a Lagrangian phase the Legendre transform, computed).
    invariants : mapping of str to sympy.Expr
        Declared conserved quantities; :meth:`check_invariants` decides each (Lie derivative 0).
    lagrangian : sympy.Expr or None
        Kept when the field was derived from it.
    flow : tuple of sympy.Expr or None
        The closed-form flow ``x(t; x0)``, one expression per state variable, in the elapsed time
        :data:`FLOW_TIME` and the state symbols (standing for the initial state ``x0``) and the
        parameters.  Verified by :func:`check_flow` when the phase is built, for all parameter
        values: ``flow(0) = x0`` and ``d/dt flow = field(flow)``; otherwise :class:`InvalidModel`
        naming the phase.  ``None``: no closed form (the phase is integrated).
    domain : tuple of sympy.Expr
        Expressions in the state and parameters that stay positive along the phase (e.g. the SLIP's
        COM height ``z > 0``); the engine refuses a phase that reaches ``domain_i = 0`` before its
        event (a fall, not a stride).  Empty: no constraint.
    """

    name: str
    state: tuple
    field: tuple
    energy: sp.Expr | None = None
    invariants: Mapping = field(default_factory=dict)
    lagrangian: sp.Expr | None = None
    flow: tuple | None = None
    domain: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "domain", _tuple_expr(self.domain, f"phases.{self.name}.domain"))
        state = tuple(self.state)
        if not all(isinstance(s, sp.Symbol) for s in state) or len(set(state)) != len(state):
            raise InvalidModel(f"phases.{self.name}.state", "distinct SymPy symbols expected")
        f = _tuple_expr(self.field, f"phases.{self.name}.field")
        if len(f) != len(state):
            raise InvalidModel(f"phases.{self.name}.field", f"{len(f)} components for {len(state)} state variables")
        object.__setattr__(self, "state", state)
        object.__setattr__(self, "field", f)
        if self.flow is not None:
            where = f"phases.{self.name}.flow"
            if FLOW_TIME in state:
                raise InvalidModel(where, f"a state variable is named {FLOW_TIME}, the flow's time; rename it")
            flow = _tuple_expr(self.flow, where)
            if len(flow) != len(state):
                raise InvalidModel(where, f"{len(flow)} components for {len(state)} state variables")
            check_flow(state, f, flow, where)
            object.__setattr__(self, "flow", flow)
        inv = dict(self.invariants)
        if self.energy is not None:
            inv.setdefault("energy", sp.sympify(self.energy))
        object.__setattr__(self, "invariants", MappingProxyType(inv))

    @classmethod
    def from_lagrangian(cls, name: str, L: sp.Expr, q: Sequence[sp.Symbol], qd: Sequence[sp.Symbol],
                        invariants: Mapping | None = None) -> "Phase":
        """The phase whose field is derived from ``L`` by :func:`euler_lagrange_field`.

        The energy is the Legendre transform ``sum qd dL/dqd - L``.
        """
        f = euler_lagrange_field(L, q, qd)
        energy = sp.expand(sum(v * sp.diff(L, v) for v in qd) - L)
        return cls(name, tuple(q) + tuple(qd), f, energy=energy, invariants=dict(invariants or {}), lagrangian=L)

    def lie_derivative(self, expr: sp.Expr) -> sp.Expr:
        """``d/dt expr`` along the field (zero for an invariant)."""
        return sum(sp.diff(expr, s) * fi for s, fi in zip(self.state, self.field))

    def check_invariants(self, subs: Mapping | None = None) -> dict:
        """``{name: bool}``: the Lie derivative of each invariant vanishes, decided by
        :func:`symfactor.symbolic.derivation.identity_holds` (simplify and rational points)."""
        from ..derivation import identity_holds

        out = {}
        for name, expr in self.invariants.items():
            lie = self.lie_derivative(sp.sympify(expr))
            if subs:
                lie = lie.subs(subs)
            syms = sorted(lie.free_symbols, key=str)
            out[name] = bool(identity_holds(sp.Matrix([lie]), sp.Matrix([0]), syms))
        return out


@dataclass(frozen=True)
class Transition(_ByValue):
    """Integrate ``phase`` until ``guard``; then ``reset`` (expressions in the phase state giving
    the next phase's state, in its order; ``None`` = identity) and continue in ``target``.
    ``t_max`` (a number or an expression in the parameters) bounds the phase's duration."""

    phase: str
    guard: Guard
    reset: tuple | None = None
    target: str | None = None
    t_max: object = 100

    def __post_init__(self):
        if self.reset is not None:
            object.__setattr__(self, "reset", _tuple_expr(self.reset, f"transitions.{self.phase}.reset"))


@dataclass(frozen=True)
class Section(_ByValue):
    """Poincare section: ``P = post o Pi o cycle o Sigma`` on ``coordinates``.

    ``sigma``: the first phase's state in terms of the coordinates (and parameters);
    ``pi``: the coordinates in terms of the state reached after the last transition;
    ``post``: an optional map of the coordinates (e.g. a mirror), identity if ``None``;
    ``box``: ``(lo, hi)`` per coordinate (numbers or parameter expressions) scanned for fixed points;
    ``symmetry``: expressions in the coordinates (the start) and the state after the *first*
    transition that all vanish when that phase's orbit is invariant under the reversor named
    ``symmetry_reversor`` (which must hold for the bound parameters).
    """

    name: str
    coordinates: tuple
    sigma: tuple
    pi: tuple
    post: tuple | None = None
    doc: str = ""
    box: tuple | None = None
    symmetry: tuple | None = None
    symmetry_reversor: str | None = None

    def __post_init__(self):
        coords = tuple(self.coordinates)
        object.__setattr__(self, "coordinates", coords)
        object.__setattr__(self, "sigma", _tuple_expr(self.sigma, f"sections.{self.name}.sigma"))
        object.__setattr__(self, "pi", _tuple_expr(self.pi, f"sections.{self.name}.pi"))
        if len(self.pi) != len(coords):
            raise InvalidModel(f"sections.{self.name}.pi", f"{len(self.pi)} expressions for {len(coords)} coordinates")
        if self.box is not None:
            box = tuple(tuple(_tuple_expr(b, f"sections.{self.name}.box")) for b in self.box)
            if len(box) != len(coords) or any(len(b) != 2 for b in box):
                raise InvalidModel(f"sections.{self.name}.box", f"one (lo, hi) pair per coordinate ({len(coords)})")
            object.__setattr__(self, "box", box)
        if self.symmetry is not None:
            object.__setattr__(self, "symmetry", _tuple_expr(self.symmetry, f"sections.{self.name}.symmetry"))
        if self.post is not None:
            object.__setattr__(self, "post", _tuple_expr(self.post, f"sections.{self.name}.post"))
            if len(self.post) != len(coords):
                raise InvalidModel(f"sections.{self.name}.post", f"{len(self.post)} expressions for {len(coords)} coordinates")

    @property
    def coordinate_names(self) -> list[str]:
        return [str(c) for c in self.coordinates]


@dataclass(frozen=True)
class Reversor(_ByValue):
    """A declared symmetry ``G`` of a phase field (decided by :meth:`HybridModel.verified_reversors`).

    ``kind="reversal"``: ``D G f = -f o G`` (eq. (7)); ``kind="equivariance"``: ``D G f = f o G``.
    ``holds`` is computed (for the parameter values bound in the model), never typed in.
    """

    name: str
    phase: str
    map: tuple
    kind: str = "reversal"
    holds: bool | None = None
    doc: str = ""

    def __post_init__(self):
        if self.kind not in ("reversal", "equivariance"):
            raise InvalidModel(f"reversors.{self.name}.kind", f"received {self.kind!r}, expected 'reversal' or 'equivariance'")
        object.__setattr__(self, "map", _tuple_expr(self.map, f"reversors.{self.name}.map"))


def check_symmetry(phase: Phase, G: Sequence[sp.Expr], kind: str, subs: Mapping) -> bool:
    """Decide ``D G f = -f o G`` (reversal, eq. (7)) or ``D G f = f o G`` (equivariance), and
    ``G o G = id``, for ``phase`` with ``subs`` bound.

    Cheapest sound route first: the residual expanded to exactly 0 proves the identity; a
    non-zero value at a random rational point (30 digits) refutes it; otherwise the full
    decision of :func:`symfactor.symbolic.symmetry.check_time_reversal` (reversals) or
    :func:`symfactor.symbolic.derivation.identity_holds` (simplify and rational points).
    Decided once per field, map, kind and parameter values (cached for the process).
    """
    key = (tuple(phase.state), tuple(phase.field), tuple(sp.sympify(e) for e in G), kind,
           tuple(sorted(((sp.sympify(k), sp.sympify(v)) for k, v in subs.items()), key=lambda kv: str(kv[0]))))
    hit = _SYMMETRY.get(key)
    if hit is None:
        hit = _check_symmetry(phase, G, kind, subs)
        if len(_SYMMETRY) > 256:
            _SYMMETRY.clear()
        _SYMMETRY[key] = hit
    return hit


#: decided symmetries by (state, field, map, kind, parameter values): the symmetry solver, the
#: reversor verification and the claims ask for the same map of the same field more than once
_SYMMETRY: dict = {}


def _check_symmetry(phase: Phase, G: Sequence[sp.Expr], kind: str, subs: Mapping) -> bool:
    from ..derivation import identity_holds
    from ..symmetry import check_time_reversal

    X = list(phase.state)
    f = sp.Matrix([sp.sympify(e).subs(subs) for e in phase.field])
    Gm = sp.Matrix([sp.sympify(e).subs(subs) for e in G])
    swap = dict(zip(X, Gm))
    sign = 1 if kind == "reversal" else -1
    residual = Gm.jacobian(X) * f + sign * f.subs(swap, simultaneous=True)
    invol = Gm.subs(swap, simultaneous=True) - sp.Matrix(X)
    both = list(residual) + list(invol)
    if all(sp.expand(e) == 0 for e in both):
        return True
    ranges = [(-0.4, 0.4)] * len(X)
    if not identity_holds(sp.Matrix(both), sp.zeros(len(both), 1), X, ranges, simplify=False):
        return False
    if kind == "reversal":
        return bool(check_time_reversal(f, X, Gm, ranges=ranges))
    return bool(identity_holds(sp.Matrix(both), sp.zeros(len(both), 1), X, ranges))


# ----------------------------------------------------------------------------- the model
@dataclass(frozen=True)
class HybridModel(_ByValue):
    """A hybrid model: parameters, phases, one cycle of transitions, sections, reversors.

    Build with the fields below; :meth:`with_params` returns a validated copy with other
    parameter values.  ``values`` holds the current exact value of every parameter.

    Raises
    ------
    InvalidModel
        Naming the field: an unknown phase in a transition, a reset of the wrong length, a
        section whose lift does not match the first phase, an unknown symbol, ...
    """

    name: str
    parameters: tuple
    phases: tuple
    cycle: tuple
    sections: tuple
    reversors: tuple = ()
    policy: tuple = ()
    doc: str = ""
    values: Mapping = field(default_factory=dict)
    key: tuple = field(init=False, repr=False, compare=False, default=())

    def __post_init__(self):
        params = {p.name: p for p in self.parameters}
        if len(params) != len(self.parameters):
            raise InvalidModel("parameters", "duplicate parameter names")
        vals = {}
        for name, p in params.items():
            vals[name] = p.validate(self.values[name]) if name in self.values else p.default
        unknown = set(self.values) - set(params)
        if unknown:
            raise InvalidParameter(sorted(unknown)[0], str(self.values[sorted(unknown)[0]]),
                                   f"a parameter of model {self.name}: {sorted(params)}")
        object.__setattr__(self, "values", MappingProxyType(vals))
        phases = {ph.name: ph for ph in self.phases}
        if not self.cycle:
            raise InvalidModel("cycle", "at least one transition")
        policy = tuple(self.policy)
        for tr in self.cycle:  # a guard's policy variable is a policy variable of the model
            if tr.guard.policy is not None and tr.guard.policy not in policy:
                policy += (tr.guard.policy,)
        object.__setattr__(self, "policy", policy)
        pnames = {p.symbol for p in self.parameters} | {sp.Symbol(n, real=True) for n in self.policy}
        for i, tr in enumerate(self.cycle):
            if tr.phase not in phases:
                raise InvalidModel(f"cycle[{i}].phase", f"unknown phase {tr.phase!r}; phases: {sorted(phases)}")
            ph = phases[tr.phase]
            _check_symbols(tr.guard.function, set(ph.state) | pnames, f"cycle[{i}].guard")
            nxt = self.cycle[i + 1].phase if i + 1 < len(self.cycle) else None
            if tr.target is not None and tr.target not in phases:
                raise InvalidModel(f"cycle[{i}].target", f"unknown phase {tr.target!r}")
            if nxt is not None and tr.target is not None and tr.target != nxt:
                raise InvalidModel(f"cycle[{i}].target", f"{tr.target!r} but the next transition integrates {nxt!r}")
            nxt_phase = phases[tr.target or nxt] if (tr.target or nxt) else ph
            if tr.reset is not None:
                if len(tr.reset) != len(nxt_phase.state):
                    raise InvalidModel(f"cycle[{i}].reset", f"{len(tr.reset)} expressions for the "
                                       f"{len(nxt_phase.state)} state variables of phase {nxt_phase.name!r}")
                for e in tr.reset:
                    _check_symbols(e, set(ph.state) | pnames, f"cycle[{i}].reset")
            elif nxt_phase.state != ph.state:
                raise InvalidModel(f"cycle[{i}].reset", f"phase {ph.name!r} -> {nxt_phase.name!r} changes the state; give a reset")
        for ph in self.phases:
            for e in ph.field:
                _check_symbols(e, set(ph.state) | pnames, f"phases.{ph.name}.field")
            for e in ph.domain:
                _check_symbols(e, set(ph.state) | pnames, f"phases.{ph.name}.domain")
            for e in ph.flow or ():
                _check_symbols(e, set(ph.state) | {p.symbol for p in self.parameters} | {FLOW_TIME},
                               f"phases.{ph.name}.flow")
        first = phases[self.cycle[0].phase]
        last = self.final_phase
        if not self.sections:
            raise InvalidModel("sections", "at least one section")
        for sec in self.sections:
            if len(sec.sigma) != len(first.state):
                raise InvalidModel(f"sections.{sec.name}.sigma", f"{len(sec.sigma)} expressions for the "
                                   f"{len(first.state)} state variables of phase {first.name!r}")
            for e in sec.sigma + (sec.post or ()):
                _check_symbols(e, set(sec.coordinates) | pnames, f"sections.{sec.name}.sigma")
            for e in sec.pi:
                _check_symbols(e, set(last.state) | pnames, f"sections.{sec.name}.pi")
        object.__setattr__(self, "key", (
            self.name, tuple(sorted((k, sp.srepr(v)) for k, v in vals.items())),
            tuple((ph.name, tuple(map(sp.srepr, ph.field)), tuple(map(sp.srepr, ph.domain))) for ph in self.phases),
            tuple((tr.phase, sp.srepr(tr.guard.function), tr.guard.direction,
                   None if tr.reset is None else tuple(map(sp.srepr, tr.reset)), str(tr.t_max)) for tr in self.cycle),
            tuple((s.name, tuple(map(sp.srepr, s.sigma + s.pi + (s.post or ())))) for s in self.sections)))
        for r in self.reversors:
            if r.phase not in phases:
                raise InvalidModel(f"reversors.{r.name}.phase", f"unknown phase {r.phase!r}")
            if len(r.map) != len(phases[r.phase].state):
                raise InvalidModel(f"reversors.{r.name}.map", f"{len(r.map)} components for {len(phases[r.phase].state)}")

    def verified_reversors(self) -> tuple:
        """The reversors with ``holds`` decided for the bound parameter values (cached)."""
        key = (self.key, tuple((r.name, r.map, r.kind) for r in self.reversors))
        hit = _VERIFIED.get(key)
        if hit is None:
            subs = self.subs
            hit = tuple(replace(r, holds=check_symmetry(self.phase(r.phase), r.map, r.kind, subs))
                        for r in self.reversors)
            _VERIFIED[key] = hit
        return hit

    def verified_reversor(self, name: str) -> Reversor:
        """The reversor ``name`` with ``holds`` decided for the bound parameter values (only it:
        a section's symmetry test needs one of them)."""
        for r in self.reversors:
            if r.name == name:
                return replace(r, holds=check_symmetry(self.phase(r.phase), r.map, r.kind, self.subs))
        raise InvalidParameter("reversor", name, f"one of {sorted(r.name for r in self.reversors)}")

    def diagonal_reversors(self, phase: str | None = None, kind: str = "reversal") -> list[tuple[int, ...]]:
        """The symmetry solver: every sign vector ``s`` with ``diag(s)`` a ``kind`` symmetry of the
        phase field for the bound parameters (all ``2^n`` decided by :func:`check_symmetry`).

        Refutation first, shared by all candidates: the field is evaluated (compiled, 45 digits;
        else SymPy's evalf at 30) at one random rational point ``p`` and at its ``2^n`` sign images
        ``s p``; a candidate whose residual ``s_i f_i(p) + f_i(s p)`` (reversal; ``-`` for
        equivariance) is non-zero there is not a symmetry.  ``diag(s)`` is always an involution.
        Only the survivors go to :func:`check_symmetry` for the full decision."""
        import itertools
        import random

        import mpmath

        ph = self.phase(phase) if phase is not None else self.first_phase
        X = list(ph.state)
        subs = self.subs
        signs = list(itertools.product((1, -1), repeat=len(X)))
        f = [sp.sympify(e).subs(subs) for e in ph.field]
        rng = random.Random(2004)
        p = [sp.Rational(rng.randint(-400, 400), 1000) for _ in X]
        values: dict[tuple, list] = {}
        # the field compiled once (mpmath, 45 digits: rounding far below the 1e-25 threshold);
        # SymPy's adaptive evalf (30 digits) where it cannot be compiled or evaluated
        fast = None
        if set().union(*(e.free_symbols for e in f)) <= set(X):
            try:
                fast = sp.lambdify(X, f, modules="mpmath")
            except Exception:  # an object lambdify cannot print
                fast = None

        def evaluate(point):
            if fast is not None:
                try:
                    with mpmath.workdps(45):
                        return [complex(mpmath.mpc(v)) for v in fast(*[mpmath.mpf(c.p) / c.q for c in point])]
                except Exception:  # a pole or branch the compiled form does not handle: evalf decides
                    pass
            vals = [sp.N(e.evalf(30, subs=dict(zip(X, point))), 30) for e in f]
            return [complex(v) if v.is_number else None for v in vals]

        def at(sg):
            if sg not in values:
                values[sg] = evaluate([a * v for a, v in zip(sg, p)])
            return values[sg]

        sign = 1 if kind == "reversal" else -1
        f0 = at(signs[0])

        def survives(sg) -> bool:
            for a, v0, v in zip(sg, f0, at(sg)):
                if v0 is None or v is None or abs(a * v0 + sign * v) > 1e-25:
                    return False
            return True

        return [sg for sg in signs
                if survives(sg) and check_symmetry(ph, [a * b for a, b in zip(sg, X)], kind, subs)]

    # ------------------------------------------------------------------ access
    @property
    def subs(self) -> dict:
        """Parameter symbol -> exact value."""
        return {sp.Symbol(k, real=True): v for k, v in self.values.items()}

    def phase(self, name: str) -> Phase:
        for ph in self.phases:
            if ph.name == name:
                return ph
        raise InvalidParameter("phase", name, f"one of {[p.name for p in self.phases]}")

    @property
    def first_phase(self) -> Phase:
        return self.phase(self.cycle[0].phase)

    @property
    def final_phase(self) -> Phase:
        tr = self.cycle[-1]
        if tr.target is not None:
            return self.phase(tr.target)
        return self.phase(tr.phase)

    def section(self, name: str | None = None) -> Section:
        if name is None:
            return self.sections[0]
        for s in self.sections:
            if s.name == name:
                return s
        raise InvalidParameter("section", name, f"one of {[s.name for s in self.sections]}")

    def with_params(self, **values) -> "HybridModel":
        """A copy with other parameter values (validated against each :class:`Parameter`)."""
        v = dict(self.values)
        v.update(values)
        return replace(self, values=v)

    def bind(self, expr):
        """``expr`` with the parameter values substituted."""
        return sp.sympify(expr).subs(self.subs)

    @property
    def runnable(self) -> bool:
        """False while policy variables are unbound."""
        return not self.policy

    def to_dict(self, verify: bool = True) -> dict:
        """Description for ``symfactor models --json`` (``verify``: decide the reversors)."""
        return {
            "name": self.name,
            "doc": self.doc,
            "parameters": [dict(p.to_dict(), value=sp.sstr(self.values[p.name])) for p in self.parameters],
            "phases": [{"name": ph.name, "state": [str(s) for s in ph.state],
                        "derived_from": "lagrangian" if ph.lagrangian is not None else "field",
                        "invariants": sorted(ph.invariants),
                        "flow": None if ph.flow is None else [sp.sstr(e) for e in ph.flow],
                        "domain": [sp.sstr(e) for e in ph.domain]} for ph in self.phases],
            "cycle": [{"phase": tr.phase, "guard": tr.guard.name, "function": sp.sstr(tr.guard.function),
                       "direction": tr.guard.direction, "reset": tr.reset is not None,
                       "policy": tr.guard.policy} for tr in self.cycle],
            "sections": [{"name": s.name, "coordinates": s.coordinate_names, "post": s.post is not None,
                          "doc": s.doc} for s in self.sections],
            "reversors": [{"name": r.name, "phase": r.phase, "kind": r.kind, "map": [sp.sstr(e) for e in r.map],
                           "holds": r.holds} for r in (self.verified_reversors() if verify else self.reversors)],
            "policy": list(self.policy),
            "runnable": self.runnable,
        }

    def __repr__(self) -> str:
        vals = ", ".join(f"{k}={sp.sstr(v)}" for k, v in self.values.items())
        return f"HybridModel({self.name}: {vals})"


_VERIFIED: dict = {}


def _check_symbols(expr, allowed: set, where: str) -> None:
    extra = sp.sympify(expr).free_symbols - allowed
    if extra:
        raise InvalidModel(where, f"unknown symbols {sorted(map(str, extra))}; allowed {sorted(map(str, allowed))}")
