"""Small helpers shared by the numeric modules: exact constants, formatting (and the precision check of :mod:`.precision`).

One place for what the stance, flight, return-map, fixed-point and orbit modules all need, so
their messages and limits cannot drift apart.
"""

from __future__ import annotations

from collections.abc import Sequence

import mpmath
import sympy as sp
from mpmath import mp

from symfactor.symbolic.expressions import exact_number

from .precision import CONVERSION_GUARD_DIGITS, DPS_MAX, DPS_MIN, check_dps

__all__ = ["DPS_MIN", "DPS_MAX", "check_dps", "exact_constant", "mp_const", "fmt_vector"]

#: ``check_dps``, ``DPS_MIN`` and ``DPS_MAX`` are :mod:`symfactor.numeric.precision`'s (re-exported here).

#: Exact real constants from user values (one implementation, in the expression layer).
exact_constant = exact_number


def mp_const(value, name: str = "value") -> mpmath.mpf:
    """An exact constant (e.g. ``21/10``, ``pi``, ``"1/6"``) as an mpf at the current precision."""
    v = exact_constant(value, name)
    if v.is_Rational:
        return mpmath.mpf(int(v.p)) / int(v.q)
    return mpmath.mpf(str(sp.N(v, mp.dps + CONVERSION_GUARD_DIGITS)))


def fmt_vector(x: Sequence, digits: int = 10) -> str:
    """``(a, b, ...)`` with ``digits`` significant digits, for error messages."""
    return "(" + ", ".join(mpmath.nstr(v, digits) for v in x) + ")"
