"""Exact zero tests: is an expression identically zero, cheaply when a cheap route decides.

``sympy.simplify`` tries dozens of rewritings and is the most expensive step of most symbolic
checks, yet most residuals that vanish already vanish after expansion or after cancelling a
common denominator.  :func:`is_zero` tries those exact routes first and calls ``simplify`` only
when they do not reach ``0``; :func:`simplify_residual` does the same for a residual that is
kept (``0`` when it vanishes, else the ``simplify``'d form, exactly what ``simplify`` alone would
return).  Every route is an exact symbolic rewriting, never a numerical evaluation: a ``True``
here is a proof, as ``simplify(e) == 0`` is.
"""

from __future__ import annotations

import sympy as sp
from sympy.polys.polyerrors import PolynomialError

__all__ = ["is_zero", "simplify_residual"]


def _cheap_zero(e: sp.Expr) -> bool:
    """True when ``e`` is 0 after ``expand`` or after ``cancel`` (both exact); False: undecided."""
    if e == 0:
        return True
    try:
        if sp.expand(e) == 0:
            return True
        return sp.cancel(e) == 0
    except (PolynomialError, TypeError, ValueError, NotImplementedError):  # not a rational function of its atoms
        return False


def is_zero(expr) -> bool:
    """True when ``expr`` is identically zero: by ``expand``, ``cancel`` or, failing both, ``simplify``.

    Parameters
    ----------
    expr : sympy.Expr or number

    Returns
    -------
    bool
        ``True`` only with an exact symbolic proof; ``False`` when no route reached ``0`` (as
        ``simplify(expr) == 0`` would say).
    """
    e = sp.sympify(expr)
    if isinstance(e, sp.Expr) and _cheap_zero(e):
        return True
    return sp.simplify(e) == 0


def simplify_residual(expr) -> sp.Expr:
    """``0`` when a cheap exact route shows ``expr`` vanishes, else ``sympy.simplify(expr)``."""
    e = sp.sympify(expr)
    if isinstance(e, sp.Expr) and _cheap_zero(e):
        return sp.Integer(0)
    return sp.simplify(e)
