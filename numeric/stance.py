"""Arbitrary-precision stance integration with exact liftoff location (Sections 2.4, 3.1.1).

The stance field :math:`\\hat f_1` of eq. (13) is compiled once per model into a Taylor tape
(:mod:`symfactor.numeric.taylor`) and integrated by a high-order Taylor method on gmpy2
``mpfr`` numbers.  Liftoff is the :class:`Event` ``g = y^2 + z^2 - 1`` (``zeta = 1``) crossed
upwards (``direction=+1``) at ``t > 0``; the stance map :math:`\\hat F_1` of Section 3.1.1 maps
a touchdown state to the liftoff state.

Order and step (Jorba & Zou 2005, Section 3.2): with a per-step tolerance
``eps = 10^-(dps + 4)`` (four digits of margin for the error accumulated over the steps) the order is

.. math::  p = \\lceil -\\tfrac12 \\ln \\varepsilon + 1 \\rceil = \\lceil 1.1513\\,(\\mathrm{dps}+4) + 1\\rceil

and the step is :math:`h = e^{-2} e^{-0.7/(p-1)} \\min(\\rho_{p-1}, \\rho_p)` with
:math:`\\rho_m = (\\max(1, \\|x_0\\|_\\infty) / \\|x_m\\|_\\infty)^{1/m}` from the last two
coefficient norms of the state (not of the variational part, whose series has the same radius of
convergence; so ``jacobian=True`` takes the same steps).  Arithmetic is done at ``ceil(dps log2 10) + 24`` bits
(``INTEGRATOR_GUARD_BITS`` of :mod:`symfactor.numeric.precision`; ``dps`` is the digits the caller asks
of the integrator -- a return map asks for its working digits, and no digit guard is added here).

Arithmetic: every step's coefficients ``k >= 1`` are computed in scaled fixed point on GMP integers
(:mod:`symfactor.numeric.codegen_fixed`, absolute errors ``2^-(prec+32)`` in the time ``t / 2^b``)
for steps ``|h| <= 2^b``, ``2^b`` at least twice the previous step (the first step: twice the step
an order-8 probe series suggests); a longer step is redone with the ``mpfr`` code.  Where the tape
has unrolled fixed-point code the coefficients stay integers (:meth:`Tape.series_aux_fixed`): the
step size is read from them, the state is advanced by an integer Horner scheme in the scaled time
(one ``mpfr`` rounding per component), and only the series of ``g`` and of ``z`` are converted to
``mpfr`` for the event and positivity tests below.

Events (never missed inside a step): on every step the Taylor polynomial ``P(tau)`` of ``g`` is
formed; the number of its roots in ``(0, h]`` is bounded by Descartes' rule of signs applied to
``(1+u)^p P(h/(1+u))`` (a rigorous upper bound for the polynomial, which equals ``g`` on the step
to the working tolerance).  A zero count proves the step free of crossings; otherwise the
interval is bisected until the first root is isolated, and the root is polished by safeguarded
Newton on ``P`` to working precision.  The root at ``t = 0`` of a touchdown state is skipped by
rule: if ``|g(x0)| <= 10^-(dps-3)`` the first step uses ``P(tau)/tau`` (the factor ``tau`` divided
out exactly), whose value at 0 is ``g'(0) = 2 (y ydot + z zdot)`` and must be negative
(compression); for a grazing touchdown (``|g'(0)| <= 10^-(dps-3)``) ``tau`` is divided out once
more and ``g''(0) < 0`` decides.  Every event is verified by re-evaluating ``zeta - 1`` at the event state
(``event_residual``) and refused beyond ``10^-(dps-1)``.

Variational equations: :math:`\\Phi' = D_x \\hat f_1(x)\\,\\Phi`, ``Phi(0) = I``, integrated in the
same tape (``D_x f`` compiled symbolically).  The derivative of the stance map with the
event-time correction is

.. math:: D\\hat F_1 = \\Phi + \\hat f_1(x(t_e))\\,\\nabla t, \\qquad
          \\nabla t = -\\frac{\\nabla g(x(t_e))\\,\\Phi}{\\nabla g(x(t_e)) \\cdot \\hat f_1(x(t_e))}.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import gmpy2
import mpmath
import sympy as sp

from symfactor.symbolic.errors import InvalidParameter, InvalidState, NoConvergence, NoLiftoff
from symfactor.symbolic.models import SlipModel, y, z

from .codegen_fixed import _scales as fixed_scales
from .precision import INTEGRATOR_GUARD_BITS, TAYLOR_MARGIN_DIGITS, check_dps
from .taylor import cached_tape, compile_tape, horner, mpfr_context, prec_bits, to_mpf, to_mpfr

__all__ = ["Event", "LIFTOFF", "StanceResult", "integrate_stance", "stance_flow", "taylor_order", "default_t_max",
           "clear_cache"]

MAX_STEPS = 20000

_fma = gmpy2.fma
_HALF = gmpy2.mpfr(0.5)

#: Order of the probe series whose step estimate bounds the first step (see ``_run``).
_PROBE_ORDER = 8


@dataclass(frozen=True)
class Event:
    """A terminal event ``function(x) = 0`` crossed in ``direction`` (+1: from below to above).

    ``function`` is a SymPy expression in the model's full state.  A start on the event
    surface (``|function| <= 10^-(dps-3)``) is not an event: that root at ``t = 0`` is removed
    by dividing the step polynomial by ``tau``.
    """

    function: sp.Expr
    direction: int = +1
    name: str = "event"

    def __post_init__(self):
        if self.direction != +1:
            raise InvalidParameter("direction", self.direction, "+1 (upward crossing; the only rule used in stance)")
        if isinstance(self.function, str):
            raise InvalidParameter("function", self.function, "a SymPy expression in the model's state (parse user "
                                   "text with symfactor.symbolic.expressions.parse_expression first)")
        object.__setattr__(self, "function", sp.sympify(self.function))


#: Liftoff: the leg length zeta returns to its rest length 1 while extending (Section 2.4).
LIFTOFF = Event(y**2 + z**2 - 1, +1, "liftoff zeta = 1")


@dataclass(frozen=True)
class StanceResult:
    """Outcome of :func:`integrate_stance` (the stance map :math:`\\hat F_1`, Section 3.1.1).

    Attributes
    ----------
    t : mpf
        Stance duration (liftoff time).
    x : tuple of mpf
        Full liftoff state in ``model.state`` order.
    stm : mpmath.matrix or None
        State-transition matrix :math:`\\Phi = \\partial x(t)/\\partial x_0` at fixed ``t``.
    jacobian : mpmath.matrix or None
        :math:`D\\hat F_1 = \\Phi + \\hat f_1(x(t))\\nabla t`.
    grad_t : mpmath.matrix or None
        Row vector :math:`\\nabla t` (1 x n).
    event_residual : mpf
        ``zeta - 1`` re-evaluated at the returned state.
    steps : int
        Taylor steps taken.
    dps : int
        Precision of every number above.
    """

    t: object
    x: tuple
    stm: object
    jacobian: object
    grad_t: object
    event_residual: object
    steps: int
    dps: int


def taylor_order(dps: int) -> int:
    """Jorba-Zou order for ``dps`` digits with a ``TAYLOR_MARGIN_DIGITS`` (4) digit margin: ``ceil(1.1513 (dps+4) + 1)``."""
    return int(math.ceil(0.5 * math.log(10) * (dps + TAYLOR_MARGIN_DIGITS) + 1))


# ------------------------------------------------------------------------------ compilation
def _phi_symbols(n):
    return [[sp.Symbol(f"_Phi_{i}_{j}", real=True) for j in range(n)] for i in range(n)]


def _field_jacobian(model: SlipModel) -> sp.Matrix:
    """``D_x f`` of eq. (13) in block form ``[[0, 1], [-M^-1 H, 0]]``.

    ``H`` is the Hessian of ``V`` in the positions ``q = (y, z[, theta])``, built once per
    unordered pair so that the tape shares ``H_ab = H_ba``; ``M = diag(1, 1[, I])``.  (Position
    rows of (13) are the velocities; velocity rows are ``-grad V / M`` minus gravity, whose
    derivative in the velocities vanishes.)
    """
    X = list(model.state)
    n = len(X)
    d = n // 2
    q = X[:d]
    V = model.V
    mass = [sp.Integer(1), sp.Integer(1), model.I][:d]
    H = {}
    for a in range(d):
        for b in range(a, d):
            H[a, b] = H[b, a] = sp.diff(V, q[a], q[b])
    J = sp.zeros(n, n)
    for a in range(d):
        J[a, d + a] = 1
        for b in range(d):
            J[d + a, b] = -H[a, b] / mass[a]
    return J


def _stance_tape(model: SlipModel, jacobian: bool, event: Event = None):
    """Tape of the stance field (and of Phi' = Df Phi), with the event function as aux output."""
    event = LIFTOFF if event is None else event

    def build():
        f = list(model.stance_field())
        X = list(model.state)
        aux = [event.function]
        if not jacobian:
            return compile_tape(f, X, mode="ode", aux=aux)
        n = len(X)
        J = _field_jacobian(model)
        P = _phi_symbols(n)
        rhs = list(f)
        for i in range(n):
            for j in range(n):
                rhs.append(sum((J[i, k] * P[k][j] for k in range(n) if J[i, k] != 0), sp.Integer(0)))
        return compile_tape(rhs, X + [P[i][j] for i in range(n) for j in range(n)], mode="ode", aux=aux)

    return cached_tape((repr(model), "stance+var" if jacobian else "stance", str(event.function)), build)


def _map_tape(model: SlipModel, what, exprs_fn):
    return cached_tape((repr(model), what), lambda: compile_tape(exprs_fn(), list(model.state), mode="map"))


@dataclass(frozen=True)
class _Compiled:
    model_ref: object
    stance: object
    stance_var: object
    field: object
    event_grad: object
    t_max: float
    z_index: int


_BY_ID: dict = {}


def _compiled(model: SlipModel) -> _Compiled:
    """Everything compiled for ``model``, cached by ``repr(model)`` (and by object identity,
    validated through a weak reference, so repeated calls skip the SymPy printing of the key)."""
    import weakref

    hit = _BY_ID.get(id(model))
    if hit is not None and hit.model_ref() is model:
        return hit
    c = _Compiled(
        model_ref=weakref.ref(model),
        stance=_stance_tape(model, False),
        stance_var=None,
        field=_map_tape(model, "field", lambda: list(model.stance_field())),
        event_grad=_map_tape(model, ("event-grad", str(LIFTOFF.function)),
                             lambda: [sp.diff(LIFTOFF.function, s) for s in model.state]),
        t_max=default_t_max(model),
        z_index=list(model.state).index(z),
    )
    if len(_BY_ID) > 64:
        _BY_ID.clear()
    _BY_ID[id(model)] = c
    return c


def _var_tape(model: SlipModel, comp: _Compiled):
    if comp.stance_var is None:
        object.__setattr__(comp, "stance_var", _stance_tape(model, True))
    return comp.stance_var


def default_t_max(model: SlipModel) -> float:
    """Ten linear-spring periods ``2 pi / sqrt(k)``, ``k = d^2 V/dz^2`` at ``y = 0, z = 1`` (100 if k <= 0)."""
    return _t_max_of(model.V, tuple(model.state))


@functools.cache
def _t_max_of(V: sp.Expr, state: tuple) -> float:
    """:func:`default_t_max` for the potential ``V`` in the coordinates ``state`` (derived once per run)."""
    subs = {s: 0 for s in state if s != z}
    k = sp.diff(V, z, 2).subs(subs).subs(z, 1)
    try:
        kf = float(sp.N(k, 20))
    except (TypeError, ValueError):
        kf = float("nan")
    if not math.isfinite(kf) or kf <= 0:
        return 100.0
    return 10 * 2 * math.pi / math.sqrt(kf)


# ------------------------------------------------------------------------------ input checks
def _state_in(model: SlipModel, xhat0, name="xhat0"):
    names = [str(s) for s in model.state]
    try:
        values = list(xhat0)
    except TypeError:
        raise InvalidParameter(name, xhat0, f"a sequence of {len(names)} numbers {names}") from None
    if len(values) != len(names):
        raise InvalidParameter(name, xhat0, f"{len(names)} numbers in the order {names}")
    return [to_mpfr(v, f"{name}[{n}]") for v, n in zip(values, names)]


# ------------------------------------------------------------------------------ polynomial tools
def _step_size(series, order, hmax):
    """Jorba-Zou step from the last two coefficient norms (see module docstring)."""
    norm0 = max(abs(float(s[0])) for s in series)
    na = max(abs(float(s[order - 1])) for s in series)
    nb = max(abs(float(s[order])) for s in series)
    scale = max(1.0, norm0)
    rhos = []
    if na > 0:
        rhos.append((scale / na) ** (1.0 / (order - 1)))
    if nb > 0:
        rhos.append((scale / nb) ** (1.0 / order))
    if not rhos:
        return hmax
    h = min(rhos) * math.exp(-2.0 - 0.7 / (order - 1))
    return min(h, hmax)


def _taylor_shift(c, a):
    """Coefficients of ``P(x + a)`` (in place on a copy)."""
    c = list(c)
    n = len(c) - 1
    for i in range(n):
        for j in range(n - 1, i - 1, -1):
            c[j] = c[j] + a * c[j + 1]
    return c


def _descartes(c, a, w):
    """Descartes bound on the roots of ``P`` in ``(a, a + w)``: sign variations of
    ``(1+u)^n Q(1/(1+u))`` with ``Q(s) = P(a + w s)``."""
    q = _taylor_shift(c, a) if a != 0 else list(c)
    p = w
    for k in range(1, len(q)):
        q[k] = q[k] * p
        p = p * w
    q.reverse()
    count = 0
    last = 0
    for v in _shift_by_one(q):
        if v > 0:
            s = 1
        elif v < 0:
            s = -1
        else:
            continue
        if last and s != last:
            count += 1
        last = s
    return count


#: Widest binary-exponent span of the coefficients that :func:`_shift_by_one` turns into exact
#: integers; a wider one (a coefficient of 1e-1000000 beside 1) would make integers of millions of
#: bits, and the shift is then the ``mpfr`` Horner additions used before the exact route.
SHIFT_SPAN_BITS = 1 << 14


def _shift_by_one(q):
    """The coefficients of ``Q(u + 1)``, exactly: the ``mpfr`` coefficients as integers over one
    power of two, shifted by python-flint's ``fmpz_poly`` composition (for the signs only).  Beyond
    :data:`SHIFT_SPAN_BITS` of exponent span: Horner additions in ``mpfr``."""
    from flint import fmpz_poly

    parts = [v.as_mantissa_exp() for v in q]
    es = [int(e) for m, e in parts if m]
    e0 = min(es, default=0)
    if es and max(es) - e0 > SHIFT_SPAN_BITS:
        q = list(q)
        n = len(q) - 1
        for i in range(n):
            for j in range(n - 1, i - 1, -1):
                q[j] = q[j] + q[j + 1]
        return q
    ints = [int(m) << (int(e) - e0) if m else 0 for m, e in parts]
    return fmpz_poly(ints)(fmpz_poly([1, 1])).coeffs()


def _horner_d(c, x):
    """``(P(x), P'(x))`` by Horner's scheme with fused multiply-adds (one rounding each)."""
    p = c[-1] * 1
    d = p * 0
    for a in c[-2::-1]:
        d = _fma(d, x, p)
        p = _fma(p, x, a)
    return p, d


def _float_newton(c, a, b):
    """A double-precision start for :func:`_newton_root`: safeguarded Newton on the rounded
    coefficients in ``[a, b]`` (``P(a) < 0 <= P(b)``), or None when the doubles cannot resolve it."""
    f = [float(v) for v in c]
    lo, hi = float(a), float(b)
    if not (math.isfinite(lo) and math.isfinite(hi) and all(math.isfinite(v) for v in f)):
        return None
    x = 0.5 * (lo + hi)
    for _ in range(60):
        p = f[-1]
        d = 0.0
        for v in f[-2::-1]:
            d = d * x + p
            p = p * x + v
        if p < 0:
            lo = x
        else:
            hi = x
        xn = x - p / d if d > 0 else 0.5 * (lo + hi)
        if not lo <= xn <= hi:
            xn = 0.5 * (lo + hi)
        if abs(xn - x) <= 4e-16 * abs(x) or hi - lo <= 4e-16 * abs(x):
            return xn
        x = xn
    return None


def _first_upward_root_bracket(c, h, depth_max=80):
    """First ``[a, b]`` in ``(0, h]`` with ``P(a) < 0 <= P(b)`` holding a root, or None.

    Requires ``P(0) < 0``.  Uses Descartes' rule of signs to discard root-free intervals.
    """
    stack = [(h * 0, h, 0)]
    while stack:
        a, b, depth = stack.pop()
        cnt = _descartes(c, a, b - a)
        if cnt == 0:
            continue
        pa = horner(c, a)
        pb = horner(c, b)
        if cnt == 1 and pa < 0 <= pb:
            return a, b
        if depth >= depth_max:
            if pa < 0 <= pb:
                return a, b
            continue
        m = (a + b) / 2
        stack.append((m, b, depth + 1))  # right half examined after the left
        stack.append((a, m, depth + 1))
    return None


def _newton_root(c, a, b, tol, maxit=200):
    """Root of ``P`` in ``[a, b]`` with ``P(a) < 0 <= P(b)``: Newton safeguarded by bisection,
    started from the double-precision root of the rounded coefficients when that lies in the bracket."""
    x = (a + b) / 2
    xf = _float_newton(c, a, b)
    if xf is not None:
        xs = gmpy2.mpfr(xf)
        if a < xs < b:
            x = xs
    for it in range(maxit):
        p, d = _horner_d(c, x)
        if p == 0:
            return x, it
        if p < 0:
            a = x
        else:
            b = x
        xn = x - p / d if d > 0 else None
        if xn is None or not (a <= xn <= b):
            xn = (a + b) / 2
        if abs(xn - x) <= tol or b - a <= tol:
            return xn, it
        x = xn
    raise NoConvergence("liftoff event time (Newton on the step polynomial)", float(b - a), float(tol), maxit,
                        "the event polynomial is too flat; the leg may graze zeta = 1")


#: Relative error bound per coefficient of the double-precision filters below (rounding of the
#: coefficient, of ``|h|`` and of its powers, of the product and of the sum of non-negative terms:
#: at most ``4 (len + 2)`` units of ``2^-53``); the absolute slack per coefficient for a product or
#: a coefficient in the subnormal range (``|h| <= 1``, so every power is at most 1); the largest
#: coefficient sum filtered; below ``_FILTER_TINY`` a power ends the sum, the rest bounded by
#: ``sum_k |c_k|`` times that power.
_FILTER_ULPS = 4
_FILTER_SLACK = 1e-300
_FILTER_MAX = 1e250
_FILTER_TINY = 1e-280


def _float_sums(c, h, signed):
    """``(c_0, S)`` in doubles: ``S`` a rigorous upper bound of ``sum_{k>=1} t_k |h|^k``,
    ``t_k = max(c_k, 0)`` (``signed``) or ``|c_k|``; None outside the safe range (``|h| > 1``, a
    coefficient sum not below ``_FILTER_MAX``, a non-finite or unconvertible coefficient)."""
    ah = abs(float(h))
    try:
        f = list(map(float, c))
    except OverflowError:  # an integer coefficient beyond the doubles (a very fine fixed point)
        return None
    size = sum(map(abs, f))  # NaN or inf when a coefficient is
    if not (ah <= 1.0 and size < _FILTER_MAX):
        return None
    acc = 0.0
    p = ah
    for v in f[1:]:
        if p < _FILTER_TINY:  # p decreases (ah <= 1): every remaining term is at most |c_k| p
            acc += size * p
            break
        if v > 0:
            acc += v * p
        elif not signed:
            acc -= v * p
        p *= ah
    rel = _FILTER_ULPS * (len(f) + 2) * 2.0 ** -53
    return f[0], acc * (1 + rel) + len(f) * _FILTER_SLACK


def _float_positive(c, h):
    """True if ``c_0 - sum_k |c_k| |h|^k > 0`` provably (doubles with a rigorous error bound);
    False means "not shown" (the ``mpfr`` test decides)."""
    r = _float_sums(c, h, False)
    return r is not None and r[0] * (1 - 2.0 ** -52) - r[1] > 0


def _float_negative(c, h):
    """True if ``c_0 + sum_k max(c_k, 0) |h|^k < 0`` provably (see :func:`_float_positive`)."""
    r = _float_sums(c, h, True)
    return r is not None and r[0] * (1 - 2.0 ** -52) + r[1] < 0


def _positive_on(c, h):
    """True if the polynomial is > 0 on ``[0, h]`` (cheap bound, else Descartes with bisection)."""
    if c[0] <= 0:
        return False
    if _float_positive(c, h):
        return True
    ah = abs(h)
    bound = c[0]
    p = ah
    for a in c[1:]:
        bound -= abs(a) * p
        p *= ah
    if bound > 0:
        return True
    if h < 0:  # reflect for backward steps
        c = [a if k % 2 == 0 else -a for k, a in enumerate(c)]
    neg = [-a for a in c]
    return _first_upward_root_bracket(neg, ah, depth_max=40) is None and horner(c, ah) > 0


def _negative_on(c, h):
    """Cheap rigorous test that ``P < 0`` on ``[0, h]`` (``h > 0``): ``c_0 + sum_k max(c_k, 0) h^k < 0``."""
    if not c[0] < 0:
        return False
    if _float_negative(c, h):
        return True
    acc = c[0]
    p = h
    for a in c[1:]:
        if a > 0:
            acc += a * p
        p *= h
    return acc < 0


def divide_out_start_root(poly, tol):
    """The event polynomial of the first step with its root at ``tau = 0`` removed by rule.

    The start lies on the event surface, so ``poly[0] = 0``: divide by ``tau``, and again (at most
    three times in all) while the next coefficient vanishes to ``tol`` (a grazing start), so the
    direction is decided by the first non-vanishing derivative.  Returns ``(poly, divided)``.
    """
    poly = poly[1:]
    divided = 1
    while abs(poly[0]) <= tol and divided < 3:
        poly = poly[1:]
        divided += 1
    return poly, divided


def event_polynomial(gser, on_surface: bool, tol, *, wrong_way, crossed):
    """A step's event polynomial (the Taylor polynomial of ``g``, negative at 0), checked.

    ``on_surface``: the first step of a start on the event surface; its root at ``tau = 0`` is
    removed by :func:`divide_out_start_root`.  A polynomial that is not negative at 0 is refused
    with :class:`InvalidState`: the message ``wrong_way(divided, derivative)`` for a start moving
    off the surface the wrong way (order and value of the first non-vanishing derivative), else
    ``crossed()`` (the event surface was passed undetected).
    """
    if on_surface:
        poly, divided = divide_out_start_root(gser, tol)
        if not poly[0] < 0:
            raise InvalidState(wrong_way(divided, float(poly[0]) * math.factorial(divided)))
        return poly
    if not gser[0] < 0:
        raise InvalidState(crossed())
    return gser


def event_in_step(poly, h, t):
    """First upward root of ``poly`` (negative at 0) in the step ``[0, h]``, or a shorter step.

    Returns ``(h, tau)``: ``tau`` the root (Newton on an isolating bracket, tolerance a few ulps of
    ``|t| + |h|``) or None, and ``h`` the step to take when there is none -- halved when a root
    may sit near the end but the first half is provably root-free.
    """
    if _negative_on(poly, h):
        return h, None
    if not horner(poly, h) > 0 and _descartes(poly, h * 0, h / 2) == 0:
        return h / 2, None
    br = _first_upward_root_bracket(poly, h)
    if br is None:
        if not horner(poly, h) > 0:
            return h, None
        br = (h * 0, h)  # a sign change the bound cannot have missed: bisect it
    tol = gmpy2.mpfr(2) ** (-(gmpy2.get_context().precision - 2)) * max(1, abs(t) + abs(h))
    tau, _ = _newton_root(poly, br[0], br[1], tol)
    return h, tau


def _finite(series):
    return all(gmpy2.is_finite(s[0]) for s in series)


# ------------------------------------------------------------------------------ integrator core
def _advance(series, tau):
    """Every series' Taylor polynomial at ``tau`` (Horner with fused multiply-adds, one rounding each)."""
    fma = _fma
    out = []
    for s in series:
        acc = s[-1] * 1
        for a in s[-2::-1]:
            acc = fma(acc, tau, a)
        out.append(acc)
    return out


def _fixed_float(v, e):
    """The integer ``v`` times ``2^e`` as a double: 0 on underflow, +-inf on overflow (as ``float``
    of the ``mpfr`` coefficient); a long ``v`` is cut to 64 bits first."""
    b = v.bit_length()
    try:
        if b > 960:
            return math.ldexp(float(v >> (b - 64)), e + b - 64)
        return math.ldexp(float(v), e)
    except OverflowError:
        return math.inf if v > 0 else -math.inf


def _fixed_step_size(ints, F, sg, order, hmax):
    """:func:`_step_size` from the integer coefficients of :meth:`Tape.series_aux_fixed`
    (coefficient ``k`` of a list is ``V 2^-(F + sg k)``)."""
    return _step_size([(_fixed_float(s[0], -F),) + (0.0,) * (order - 2)
                       + (_fixed_float(s[order - 1], -(F + sg * (order - 1))), _fixed_float(s[order], -(F + sg * order)))
                       for s in ints], order, hmax)


def _advance_fixed(ints, tau, F, sg):
    """:func:`_advance` on the integer coefficients of :meth:`Tape.series_aux_fixed`.

    Horner's scheme in the scaled time ``s = tau / 2^sg`` (``|s| <= 1``) held as the integer
    ``S = floor(s 2^F)``: each step ``acc S 2^-F`` is floored, so the value carries an absolute
    error below ``(order + 1) 2^-F`` (with ``F >= prec + 32`` bits, see
    :mod:`~symfactor.numeric.codegen_fixed`), and is rounded to ``mpfr`` once.
    """
    m, e = tau.as_mantissa_exp()
    shift = int(e) - sg + F
    S = m << shift if shift >= 0 else m >> -shift
    scale = _HALF ** F  # 2^-F, exact (gmpy2.mul_2exp costs six times as much)
    out = []
    for s in ints:
        acc = s[-1]
        for v in s[-2::-1]:
            acc = ((acc * S) >> F) + v
        out.append(acc * scale)
    return out


def _scaled(h, sg):
    """``h / 2^sg`` as a double."""
    return math.ldexp(float(h), -sg)


def _z_positive(fixed, zser, ints, zi, h, F, sg, order):
    """:func:`_positive_on` for ``z`` on ``[0, h]``: on the integer coefficients by the double
    filter first, else on the ``mpfr`` series (converted from the integers if need be)."""
    if not fixed:
        return _positive_on(zser, h)
    if _float_positive(ints[zi], _scaled(h, sg)):
        return True
    return _positive_on([v * p for v, p in zip(ints[zi], fixed_scales(F, sg, order))], h)


def _run(model, x0, dps, *, jacobian, t_end=None, t_max=None):
    n = len(model.state)
    comp = _compiled(model)
    tape = _var_tape(model, comp) if jacobian else comp.stance
    order = taylor_order(dps)
    zi = comp.z_index
    state = list(x0)
    if jacobian:
        for i in range(n):
            for j in range(n):
                state.append(gmpy2.mpfr(1 if i == j else 0))
    t = gmpy2.mpfr(0)
    steps = 0
    tol_section = gmpy2.mpfr(10) ** (-(dps - 3))
    sign = -1 if t_end is not None and t_end < 0 else 1
    first = True
    on_section = False
    # a low-order probe: g(x0), and (for fixed-point steps) a first step estimate whose double
    # bounds the first step (2^bound)
    bound = None
    if tape.uses_fixed_point(order):
        probe = tape.series_aux(state, _PROBE_ORDER)
        h_probe = _step_size(probe[0][:n], _PROBE_ORDER, float(abs(t_end)) if t_end is not None else float(t_max))
        bound = math.frexp(h_probe)[1] + 1 if math.isfinite(h_probe) else None
    else:
        probe = tape.series_aux(state, 1)
    if t_end is None:
        g0 = probe[1][0][0]
        if g0 > tol_section:
            raise InvalidState(
                f"state {[float(v) for v in x0]} has zeta^2 - 1 = {float(g0):.3e} > 0 (tolerance 1e-{dps - 3} "
                f"at dps {dps}): stance starts on the touchdown section zeta = 1 (to working precision; "
                "compute y = -sqrt(1 - z^2) at the requested dps) or inside it (zeta < 1)")
        on_section = abs(g0) <= tol_section
    while True:
        if t_end is not None and t == t_end:
            return t, state, steps, None
        if steps >= MAX_STEPS:
            raise NoLiftoff(t_max if t_max is not None else float(t_end), [float(v) for v in state[:n]],
                            f"step size collapsed after {steps} steps (singular field: leg length near 0?)")
        if t_end is not None:
            hmax = float(abs(t_end - t))
        else:
            hmax = max(float(t_max) - float(t), 1e-300)  # never step past t_max
        # the coefficients are computed for steps up to 2^bound (twice the last step or the probe's
        # estimate, or more) in scaled fixed point and kept as integers (Tape.series_aux_fixed):
        # the state is advanced by an integer Horner scheme, and only the event's and z's series
        # are converted to mpfr; the mpfr code when there is none or the step is longer.
        # Step control on the state only: the variational series share its radius of convergence,
        # and a run with jacobian=True then takes exactly the steps of one without.
        fixed = tape.series_aux_fixed(state, order, bound) if bound is not None else None
        longer = False
        if fixed is not None:
            hf = _fixed_step_size(fixed[1][:n], fixed[0], bound, order, hmax)
            if hf > math.ldexp(1.0, bound):
                fixed, longer = None, True
        if fixed is not None:
            F, ints, (gints,) = fixed
            gser = zser = None  # converted to mpfr only when the double filters cannot decide
            sg = bound
        else:
            # no integer coefficients: fixed point converted to mpfr (the loop form of a tape too
            # large to unroll), redone in mpfr for a longer step; or the mpfr code
            series, (gser,) = tape.series_aux(state, order, step_bound_log2=None if longer else bound)
            if not _finite(series):
                raise InvalidState(f"stance field not finite at state {[float(v) for v in state[:n]]} "
                                   "(leg length zeta = 0?)")
            hf = _step_size(series[:n], order, hmax)
            if not longer and bound is not None and hf > math.ldexp(1.0, bound):
                series, (gser,) = tape.series_aux(state, order)
                hf = _step_size(series[:n], order, hmax)
            zser = series[zi]
            ints = F = sg = None
        bound = math.frexp(hf)[1] + 1
        h = gmpy2.mpfr(hf)
        if t_end is not None:
            rem = abs(t_end - t)
            if h >= rem:
                h = rem
            h = h * sign
        steps += 1
        # integer coefficients: the rigorous double filters read them in the scaled time
        # s = h / 2^sg (the common factor 2^-F of every coefficient does not change a sign)
        if t_end is None and fixed and not (first and on_section) and _float_negative(gints, _scaled(h, sg)):
            first = False  # g < 0 on the whole step (hence g(0) < 0 too): no event in it
        elif t_end is None:
            if fixed:
                scales = fixed_scales(F, sg, order)
                gser = [v * p for v, p in zip(gints, scales)]
            # the root at t = 0 is removed by rule: divide P by tau (and again by tau for a
            # grazing touchdown whose radial velocity vanishes to working precision, so that
            # compression is decided by the next derivative)
            poly = event_polynomial(
                gser, first and on_section, tol_section,
                wrong_way=lambda divided, d: (
                    f"touchdown state {[float(v) for v in x0]} is on zeta = 1 but not compressing: "
                    f"the first non-vanishing derivative of zeta^2 - 1 (order {divided}) is "
                    f"{d} >= 0; expected < 0 (d(zeta^2)/dt = 2(y yd + z zd) < 0 at touchdown)"),
                crossed=lambda: f"leg length zeta >= 1 at t = {float(t)} inside stance (state {[float(v) for v in state[:n]]})")
            first = False
            h, tau = event_in_step(poly, h, t)
            if tau is not None:
                if not _z_positive(fixed, zser, ints, zi, tau, F, sg, order):
                    raise InvalidState(f"leg collapsed: COM height z reached 0 during stance near t = {float(t)}")
                return t + tau, (_advance_fixed(ints, tau, F, sg) if fixed else _advance(series, tau)), steps, tau
        if not _z_positive(fixed, zser, ints, zi, h, F, sg, order):
            raise InvalidState(f"leg collapsed: COM height z reaches 0 during stance near t = {float(t)} "
                               f"(state {[float(v) for v in state[:n]]})")
        state = _advance_fixed(ints, h, F, sg) if fixed else _advance(series, h)
        t = t + h
        if t_end is None and t >= t_max:
            raise NoLiftoff(t_max, [float(v) for v in state[:n]], "the leg length did not return to 1")


def _mat(rows):
    return mpmath.matrix(rows)


def integrate_stance(model: SlipModel, xhat0, *, dps: int = 30, jacobian: bool = False, t_max=None) -> StanceResult:
    """Integrate the stance field (13) from ``xhat0`` to liftoff (stance map F1 of Section 3.1.1).

    Parameters
    ----------
    model : SlipModel
    xhat0 : sequence of mpf, str, int, float or mpfr
        Full state in ``model.state`` order, on the touchdown section (``zeta = 1`` to working
        precision, compressing) or inside it (``zeta < 1``, e.g. mid-stance ``y = 0, zd = 0``).
    dps : int
        Decimal digits of every returned number.
    jacobian : bool
        Also integrate the variational equations and return ``stm``, ``grad_t``, ``jacobian``.
    t_max : number, optional
        Largest stance time; default :func:`default_t_max` (ten linear-spring periods).

    Returns
    -------
    StanceResult

    Raises
    ------
    InvalidState
        ``zeta > 1`` off the section, a touchdown state that is not compressing, or a collapse
        (``z`` reaching 0, singular field) during stance.
    NoLiftoff
        No liftoff before ``t_max``.
    NoConvergence
        The event could not be verified (``|zeta - 1| > 10^-(dps-1)`` at the located event).

    Examples
    --------
    >>> from symfactor.symbolic.models import slip2d
    >>> import mpmath
    >>> with mpmath.mp.workdps(30):  # Sigma (23) at (at least) the requested precision
    ...     z0, zd0 = mpmath.mpf("0.8772"), mpmath.mpf("-0.0764")
    ...     x0 = [-mpmath.sqrt(1 - z0**2), z0, mpmath.sqrt(2 * (mpmath.mpf("2.1") - z0) - zd0**2), zd0]
    >>> r = integrate_stance(slip2d(), x0, dps=20)
    >>> mpmath.nstr(r.t, 15), r.x[1] > 0, abs(r.event_residual) < mpmath.mpf(10) ** -18
    ('0.631050446410755', True, True)
    """
    if not isinstance(model, SlipModel):
        raise InvalidParameter("model", model, "a SlipModel (symfactor.symbolic.models.slip2d / slip3d)")
    check_dps(dps)
    n = len(model.state)
    tmax = _compiled(model).t_max if t_max is None else t_max
    try:
        tmax_f = float(tmax)
    except (TypeError, ValueError):
        raise InvalidParameter("t_max", t_max, "a positive number") from None
    if not (math.isfinite(tmax_f) and tmax_f > 0):
        raise InvalidParameter("t_max", t_max, "a positive finite number")
    prec = prec_bits(dps, INTEGRATOR_GUARD_BITS)
    with mpfr_context(prec):
        x0 = _state_in(model, xhat0)
        # the same stance asked again (fixed-point searches, claims sharing a fixed point): the
        # result is a pure function of the tape, the exact start, dps, jacobian and t_max
        key = (id(_compiled(model).stance), tuple(x0), dps, bool(jacobian), tmax_f)
        hit = _RESULTS.get(key)
        if hit is not None:
            return hit
        te, st, steps, _tau = _run(model, x0, dps, jacobian=jacobian, t_max=tmax_f)
        xe = st[:n]
        zeta_minus_1 = gmpy2.sqrt(xe[0] ** 2 + xe[1] ** 2) - 1
        stm = gradt = jac = None
        if jacobian:
            comp = _compiled(model)
            f = comp.field(xe)
            dg = comp.event_grad(xe)
            Phi = [[st[n + i * n + j] for j in range(n)] for i in range(n)]
            denom = gmpy2.fsum(a * b for a, b in zip(dg, f))
            if denom <= 0:
                raise InvalidState(f"liftoff is tangential: grad(g) . f = {float(denom)} <= 0 at the event")
            gPhi = [gmpy2.fsum(dg[k] * Phi[k][j] for k in range(n)) for j in range(n)]
            gt_row = [-v / denom for v in gPhi]
            J = [[Phi[i][j] + f[i] * gt_row[j] for j in range(n)] for i in range(n)]
    with mpmath.mp.workdps(dps):
        res = to_mpf(zeta_minus_1)
        tol = mpmath.mpf(10) ** (-(dps - 1))
        if abs(res) > tol:
            raise NoConvergence("liftoff event verification |zeta - 1|", res, tol, None,
                                "the located event state is not on zeta = 1; report this state")
        out_x = tuple(to_mpf(v) for v in xe)
        if jacobian:
            stm = _mat([[to_mpf(v) for v in row] for row in Phi])
            jac = _mat([[to_mpf(v) for v in row] for row in J])
            gradt = _mat([[to_mpf(v) for v in gt_row]])
        out = StanceResult(t=to_mpf(te), x=out_x, stm=stm, jacobian=jac, grad_t=gradt,
                           event_residual=res, steps=steps, dps=dps)
    if len(_RESULTS) > 4096:
        _RESULTS.clear()
    _RESULTS[key] = out
    return out


#: Results of :func:`integrate_stance` by (stance tape, exact start, dps, jacobian, t_max); the
#: tapes live in :func:`~symfactor.numeric.tape.cached_tape`'s cache for the process, so their
#: ids are never reused.
_RESULTS: dict = {}


def clear_cache() -> None:
    """Forget the memoised stance results (benchmarks time the integration itself)."""
    _RESULTS.clear()


def stance_flow(model: SlipModel, xhat0, time, *, dps: int = 30):
    """The stance flow :math:`\\hat f_1^{\\,time}(\\hat x_0)` of eq. (13) (no event; ``time`` may be negative).

    Returns
    -------
    tuple of mpf
        The full state after ``time``.
    """
    if not isinstance(model, SlipModel):
        raise InvalidParameter("model", model, "a SlipModel")
    check_dps(dps)
    prec = prec_bits(dps, INTEGRATOR_GUARD_BITS)
    with mpfr_context(prec):
        x0 = _state_in(model, xhat0)
        T = to_mpfr(time, "time")
        _t, st, _steps, _ = _run(model, x0, dps, jacobian=False, t_end=T)
    with mpmath.mp.workdps(dps):
        return tuple(to_mpf(v) for v in st)
