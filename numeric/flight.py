"""Flight phase: closed-form flow (17), touchdown event (19) and the flight map F2 with its
implicit-function Jacobian (Section 3.1.2).

The flight map acts on REDUCED liftoff coordinates ``x0 = (z0, zd0)`` (2DoF) or
``(z0, theta0, zd0, thetad0)`` (3DoF).  The flow (17) is

.. math::  z(t) = z_0 + \\dot z_0 t - t^2/2,\\quad \\dot z(t) = \\dot z_0 - t,\\quad
           \\theta(t) = \\theta_0 + \\dot\\theta_0 t,\\quad \\dot\\theta(t) = \\dot\\theta_0 .

The touchdown event is the FIRST ``t > 0`` with

.. math::  h_2(x_0, t) = z(t) - \\cos\\phi(t, x_0) = 0      \\qquad (19)

(for ``active_after="apex"`` policies the first root after the apex time
``t_A = max(0, zd0)``; before it the toe is held clear of the ground, as the paper assumes for
(44), (46), (47)).  Event rule: the search runs over ``(t_start, t_fall]`` with ``t_fall`` the
instant the COM would reach ``z = 0``; the first root is found by the one first-root service,
:func:`symfactor.numeric.first_root.first_root` (an interval-certified bracket for SymPy policies,
whose enclosures of ``h2`` and ``dh2/dt`` this module builds from the policy's interval version; a
double-precision scan with a spacing adapted to the policy's angular rate for callables, a
heuristic, stated as such; safeguarded Newton to working precision), and its residual is
verified here.  A root exactly at the starting instant is skipped by rule: only a sign change
strictly after it counts, and ``h2 = 0`` at liftoff with the toe moving down is
refused as "toe below ground".

The Jacobian of ``F2(x0) = f_2^{t(x0)}(x0)`` follows from the implicit-function theorem:

.. math::  \\nabla t = -\\nabla_{x_0} h_2 / \\partial_t h_2, \\qquad
           D F_2 = \\partial_{x_0} f_2^{t} + f_2(x(t))\\,\\nabla t ,

with ``\\nabla_{x0} h2 = \\partial_{x0} z(t) + \\sin\\phi\\,\\nabla_{x0}\\phi`` and
``\\partial_t h2 = \\dot z(t) + \\sin\\phi\\,\\partial_t\\phi``, using the policy's symbolic partial
derivatives (no finite differences).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import mpmath
import sympy as sp
from sympy.core.function import AppliedUndef
from mpmath import mp

from symfactor.symbolic.errors import InvalidParameter, InvalidPolicy, InvalidState, NoConvergence, NoTouchdown
from symfactor.symbolic.models import SlipModel, t as T_SYM
from symfactor.symbolic.policy import Policy

from ._util import check_dps, fmt_vector
from .first_root import IV_NAMESPACE, first_root
from .precision import CONVERSION_GUARD_DIGITS, MAP_GUARD_DIGITS

__all__ = [
    "FlightResult",
    "CompiledPolicy",
    "CallablePolicy",
    "compile_policy",
    "flight_flow",
    "touchdown",
    "h2",
    "to_mpf_vector",
]

#: The flight's one guard: it works at ``dps + MAP_GUARD_DIGITS`` (the map's guard, precision.py).  A
#: return map calls it with its REQUESTED dps, so inside the map it runs at the map's working precision.
_GUARD = MAP_GUARD_DIGITS


# ----------------------------------------------------------------------------- helpers
def to_mpf_vector(x, n: int, name: str = "x") -> tuple:
    """Convert a sequence of numbers/strings to a tuple of ``n`` mpf at the current precision.

    Raises
    ------
    InvalidParameter
        Wrong length, non-numeric or non-finite entries.
    """
    try:
        vals = list(x)
    except TypeError:
        raise InvalidParameter(name, x, f"a sequence of {n} real numbers") from None
    if len(vals) != n:
        raise InvalidParameter(name, x, f"a sequence of {n} real numbers (received {len(vals)})")
    out = []
    for v in vals:
        try:
            if isinstance(v, sp.Basic):
                v = sp.N(v, mp.dps + CONVERSION_GUARD_DIGITS)
                v = mpmath.mpf(str(v))
            else:
                v = mpmath.mpf(v)
        except (TypeError, ValueError, ArithmeticError):  # mpmath.mpf("1/0") raises ZeroDivisionError
            raise InvalidParameter(name, x, f"{n} real numbers; {v!r} is not a real number") from None
        if not mpmath.isfinite(v):
            raise InvalidParameter(name, x, f"{n} finite real numbers")
        out.append(v)
    return tuple(out)


def _real(value, what: str, t, x0):
    """Return ``value`` as mpf; refuse complex results (e.g. acos of an argument > 1)."""
    if isinstance(value, mpmath.mpc):
        if abs(value.imag) > mpmath.mpf(10) ** (-mp.dps + 3) * max(1, abs(value.real)):
            raise InvalidPolicy(
                f"{what} is not real at t={mpmath.nstr(t, 8)}, x0={[mpmath.nstr(v, 8) for v in x0]}: "
                f"{mpmath.nstr(value, 8)}; the policy is undefined there (e.g. acos/asin/sqrt outside "
                "their domain)"
            )
        return value.real
    return mpmath.mpf(value)


# ----------------------------------------------------------------------------- policies
@dataclass(frozen=True)
class CallablePolicy:
    """A leg-angle policy given as Python callables instead of a SymPy expression.

    Parameters
    ----------
    phi : callable ``phi(t, x0) -> angle``
        Evaluated with mpf arguments (``x0`` a tuple in reduced order) at the working
        precision; must return an mpf accurate to that precision (and may be called with floats
        during bracketing).
    dphi_dt : callable ``(t, x0) -> d phi / dt``
        Exact partial derivative in time (no finite differences are taken by symfactor).
    dphi_dx0 : callable ``(t, x0) -> sequence``
        Exact partial derivatives with respect to the reduced liftoff coordinates, in the order
        of ``x0``.
    active_after : {"liftoff", "apex"}
    max_rate : float, optional
        An upper bound of ``|d phi/dt|`` on the flight interval; sets the bracketing grid.
    name : str
    """

    phi: Callable
    dphi_dt: Callable
    dphi_dx0: Callable
    active_after: str = "liftoff"
    max_rate: float | None = None
    name: str = "callable policy"

    def __post_init__(self):
        for attr in ("phi", "dphi_dt", "dphi_dx0"):
            if not callable(getattr(self, attr)):
                raise InvalidParameter(attr, getattr(self, attr), "a callable (t, x0) -> value")
        if self.active_after not in ("liftoff", "apex"):
            raise InvalidParameter("active_after", self.active_after, "'liftoff' or 'apex'")


@dataclass(frozen=True)
class CompiledPolicy:
    """A policy bound to a model and compiled to mpmath (and float) functions, once.

    Attributes
    ----------
    phi, dphi_dt, dphi_dx0 : callables on ``(t, *x0)``
    phi_float, dphi_dt_float : float versions for bracketing (``None`` if not available)
    phi_iv, dphi_dt_iv : interval versions (``mpmath.iv``) for the rigorous first-root search
        (``None`` for callables or functions without an interval version)
    active_after : str
    name : str
    expr : sympy.Expr or None
        The bound expression (None for callables).
    """

    phi: Callable
    dphi_dt: Callable
    dphi_dx0: Callable
    phi_float: Callable | None
    dphi_dt_float: Callable | None
    active_after: str
    name: str
    n: int
    expr: sp.Expr | None = None
    max_rate: float | None = None
    phi_iv: Callable | None = field(default=None, repr=False)
    dphi_dt_iv: Callable | None = field(default=None, repr=False)
    _source: object = field(default=None, repr=False, compare=False)

    def angle(self, tt, x0):
        return _real(_call(self, self.phi, "phi", tt, x0), "phi", tt, x0)

    def rate(self, tt, x0):
        return _real(_call(self, self.dphi_dt, "d phi/dt", tt, x0), "d phi/dt", tt, x0)

    def gradient(self, tt, x0):
        return tuple(_real(v, "d phi/dx0", tt, x0) for v in _call(self, self.dphi_dx0, "d phi/dx0", tt, x0))


def _call(cp, f, what: str, tt, x0):
    """Evaluate a compiled policy function; a singularity (e.g. ``1/t`` at ``t = 0``, ``log(0)``)
    or an overflow becomes an :class:`InvalidPolicy` naming the policy, the instant and the state."""
    try:
        return f(tt, *x0)
    except (ZeroDivisionError, OverflowError, ValueError) as exc:
        raise InvalidPolicy(
            f"policy {cp.name}: {what} cannot be evaluated at t={mpmath.nstr(tt, 8)}, "
            f"x0={[mpmath.nstr(v, 8) for v in x0]} ({type(exc).__name__}: {str(exc) or 'singular'}); expected a leg "
            "angle defined on the whole flight, from liftoff t=0 to touchdown"
        ) from None


_CACHE: dict = {}


def compile_policy(model: SlipModel, policy) -> CompiledPolicy:
    """Bind ``policy`` to ``model`` and compile phi and its partial derivatives (cached).

    Raises
    ------
    InvalidPolicy
        Unbound parameters, pitch variables with a 2DoF model, undefined functions (e.g. an
        abstract ``alpha(t)`` without a profile), or variables other than the liftoff state.
    """
    if isinstance(policy, CompiledPolicy):
        return policy
    n = len(model.reduced)
    if isinstance(policy, CallablePolicy):
        def wrap(f):
            return lambda tt, *x0: f(tt, tuple(x0))
        return CompiledPolicy(
            phi=wrap(policy.phi), dphi_dt=wrap(policy.dphi_dt), dphi_dx0=wrap(policy.dphi_dx0),
            phi_float=None, dphi_dt_float=None, active_after=policy.active_after, name=policy.name,
            n=n, expr=None, max_rate=policy.max_rate, _source=policy,
        )
    if not isinstance(policy, Policy):
        raise InvalidParameter("policy", policy, "a symfactor Policy, CallablePolicy or CompiledPolicy")
    key = (repr(model), repr(policy))
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    expr = bound_expression(policy, model.liftoff, model=model)
    args = (T_SYM, *model.liftoff)
    # model.liftoff is ordered like model.reduced: (z0, theta0, zd0, thetad0) or (z0, zd0)
    d_t = sp.diff(expr, T_SYM)
    d_x = [sp.diff(expr, s) for s in model.liftoff]
    phi = sp.lambdify(args, expr, modules="mpmath")
    dphi_dt = sp.lambdify(args, d_t, modules="mpmath")
    grad = sp.lambdify(args, d_x, modules="mpmath")
    try:
        phi_f = sp.lambdify(args, expr, modules="math")
        dphi_dt_f = sp.lambdify(args, d_t, modules="math")
    except Exception:  # pragma: no cover - exotic functions without a math equivalent
        phi_f = dphi_dt_f = None
    phi_iv, dphi_dt_iv = _interval_functions(args, expr, d_t, n)
    cp = CompiledPolicy(
        phi=phi, dphi_dt=dphi_dt, dphi_dx0=lambda tt, *x0: grad(tt, *x0),
        phi_float=phi_f, dphi_dt_float=dphi_dt_f, active_after=policy.active_after,
        name=policy.name or str(policy.expr), n=n, expr=expr, phi_iv=phi_iv, dphi_dt_iv=dphi_dt_iv,
        _source=policy,
    )
    if len(_CACHE) > 256:
        _CACHE.clear()
    _CACHE[key] = cp
    return cp



def bound_expression(policy: Policy, variables, *, model=None) -> sp.Expr:
    """The bound and checked expression ``phi(t, x0)`` of a symbolic policy (the one binding step).

    :meth:`Policy.bound` substitutes the parameters (and ``model``'s ``E0``; ``variables`` stay
    free); then refused: undefined functions, free symbols other than ``t`` and ``variables``, and
    a singular value at the start of the search (:func:`_check_defined_at_start`).  Used by
    :func:`compile_policy` (``variables`` the SLIP's liftoff state) and by the general engine
    (:mod:`symfactor.numeric.hybrid_map`: the start state of the guard's phase).

    Raises
    ------
    InvalidPolicy
    """
    variables = tuple(variables)
    expr = policy.bound(model, variables)
    if expr.atoms(AppliedUndef):
        raise InvalidPolicy(
            f"policy {policy.name or policy.expr}: contains undefined function(s) "
            f"{sorted(map(str, expr.atoms(AppliedUndef)))}; give a concrete profile"
        )
    extra = expr.free_symbols - {T_SYM, *variables}
    if extra:
        raise InvalidPolicy(f"policy {policy.name or policy.expr}: unknown variables {sorted(map(str, extra))}")
    _check_defined_at_start(policy, expr)
    return expr


def _check_defined_at_start(policy, expr) -> None:
    """Refuse a policy that is singular where the touchdown search starts: liftoff ``t = 0``
    (every policy: also the start of an apex policy after a liftoff with ``zd0 <= 0``) and, for
    an apex policy, the apex time ``t = zd0``."""
    from symfactor.symbolic.models import zd0

    if expr.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        raise InvalidPolicy(f"policy {policy.name or policy.expr}: contains an infinite or undefined constant "
                            f"(phi = {expr}); expected a finite leg angle")
    starts = [(sp.Integer(0), "liftoff t=0")]
    if policy.active_after == "apex":
        starts.append((zd0, "the apex t=zd0"))
    for at, label in starts:
        value = expr.subs(T_SYM, at)
        if value.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
            raise InvalidPolicy(
                f"policy {policy.name or policy.expr}: singular at {label} (phi = {value} there); expected a leg "
                "angle defined on the whole flight, from liftoff to touchdown"
            )

# ----------------------------------------------------------------------------- interval enclosures
_IV = mpmath.iv


def _interval_functions(args, expr, d_t, n):
    """Interval versions of phi and d phi/dt, or (None, None) if the expression has no extension."""
    try:
        f = sp.lambdify(args, expr, modules=[IV_NAMESPACE, "mpmath"])
        g = sp.lambdify(args, d_t, modules=[IV_NAMESPACE, "mpmath"])
        probe = [_IV.mpf([0.1, 0.2])] + [_IV.mpf(0.5)] * n
        for fn in (f, g):
            v = fn(*probe)
            if not isinstance(_IV.mpf(v), type(_IV.mpf(1))):
                return None, None
        return f, g
    except Exception:  # noqa: BLE001 - any failure means: use the float-grid bracketing instead
        return None, None


# ----------------------------------------------------------------------------- flow
def flight_flow(x0: Sequence, time) -> tuple:
    """Closed-form flight flow (17) on reduced coordinates; ``time`` may be negative.

    ``x0`` is ``(z0, zd0)`` or ``(z0, theta0, zd0, thetad0)`` (mpf): the reduced state of
    ``SlipModel.reduced``, positions then their velocities, ``z`` first; returns the state at
    ``time`` (positions ``q0 + qd0 t``, gravity on ``z``).
    """
    k = len(x0) // 2
    pos = tuple(x0[i] + x0[k + i] * time for i in range(k))
    return (pos[0] - time * time / 2, *pos[1:], x0[k] - time, *x0[k + 1:])


def _split(x0):
    """``(z0, zd0)`` of a reduced state (positions then velocities, ``z`` first)."""
    return x0[0], x0[len(x0) // 2]


def h2(cp: CompiledPolicy, x0, tt):
    """Threshold function (19): ``z(t) - cos(phi(t, x0))``."""
    z0, zd0 = _split(x0)
    return z0 + zd0 * tt - tt * tt / 2 - mpmath.cos(cp.angle(tt, x0))


def _dh2_dt(cp, x0, tt):
    z0, zd0 = _split(x0)
    return zd0 - tt + mpmath.sin(cp.angle(tt, x0)) * cp.rate(tt, x0)


# ----------------------------------------------------------------------------- result
@dataclass(frozen=True)
class FlightResult:
    """Result of one flight phase (touchdown event of eq. (19)).

    Attributes
    ----------
    t : mpf
        Flight time ``t_TD`` (liftoff to touchdown).
    x : tuple of mpf
        Reduced touchdown state ``F2(x0)``.
    jacobian : mpmath.matrix or None
        ``D F2(x0)`` by the implicit-function theorem.
    grad_t : tuple of mpf or None
        ``nabla_{x0} t_TD``.
    residual : mpf
        ``h2`` re-evaluated at the returned time.
    dps : int
    x0 : tuple of mpf
        The liftoff state.
    phi : mpf
        Leg angle at touchdown; ``sin(phi)`` is the COM's fore-aft position relative to the new
        toe (must be ``< 0`` for the Poincare section (20)).
    dh2_dt : mpf
        ``d h2 / dt`` at touchdown (transversality; nonzero).
    t_start : mpf
        Instant from which the root was searched (0, or the apex time for apex policies).
    """

    t: mpmath.mpf
    x: tuple
    jacobian: object
    grad_t: tuple | None
    residual: mpmath.mpf
    dps: int
    x0: tuple = ()
    phi: mpmath.mpf | None = None
    dh2_dt: mpmath.mpf | None = None
    t_start: mpmath.mpf | None = None

    @property
    def y_touchdown(self):
        """Fore-aft COM position relative to the new toe at touchdown, ``sin(phi)``."""
        return mpmath.sin(self.phi)

    @property
    def on_section(self) -> bool:
        """True when the touchdown lies on the Poincare section (20) (COM behind the toe)."""
        return bool(mpmath.sin(self.phi) < 0)


# ----------------------------------------------------------------------------- bracketing
def _float_h(cp, x0f, tt):
    z0, zd0 = _split(x0f)
    if cp.phi_float is not None:
        ph = cp.phi_float(tt, *x0f)
        rate = cp.dphi_dt_float(tt, *x0f)
        if isinstance(ph, complex) or isinstance(rate, complex):
            raise ValueError("complex")
    else:
        with mp.workdps(15):
            ph = float(cp.angle(mpmath.mpf(tt), tuple(mpmath.mpf(v) for v in x0f)))
            rate = float(cp.rate(mpmath.mpf(tt), tuple(mpmath.mpf(v) for v in x0f)))
    h = z0 + zd0 * tt - 0.5 * tt * tt - math.cos(ph)
    dh = zd0 - tt + math.sin(ph) * rate
    return h, dh, rate


def _scan_step(cp, x0f, t_start: float, t_end: float) -> float:
    """Spacing of the double-precision fallback scan, adapted to the policy's angular rate: at most
    ``span/200``, ``0.05/omega`` and ``0.02`` (``omega`` = the larger of ``max_rate`` and the rate
    probed at 65 instants)."""
    samples = 64
    rates = []
    for i in range(samples + 1):
        tt = t_start + (t_end - t_start) * i / samples
        try:
            rates.append(abs(_float_h(cp, x0f, tt)[2]))
        except (ValueError, OverflowError, ZeroDivisionError):
            rates.append(0.0)
    omega = max([cp.max_rate or 0.0] + rates)
    span = t_end - t_start
    return min(span / 200.0, 0.05 / max(omega, 1e-9), 0.02)


def _h2_functions(cp, x0):
    """``h2`` of (19) for :func:`~symfactor.numeric.first_root.first_root`: mpmath, interval
    (``None`` without an interval version of the policy) and double-precision scan functions."""
    h = lambda tt: h2(cp, x0, tt)  # noqa: E731
    dh = lambda tt: _dh2_dt(cp, x0, tt)  # noqa: E731
    h_iv = dh_iv = None
    if cp.phi_iv is not None:
        X = [_IV.mpf(v) for v in x0]
        zi, zdi = _split(X)
        h_iv = lambda T: zi + zdi * T - T * T / 2 - _IV.cos(cp.phi_iv(T, *X))  # noqa: E731
        dh_iv = lambda T: zdi - T + _IV.sin(cp.phi_iv(T, *X)) * cp.dphi_dt_iv(T, *X)  # noqa: E731
    x0f = tuple(float(v) for v in x0)

    def scan(tt):
        try:
            return _float_h(cp, x0f, tt)[:2]
        except (ValueError, OverflowError, ZeroDivisionError):
            raise InvalidPolicy(
                f"policy {cp.name}: cannot be evaluated at t={tt:.6g} for liftoff state "
                f"{[f'{v:.6g}' for v in x0f]} (outside the domain of a function in it)"
            ) from None

    return h, dh, h_iv, dh_iv, scan, x0f


# ----------------------------------------------------------------------------- touchdown
def touchdown(model: SlipModel, policy, x0, *, dps: int = 30, jacobian: bool = False) -> FlightResult:
    """Flight map ``F2``: from the reduced liftoff state ``x0`` to the touchdown state.

    Parameters
    ----------
    model : SlipModel
    policy : Policy or CallablePolicy or CompiledPolicy
        Leg angle ``phi(t, x0)`` of eq. (19).
    x0 : sequence
        Reduced liftoff state ``(z0, zd0)`` or ``(z0, theta0, zd0, thetad0)`` (mpf, str, float).
    dps : int
        Requested precision (decimal digits): the root is refined at ``dps + MAP_GUARD_DIGITS``
        and checked against ``10^-dps`` (a return map passes its requested ``dps``, not its
        working one, so the guard is not added twice).
    jacobian : bool
        Also return ``D F2(x0)`` and ``nabla t_TD`` (implicit-function theorem, Section 3.1.2).

    Returns
    -------
    FlightResult

    Raises
    ------
    InvalidParameter
        Malformed ``x0`` or ``dps``.
    InvalidState
        ``z0 <= 0`` (COM on or below the ground).
    NoTouchdown
        The toe is below the ground at liftoff (or at activation for apex policies), or never
        reaches it before the COM would hit the ground.
    NoConvergence
        The touchdown time could not be refined to the working precision.

    References
    ----------
    Eqs. (17), (19), (26), (30)-(31) of Altendorfer, Koditschek, Holmes (2004).
    """
    check_dps(dps)
    cp = compile_policy(model, policy)
    n = len(model.reduced)
    with mp.workdps(dps + _GUARD):
        x0 = to_mpf_vector(x0, n, "x0")
        z0, zd0 = _split(x0)
        if z0 <= 0:
            raise InvalidState(f"liftoff state x0={fmt_vector(x0)}: z0={mpmath.nstr(z0, 8)} <= 0, expected the COM above ground")
        t_fall = zd0 + mpmath.sqrt(zd0 * zd0 + 2 * z0)
        t_start = mpmath.mpf(0)
        if cp.active_after == "apex" and zd0 > 0:
            t_start = zd0
        h_start = h2(cp, x0, t_start)
        scale_tol = mpmath.mpf(10) ** (-(dps + _GUARD) + 4)
        if h_start < -scale_tol:
            where = "at liftoff" if t_start == 0 else f"at activation t_A={mpmath.nstr(t_start, 8)}"
            raise NoTouchdown(
                f"policy {cp.name}: toe below ground {where} (h2 = z - cos(phi) = {mpmath.nstr(h_start, 8)} < 0) "
                f"for liftoff state x0={fmt_vector(x0)}; expected the toe above ground (h2 > 0)",
                t_max=t_fall, state=x0,
            )
        if t_start > 0 and h_start <= scale_tol:
            raise NoTouchdown(
                f"policy {cp.name}: toe on or below ground at activation t_A={mpmath.nstr(t_start, 8)} "
                f"(h2 = z - cos(phi) = {mpmath.nstr(h_start, 8)} <= 0) for liftoff state x0={fmt_vector(x0)}; "
                "an apex-activated policy must start with the toe above ground",
                t_max=t_fall, state=x0,
            )
        if abs(h_start) <= scale_tol:
            slope = _dh2_dt(cp, x0, t_start)
            if slope <= 0:
                raise NoTouchdown(
                    f"policy {cp.name}: toe on the ground and moving down at t={mpmath.nstr(t_start, 8)} "
                    f"(h2 = 0, dh2/dt = {mpmath.nstr(slope, 8)} <= 0) for x0={fmt_vector(x0)}",
                    t_max=t_fall, state=x0,
                )
        h, dh, h_iv, dh_iv, scan, x0f = _h2_functions(cp, x0)
        fr = first_root(h, dh, t_start, t_fall, dps=dps + _GUARD, h_iv=h_iv, dh_iv=dh_iv, scan=scan,
                        step=lambda: _scan_step(cp, x0f, float(t_start), float(t_fall)), start_tol=scale_tol)
        if not fr.found:
            raise NoTouchdown(
                f"policy {cp.name}: the toe never reaches the ground before the COM would hit it "
                f"(t in ({mpmath.nstr(t_start, 8)}, {mpmath.nstr(t_fall, 8)}]) for liftoff state x0={fmt_vector(x0)}",
                t_max=t_fall, state=x0,
            )
        tt, res, dh = fr.t, fr.residual, fr.slope
        ph = cp.angle(tt, x0)
        tol = mpmath.mpf(10) ** (-dps) * max(1, abs(dh) * max(1, abs(tt)))
        if not abs(res) <= tol:
            raise NoConvergence("touchdown time (h2 = 0)", mpmath.nstr(res, 5), mpmath.nstr(tol, 5))
        xt = flight_flow(x0, tt)
        jac = grad = None
        if jacobian:
            if dh == 0:
                raise NoTouchdown(f"policy {cp.name}: grazing touchdown (dh2/dt = 0) at t={mpmath.nstr(tt, 8)}; the flight map is not differentiable there")
            gphi = cp.gradient(tt, x0)
            s = mpmath.sin(ph)
            # flow (17): position ip moves with velocity iv; z (index 0) also falls, zd decreases
            flow = mpmath.eye(n)
            f = [mpmath.mpf(0)] * n  # d flow / dt at the touchdown
            for ip, iv in model.reduced_pairs:
                flow[ip, iv] = tt
                f[ip] = xt[iv]
            izd = model.reduced_pairs[0][1]
            f[izd] = mpmath.mpf(-1)
            dz = flow[0, :]  # d z(t) / d x0
            grad = tuple(-(dz[i] + s * gphi[i]) / dh for i in range(n))
            jac = mpmath.matrix(n, n)
            for i in range(n):
                for j in range(n):
                    jac[i, j] = flow[i, j] + f[i] * grad[j]
        return FlightResult(t=tt, x=tuple(xt), jacobian=jac, grad_t=grad, residual=res, dps=dps,
                            x0=x0, phi=ph, dh2_dt=dh, t_start=t_start)

