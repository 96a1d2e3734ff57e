"""Number plumbing of the Taylor tapes: MPFR contexts, conversions, exact integers.

Owns the conversion of user numbers (mpmath ``mpf``, strings, ints, floats, SymPy numbers) to
gmpy2 ``mpfr`` at a local context precision and back to ``mpf``; the bits of a working
precision (:func:`prec_bits`); Horner evaluation of a coefficient list; and the namespace of
elementary functions that the generated Python code of a tape (:mod:`.codegen_mpfr`) runs on,
for ``mpfr`` and for Python ``float``.
"""

from __future__ import annotations

import math

import gmpy2
import sympy as sp

from symfactor.symbolic.errors import InvalidParameter

from .precision import INTEGRATOR_GUARD_BITS, check_dps, digits_to_bits

__all__ = ["KINDS", "prec_bits", "mpfr_context", "to_mpfr", "to_mpf", "horner", "namespace"]

#: Number types the generated Python code of a tape runs on.
KINDS = ("mpfr", "float")


def prec_bits(dps: int, guard: int = INTEGRATOR_GUARD_BITS) -> int:
    """Working precision in bits for ``dps`` decimal digits plus ``guard`` guard bits
    (:func:`symfactor.numeric.precision.digits_to_bits`; any ``dps >= 5`` is accepted here, the
    API's range is checked at the boundary)."""
    return digits_to_bits(check_dps(dps, "dps", lo=5, hi=10**6), guard)


def mpfr_context(prec: int):
    """A local gmpy2 context at ``prec`` bits (nothing leaks to the caller's context)."""
    return gmpy2.context(gmpy2.get_context(), precision=prec)


def to_mpfr(value, name: str = "value"):
    """Convert mpf / str / int / float / mpfr / SymPy number to ``mpfr`` at the current context.

    mpmath ``mpf`` is converted exactly through its mantissa and exponent (then rounded to the
    current gmpy2 precision); strings are read by MPFR at the current precision.
    """
    import mpmath

    if isinstance(value, bool):
        raise InvalidParameter(name, value, "a real number (mpf, str, int, float or mpfr)")
    if isinstance(value, gmpy2.mpfr().__class__):
        return +value
    if isinstance(value, mpmath.mpf):
        sign, man, exp, _bc = value._mpf_
        if not man:
            if exp == 0 or value == 0:
                return gmpy2.mpfr(0)
            raise InvalidParameter(name, value, "a finite real number")
        m = gmpy2.mpz(-man if sign else man)
        return gmpy2.mul_2exp(gmpy2.mpfr(m, max(gmpy2.get_context().precision, int(m.bit_length()))), exp) * 1
    if isinstance(value, (int, gmpy2.mpz().__class__)):
        return gmpy2.mpfr(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise InvalidParameter(name, value, "a finite real number")
        return gmpy2.mpfr(value)
    if isinstance(value, str):
        try:
            out = gmpy2.mpfr(value.strip())
        except (ValueError, TypeError):
            raise InvalidParameter(name, value, "a decimal number string such as '0.8772'") from None
        if not gmpy2.is_finite(out):
            raise InvalidParameter(name, value, "a finite real number")
        return out
    if isinstance(value, sp.Basic):
        if not (value.is_number and value.is_real):
            raise InvalidParameter(name, value, "a real number")
        digits = int(gmpy2.get_context().precision * 0.30103) + 10
        return gmpy2.mpfr(str(sp.N(value, digits)))
    if isinstance(value, mpmath.mpc):
        raise InvalidParameter(name, value, "a real number, not complex")
    import numbers

    if isinstance(value, numbers.Integral):  # numpy integers
        return gmpy2.mpfr(int(value))
    if isinstance(value, numbers.Real):  # numpy floating scalars
        return to_mpfr(float(value), name)
    raise InvalidParameter(name, value, "a real number (mpf, str, int, float or mpfr)")


def to_mpf(value):
    """Convert an ``mpfr`` (or float) to an mpmath ``mpf`` at the current mpmath precision."""
    import mpmath
    from mpmath.libmp import from_man_exp

    if isinstance(value, float):
        return mpmath.mpf(value)
    if not gmpy2.is_finite(value):
        raise InvalidParameter("value", value, "a finite number (computation overflowed)")
    if value == 0:
        return mpmath.mpf(0)
    man, exp = value.as_mantissa_exp()
    return mpmath.mpf(from_man_exp(int(man), int(exp), mpmath.mp.prec, "n"))


def horner(coeffs, tau):
    """Evaluate ``sum_k coeffs[k] tau^k``."""
    acc = coeffs[-1] * 1
    for c in reversed(coeffs[:-1]):
        acc = acc * tau + c
    return acc


_INTS: dict = {}


def _mpfr_ints(n: int):
    """``(N, NN)`` with ``N[k] = k`` and ``NN[k] = -k`` as exact 64-bit ``mpfr`` (``k < n``).

    Dividing by an ``mpfr`` holding the integer exactly rounds like dividing by the Python int
    (one correctly rounded operation at the context precision) but avoids the int conversion.
    """
    hit = _INTS.get(("mpfr", n))
    if hit is None:
        hit = (tuple(gmpy2.mpfr(k, 64) for k in range(n)), tuple(gmpy2.mpfr(-k, 64) for k in range(n)))
        _INTS[("mpfr", n)] = hit
    return hit


def _float_ints(n: int):
    hit = _INTS.get(("float", n))
    if hit is None:
        hit = (tuple(float(k) for k in range(n)), tuple(float(-k) for k in range(n)))
        _INTS[("float", n)] = hit
    return hit


def namespace(kind: str) -> dict:
    """The functions the generated Python code of a tape calls, for ``kind`` ``"mpfr"`` or ``"float"``."""
    if kind == "mpfr":
        return {"sqrt": gmpy2.sqrt, "exp": gmpy2.exp, "log": gmpy2.log, "sin_cos": gmpy2.sin_cos,
                "atan": gmpy2.atan, "asin": gmpy2.asin, "fsum": gmpy2.fsum, "zero": gmpy2.mpfr(0),
                "ints": _mpfr_ints}
    return {"sqrt": math.sqrt, "exp": math.exp, "log": math.log,
            "sin_cos": lambda a: (math.sin(a), math.cos(a)), "atan": math.atan, "asin": math.asin,
            "fsum": math.fsum, "zero": 0.0, "ints": _float_ints}
