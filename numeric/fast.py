"""Double-precision return maps for sweeps and figures (issue 3, item 7).

:class:`FastReturnMap` computes the same maps as the high-precision
:class:`symfactor.numeric.return_map.ReturnMap` -- the stance factor
:math:`R_1 = \\Pi\\circ\\hat G\\circ\\hat F_1\\circ\\Sigma`, the flight factor
:math:`R_2 = F_2\\circ G` and :math:`R = R_2\\circ R_1` of eq. (24) -- on IEEE doubles (numpy),
and on *batches* of states at once, which is what grids (Figs 2 and 4) need.

Method
------
Stance (eq. (13)).  A float64 Taylor integrator compiled to machine code by numba
(:mod:`symfactor.numeric.float_stance`, loaded through :mod:`symfactor.numeric.jit`), evaluating
the *same* tapes as the high-precision path (:func:`float_stance_model`): order 20 with the
Jorba-Zou step for ``eps = 2^-52``; the liftoff event :math:`g = y^2 + z^2 - 1` crossed upwards
is the tape's auxiliary output, its step polynomial screened by a sign bound and Descartes' rule
with bisection, the first root polished by Newton.  The root at ``t = 0`` of a touchdown state is
divided out (``P/tau``; its value at 0, :math:`\\dot g(0) = 2(y\\dot y + z\\dot z)`, must be
negative: a touchdown state that does not compress the leg is refused).  The variational
equations :math:`\\dot\\Phi = D\\hat f_1\\,\\Phi` are integrated in Taylor form with the same
steps, and the Jacobian of the stance map carries the event-time correction
:math:`D\\hat F_1 = \\Phi + \\hat f_1(\\hat x(t_1))\\,\\nabla t_1` with
:math:`\\nabla t_1 = -\\nabla g\\,\\Phi / (\\nabla g\\cdot \\hat f_1)`.  Batches are integrated
row by row inside one compiled call, the lift :math:`\\Sigma`, :math:`\\hat G`, :math:`\\Pi` and the chain
rule for :math:`D R_1` included (:func:`symfactor.numeric.float_stance.reduced_stance_batch`).

Flight (eqs. (17), (19)).  Closed-form flow; the touchdown time is the first ``t`` after the
policy becomes active (``0``, or the apex time ``t_A = zd0`` for ``active_after="apex"``) where
:math:`h_2 = z(t) - \\cos\\phi(t, x_0)` changes sign from positive to non-positive.  It is
bracketed on a grid fine enough for the policy's angular speed, up to the time where
``z(t) = -1`` (beyond it ``h_2 < 0`` for every angle, so a root always lies before it), refined by
Brent's method and polished by Newton.  The Jacobian of :math:`F_2` follows from the implicit
function theorem, :math:`\\nabla t_2 = -\\partial_{x_0}h_2/\\partial_t h_2`.  For a symbolic
:class:`~symfactor.symbolic.policy.Policy` this runs in machine code
(:mod:`symfactor.numeric.float_flight`, batched): the policy and its ``t``- and
``x0``-derivatives are one ``"map"`` tape (:func:`float_policy`, parameters as inputs, so a sweep
over parameter values shares one compiled callback).  A :class:`NumericPolicy` (or a policy the
tape compiler does not support) runs the same rule in Python with numpy and ``brentq``.

Errors are those of the high-precision path: :class:`~symfactor.symbolic.errors.EnergyTooLow`,
:class:`~symfactor.symbolic.errors.InvalidState`, :class:`~symfactor.symbolic.errors.NoLiftoff`,
:class:`~symfactor.symbolic.errors.NoTouchdown`, :class:`~symfactor.symbolic.errors.NoConvergence`,
:class:`~symfactor.symbolic.errors.InvalidPolicy`.  Batch methods do not raise for one bad member;
they return ``NaN`` rows and a per-member ``status`` message instead.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sympy as sp

from symfactor.symbolic.errors import (
    EnergyTooLow,
    InvalidExpression,
    InvalidParameter,
    InvalidPolicy,
    InvalidState,
    NoConvergence,
    NoLiftoff,
    NoTouchdown,
    SymfactorError,
)
from symfactor.symbolic.models import SlipModel, t as t_sym, yd as yd_sym, z as z_sym, zd as zd_sym
from symfactor.symbolic.policy import POLICY_VARIABLES, Policy

from . import float_flight as ff
from . import float_stance as fs
from . import codegen_float
from .float_newton import float_newton
from .jit import callbacks, flight_kernels, stance_kernels
from .stance import LIFTOFF, _field_jacobian
from .tape import cached_tape, compile_tape

__all__ = [
    "NumericPolicy",
    "FastStep",
    "FastBatch",
    "FastOrbit",
    "FastFixedPoint",
    "FastReturnMap",
    "fast_map",
    "stance_float64",
    "float_stance_model",
    "float_policy",
]

_T_MAX_STANCE = 50.0
#: Default mid-stance heights of :meth:`FastReturnMap.symmetric_fixed_points` (the sweep's grid).
SCAN_Z_MID = np.linspace(0.005, 0.9995, 800)
#: Grading of :meth:`FastReturnMap.symmetric_family` towards each branch end inside the grid (where
#: the curve stops existing, or folds back in ``z_m`` in 3DoF), bisected to ``tol``: ``points`` heights
#: ``z_end -+ width s^2``.
SCAN_GRADE = {"width": 0.02, "points": 50, "tol": 1e-7}
#: :meth:`FastReturnMap.symmetric_family` is bisected until neighbouring ``(thetad_m, x)`` differ by at most this.
SCAN_BISECT_DX = 0.02


# ============================================================================ policies
@dataclass(frozen=True)
class NumericPolicy:
    """A leg-angle policy given by numpy callables (e.g. an interpolated profile, eq. (47)).

    Parameters
    ----------
    phi : callable
        ``phi(t, x0)`` -- ``t`` a float or 1-D array, ``x0`` the reduced liftoff state
        ``(z0, [theta0,] zd0, [thetad0])``; returns the leg angle (broadcast like ``t``).
    dphi_dt : callable
        ``dphi_dt(t, x0)``, same shapes.
    dphi_dx0 : callable
        ``dphi_dx0(t, x0)`` -> sequence of ``len(x0)`` partial derivatives at scalar ``t``.
    active_after : {"liftoff", "apex"}
        As for :class:`~symfactor.symbolic.policy.Policy`.
    name : str
        Label for reports.
    """

    phi: Callable
    dphi_dt: Callable
    dphi_dx0: Callable
    active_after: str = "liftoff"
    name: str = ""

    def __post_init__(self):
        if self.active_after not in ("liftoff", "apex"):
            raise InvalidParameter("active_after", self.active_after, "'liftoff' or 'apex'")
        for attr in ("phi", "dphi_dt", "dphi_dx0"):
            if not callable(getattr(self, attr)):
                raise InvalidParameter(attr, getattr(self, attr), "a callable (t, x0) -> angle")


def _lambdify_policy(model: SlipModel, policy: Policy) -> NumericPolicy:
    expr = policy.bound(model)
    if expr.atoms(sp.core.function.AppliedUndef):
        raise InvalidPolicy(
            f"policy {policy.name or expr} contains the undefined function(s) "
            f"{sorted(map(str, expr.atoms(sp.core.function.AppliedUndef)))}; the double-precision "
            "path needs a concrete profile (give an expression in t, or a NumericPolicy)"
        )
    args = (t_sym, *model.liftoff)
    f = sp.lambdify(args, expr, "numpy")
    ft = sp.lambdify(args, sp.diff(expr, t_sym), "numpy")
    fx = sp.lambdify(args, [sp.diff(expr, s) for s in model.liftoff], "numpy")

    def phi(tt, x0):
        tt = np.asarray(tt, dtype=float)
        return np.broadcast_to(np.asarray(f(tt, *x0), dtype=float), tt.shape)

    def dphi_dt(tt, x0):
        tt = np.asarray(tt, dtype=float)
        return np.broadcast_to(np.asarray(ft(tt, *x0), dtype=float), tt.shape)

    def dphi_dx0(tt, x0):
        return np.array([float(v) for v in fx(float(tt), *x0)], dtype=float)

    return NumericPolicy(phi, dphi_dt, dphi_dx0, policy.active_after, policy.name or str(expr))


# ============================================================================ results
@dataclass(frozen=True)
class FastStep:
    """One map evaluation on a single state.

    Attributes
    ----------
    x : numpy.ndarray
        Image in reduced coordinates (``model.coordinate_names``).
    jacobian : numpy.ndarray or None
        Jacobian of the map at the argument (reduced coordinates).
    t : float
        Duration of the phase (stance time for ``R1``, flight time for ``R2``, stride time for
        ``R``).
    residual : float
        Event residual re-evaluated at the event (``zeta^2 - 1`` for stance, ``h_2`` for
        flight; the larger of the two for ``R``).
    """

    x: np.ndarray
    jacobian: np.ndarray | None
    t: float
    residual: float
    phi: float | None = None


@dataclass(frozen=True)
class FastBatch:
    """A map evaluated on a batch of states (rows).  Failed rows are ``NaN``.

    Attributes
    ----------
    x : numpy.ndarray, shape (B, n)
    jacobian : numpy.ndarray, shape (B, n, n), or None
    t : numpy.ndarray, shape (B,)
    status : tuple of str
        ``"ok"`` or the :class:`~symfactor.symbolic.errors.SymfactorError` instance for that row (re-raisable).
    """

    x: np.ndarray
    jacobian: np.ndarray | None
    t: np.ndarray
    status: tuple
    phi: np.ndarray | None = None
    liftoff: np.ndarray | None = None

    @property
    def ok(self) -> np.ndarray:
        return np.array([s == "ok" for s in self.status], dtype=bool)

    @property
    def forward(self) -> np.ndarray:
        """Rows whose stance ends moving forward past the toe (``y > 0`` and ``ydot > 0`` at
        liftoff), i.e. a running stride rather than a bounce back (needs ``liftoff``)."""
        if self.liftoff is None:
            return self.ok
        iyd = self.liftoff.shape[1] // 2  # full state (q, qd) with y first in q
        with np.errstate(invalid="ignore"):
            return self.ok & (self.liftoff[:, 0] > 0) & (self.liftoff[:, iyd] > 0)


@dataclass(frozen=True)
class FastOrbit:
    """Iterates of ``R``: ``points[0]`` is the start; ``status`` ``"ok"`` or ``"fell"``."""

    points: np.ndarray
    status: str
    message: str


@dataclass(frozen=True)
class FastFixedPoint:
    """A fixed point of ``R`` found by Newton's method in double precision."""

    x: np.ndarray
    residual: float
    iterations: int
    jacobian: np.ndarray
    eigenvalues: np.ndarray
    det: float
    stability: str
    symmetric: bool
    R1_eigenvalues: np.ndarray
    eigen_stability: str = ""


# ============================================================================ compiled model
def float_stance_model(model: SlipModel) -> tuple:
    """The stance tapes of ``model`` compiled for the float64 kernels (:mod:`.float_stance`): ``(MI, MF, callbacks)``.

    The same tapes as the MPFR path (:mod:`symfactor.numeric.stance`): the stance field with
    the liftoff function as auxiliary output (``S``); the field with the liftoff function and
    the non-constant entries of ``D_x f`` (eq. (13)'s Jacobian, block form with the Hessian of
    ``V``) as auxiliary outputs (``J``, for the variational equations); the field and the event
    gradient as maps (``F``, ``G``); the sparsity of ``D_x f``; the index of ``z``.  Cached per model.
    """
    byid = _BY_ID.get(id(model))
    if byid is not None and byid[0]() is model:  # skip the SymPy printing of the key
        return byid[1]
    key = repr(model)
    hit = _MODELS.get(key)
    if hit is not None:
        _remember(model, hit)
        return hit
    X = list(model.state)
    n = len(X)
    f = list(model.stance_field())
    g = LIFTOFF.function
    J = _field_jacobian(model)
    entries, jx = [], []
    for i in range(n):
        for j in range(n):
            e = J[i, j]
            if e == 0:
                continue
            if not (e.free_symbols & set(X)):
                entries.append((i, j, -1, float(sp.N(e, 30))))
            else:
                if e not in jx:
                    jx.append(e)
                entries.append((i, j, jx.index(e) + 1, 0.0))
    S = cached_tape((key, "stance"), lambda: compile_tape(f, X, mode="ode", aux=[g]))
    Jt = cached_tape((key, "stance+Df"), lambda: compile_tape(f, X, mode="ode", aux=[g] + jx))
    F = cached_tape((key, "field"), lambda: compile_tape(f, X, mode="map"))
    G = cached_tape((key, "event-grad", str(g)), lambda: compile_tape([sp.diff(g, s) for s in X], X, mode="map"))
    cb = callbacks([("series_state", codegen_float.emit_ode_series(S, "series_state"), codegen_float.ODE_SIGNATURE),
                    ("series_jac", codegen_float.emit_ode_series(Jt, "series_jac"), codegen_float.ODE_SIGNATURE),
                    ("field", codegen_float.emit_map_eval(F, "field"), codegen_float.MAP_SIGNATURE),
                    ("event_grad", codegen_float.emit_map_eval(G, "event_grad"), codegen_float.MAP_SIGNATURE)])
    rows = [-1 if k < 0 else int(Jt.aux[k]) for _i, _j, k, _c in entries]
    consts = [[e[3] for e in entries]] + [codegen_float.float_constants(tp) for tp in (S, Jt, F, G)]
    offsets = np.cumsum([0] + [len(c) for c in consts])
    header = [cb["series_state"][0], cb["series_jac"][0], cb["field"][0], cb["event_grad"][0],
              S.aux[0], S.n_nodes, Jt.aux[0], Jt.n_nodes, X.index(z_sym), n, len(entries), offsets[0]]
    for k in range(1, 5):
        header += [offsets[k], len(consts[k])]
    MI = np.array(header + [e[0] for e in entries] + [e[1] for e in entries] + rows, dtype=np.int64)
    MF = np.array([v for c in consts for v in c] or [0.0], dtype=np.float64)
    M = (MI, MF, cb)  # cb keeps the compiled callbacks (and so their addresses) alive
    if len(_MODELS) > 64:
        _MODELS.clear()
    _MODELS[key] = M
    _remember(model, M)
    return M


_MODELS: dict = {}
_BY_ID: dict = {}


def _remember(model, M):
    import weakref

    if len(_BY_ID) > 64:
        _BY_ID.clear()
    _BY_ID[id(model)] = (weakref.ref(model), M)


@dataclass(frozen=True)
class FloatPolicy:
    """A policy compiled for the float64 flight kernels (:mod:`.float_flight`).

    Attributes
    ----------
    address : numpy.ndarray of int64
        Addresses of the C callbacks ``(t, x0..., p...) -> phi``, ``-> dphi/dt`` and
        ``-> (phi, dphi/dt, dphi/dx0...)``, then two flags: ``phi`` is total in ``t`` (only
        operations defined for every finite argument act on ``t``-dependent values), and
        ``dphi/dt`` does not depend on ``t`` (:mod:`.float_flight`).
    K : tuple of numpy.ndarray
        The tapes' constants.
    P : numpy.ndarray
        Parameter values, in the order of ``parameters``.
    parameters : tuple of str
    active_after : str
    name : str
    keep : object
        The compiled callback (keeps ``address`` valid).
    """

    address: np.ndarray
    K: tuple
    P: np.ndarray
    parameters: tuple
    active_after: str
    name: str
    keep: object = None


def float_policy(model: SlipModel, policy: Policy) -> FloatPolicy | None:
    """``policy`` on ``model`` compiled for the float64 flight kernels, or None if the tape compiler
    does not support its expression (the caller then lambdifies).

    The tape is built from ``policy.expr`` with the parameters (and ``E0``) as *inputs*, so it is
    cached per expression and reused for every parameter value (a sweep).

    Raises
    ------
    InvalidPolicy
        Undefined functions (an arbitrary profile), a parameter without a value, or a 3DoF
        variable with a 2DoF model.
    """
    expr = policy.expr
    lift = tuple(model.liftoff)
    key = (expr, lift)
    hit = _POLICIES.get(key)
    if hit is None:
        hit = _compile_policy(expr, lift, policy.name or str(expr))
        if len(_POLICIES) > 256:
            _POLICIES.clear()
        _POLICIES[key] = hit
    psyms, error, address, K, keep = hit
    if error is not None:
        raise InvalidPolicy(error)
    values = dict(policy.params)
    values.setdefault("E0", model.E0)
    missing = [s.name for s in psyms if s.name not in values]
    if missing:
        raise InvalidPolicy(f"policy {policy.name or expr}: no value for parameter(s) {missing}; "
                            "give them with --param NAME=VALUE")
    if address is None:
        return None
    P = np.array([_float(values[s.name]) for s in psyms], dtype=np.float64)
    return FloatPolicy(address, K, P, tuple(s.name for s in psyms), policy.active_after, policy.name or str(expr), keep)


def _compile_policy(expr, lift, name):
    """``(parameter symbols, error message or None, address, constants, callback)`` for a policy expression."""
    undef = expr.atoms(sp.core.function.AppliedUndef)
    if undef:
        return ((), f"policy {name} contains the undefined function(s) {sorted(map(str, undef))}; the "
                "double-precision path needs a concrete profile (give an expression in t, or a NumericPolicy)",
                None, None, None)
    variables = set(POLICY_VARIABLES.values())
    psyms = tuple(sorted((s for s in expr.free_symbols if s not in variables), key=lambda s: s.name))
    if expr.free_symbols & (variables - set(lift) - {t_sym}):
        return (psyms, f"policy {name} uses theta0/thetad0 but the 2DoF model has no pitch", None, None, None)
    inputs = (t_sym, *lift, *psyms)
    dt = sp.diff(expr, t_sym)
    try:
        tapes = [compile_tape([expr], inputs, mode="map"), compile_tape([dt], inputs, mode="map"),
                 compile_tape([expr, dt] + [sp.diff(expr, v) for v in lift], inputs, mode="map")]
    except InvalidExpression:
        return (psyms, None, None, None, None)
    names = ("policy_phi", "policy_rate", "policy_all")
    cb = callbacks([(nm, codegen_float.emit_map_eval(tp, nm), codegen_float.MAP_SIGNATURE) for nm, tp in zip(names, tapes)],
                   "policy")
    flags = np.array([_total_in_t(tapes[0]), not dt.has(t_sym)], dtype=np.int64)
    address = np.array([cb[nm][0] for nm in names] + list(flags), dtype=np.int64)
    K = tuple(np.array(codegen_float.float_constants(tp), dtype=np.float64) for tp in tapes)
    return (psyms, None, address, K, cb)


#: Tape operations defined (finite) for every finite argument.
_TOTAL_OPS = frozenset({"const", "add", "sub", "neg", "cadd", "cmul", "mul", "sincos", "dlist"})


def _total_in_t(tape) -> bool:
    """Every operation of ``tape`` on a value that depends on ``t`` (input 0) is total (no
    division, root, logarithm, power...): a leg angle finite at one ``t`` is finite at every ``t``."""
    dep = {0}
    for op in tape.ops:
        if any(a in dep for a in op.args):
            if op.kind not in _TOTAL_OPS:
                return False
            dep.add(op.out)
            if op.kind == "sincos":
                dep.add(op.out + 1)
    return True


def _float(v) -> float:
    """The double nearest to an exact SymPy number (cached: sweeps repeat values)."""
    f = _FLOATS.get(v)
    if f is None:
        f = float(sp.N(v, 30))
        if len(_FLOATS) > 100_000:
            _FLOATS.clear()
        _FLOATS[v] = f
    return f


_FLOATS: dict = {}
_POLICIES: dict = {}
_POTENTIALS: dict = {}


def _potential(model: SlipModel):
    """``V(y, z[, theta])`` of ``model`` lambdified (numpy), cached per model."""
    import weakref

    hit = _POTENTIALS.get(id(model))
    if hit is not None and hit[0]() is model:
        return hit[1]
    f = sp.lambdify(model.configuration, model.V, "numpy")
    if len(_POTENTIALS) > 64:
        _POTENTIALS.clear()
    _POTENTIALS[id(model)] = (weakref.ref(model), f)
    return f


def _shape_data(model: SlipModel) -> dict:
    """:class:`FastReturnMap`'s attributes that depend on the model's shape only, cached per model."""
    import weakref

    hit = _SHAPES.get(id(model))
    if hit is not None and hit[0]() is model:
        return hit[1]
    G = np.diag(np.array(model.G_signs, dtype=float))
    fam = model.symmetric_family
    d = {"dof": model.dof, "n": model.section_dim, "N": model.state_dim, "E0": float(model.E0), "I": float(model.I),
         "_G": G, "_gsign": np.ascontiguousarray(np.diag(G)),
         "_Ghat_signs": np.array(model.G_hat_signs, dtype=float),
         # index of zd in the reduced state, and of (y, yd) in the full state
         "_izd": model.reduced.index(zd_sym), "_iyd": model.state.index(yd_sym), "_pi": list(model.reduced_index),
         # (index, mass) of the reduced velocities; (position, velocity) pairs of the reduced state
         "_masses": tuple((i, float(m)) for i, m in model.reduced_masses), "_pairs": model.reduced_pairs,
         # the symmetric-orbit family: its coordinates' indices in the full state, and their masses
         "_family": [model.state.index(c) for c in fam],
         "_family_masses": tuple((k, float(m)) for k, c in enumerate(fam)
                                 for v, m in zip(model.velocities, model.masses) if v == c)}
    if len(_SHAPES) > 64:
        _SHAPES.clear()
    _SHAPES[id(model)] = (weakref.ref(model), d)
    return d


_SHAPES: dict = {}
#: :meth:`FastReturnMap.symmetric_family` per (model, heights, grading, bisection): policy-independent.
_FAMILIES: dict = {}


def _flight_error(code, x0, info, name, active_after):
    """The library exception for a flight kernel status code (:mod:`.float_flight`)."""
    x0 = [float(v) for v in x0]
    i0, i1, i2, i3 = (float(v) for v in info)
    if code == ff.FSTATUS_Z0:
        return InvalidState(f"liftoff state x0={x0}: z0={i0!r} <= 0, expected the COM above ground")
    if code == ff.FSTATUS_PHI0:
        return InvalidPolicy(f"policy {name}: leg angle not finite at t = {i0} for liftoff state {x0}")
    if code == ff.FSTATUS_BELOW:
        when = "at liftoff" if i0 == 0.0 else f"when the policy becomes active at the apex t_A = {i0!r}"
        return NoTouchdown(
            f"toe below the ground {when}: h2 = z - cos(phi) = {i1!r} < 0 for liftoff state "
            f"{x0} (policy {name}); the leg cannot be placed", t_max=i2, state=x0)
    if code == ff.FSTATUS_NOT_FINITE:
        return InvalidPolicy(f"policy {name}: leg angle not finite at t = {i0!r} for liftoff state {x0}")
    if code == ff.FSTATUS_NEVER:
        return NoTouchdown(
            f"policy {name}: the toe never reaches the ground before the COM would hit it "
            f"(t in ({i0!r}, {i1!r}]) for liftoff state x0={x0}", t_max=i1, state=x0)
    if code == ff.FSTATUS_INTO:
        return NoTouchdown(f"the toe moves into the ground at t = {i0!r} (h2 = {i1!r}, dh2/dt = {i2!r}) "
                           f"for liftoff state {x0}", t_max=i3, state=x0)
    if code == ff.FSTATUS_TANGENTIAL:
        return NoConvergence("touchdown time (tangential touchdown, dh2/dt = 0)", i0, 0.0,
                             hint="the implicit-function theorem does not apply here")
    if code == ff.FSTATUS_BRENT:
        return NoConvergence(f"touchdown time (Brent's method on h2 in [{i0!r}, {i1!r}])", float("nan"), 1e-15,
                             hint="no sign change of h2 in the bracket, or no convergence in 200 iterations")
    return InvalidState(f"float64 flight kernel status {code} for liftoff state {x0}")  # pragma: no cover


# ============================================================================ the map

class FastReturnMap:
    """Return map ``R = R2 o R1`` (eq. (24)) of a SLIP model and policy, in double precision.

    Parameters
    ----------
    model : SlipModel
        2DoF or 3DoF model (Section 2.4).
    policy : Policy or NumericPolicy
        Leg-angle policy :math:`\\phi(t, x_0)` (eq. (19)).

    Notes
    -----
    Coordinates are the reduced touchdown coordinates ``model.coordinate_names``:
    ``(z, zd)`` or ``(z, theta, zd, thetad)``.  Agreement with the high-precision path is
    tested to ``1e-13`` (states and Jacobians, 2DoF and 3DoF, against dps 30).

    Examples
    --------
    >>> from symfactor.symbolic.models import slip2d
    >>> from symfactor.symbolic.policy import rhex
    >>> import sympy as sp
    >>> fm = FastReturnMap(slip2d(), rhex(14, 1, sp.pi))
    >>> fp = fm.fixed_point()
    >>> round(float(fp.x[0]), 4)
    0.8772
    """

    def __init__(self, model: SlipModel, policy: Policy | NumericPolicy):
        if not isinstance(model, SlipModel):
            raise InvalidParameter("model", type(model).__name__, "a SlipModel (slip2d(), slip3d(), ...)")
        self._flight = None
        if isinstance(policy, Policy):
            self._flight = float_policy(model, policy)
            npol = _lambdify_policy(model, policy) if self._flight is None else None
        elif isinstance(policy, NumericPolicy):
            npol = policy
        else:
            raise InvalidParameter("policy", type(policy).__name__, "a Policy or a NumericPolicy")
        self.model = model
        self.policy = policy
        self._npol = npol
        self._stance = float_stance_model(model)
        # the model's shape data (SymPy matrices behind them: cached per model, a sweep builds a map per grid point)
        self.__dict__.update(_shape_data(model))

    def __repr__(self) -> str:
        return f"FastReturnMap({self.model!r}, {self._flight.name if self._npol is None else self._npol.name})"

    @property
    def _pol(self) -> NumericPolicy:
        """The policy as numpy callables (lambdified on first use where the kernels serve the flight)."""
        if self._npol is None:
            self._npol = _lambdify_policy(self.model, self.policy)
        return self._npol

    def _phi(self, T, X0) -> np.ndarray:
        """The leg angle ``phi(T[b], X0[b])`` for rows of reduced liftoff states."""
        T = np.ascontiguousarray(np.atleast_1d(np.asarray(T, dtype=float)))
        X0 = np.ascontiguousarray(np.atleast_2d(np.asarray(X0, dtype=float)))
        if self._flight is None:
            return np.array([float(self._pol.phi(tt, x0)) for tt, x0 in zip(T, X0)])
        out = np.empty(T.shape[0])
        fp = self._flight
        flight_kernels().phi_batch(T, X0, fp.address, fp.K, fp.P, out)
        return out

    def _flight_batch(self, X, jac, gsign):
        """The flight kernel on rows ``X`` (``x0 = X * gsign``): ``(x, DF, RES, status)``."""
        X = np.ascontiguousarray(X, dtype=float)
        B, n = X.shape
        fp = self._flight
        XE = np.full((B, n), np.nan)
        DF = np.full((B, n, n) if jac else (B, 0, 0), np.nan)
        RES = np.full((B, 3), np.nan)
        INFO = np.zeros((B, 4))
        ST = np.empty(B, dtype=np.int64)
        flight_kernels().flight_batch(X, bool(jac), fp.active_after == "apex", gsign, fp.address, fp.K, fp.P,
                                       XE, DF, RES, INFO, ST)
        status = ["ok"] * B
        for b in np.nonzero(ST)[0]:
            XE[b] = np.nan
            RES[b] = np.nan
            if jac:
                DF[b] = np.nan
            status[b] = ("not evaluated (input not finite)" if ST[b] == ff.FSTATUS_INPUT else
                         _flight_error(int(ST[b]), X[b] * gsign, INFO[b], fp.name, fp.active_after))
        return XE, (DF if jac else None), RES, status

    # ------------------------------------------------------------------ input checks
    def _as_state(self, x, name="x") -> np.ndarray:
        try:
            arr = np.asarray(x, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidParameter(name, x, f"{self.n} numbers {self.model.coordinate_names}") from exc
        if arr.shape != (self.n,):
            raise InvalidParameter(name, x, f"{self.n} numbers {self.model.coordinate_names}")
        if not np.all(np.isfinite(arr)):
            raise InvalidParameter(name, x, "finite numbers")
        return arr

    def _as_batch(self, X, name="X") -> np.ndarray:
        arr = np.asarray(X, dtype=float)
        if arr.ndim == 1 and arr.shape == (self.n,):
            arr = arr[None, :]
        if arr.ndim != 2 or arr.shape[1] != self.n:
            raise InvalidParameter(name, f"array of shape {arr.shape}", f"shape (B, {self.n}) of states {self.model.coordinate_names}")
        return arr

    # ------------------------------------------------------------------ section maps
    def G(self, x) -> np.ndarray:
        """Reduced time-reversal symmetry ``G`` (``diag(1, -1)`` / ``diag(1, -1, -1, 1)``)."""
        return np.asarray(x, dtype=float) @ self._G

    def ydot_squared(self, X) -> np.ndarray:
        """``ydot^2 = 2(E0 - z) - zd^2 - I thetad^2`` on the touchdown section (V = 0 there, P3)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        val = 2.0 * (self.E0 - X[:, 0])
        for i, m in self._masses:
            val = val - m * X[:, i] ** 2
        return val

    def Sigma(self, X) -> np.ndarray:
        """Lift (23) of reduced touchdown states (rows) to full states (rows).

        ``y = -sqrt(1 - z^2)``, ``ydot = +sqrt(ydot^2)``.  Raises for a single state outside the
        domain; for batches use :meth:`_sigma_batch`.
        """
        X = np.asarray(X, dtype=float)
        single = X.ndim == 1
        full, status = self._sigma_batch(np.atleast_2d(X))
        if single and status[0] != "ok":
            raise status[0]
        return full[0] if single else full

    def _sigma_batch(self, X):
        B = X.shape[0]
        z = X[:, 0]
        yd2 = self.ydot_squared(X)
        status = []
        for b in range(B):
            if not (0.0 < z[b] < 1.0):
                status.append(InvalidState(
                    f"touchdown state {X[b].tolist()}: z = {float(z[b])!r} outside (0, 1); on the section "
                    "(20) y = -sqrt(1 - z^2) needs 0 < z < 1"))
            elif not yd2[b] > 0.0:
                status.append(EnergyTooLow(self.E0, X[b].tolist(), float(yd2[b])))
            else:
                status.append("ok")
        with np.errstate(invalid="ignore"):
            y = -np.sqrt(1.0 - z**2)
            yd = np.sqrt(yd2)
        full = np.empty((B, self.N))
        full[:, self._pi] = X
        full[:, 0] = y
        full[:, self._iyd] = yd
        return full, status

    def _dSigma(self, X, full):
        """Jacobian of Sigma (rows of full-state x reduced), batch (B, N, n)."""
        B = X.shape[0]
        J = np.zeros((B, self.N, self.n))
        z = X[:, 0]
        y = full[:, 0]
        yd = full[:, self._iyd]
        J[:, 0, 0] = -z / y  # d(-sqrt(1-z^2))/dz = z/sqrt(1-z^2) = -z/y
        J[:, self._pi, range(self.n)] = 1.0  # the reduced coordinates are copied
        # ydot = sqrt(2(E0 - z) - sum m v^2): d/dz = -1/ydot, d/dv = -m v/ydot
        J[:, self._iyd, 0] = -1.0 / yd
        for i, m in self._masses:
            J[:, self._iyd, i] = -m * X[:, i] / yd
        return J

    def Pi(self, xhat) -> np.ndarray:
        """Projection of full states onto reduced coordinates."""
        xhat = np.asarray(xhat, dtype=float)
        return xhat[..., self._pi]

    def _Ghat(self):
        return np.diag(self._Ghat_signs)

    # ------------------------------------------------------------------ stance
    def stance_batch(self, Xhat0, *, jacobian=False, t_max=_T_MAX_STANCE):
        """Integrate the stance field (13) from full states (rows) until liftoff.

        Returns
        -------
        (t, xhat, DF, status) : arrays ``(B,)``, ``(B, N)``, ``(B, N, N)`` or None, list
            ``DF`` is the stance-map Jacobian with the event-time correction.
        """
        return _integrate_stance(self._stance, np.asarray(Xhat0, dtype=float), jacobian, t_max)

    def stance(self, xhat0, *, jacobian=False, t_max=_T_MAX_STANCE):
        """Single-state version of :meth:`stance_batch`; raises on failure.

        Returns ``(t, xhat, DF)``.
        """
        return stance_float64(self.model, xhat0, jacobian=jacobian, t_max=t_max)

    # ------------------------------------------------------------------ R1
    def R1_batch(self, X, jacobian=False) -> FastBatch:
        """Stance factor :math:`R_1 = \\Pi\\hat G\\hat F_1\\Sigma` (24) on a batch of states (one kernel call:
        :func:`symfactor.numeric.float_stance.reduced_stance_batch`)."""
        X = np.ascontiguousarray(self._as_batch(X))
        B = X.shape[0]
        xs, J, lift, RES, ST = self._r1_raw(X, jacobian)
        ts = RES[:, 0].copy()
        status = ["ok"] * B
        for b in np.nonzero(ST)[0]:
            ts[b] = np.nan
            xs[b] = np.nan
            lift[b] = np.nan
            if jacobian:
                J[b] = np.nan
            code = int(ST[b])
            if code == fs.STATUS_SIGMA_Z:
                status[b] = InvalidState(
                    f"touchdown state {X[b].tolist()}: z = {float(X[b, 0])!r} outside (0, 1); on the section "
                    "(20) y = -sqrt(1 - z^2) needs 0 < z < 1")
            elif code == fs.STATUS_ENERGY:
                status[b] = EnergyTooLow(self.E0, X[b].tolist(), float(RES[b, 1]))
            else:
                full, _ = self._sigma_batch(X[b:b + 1])
                status[b] = _status_error(code, full[0], RES[b], _T_MAX_STANCE)
        return FastBatch(xs, J if jacobian else None, ts, tuple(status), None, lift)

    def _r1_raw(self, X, jacobian):
        """The stance kernel on C-contiguous rows ``X``: ``(x, J, liftoff, RES, status codes)``."""
        B, n = X.shape
        xs = np.full((B, n), np.nan)
        J = np.full((B, n, n) if jacobian else (B, 0, 0), np.nan)
        lift = np.full((B, self.N), np.nan)
        RES = np.empty((B, 3))
        ST = np.empty(B, dtype=np.int64)
        kern = stance_kernels()
        kern.reduced_stance_batch(X, bool(jacobian), _T_MAX_STANCE, ORDER, self._stance[0], self._stance[1],
                                  self.E0, self.I, xs, J, lift, RES, ST)
        return xs, J, lift, RES, ST

    def R1(self, x, jacobian=False) -> FastStep:
        """Stance factor :math:`R_1` (eq. (24)) on one state; raises on failure."""
        x = self._as_state(x)
        r = self.R1_batch(x[None, :], jacobian)
        _raise(r.status[0])
        lo = r.liftoff[0]
        res = float(lo[0] ** 2 + lo[1] ** 2 - 1.0)  # event residual zeta^2 - 1, re-evaluated at liftoff
        return FastStep(r.x[0], r.jacobian[0] if jacobian else None, float(r.t[0]), res)

    # ------------------------------------------------------------------ flight
    def touchdown(self, x0, jacobian=False):
        """Flight from the reduced liftoff state ``x0`` to touchdown (eqs. (17), (19)).

        Returns
        -------
        (t, x, DF2, residual, phi)
            Flight time, touchdown state (reduced), Jacobian of :math:`F_2` (or None), the
            residual :math:`h_2` at the touchdown time and the leg angle there (``sin(phi) < 0``:
            COM behind the new toe, on the section (20)).

        Raises
        ------
        NoTouchdown
            If the toe is below the ground when the policy becomes active.
        """
        x0 = self._as_state(x0, "x0")
        if self._flight is not None:
            x, J, RES, st = self._flight_batch(x0[None, :], jacobian, np.ones(self.n))
            _raise(st[0])
            return float(RES[0, 0]), x[0], (J[0] if jacobian else None), float(RES[0, 1]), float(RES[0, 2])
        pol = self._pol
        z0, zd0 = x0[0], x0[self._izd]
        if not z0 > 0.0:
            raise InvalidState(f"liftoff state x0={x0.tolist()}: z0={float(z0)!r} <= 0, expected the COM above ground")
        t0 = max(0.0, zd0) if pol.active_after == "apex" else 0.0
        t_end = zd0 + math.sqrt(zd0 * zd0 + 2.0 * z0)  # the COM would reach z = 0

        def h2(tt):
            tt = np.asarray(tt, dtype=float)
            return z0 + zd0 * tt - 0.5 * tt * tt - np.cos(pol.phi(tt, x0))

        def dh2(tt):
            tt = np.asarray(tt, dtype=float)
            return zd0 - tt + np.sin(pol.phi(tt, x0)) * pol.dphi_dt(tt, x0)

        coarse = np.linspace(t0, t_end, 257)
        with np.errstate(all="ignore"):
            rate = np.nanmax(np.abs(pol.dphi_dt(coarse, x0))) if coarse.size else 0.0
            if not np.isfinite(rate):
                rate = 0.0
            dt = min(0.01, 0.1 / rate) if rate > 0 else 0.01
            npts = int(min(2_000_000, max(257, math.ceil((t_end - t0) / dt) + 1)))
            grid = np.linspace(t0, t_end, npts)
            h = h2(grid)
        scale = 1.0 + abs(z0)
        if not np.isfinite(h[0]):
            raise InvalidPolicy(f"policy {pol.name}: leg angle not finite at t = {t0} for liftoff state {x0.tolist()}")
        if h[0] < -1e-12 * scale:
            when = "at liftoff" if t0 == 0.0 else f"when the policy becomes active at the apex t_A = {float(t0)!r}"
            raise NoTouchdown(
                f"toe below the ground {when}: h2 = z - cos(phi) = {float(h[0])!r} < 0 for liftoff state "
                f"{x0.tolist()} (policy {pol.name}); the leg cannot be placed", t_max=t_end, state=x0.tolist())
        bad = ~np.isfinite(h)
        if bad.any():
            raise InvalidPolicy(f"policy {pol.name}: leg angle not finite at t = {float(grid[np.argmax(bad)])!r} for liftoff state {x0.tolist()}")
        neg = np.nonzero(h[1:] <= 0.0)[0]
        if neg.size == 0:
            raise NoTouchdown(
                f"policy {pol.name}: the toe never reaches the ground before the COM would hit it "
                f"(t in ({float(t0)!r}, {float(t_end)!r}]) for liftoff state x0={x0.tolist()}", t_max=t_end, state=x0.tolist())
        i = neg[0] + 1
        a, b = grid[i - 1], grid[i]
        if h[i] == 0.0:
            tt = b
        elif i - 1 == 0 and h[0] <= 1e-12 * scale and dh2(a) <= 0.0:
            raise NoTouchdown(f"the toe moves into the ground at t = {float(a)!r} (h2 = {float(h[0])!r}, dh2/dt = {float(dh2(a))!r}) "
                              f"for liftoff state {x0.tolist()}", t_max=t_end, state=x0.tolist())
        else:
            if h[i - 1] <= 0.0:  # touching at the start of the window: root strictly inside
                a = a + 1e-12 * max(1.0, abs(a))
            from scipy.optimize import brentq  # noqa: PLC0415 - imported only when this Python fallback runs (slow import)

            tt = brentq(lambda s: float(h2(s)), a, b, xtol=1e-15, rtol=8.9e-16, maxiter=200)
        # Newton polish
        for _ in range(3):
            d = float(dh2(tt))
            if d == 0.0:
                break
            step = float(h2(tt)) / d
            if not abs(step) < (b - a) + 1e-12:
                break
            tt -= step
            if abs(step) < 1e-17 * max(1.0, tt):
                break
        resid = float(h2(tt))
        # free flight (17) of the reduced state: positions q0 + qd0 t, gravity on z (index 0)
        x = x0.copy()
        for ip, iv in self._pairs:
            x[ip] = x0[ip] + x0[iv] * tt
        x[0] = x[0] - 0.5 * tt * tt
        x[self._izd] = zd0 - tt
        J = None
        if jacobian:
            ph = float(pol.phi(tt, x0))
            s = math.sin(ph)
            dpx = np.asarray(pol.dphi_dx0(tt, x0), dtype=float)
            ht = float(dh2(tt))
            if ht == 0.0:
                raise NoConvergence("touchdown time (tangential touchdown, dh2/dt = 0)", resid, 0.0,
                                    hint="the implicit-function theorem does not apply here")
            dFx = np.eye(self.n)
            dFt = np.zeros(self.n)
            for ip, iv in self._pairs:
                dFx[ip, iv] = tt
                dFt[ip] = x0[iv]
            dFt[0] = zd0 - tt
            dFt[self._izd] = -1.0
            hx = dFx[0] + s * dpx  # h2 = z(t) - cos(phi)
            grad_t = -hx / ht
            J = dFx + np.outer(dFt, grad_t)
        return tt, x, J, resid, float(pol.phi(tt, x0))

    def R2(self, x, jacobian=False) -> FastStep:
        """Flight factor :math:`R_2 = F_2\\circ G` (eq. (24)) on one state."""
        x = self._as_state(x)
        if self._flight is not None:
            xt, J, RES, st = self._flight_batch(x[None, :], jacobian, self._gsign)
            _raise(st[0])
            return FastStep(xt[0], J[0] if jacobian else None, float(RES[0, 0]), float(RES[0, 1]), float(RES[0, 2]))
        tt, xt, J, res, ph = self.touchdown(self.G(x), jacobian)
        return FastStep(xt, (J @ self._G) if jacobian else None, tt, res, ph)

    def R2_batch(self, X, jacobian=False) -> FastBatch:
        """:meth:`R2` on a batch (one kernel call, or a loop over rows for a :class:`NumericPolicy`)."""
        X = self._as_batch(X)
        if self._flight is not None:
            xs, J, RES, st = self._flight_batch(X, jacobian, self._gsign)
            return FastBatch(xs, J, RES[:, 0].copy(), tuple(st), RES[:, 2].copy())
        B = X.shape[0]
        xs = np.full((B, self.n), np.nan)
        J = np.full((B, self.n, self.n), np.nan) if jacobian else None
        ts = np.full(B, np.nan)
        phis = np.full(B, np.nan)
        status = []
        for b in range(B):
            if not np.all(np.isfinite(X[b])):
                status.append("not evaluated (input not finite)")
                continue
            try:
                r = self.R2(X[b], jacobian)
            except SymfactorError as exc:
                status.append(exc)
                continue
            xs[b], ts[b], phis[b] = r.x, r.t, r.phi
            if jacobian:
                J[b] = r.jacobian
            status.append("ok")
        return FastBatch(xs, J, ts, tuple(status), phis)

    # ------------------------------------------------------------------ R
    def R_batch(self, X, jacobian=False) -> FastBatch:
        """Full return map :math:`R = R_2\\circ R_1` on a batch of states."""
        r1 = self.R1_batch(X, jacobian)
        r2 = self.R2_batch(np.where(np.isfinite(r1.x), r1.x, np.nan), jacobian)
        status = tuple(s1 if s1 != "ok" else s2 for s1, s2 in zip(r1.status, r2.status))
        J = np.einsum("bij,bjk->bik", r2.jacobian, r1.jacobian) if jacobian else None
        ok = np.array([s == "ok" for s in status])
        x = np.where(ok[:, None], r2.x, np.nan)
        return FastBatch(x, J, r1.t + r2.t, status, r2.phi, r1.liftoff)

    def R(self, x, jacobian=False) -> FastStep:
        """Full return map :math:`R = R_2\\circ R_1` (eq. (24)) on one state; raises on failure."""
        if self._flight is not None:  # both kernels, without the per-factor result objects
            x = self._as_state(x)[None, :]
            xs, J1, lift, RES, ST = self._r1_raw(x, jacobian)
            if ST[0]:
                _raise(self.R1_batch(x).status[0])
            xe, J2, RES2, st = self._flight_batch(xs, jacobian, self._gsign)
            _raise(st[0])
            res1 = float(lift[0, 0] ** 2 + lift[0, 1] ** 2 - 1.0)
            return FastStep(xe[0], J2[0] @ J1[0] if jacobian else None, float(RES[0, 0]) + float(RES2[0, 0]),
                            max(abs(res1), abs(float(RES2[0, 1]))), float(RES2[0, 2]))
        a = self.R1(x, jacobian)
        b = self.R2(a.x, jacobian)
        J = b.jacobian @ a.jacobian if jacobian else None
        return FastStep(b.x, J, a.t + b.t, max(abs(a.residual), abs(b.residual)), b.phi)

    def jacobian(self, x) -> np.ndarray:
        """:math:`D_xR(x)` with event-time corrections in both phases."""
        return self.R(x, jacobian=True).jacobian

    def det_batch(self, X) -> np.ndarray:
        """``det D_x R`` on a batch of states (NaN where the map fails)."""
        r = self.R_batch(X, jacobian=True)
        return np.linalg.det(np.where(np.isfinite(r.jacobian), r.jacobian, 0.0)) * np.where(r.ok, 1.0, np.nan)

    # ------------------------------------------------------------------ apex (Appendix B)
    def apex(self, x) -> np.ndarray:
        """Apex coordinates :math:`T_A(x)` of Appendix B: ``(y_A, z_A)``.

        ``y_A = y_LO + ydot_LO zd_LO``, ``z_A = z_LO + zd_LO^2/2`` from the integrated liftoff
        state of the stance that starts at ``x`` (``y_LO < 0`` after a bounce), as
        :meth:`symfactor.numeric.return_map.ReturnMap.apex`.
        """
        x = self._as_state(x)
        r = self.R1_batch(x[None, :])
        _raise(r.status[0])
        lo = r.liftoff[0]  # full liftoff state (y, z, [theta,] yd, zd, [thetad])
        iyd, izd = self._iyd, self.model.state.index(zd_sym)
        if not lo[izd] > 0:
            raise InvalidState(f"liftoff state {lo.tolist()} has zd_LO = {float(lo[izd])!r} <= 0: the COM is not "
                               "rising at liftoff, so no apex follows it; expected zd_LO > 0 (t_apex = zd_LO)")
        return np.array([lo[0] + lo[iyd] * lo[izd], lo[1] + 0.5 * lo[izd] ** 2])

    # ------------------------------------------------------------------ orbits
    def orbit(self, x0, n: int) -> FastOrbit:
        """Iterate ``R`` ``n`` times from ``x0``, stopping with status ``"fell"`` on a fall.

        A fall is any failure of the map (COM at or below the ground, energy too low, no liftoff,
        no touchdown) or a touchdown off the Poincare section (20) (``sin(phi) >= 0``), as in
        :func:`symfactor.numeric.orbit.orbit`.
        """
        return self.orbits([x0], n)[0]

    def orbits(self, X0, n: int) -> list[FastOrbit]:
        """Iterate ``R`` from several starts at once (the stance is integrated as one batch)."""
        if not isinstance(n, (int, np.integer)) or n < 0:
            raise InvalidParameter("n", n, "a non-negative number of strides")
        X = self._as_batch(X0, "X0").copy()
        if X.shape[0] <= 4:  # few orbits: stride by stride per orbit (the same compiled integrator)
            return [self._orbit_scalar(x, n) for x in X]
        B = X.shape[0]
        pts = np.full((n + 1, B, self.n), np.nan)
        pts[0] = X
        alive = np.ones(B, bool)
        stopped = [None] * B
        for k in range(n):
            idx = np.nonzero(alive)[0]
            if idx.size == 0:
                break
            r = self.R_batch(X[idx])
            for j, b in enumerate(idx):
                s = r.status[j]
                if s == "ok" and not math.sin(r.phi[j]) < 0.0:
                    s = (f"touchdown off the Poincare section (20): the COM is not behind the new toe "
                         f"(sin(phi) = {math.sin(r.phi[j])!r} >= 0) at x = {r.x[j].tolist()}")
                if s != "ok":
                    alive[b] = False
                    stopped[b] = (k, f"stride {k + 1}: {s}")
                else:
                    X[b] = r.x[j]
                    pts[k + 1, b] = r.x[j]
        out = []
        for b in range(B):
            if stopped[b] is None:
                out.append(FastOrbit(pts[:, b].copy(), "ok", f"{n} strides"))
            else:
                k, msg = stopped[b]
                out.append(FastOrbit(pts[: k + 1, b].copy(), "fell", msg))
        return out

    def _orbit_scalar(self, x, n):
        pts = [np.array(x, dtype=float)]
        for k in range(n):
            try:
                r = self.R(pts[-1])
            except SymfactorError as exc:
                return FastOrbit(np.array(pts), "fell", f"stride {k + 1}: {exc}")
            if not math.sin(r.phi) < 0.0:
                return FastOrbit(np.array(pts), "fell",
                                 f"stride {k + 1}: touchdown off the Poincare section (20): the COM is not behind the "
                                 f"new toe (sin(phi) = {math.sin(r.phi)!r} >= 0) at x = {r.x.tolist()}")
            pts.append(r.x)
        return FastOrbit(np.array(pts), "ok", f"{n} strides")

    # ------------------------------------------------------------------ fixed points
    def _midstance_full(self, P):
        """Mid-stance states on ``Fix G-hat`` for rows ``P`` of the parameters
        ``model.symmetric_family`` (``z_m`` first), ``ydot_m = sqrt(ydot^2)`` from the energy
        (NaN where ``ydot^2 <= 0``); returns ``(full states, ydot^2)``."""
        zm = P[:, 0]
        Vf = _potential(self.model)
        full = np.zeros((P.shape[0], self.N))
        full[:, self._family] = P
        with np.errstate(invalid="ignore", divide="ignore"):
            V = np.broadcast_to(np.asarray(Vf(*(full[:, i] for i in range(self.N // 2))), dtype=float), zm.shape)
            yd2 = 2.0 * (self.E0 - zm - V)
            for k, m in self._family_masses:
                yd2 = yd2 - m * P[:, k] ** 2
            full[:, self._iyd] = np.sqrt(np.where(yd2 > 0, yd2, np.nan))
        return full, yd2

    def mid_stance_curve(self, z_mid) -> FastBatch:
        """Footnote 12: the set of all possible symmetric fixed points.

        Symmetric stance orbits cross ``Fix G-hat`` (``y = 0, zd = 0``, and ``theta = 0`` in
        3DoF) at mid-stance; at energy ``E0`` the parameters ``model.symmetric_family`` (the
        height ``z_m``, and the pitch rate in 3DoF) fix ``ydot_m`` there.  Integrating from there
        to liftoff and applying ``G`` gives the touchdown state of a fixed point of ``R1``.

        Parameters
        ----------
        z_mid : array_like, shape (B,) or (B, k)
            Mid-stance heights (a one-parameter family: the 2DoF curve) or rows of the ``k``
            family parameters.

        Returns
        -------
        FastBatch
            The touchdown states and twice the half-stance times.
        """
        P = np.asarray(z_mid, dtype=float)
        P = P.reshape(-1, 1) if P.ndim <= 1 else P
        if P.ndim != 2 or P.shape[1] != len(self._family):
            raise InvalidParameter("z_mid", f"array of shape {np.shape(z_mid)}",
                                   f"rows of the {len(self._family)} mid-stance parameters "
                                   f"{[str(c) for c in self.model.symmetric_family]}")
        zm = P[:, 0]
        full, yd2 = self._midstance_full(P)
        status = ["ok" if (0 < zm[i] < 1 and yd2[i] > 0) else
                  InvalidState(f"mid-stance height z_m = {float(zm[i])!r}: needs 0 < z_m < 1 and E0 - z_m - V > 0")
                  for i in range(zm.size)]
        idx = np.array([i for i, s in enumerate(status) if s == "ok"], dtype=int)
        xs = np.full((zm.size, self.n), np.nan)
        ts = np.full(zm.size, np.nan)
        if idx.size:
            t, xl, _, st = _integrate_stance(self._stance, full[idx], False, _T_MAX_STANCE)
            for k, i in enumerate(idx):
                status[i] = st[k]
                if st[k] == "ok":
                    xs[i] = xl[k, self._pi] * self._gsign
                    ts[i] = 2 * t[k]
        return FastBatch(xs, None, ts, tuple(status))

    def touchdown_condition(self, X, phi=None) -> np.ndarray:
        """The policy's symmetric-flight condition :math:`h_2(Gx, 2\\dot z_0)` on rows ``X`` of touchdown states.

        The liftoff state ``G x`` touches down exactly at the symmetric time ``2 zd0`` where it
        vanishes.  ``phi(T, X0)`` (rows of liftoff states) defaults to the map's policy.
        """
        X0 = self.G(np.atleast_2d(np.asarray(X, dtype=float)))
        ts = 2 * X0[:, self._izd]
        with np.errstate(invalid="ignore"):
            ph = self._phi(ts, X0) if phi is None else phi(ts, X0)
            return X0[:, 0] + X0[:, self._izd] * ts - 0.5 * ts * ts - np.cos(ph)

    def symmetric_family(self, z_mid=None, *, grade=SCAN_GRADE, bisect_dx=SCAN_BISECT_DX):
        """Every branch of the curve of symmetric stance orbits (:func:`.symmetric_family.family`;
        it depends on the model only, and is kept per model): default heights :data:`SCAN_Z_MID`,
        graded towards each branch end (:data:`SCAN_GRADE`) and bisected where it is steep
        (:data:`SCAN_BISECT_DX`)."""
        import weakref  # noqa: PLC0415

        from . import symmetric_family as sf  # noqa: PLC0415

        zm = SCAN_Z_MID if z_mid is None else np.asarray(z_mid, dtype=float)
        key = (id(self.model), zm.tobytes(), repr(grade), bisect_dx)
        hit = _FAMILIES.get(key)
        if hit is not None and hit[0]() is self.model:
            return hit[1]
        fam = sf.family(self, zm, grade=grade, bisect_dx=bisect_dx)
        if len(_FAMILIES) > 16:
            _FAMILIES.clear()
        _FAMILIES[key] = (weakref.ref(self.model), fam)
        return fam

    def symmetric_fixed_points(self, z_mid=None, *, family=None, condition=None, exact=True, ztol=1e-15,
                               screen=1e-9) -> list[np.ndarray]:
        """Symmetric fixed points: roots of ``R(x) = x`` on the family of symmetric stance orbits.

        The family's model-only conditions (every position but ``z`` symmetric at the flight
        apex: none in 2DoF, the pitch in 3DoF) cut it down to a curve, computed branch by branch
        (:meth:`symmetric_family`, or ``family`` if given); along every branch the sign changes of
        the policy's condition :meth:`touchdown_condition` (or ``condition``) are refined by the
        secant method kept inside the bracket, on the exact branch or (``exact=False``) on its
        cubic spline, to ``ztol`` in ``z_m``, and a root is kept if the flight ``R2`` moves it by at
        most ``screen`` (:func:`.symmetric_family.roots`).  The default heights are
        :data:`SCAN_Z_MID` (800 points on ``[0.005, 0.9995]``; the former 200 points on
        ``[0.5, 0.999]`` missed the fixed point at ``z_m ~ 0.509`` of (49) at ``k = 3/4``,
        ``omega = 14``).  One method for every family dimension: with no extra family parameter
        (2DoF) the model-only conditions are empty and each branch is a run of the footnote-12
        curve; in 3DoF the pitch condition is solved for ``thetad_m`` at every height.

        Returns
        -------
        list of ndarray
            Touchdown states, branch by branch in the order of ``z_m``.
        """
        from . import symmetric_family as sf  # noqa: PLC0415

        fam = self.symmetric_family(z_mid) if family is None else family
        return sf.roots(self, fam, self.touchdown_condition if condition is None else condition, exact=exact,
                        ztol=ztol, screen=screen)

    def symmetric_fixed_points_3d(self, z_mid=None) -> list[np.ndarray]:
        """The former name of :meth:`symmetric_fixed_points` (one method for every family dimension)."""
        return self.symmetric_fixed_points(z_mid)

    def _R_rows(self, X, jacobian):
        """:meth:`R` row by row in the ``evaluate`` form of :func:`~.float_newton.float_newton` (raises on failure)."""
        rs = [self.R(x, jacobian=jacobian) for x in X]
        return (np.array([r.x for r in rs]), np.array([r.jacobian for r in rs]) if jacobian else None,
                np.ones(len(rs), dtype=bool))

    def fixed_point(self, guess=None, *, tol=1e-13, max_iter=30) -> FastFixedPoint:
        """A fixed point of ``R`` by Newton's method with the exact Jacobian.

        Without ``guess`` the symmetric fixed point of :meth:`symmetric_fixed_points` with the least
        ``|zd|`` is used as the start.
        """
        if guess is None:
            roots = self.symmetric_fixed_points()
            if not roots:
                raise NoConvergence("symmetric fixed point search on the family of symmetric stance orbits",
                                    float("nan"), tol, hint="no symmetric fixed point found; give a guess")
            x = min(roots, key=lambda r: abs(r[self._izd]))
        else:
            x = self._as_state(guess, "guess")
        # the one float64 Newton (numeric/float_newton.py): one start, damped, failures raised
        nr = float_newton(self._R_rows, x, tol=tol, max_iter=max_iter, damped=True, errors="raise")
        x, res, it, J = nr.x[0], float(nr.residual[0]), int(nr.iterations[0]), nr.jacobian[0]
        if not nr.converged[0]:  # iterations used up: accepted within 1e3 * tol at the last iterate
            r = self.R(x, jacobian=True)
            res, it, J = float(np.max(np.abs(r.x - x))), max_iter, r.jacobian
            if not res <= 1e3 * tol:
                raise NoConvergence("Newton on R(x) = x (double precision)", res, tol, max_iter)
        ev = np.linalg.eigvals(J)
        det = float(np.linalg.det(J))
        m = np.max(np.abs(ev))
        eig = "asymptotically stable" if m < 1 - 1e-9 else ("unstable" if m > 1 + 1e-9 else "neutral")
        stab = "singular" if abs(det) < 1e-10 else eig
        try:
            sym = float(np.max(np.abs(self.R1(x).x - x))) < 1e-9
        except SymfactorError:
            sym = False
        ev1 = np.linalg.eigvals(self.R1(x, jacobian=True).jacobian)
        return FastFixedPoint(x, res, it, J, ev, det, stab, sym, ev1, eig)


def stance_float64(model: SlipModel, xhat0, *, jacobian=False, t_max=_T_MAX_STANCE):
    """The stance map :math:`\\hat F_1` in float64 from one full state (eq. (13) to liftoff).

    Returns
    -------
    (t, xhat, DF)
        Stance time, liftoff state, and the stance-map Jacobian with the event-time
        correction (``None`` unless ``jacobian``).

    Raises
    ------
    InvalidParameter, InvalidState, NoLiftoff, NoConvergence
        As :func:`symfactor.numeric.stance.integrate_stance`.
    """
    N = len(model.state)
    x = np.asarray(xhat0, dtype=float)
    if x.shape != (N,) or not np.all(np.isfinite(x)):
        raise InvalidParameter("xhat0", x.tolist(), f"{N} finite numbers {[str(s) for s in model.state]}")
    t, xs, DF, status = _integrate_stance(float_stance_model(model), x[None, :], jacobian, t_max)
    if status[0] != "ok":
        raise status[0]
    return float(t[0]), xs[0], (DF[0] if DF is not None else None)


def fast_map(model: SlipModel, policy) -> FastReturnMap:
    """Shorthand for :class:`FastReturnMap`."""
    return FastReturnMap(model, policy)



def _raise(status):
    if status == "ok":
        return
    if isinstance(status, BaseException):
        raise status
    raise InvalidState(str(status))


# ============================================================================ integrator
def _integrate_stance(model_data, X0, jac, t_max):
    """Batch stance integration to liftoff (float64 Taylor, :mod:`.float_stance`).

    Returns ``(t, xs, DF, status)``: arrays ``(B,)``, ``(B, N)``, ``(B, N, N)`` or None, and per
    row ``"ok"`` or the exception for that row.
    """
    X0 = np.asarray(X0, dtype=float)
    if X0.ndim == 1:
        X0 = X0[None, :]
    if not X0.flags.c_contiguous:
        X0 = np.ascontiguousarray(X0)
    B, n = X0.shape
    kern = stance_kernels()
    XE = np.empty((B, n))
    DF = np.empty((B, n, n) if jac else (B, 0, 0))
    RES = np.empty((B, 3))
    ST = np.empty(B, dtype=np.int64)
    kern.stance_batch(X0, bool(jac), float(t_max), ORDER, model_data[0], model_data[1], XE, DF, RES, ST)
    t = RES[:, 0].copy()
    bad = np.nonzero(ST)[0]
    status = ["ok"] * B
    for b in bad:
        t[b] = np.nan
        XE[b] = np.nan
        if jac:
            DF[b] = np.nan
        status[b] = _status_error(int(ST[b]), X0[b], RES[b], t_max)
    return t, XE, (DF if jac else None), status



#: Taylor order of the float64 stance integrator (Jorba-Zou for eps = 2^-52: ceil(-ln(eps)/2 + 1)).
ORDER = 20


def _status_error(code, x0, res, t_max):
    """The library exception for a kernel status code (:mod:`.float_stance`)."""
    x0 = [float(v) for v in x0]
    t, info = float(res[0]), float(res[1])
    if code == fs.STATUS_OUTSIDE:
        return InvalidState(f"stance start {x0}: leg longer than rest length (zeta^2 - 1 = {info!r} > {fs.TOL_SECTION})")
    if code == fs.STATUS_NOT_COMPRESSING:
        return InvalidState(
            f"touchdown state {x0}: the leg is not compressed at touchdown (first non-vanishing derivative of "
            f"zeta^2 - 1 is {info!r} >= 0; d(zeta^2)/dt = 2(y ydot + z zdot)); expected y < 0, ydot > 0 and zdot <= 0")
    if code == fs.STATUS_NO_LIFTOFF:
        return NoLiftoff(float(t_max), x0, "the leg did not return to rest length")
    if code == fs.STATUS_STEPS:
        return NoLiftoff(t, x0, f"more than {fs.MAX_STEPS} steps (step size collapsed: singular field?)")
    if code == fs.STATUS_NOT_FINITE:
        return NoLiftoff(t, x0, "stance field not finite (singular field, e.g. zeta -> 0)")
    if code == fs.STATUS_COLLAPSED:
        return InvalidState(f"leg collapsed: COM height z reaches 0 during stance near t = {t!r} (start {x0})")
    if code == fs.STATUS_INSIDE_GE_1:
        return InvalidState(f"leg length zeta >= 1 at t = {t!r} inside stance (start {x0})")
    if code == fs.STATUS_NEWTON:
        return NoConvergence("liftoff event time (Newton on the step polynomial, float64)", info, 0.0,
                             hint="the event polynomial is too flat; the leg may graze zeta = 1")
    if code == fs.STATUS_TANGENTIAL:
        return InvalidState(f"liftoff is tangential: grad(g) . f = {info!r} <= 0 at the event (start {x0})")
    return InvalidState(f"float64 stance kernel status {code} for start {x0}")  # pragma: no cover
