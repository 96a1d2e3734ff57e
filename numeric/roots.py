"""Bracketed scalar roots: regula falsi with the Illinois modification, the one copy.

Used by the symmetric-orbit scan of :mod:`symfactor.numeric.fixed_point` (a function that may
fail to evaluate) and by the stability-change search of
:mod:`symfactor.numeric.hybrid_continuation` (which needs the final bracket, whose width is the
reported tolerance).  ``mpmath.findroot(solver="illinois")`` offers neither: it has no notion of a
failed evaluation and returns no bracket.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["Bracket", "illinois"]


@dataclass(frozen=True)
class Bracket:
    """The outcome of :func:`illinois`.

    Attributes
    ----------
    root : number
        The last iterate when ``|f| <= ftol`` there, else the midpoint of the final bracket.
    a, b : number
        The final bracket (``a == b == root`` when ``|f(root)| <= ftol``).
    iterations : int
        Evaluations of ``f`` made.
    """

    root: object
    a: object
    b: object
    iterations: int

    @property
    def width(self):
        return abs(self.b - self.a)


def illinois(f: Callable, a, b, fa, fb, *, xtol, ftol=0, max_iter: int = 80) -> Bracket | None:
    """Root of ``f`` in the sign-change bracket ``[a, b]`` (either order), ``f(a) = fa``, ``f(b) = fb``.

    Stops when the bracket is at most ``xtol`` wide or ``|f(c)| <= ftol``.  ``f`` may return None
    (no value there): the midpoint is tried instead, and a second None gives up (returns None).
    """
    side = 0
    for k in range(max_iter):
        if abs(b - a) <= xtol:
            return Bracket((a + b) / 2, a, b, k)
        c = (a * fb - b * fa) / (fb - fa)
        if not (min(a, b) < c < max(a, b)):
            c = (a + b) / 2
        fc = f(c)
        if fc is None:
            c = (a + b) / 2
            fc = f(c)
            if fc is None:
                return None
        if abs(fc) <= ftol:
            return Bracket(c, c, c, k + 1)
        if (fc > 0) == (fb > 0):
            b, fb = c, fc
            if side == -1:
                fa /= 2
            side = -1
        else:
            a, fa = c, fc
            if side == 1:
                fb /= 2
            side = 1
    return Bracket((a + b) / 2, a, b, max_iter)
