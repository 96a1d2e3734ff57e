"""The first root of a scalar function of time after a start instant: the one event/first-root service.

This module owns the event rule every layer uses for a touchdown (19) -- "the FIRST ``t`` after
``t_start`` with ``h(t) = 0``":

* **Certified bracket** (:func:`first_root` with interval extensions ``h_iv``, ``dh_iv``): cells of
  ``(t_start, t_end]`` are visited left to right in ``mpmath.iv``; a cell whose enclosure of ``h``
  (natural and mean-value form, intersected) excludes 0 holds no root, a cell whose enclosure of
  ``dh/dt`` excludes 0 is monotone and holds a root iff its end values differ in sign, other cells
  are bisected.  Every earlier root is thus EXCLUDED rigorously, so two close roots that a coarse
  grid would step over are found (the result says ``certified=True``).
* **Root at the start** divided out: when ``|h(t_start)| <= start_tol`` only a sign change
  strictly after ``t_start`` counts; the sign just after it is that of ``dh/dt`` (the factor
  ``t - t_start`` divided out), and the certified search starts after a ``delta`` on which the
  enclosure of ``dh/dt`` has that sign.
* **Fallback scan** (no interval extension, or a cell the enclosures cannot decide, e.g. a domain
  edge of ``acos``): a double-precision grid of spacing ``step``, each cell also tested with the
  cubic Hermite interpolant of ``h`` and ``dh/dt`` (a possible double crossing is subdivided) --
  a heuristic, stated as such by ``certified=False``.
* **Refinement**: safeguarded Newton (bisection fallback) inside the bracket to the working
  precision ``dps``; the result carries ``h`` and ``dh/dt`` at the root.
* :data:`IV_NAMESPACE`: interval versions of the elementary functions for ``sympy.lambdify``.

Layering.  The module is pure mpmath (plus ``sympy.lambdify`` in the one symbolic entry point)
and imports no module of the numeric engine, only :mod:`symfactor.symbolic.errors`.
``numeric/flight.py`` calls :func:`first_root` with its policy's compiled functions; the symbolic
layer (``symbolic/involution.py``, ``characteristics.py``, ``hybrid_flight_map.py``) reaches the
numeric layer ONLY through :func:`first_root_of_expression`, imported inside the functions that
need it (never at import time).  ``tests/test_layering_audit.py`` checks both rules.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import mpmath
from mpmath import mp

from symfactor.symbolic.errors import InvalidParameter, NoConvergence, NotReal

__all__ = ["FirstRoot", "IV_NAMESPACE", "first_root", "first_root_of_expression"]

_IV = mpmath.iv
#: Precision (decimal digits) of the mpf bookkeeping of the certified search (cell ends, midpoints).
_BRACKET_DPS = 20
#: A cell narrower than this (relative) without a sign change is a tangency: no crossing.
_TANGENCY_WIDTH = mpmath.mpf("1e-13")


# ----------------------------------------------------------------------------- result
@dataclass(frozen=True)
class FirstRoot:
    """The first root of ``h`` on ``(t_start, t_end]``, or the statement that there is none.

    Attributes
    ----------
    t : mpf or None
        The root (working precision), ``None`` when ``h`` does not change sign on the window.
    bracket : tuple of mpf or None
        The sign-change bracket the root was refined in.
    residual, slope : mpf or None
        ``h(t)`` and ``dh/dt(t)`` at the root.
    start_value : mpf
        ``h(t_start)``.
    start_sign : int
        Sign of ``h`` just after ``t_start`` (+1 / -1; that of ``dh/dt`` for a root at the start;
        0 when ``h`` and ``dh/dt`` both vanish there: a grazing start, nothing is searched).
    certified : bool
        True when interval enclosures excluded every root before the bracket (False: the
        double-precision scan decided, a heuristic).
    dps : int
        Working precision (decimal digits) of the refinement.
    t_start, t_end : mpf
        The search window.
    """

    t: mpmath.mpf | None
    bracket: tuple | None
    residual: mpmath.mpf | None
    slope: mpmath.mpf | None
    start_value: mpmath.mpf
    start_sign: int
    certified: bool
    dps: int
    t_start: mpmath.mpf
    t_end: mpmath.mpf

    @property
    def found(self) -> bool:
        return self.t is not None

    def to_dict(self) -> dict:
        s = (lambda v: None if v is None else mpmath.nstr(v, self.dps))  # noqa: E731
        return {"t": s(self.t), "bracket": None if self.bracket is None else [s(v) for v in self.bracket],
                "residual": None if self.residual is None else mpmath.nstr(self.residual, 5),
                "slope": s(self.slope), "start_value": s(self.start_value), "start_sign": self.start_sign,
                "certified": self.certified, "dps": self.dps, "t_start": s(self.t_start), "t_end": s(self.t_end)}


# ----------------------------------------------------------------------------- interval extensions
def _iv_monotone(f, increasing: bool):
    """Interval extension of a monotone real function (outward-rounded by a relative 2^-45)."""

    def ext(x):
        x = _IV.mpf(x)
        with mp.workprec(80):
            lo, hi = f(mpmath.mpf(x.a)), f(mpmath.mpf(x.b))
            if isinstance(lo, mpmath.mpc) or isinstance(hi, mpmath.mpc):
                raise ValueError("outside the domain")
            if not increasing:
                lo, hi = hi, lo
            pad = mpmath.mpf(2) ** -45
            return _IV.mpf([lo - pad * (1 + abs(lo)), hi + pad * (1 + abs(hi))])

    return ext


#: ``sympy.lambdify`` namespace of interval functions (``modules=[IV_NAMESPACE, "mpmath"]``).
IV_NAMESPACE = {
    "mpf": _IV.mpf, "pi": _IV.pi, "e": _IV.e, "E": _IV.e,
    "cos": _IV.cos, "sin": _IV.sin, "tan": _IV.tan, "exp": _IV.exp, "log": _IV.log, "sqrt": _IV.sqrt,
    "acos": _iv_monotone(mpmath.acos, False), "asin": _iv_monotone(mpmath.asin, True),
    "atan": _iv_monotone(mpmath.atan, True),
}


# ----------------------------------------------------------------------------- the search
def _sign(v) -> int:
    return 1 if v > 0 else (-1 if v < 0 else 0)


def first_root(h: Callable, dh: Callable, t_start, t_end, *, dps: int, h_iv: Callable | None = None,
               dh_iv: Callable | None = None, scan: Callable | None = None, step: float | Callable | None = None,
               start_tol=None, expect_sign: int | None = None, max_cells: int = 4000) -> FirstRoot:
    """The first root of ``h`` on ``(t_start, t_end]``, certified when interval extensions are given.

    Parameters
    ----------
    h, dh : callable ``t -> mpf``
        The function and its exact time derivative at the working precision.
    t_start, t_end : number
        The window; a root AT ``t_start`` (``|h(t_start)| <= start_tol``) is divided out.
    dps : int
        Working precision (scoped here): Newton stops at a relative step ``10^-(dps-2)``.
    h_iv, dh_iv : callable ``iv.mpf -> iv.mpf``, optional
        Interval extensions of ``h`` and ``dh``; without them (or when they cannot decide) the
        double-precision scan brackets the root.
    scan : callable ``float -> (float, float)``, optional
        ``(h, dh)`` in double precision for the fallback scan (default: ``h``, ``dh`` at 15 digits).
        Its exceptions propagate (the caller knows what a failed evaluation means).
    step : float or callable ``() -> float``, optional
        Grid spacing of the scan (default ``min(span / 400, 0.01)``); a callable is asked only when
        the scan runs (e.g. a spacing probed from the policy's angular rate).
    start_tol : mpf, optional
        ``|h(t_start)|`` at or below it is a root at the start (default ``10^-(dps-4)``).
    expect_sign : {+1, -1}, optional
        The sign ``h`` must have just after ``t_start`` (e.g. the toe above the ground); with
        another sign nothing is searched and ``t = None`` (``start_sign`` says why).
    max_cells : int
        Cells the certified search may visit before it gives up to the scan.

    Returns
    -------
    FirstRoot
        ``t = None`` when ``h`` keeps the sign it has just after ``t_start`` on the whole window
        (or that sign is not ``expect_sign``, or the start is grazing: ``h = dh/dt = 0`` there).

    Raises
    ------
    InvalidParameter
        ``t_end <= t_start`` or a bad ``dps``.
    NoConvergence
        The refinement did not converge.
    """
    if not isinstance(dps, int) or isinstance(dps, bool) or dps < 8:
        raise InvalidParameter("dps", dps, "an integer >= 8 (working digits of the first-root refinement)")
    with mp.workdps(dps):
        ts, te = mpmath.mpf(t_start), mpmath.mpf(t_end)
        if not te > ts:
            raise InvalidParameter("t_end", mpmath.nstr(te, 8), f"a time after t_start = {mpmath.nstr(ts, 8)}")
        tol = mpmath.mpf(10) ** (-(dps - 4)) if start_tol is None else mpmath.mpf(start_tol)
        h0 = h(ts)
        at_start = abs(h0) <= tol
        start_sign = _sign(dh(ts)) if at_start else _sign(h0)
        if start_sign == 0 or (expect_sign is not None and start_sign != expect_sign):
            return FirstRoot(None, None, None, None, h0, start_sign, False, dps, ts, te)
        br, certified = "undecided", False
        if h_iv is not None and dh_iv is not None:
            with mp.workdps(_BRACKET_DPS):
                try:
                    br = _interval_bracket(h_iv, dh_iv, ts, te, start_sign, max_cells)
                except (ValueError, ZeroDivisionError, TypeError, ArithmeticError):
                    br = "undecided"  # e.g. a domain edge inside the window
            certified = br != "undecided"
        if br == "undecided":
            if scan is None:
                def scan(x):
                    with mp.workdps(15):
                        return float(h(mpmath.mpf(x))), float(dh(mpmath.mpf(x)))
            span = float(te - ts)
            dt = step() if callable(step) else step
            br = _scan_bracket(scan, float(ts), float(te), dt or min(span / 400, 0.01),
                               start_sign if at_start else None)
        if br is None:
            return FirstRoot(None, None, None, None, h0, start_sign, certified, dps, ts, te)
        a, b = (mpmath.mpf(v) for v in br)
        b = min(b, te)
        tt = _refine(h, dh, a, b, dps)
        return FirstRoot(tt, (a, b), h(tt), dh(tt), h0, start_sign, certified, dps, ts, te)


def _interval_bracket(H, D, t_start, t_end, start_sign: int, max_cells: int):
    """First sign change of ``h`` on ``(t_start, t_end]`` by interval enclosures (rigorous), or None.

    Cells are processed left to right.  A cell whose enclosure of ``h`` excludes 0 holds no root; a
    cell where the enclosure of ``dh/dt`` excludes 0 is monotone, so it holds a root iff the end
    values differ in sign (the first such cell is returned); other cells are bisected.  Below a
    relative width of ``1e-13`` a cell without sign change is a tangency or a pair of crossings the
    enclosures cannot separate: the search is then ``"undecided"`` (not certified).  Returns
    ``"undecided"`` when ``max_cells`` is exceeded.
    """

    def sign(T):
        e = H(T)
        return 1 if e.a > 0 else (-1 if e.b < 0 else 0)

    a, b = mpmath.mpf(t_start), mpmath.mpf(t_end)
    if sign(_IV.mpf(a)) == 0:
        # a root at (or too close to tell from) the start: find delta on which dh/dt has the sign h
        # has just after the start, so [a, a + delta] holds no further root
        delta = (b - a) / 64
        for _ in range(60):
            d = D(_IV.mpf([a, a + delta]))
            if (d.a > 0) if start_sign > 0 else (d.b < 0):
                break
            delta /= 2
        else:
            return "undecided"
        a = a + delta
    stack = [(a, b)]
    cells = 0
    while stack:
        lo, hi = stack.pop()
        cells += 1
        if cells > max_cells:
            return "undecided"
        T = _IV.mpf([lo, hi])
        d = D(T)
        mid = (lo + hi) / 2
        e = H(T)
        # mean-value form h(T) in h(mid) + D(T) (T - mid), intersected with the natural enclosure
        e_mv = H(_IV.mpf(mid)) + d * (T - mid)
        if max(e.a, e_mv.a) > 0 or min(e.b, e_mv.b) < 0:
            continue
        s_lo, s_hi = sign(_IV.mpf(lo)), sign(_IV.mpf(hi))
        if d.a > 0 or d.b < 0:
            if s_lo != s_hi:
                return lo, hi
            continue
        if hi - lo < _TANGENCY_WIDTH * max(1, abs(hi)):
            if s_lo != s_hi:
                return lo, hi
            # a tangency or a pair of crossings closer than the cell: not decided by the enclosures
            return "undecided"
        stack.append((mid, hi))
        stack.append((lo, mid))
    return None


def _hermite_may_cross(a, b, ha, hb, da, db) -> bool:
    """Could a function with these end values/slopes cross zero twice inside (a, b)?

    Uses the cubic Hermite interpolant sampled densely plus a slope-bound test.
    """
    L = b - a
    m = max(abs(da), abs(db))
    for i in range(1, 16):
        s = i / 16.0
        h00 = 2 * s**3 - 3 * s**2 + 1
        h10 = s**3 - 2 * s**2 + s
        h01 = -2 * s**3 + 3 * s**2
        h11 = s**3 - s**2
        v = h00 * ha + h10 * L * da + h01 * hb + h11 * L * db
        if (v > 0) != (ha > 0):
            return True
    # the end slopes point towards zero from both sides and the values are small: suspicious
    if (ha > 0) == (hb > 0):
        toward = (da < 0 if ha > 0 else da > 0) and (db > 0 if hb > 0 else db < 0)
        if toward and min(abs(ha), abs(hb)) < m * L:
            return True
    return False


def _scan_bracket(ev, t_start: float, t_end: float, step: float, start_sign: int | None):
    """First sign change of ``h`` on ``(t_start, t_end]`` in double precision: ``(a, b)`` or None.

    ``start_sign`` (a root at the start) is the sign of ``h`` just after ``t_start``; ``None``
    when ``h(t_start) != 0`` to working precision (then a float 0 there takes the slope's sign).
    """
    span = t_end - t_start
    n = max(int(math.ceil(span / step)), 1)
    dt = span / n
    a = t_start
    ha, da = ev(a)
    if start_sign is not None:  # the factor (t - t_start) divided out: only the sign just after counts
        ha = math.copysign(max(abs(ha), 1e-300), start_sign)
    elif ha == 0.0:
        ha = da if da != 0.0 else 0.0
    for i in range(1, n + 1):
        b = t_start + i * dt if i < n else t_end
        hb, db = ev(b)
        if hb == 0.0 or (hb > 0) != (ha > 0):
            return a, b
        if _hermite_may_cross(a, b, ha, hb, da, db):
            m = 64  # subdivide this cell finely
            aa, haa = a, ha
            for j in range(1, m + 1):
                bb = a + (b - a) * j / m
                hbb, _ = ev(bb)
                if hbb == 0.0 or (hbb > 0) != (haa > 0):
                    return aa, bb
                aa, haa = bb, hbb
        a, ha, da = b, hb, db
    return None


def _refine(h, dh, a, b, dps):
    """Safeguarded Newton (bisection fallback) for ``h = 0`` on the bracket ``[a, b]``."""
    ha = h(a)
    hb = h(b)
    if ha == 0 and a > 0:
        return a
    if hb == 0:
        return b
    if abs(ha) <= mpmath.mpf(10) ** (-dps + 4):
        # root at the start instant: move a slightly inside (bracket's sign is that just after)
        ha = dh(a) * (b - a) * mpmath.mpf("1e-300")
    tt = (a + b) / 2
    eps = mpmath.mpf(10) ** (-(dps - 2))
    for _ in range(200):
        v = h(tt)
        if v == 0:
            return tt
        if (v > 0) == (ha > 0):
            a, ha = tt, v
        else:
            b, hb = tt, v
        d = dh(tt)
        if d != 0 and abs(v / d) <= eps * max(1, abs(tt)):
            # a converged Newton step: tt is the root to working precision, even when the rounded
            # step lands on the bracket's end (which would otherwise restart a bisection from afar)
            return tt - v / d if a <= tt - v / d <= b else tt
        new = tt - v / d if d != 0 else (a + b) / 2
        if not (a < new < b):
            new = (a + b) / 2
        step = abs(new - tt)
        tt = new
        if step <= eps * max(1, abs(tt)):
            return tt
        if b - a <= eps * max(1, abs(tt)):
            return (a + b) / 2
    raise NoConvergence("first-root refinement (h = 0)", mpmath.nstr(h(tt), 5), mpmath.nstr(eps, 5), 200)


# ----------------------------------------------------------------------------- the symbolic layer's entry point
_COMPILED: dict = {}


def _compile(expr, symbol, names: tuple):
    """mpmath and interval functions of ``expr`` and ``d expr / d symbol`` over ``(symbol, *names)``, cached."""
    key = (expr, symbol, names)
    hit = _COMPILED.get(key)
    if hit is not None:
        return hit
    import sympy as sp  # noqa: PLC0415 - only the symbolic entry point compiles expressions

    args = (symbol, *names)
    d_expr = sp.diff(expr, symbol)
    f = sp.lambdify(args, expr, modules="mpmath")
    g = sp.lambdify(args, d_expr, modules="mpmath")
    try:
        f_iv = sp.lambdify(args, expr, modules=[IV_NAMESPACE, "mpmath"])
        g_iv = sp.lambdify(args, d_expr, modules=[IV_NAMESPACE, "mpmath"])
        probe = [_IV.mpf([0.1, 0.2])] + [_IV.mpf(0.5)] * len(names)
        for fn in (f_iv, g_iv):
            if not isinstance(_IV.mpf(fn(*probe)), type(_IV.mpf(1))):
                f_iv = g_iv = None
                break
    except Exception:  # noqa: BLE001 - any failure means: no interval extension, use the scan
        f_iv = g_iv = None
    if len(_COMPILED) > 256:
        _COMPILED.clear()
    _COMPILED[key] = out = (f, g, f_iv, g_iv)
    return out


def _point(value, interval: bool):
    """A parameter value as mpf (working precision) or as an interval enclosing it exactly."""
    p, q = getattr(value, "p", None), getattr(value, "q", None)  # a sympy Rational / Integer
    if p is not None and q is not None:
        return _IV.mpf(int(p)) / int(q) if interval else mpmath.mpf(int(p)) / int(q)
    if not isinstance(value, (str, int, float, mpmath.mpf)):
        value = str(value)  # e.g. a sympy Float: its decimal digits
    return _IV.mpf(value) if interval else mpmath.mpf(value)


def first_root_of_expression(expr, symbol, t_start, t_end, *, dps: int, params: Mapping | None = None,
                             step: float | None = None, expect_sign: int | None = None) -> FirstRoot:
    """The first root in ``symbol`` of a SymPy expression on ``(t_start, t_end]``: the symbolic layer's
    one entry point into the numeric layer.

    ``expr`` and its exact derivative are compiled once per ``(expr, symbol, parameter names)`` to
    mpmath and, where every function has one, to interval extensions (:data:`IV_NAMESPACE`), then
    :func:`first_root` brackets (certified when the extensions decide), divides out a root at
    ``t_start`` and refines.

    Parameters
    ----------
    expr : sympy.Expr
        ``h`` in ``symbol`` and the symbols of ``params``.
    symbol : sympy.Symbol
    t_start, t_end : number
    dps : int
        Working precision (scoped).
    params : mapping Symbol -> value, optional
        Values of the other symbols (SymPy rationals are kept exact in the enclosures; strings are
        read at the working precision).
    step : float, optional
        Grid spacing of the fallback scan.
    expect_sign : {+1, -1}, optional
        As for :func:`first_root`.

    Returns
    -------
    FirstRoot

    Raises
    ------
    NotReal
        ``h`` is complex (beyond rounding) at a point the scan evaluates.
    """
    if not hasattr(expr, "free_symbols"):  # a string would be sympified (evaluated) by lambdify
        raise InvalidParameter("expr", repr(expr)[:60], "a SymPy expression (user text goes through the whitelist "
                               "parser, symfactor.symbolic.expressions)")
    params = dict(params or {})
    names = tuple(params)
    f, g, f_iv, g_iv = _compile(expr, symbol, names)
    with mp.workdps(dps):
        vals = [_point(params[s], False) for s in names]
        slack = mpmath.mpf(10) ** (-dps + 3)

        def real(v, tt):
            if isinstance(v, mpmath.mpc):
                if abs(v.imag) > slack * max(1, abs(v.real)):
                    raise NotReal(mpmath.nstr(tt, 8), mpmath.nstr(v, 8))
                return v.real
            return mpmath.mpf(v)  # a constant derivative is lambdified to a Python number

        h = lambda tt: real(f(tt, *vals), tt)  # noqa: E731
        dh = lambda tt: real(g(tt, *vals), tt)  # noqa: E731
        h_iv = dh_iv = None
        if f_iv is not None:
            ivals = [_point(params[s], True) for s in names]
            h_iv = lambda T: _IV.mpf(f_iv(T, *ivals))  # noqa: E731
            dh_iv = lambda T: _IV.mpf(g_iv(T, *ivals))  # noqa: E731
        return first_root(h, dh, t_start, t_end, dps=dps, h_iv=h_iv, dh_iv=dh_iv, step=step,
                          expect_sign=expect_sign)
