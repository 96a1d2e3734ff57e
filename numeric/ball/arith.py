"""Ball arithmetic basics: scoped precision, exact conversion into ``arb``, SymPy -> ball code.

Every number that enters the rigorous pipeline becomes an ``arb`` ball containing it:

* an mpmath ``mpf`` or a gmpy2 ``mpfr`` is a dyadic number and is converted EXACTLY (mantissa
  and exponent; radius 0) -- python-flint's own ``arb(mpf)`` goes through a double and must
  never be used;
* an integer is exact; a rational ``p/q`` is the ball ``arb(p) / q`` (correctly rounded,
  radius covering the error); a decimal string is parsed by Arb into a ball containing it;
* SymPy expressions (the stance field, the lift Sigma, a policy and its derivatives) are
  compiled into closures over ball operations by :func:`compile_expr`, a small interpreter of
  the expression tree: no ``lambdify`` (whose printer turns ``1/6`` into a double division), no
  float anywhere.

The precision of python-flint is global (``flint.ctx.prec``); :func:`workprec` scopes it.
"""

from __future__ import annotations

import contextlib

import flint
import gmpy2
import mpmath
import sympy as sp
from flint import arb

from symfactor.symbolic.errors import InvalidParameter, SymfactorError

__all__ = ["BallError", "workprec", "to_ball", "ball_interval", "compile_expr", "compile_matrix", "hull", "upper",
           "lower", "mag", "arb_str", "cache_key"]


class BallError(SymfactorError, ArithmeticError):
    """A rigorous step could not be certified (enclosure test, sign, root isolation).

    Attributes
    ----------
    what : str
        The certificate that failed.
    detail : str
        The enclosures that decided it.
    """

    def __init__(self, what: str, detail: str = ""):
        self.what = what
        self.detail = detail
        super().__init__(f"{what}: {detail}" if detail else what)


@contextlib.contextmanager
def workprec(bits: int):
    """Run a block at ``bits`` bits of Arb precision; the caller's precision is restored."""
    if isinstance(bits, bool) or not isinstance(bits, int) or bits < 16:
        raise InvalidParameter("prec", bits, "an integer number of bits >= 16")
    old = flint.ctx.prec
    flint.ctx.prec = bits
    try:
        yield
    finally:
        flint.ctx.prec = old


def _dyadic(man: int, exp: int) -> arb:
    """``man * 2^exp`` exactly (Arb's ``(mantissa, exponent)`` midpoint, radius 0, at any precision)."""
    return arb((flint.fmpz(man), exp))


def to_ball(value, name: str = "value") -> arb:
    """An ``arb`` ball containing ``value`` (exact for dyadic inputs).

    Parameters
    ----------
    value : arb, int, mpmath.mpf, gmpy2.mpfr, sympy number, fractions-like str
        ``float`` is refused (a double is not what the caller meant to prove something about).
    """
    if isinstance(value, arb):
        return value
    if isinstance(value, bool):
        raise InvalidParameter(name, value, "a real number (int, mpf, mpfr, SymPy number or decimal string)")
    if isinstance(value, int):
        return arb(value)
    if isinstance(value, mpmath.mpf):
        sign, man, exp, _bc = value._mpf_
        if not man:
            if value == 0:
                return arb(0)
            raise InvalidParameter(name, value, "a finite real number")
        return _dyadic(-int(man) if sign else int(man), int(exp))
    if isinstance(value, type(gmpy2.mpfr(0))):
        if not gmpy2.is_finite(value):
            raise InvalidParameter(name, value, "a finite real number")
        if value == 0:
            return arb(0)
        man, exp = value.as_mantissa_exp()
        return _dyadic(int(man), int(exp))
    if isinstance(value, str):
        text = value.strip()
        try:
            return to_ball(sp.Rational(text), name) if "/" in text else arb(text)
        except (ValueError, TypeError, sp.SympifyError):
            raise InvalidParameter(name, value, "a decimal number string such as '0.8772'") from None
    if isinstance(value, sp.Basic):
        expr = sp.sympify(value)
        if expr.free_symbols:
            raise InvalidParameter(name, value, "a number without free symbols")
        return compile_expr(expr, ())()
    if isinstance(value, float):
        raise InvalidParameter(name, value, "an exact number (int, mpf, mpfr, SymPy number or decimal string), not a float")
    raise InvalidParameter(name, value, "a real number (int, mpf, mpfr, SymPy number or decimal string)")


_KEYS: dict = {}


def cache_key(obj) -> str:
    """``repr(obj)`` of a frozen model or policy, memoised per object.

    The ball maps look their compiled tapes and policies up by it on every call, and SymPy's
    printing costs about a millisecond a time.  The object is kept alive with its key, so its
    ``id`` cannot be reused while it is cached.
    """
    hit = _KEYS.get(id(obj))
    if hit is not None and hit[0] is obj:
        return hit[1]
    key = repr(obj)
    if len(_KEYS) > 512:
        _KEYS.clear()
    _KEYS[id(obj)] = (obj, key)
    return key


def ball_interval(lo: arb, hi: arb) -> arb:
    """The smallest ball containing both balls (their convex hull)."""
    return lo.union(hi)


hull = ball_interval


def upper(b: arb):
    """Rigorous upper bound of a ball (an ``arb`` with radius 0)."""
    return arb(b.upper())


def lower(b: arb):
    """Rigorous lower bound of a ball."""
    return arb(b.lower())


def mag(b: arb):
    """Rigorous upper bound of ``|b|``."""
    return arb(b.abs_upper())


def arb_str(b: arb, digits: int = 25) -> str:
    """Decimal text ``mid +/- rad`` of a ball (Arb's rigorous printing)."""
    return b.str(digits, radius=True)


# ------------------------------------------------------------------------------ SymPy -> balls
_UNARY = {
    sp.sin: arb.sin, sp.cos: arb.cos, sp.tan: arb.tan, sp.exp: arb.exp, sp.log: arb.log,
    sp.asin: arb.asin, sp.acos: arb.acos, sp.atan: arb.atan, sp.sinh: arb.sinh, sp.cosh: arb.cosh,
    sp.tanh: arb.tanh,
}


def _ipow(base: arb, k: int) -> arb:
    """``base^k`` for an integer ``k >= 0`` by repeated squaring (python-flint 0.9's ``arb ** int`` is
    ``nan`` for a ball whose midpoint is exactly 0, e.g. ``sqrt(y^2 + z^2) - 1`` on the liftoff surface)."""
    out = arb(1)
    while k:
        if k & 1:
            out = out * base
        k >>= 1
        if k:
            base = base * base
    return out


def _pow(base: arb, e: sp.Expr):
    if e.is_Integer:
        k = int(e)
        if k >= 0:
            return _ipow(base, k)
        return 1 / _ipow(base, -k)
    if e.is_Rational and e.q == 2:
        root = base.sqrt()
        return _ipow(root, int(e.p)) if e.p > 0 else 1 / _ipow(root, int(-e.p))
    return None


def compile_expr(expr: sp.Expr, symbols):
    """Compile a SymPy expression into a function of balls ``f(*values) -> arb``.

    Parameters
    ----------
    expr : sympy.Expr
        Built from numbers, ``pi``, ``E``, the given symbols, ``+ * **`` and
        ``sin cos tan exp log asin acos atan sinh cosh tanh sqrt``.
    symbols : sequence of sympy.Symbol
        Argument order of the compiled function.

    Raises
    ------
    InvalidParameter
        An operation without a ball extension, or a free symbol not in ``symbols``.
    """
    symbols = tuple(symbols)
    index = {s: i for i, s in enumerate(symbols)}
    expr = sp.sympify(expr)
    extra = expr.free_symbols - set(symbols)
    if extra:
        raise InvalidParameter("expr", expr, f"an expression in {[str(s) for s in symbols]} (found {sorted(map(str, extra))})")
    memo: dict = {}

    def build(e):
        hit = memo.get(e)
        if hit is not None:
            return hit
        fn = _build(e)
        memo[e] = fn
        return fn

    def _build(e):
        if e in index:
            i = index[e]
            return lambda v: v[i]
        if e.is_Integer:
            c = arb(int(e))
            return lambda v: c
        if e.is_Rational:
            p, q = int(e.p), int(e.q)
            return lambda v: arb(p) / q
        if e is sp.pi:
            return lambda v: arb.pi()
        if e is sp.E:
            return lambda v: arb.const_e()
        if e.is_Float:
            c = to_ball(mpmath.mpf(e._mpf_))
            return lambda v: c
        if e.is_Add:
            parts = [build(a) for a in e.args]

            def add(v):
                s = parts[0](v)
                for p in parts[1:]:
                    s = s + p(v)
                return s
            return add
        if e.is_Mul:
            parts = [build(a) for a in e.args]

            def mul(v):
                s = parts[0](v)
                for p in parts[1:]:
                    s = s * p(v)
                return s
            return mul
        if e.is_Pow:
            b, ex = e.args
            fb = build(b)
            if ex.is_Rational and _pow(arb(2), ex) is not None:
                return lambda v: _pow(fb(v), ex)
            fe = build(ex)
            return lambda v: (fe(v) * fb(v).log()).exp()
        func = getattr(e, "func", None)
        if func in _UNARY and len(e.args) == 1:
            fa = build(e.args[0])
            op = _UNARY[func]
            return lambda v: op(fa(v))
        if func is sp.atan2:
            fy, fx = build(e.args[0]), build(e.args[1])
            return lambda v: arb.atan2(fy(v), fx(v))
        raise InvalidParameter("expr", e, "an expression with a ball extension (+ * ** sin cos tan exp log asin "
                                          "acos atan sqrt)")

    root = build(expr)

    def f(*values):
        if len(values) != len(symbols):
            raise InvalidParameter("values", len(values), f"{len(symbols)} balls")
        return root(values)

    return f


def compile_matrix(rows, symbols):
    """Compile a SymPy matrix (or nested list) entrywise: ``f(*values) -> list of lists of arb``."""
    M = sp.Matrix(rows)
    fns = [[compile_expr(M[i, j], symbols) for j in range(M.cols)] for i in range(M.rows)]
    return lambda *v: [[fn(*v) for fn in row] for row in fns]
