"""Small helpers shared by the numeric modules: precision checks, exact constants, formatting.

One place for what the stance, flight, return-map, fixed-point and orbit modules all need, so
their messages and limits cannot drift apart.
"""

from __future__ import annotations

from collections.abc import Sequence

import mpmath
import sympy as sp
from mpmath import mp

from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.expressions import exact_number

__all__ = ["DPS_MIN", "DPS_MAX", "check_dps", "exact_constant", "mp_const", "fmt_vector"]

DPS_MIN = 10
DPS_MAX = 2000


def check_dps(dps, name: str = "dps") -> int:
    """Refuse a working precision that is not an integer in ``[DPS_MIN, DPS_MAX]`` digits."""
    if isinstance(dps, bool) or not isinstance(dps, int) or dps < DPS_MIN or dps > DPS_MAX:
        raise InvalidParameter(name, dps, f"an integer number of decimal digits between {DPS_MIN} and {DPS_MAX}")
    return dps


#: Exact real constants from user values (one implementation, in the expression layer).
exact_constant = exact_number


def mp_const(value, name: str = "value") -> mpmath.mpf:
    """An exact constant (e.g. ``21/10``, ``pi``, ``"1/6"``) as an mpf at the current precision."""
    v = exact_constant(value, name)
    if v.is_Rational:
        return mpmath.mpf(int(v.p)) / int(v.q)
    return mpmath.mpf(str(sp.N(v, mp.dps + 10)))


def fmt_vector(x: Sequence, digits: int = 10) -> str:
    """``(a, b, ...)`` with ``digits`` significant digits, for error messages."""
    return "(" + ", ".join(mpmath.nstr(v, digits) for v in x) + ")"
