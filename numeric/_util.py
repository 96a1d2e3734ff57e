"""Small helpers shared by the numeric modules: precision checks, exact constants, formatting.

One place for what the stance, flight, return-map, fixed-point and orbit modules all need, so
their messages and limits cannot drift apart.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

import mpmath
import sympy as sp
from mpmath import mp

from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.expressions import parse_constant

__all__ = ["DPS_MIN", "DPS_MAX", "check_dps", "exact_constant", "mp_const", "fmt_vector"]

DPS_MIN = 10
DPS_MAX = 2000


def check_dps(dps, name: str = "dps") -> int:
    """Refuse a working precision that is not an integer in ``[DPS_MIN, DPS_MAX]`` digits."""
    if isinstance(dps, bool) or not isinstance(dps, int) or dps < DPS_MIN or dps > DPS_MAX:
        raise InvalidParameter(name, dps, f"an integer number of decimal digits between {DPS_MIN} and {DPS_MAX}")
    return dps


def exact_constant(value, name: str = "value") -> sp.Expr:
    """A user-supplied real constant as an exact SymPy number, never via ``sympify`` of a string.

    ``str`` is parsed by the whitelist parser (:func:`symfactor.symbolic.expressions.parse_constant`,
    ``"3.3"`` -> ``33/10``, ``"pi"``, ``"1/6"``); ``int`` -> ``Integer``; ``float`` -> the Rational
    of its shortest decimal repr (``0.1`` -> ``1/10``); ``Fraction`` -> ``Rational``; ``mpf`` ->
    its exact binary value; real SymPy numbers pass unchanged.

    Raises
    ------
    InvalidParameter
        Anything else (``bool``, NaN/inf, complex or symbolic values, other types).
    """
    if isinstance(value, bool):
        raise InvalidParameter(name, value, "a real number (int, float, exact string such as '1/6' or 'pi')")
    if isinstance(value, str):
        return parse_constant(value, name)
    if isinstance(value, int):
        return sp.Integer(value)
    if isinstance(value, float):
        if value != value or value in (float("inf"), float("-inf")):
            raise InvalidParameter(name, value, "a finite real number")
        return sp.Rational(repr(value))
    if isinstance(value, Fraction):
        return sp.Rational(value.numerator, value.denominator)
    if isinstance(value, mpmath.mpf):
        if not mpmath.isfinite(value):
            raise InvalidParameter(name, value, "a finite real number")
        man, exp = mpmath.mpf(value).man_exp
        return sp.Integer(man) * sp.Integer(2) ** exp
    if isinstance(value, sp.Basic):
        if value.is_number and value.is_real and value.is_finite:
            return value
        raise InvalidParameter(name, value, "a finite real SymPy number (no free symbols)")
    raise InvalidParameter(name, value, "a real number (int, float, exact string such as '1/6' or 'pi', SymPy number)")


def mp_const(value, name: str = "value") -> mpmath.mpf:
    """An exact constant (e.g. ``21/10``, ``pi``, ``"1/6"``) as an mpf at the current precision."""
    v = exact_constant(value, name)
    if v.is_Rational:
        return mpmath.mpf(int(v.p)) / int(v.q)
    return mpmath.mpf(str(sp.N(v, mp.dps + 10)))


def fmt_vector(x: Sequence, digits: int = 10) -> str:
    """``(a, b, ...)`` with ``digits`` significant digits, for error messages."""
    return "(" + ", ".join(mpmath.nstr(v, digits) for v in x) + ")"
