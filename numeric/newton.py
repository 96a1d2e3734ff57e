"""Damped Newton with the precision ladder: the one MPFR Newton of the fixed-point solvers.

The residual ``F`` and its Jacobian come from a callable evaluated at a requested precision.
Early iterates are evaluated at a precision matched to the digits they can gain: quadratic
convergence means a step from a residual ``10^-d`` yields at most about ``2 d`` digits, so the
next evaluation runs at ``min(dps, max(p, 2 d + margin))``.  A residual at the floor of its level
(``10^-(p - 3)``) raises the level to ``min(dps, 2 p + margin)`` without a step.  The last
evaluations, and the returned residual and evaluation, are always at the full ``dps``.

Used by :mod:`symfactor.numeric.fixed_point` (SLIP's factored return map) and
:mod:`symfactor.numeric.hybrid_fixed_point` (any HybridModel).  The float64 batch Newton of
:mod:`symfactor.numeric.sweep` is a separate numpy loop (one precision, no ladder).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mpmath
from mpmath import mp

from symfactor.symbolic.errors import NoConvergence, SymfactorError

from .precision import MAP_GUARD_DIGITS

__all__ = ["Ladder", "NewtonResult", "newton"]


@dataclass(frozen=True)
class Ladder:
    """The rising-precision rule of :func:`newton`.

    Attributes
    ----------
    start : int
        Precision of the first evaluation (capped at the full ``dps``).
    margin : int
        Digits added to twice the digits gained when choosing the next level.
    """

    start: int = 15
    margin: int = 8

    def first(self, full: int) -> int:
        return min(full, self.start)

    def at_floor(self, p: int, full: int, res) -> bool:
        """True when a residual cannot improve at level ``p`` (it is at ``10^-(p - 3)``)."""
        return p < full and res <= mpmath.mpf(10) ** (-(p - 3))

    def raised(self, p: int, full: int) -> int:
        return min(full, 2 * p + self.margin)

    def after_step(self, p: int, full: int, res) -> int:
        digits = int(-mpmath.log10(res)) if res > 0 else full
        return min(full, max(p, 2 * digits + self.margin))


@dataclass(frozen=True)
class NewtonResult:
    """The last iterate of :func:`newton` and its quality.

    Attributes
    ----------
    x : tuple of mpf
    residual : mpf
        ``|F(x)|_inf`` at ``dps``.
    iterations : int
        Newton steps taken (precision raises without a step are not counted).
    history : tuple of mpf
        Residual before each step, and the final one.
    dps : int
        Precision of the final evaluation (always the full ``dps``).
    tol : mpf
    evaluation : object
        What the callable returned with ``F`` at ``x`` and ``dps`` (e.g. the map's result).
    """

    x: tuple
    residual: object
    iterations: int
    history: tuple
    dps: int
    tol: object
    evaluation: object

    @property
    def converged(self) -> bool:
        return bool(self.residual <= self.tol)


def newton(evaluate: Callable, x, *, dps: int, tol, max_iter: int, ladder: Ladder = Ladder(),
           singular: str = "the Jacobian is singular", steps: int = 12, residual_hint=None) -> NewtonResult:
    """Damped Newton on ``F(x) = 0`` with rising precision.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(p, x) -> (F, J, evaluation)``: the residual vector ``F(x)`` (mpf sequence) and
        its Jacobian (an ``mpmath.matrix``) computed at ``p`` digits, and any object to return
        with the final iterate.  May raise SymfactorError for a trial point (the step is halved).
    x : sequence
        Starting point.
    dps : int
        Full precision; the answer is evaluated at it.
    tol : mpf
        Residual at which to stop (at the full ``dps``).
    max_iter : int
        Newton steps at most.
    ladder : Ladder
        The rising-precision rule.
    singular : str
        Hint of the NoConvergence raised when ``J`` is singular.
    steps : int
        Step halvings of the line search.
    residual_hint : mpf, optional
        What the caller expects ``|F(x)|_inf`` at the start to be (e.g. the tolerance the guess
        was solved to).  A rung whose floor the hint already meets is skipped: the ladder would
        evaluate there only to find the residual at the floor and raise the precision without
        a step, so the iterates are the same and one evaluation is saved.  A wrong hint costs
        time only (the final evaluations are at ``dps`` either way).

    Returns
    -------
    NewtonResult
        Not converged when the iteration limit or the line search stopped it: check
        :attr:`NewtonResult.converged`.

    Raises
    ------
    NoConvergence
        ``J`` is singular at an iterate.
    """
    full = dps
    with mp.workdps(full + MAP_GUARD_DIGITS):  # updates and linear solves: the map's guard (precision.py)
        tol = mpmath.mpf(tol)
        x = tuple(mpmath.mpf(v) for v in x)
        n = len(x)

        def ev(p, xx):
            F, J, out = evaluate(p, xx)
            return F, J, out, max(abs(v) for v in F)

        p = ladder.first(full)
        while residual_hint is not None and ladder.at_floor(p, full, mpmath.mpf(residual_hint)):
            p = ladder.raised(p, full)
        F, J, out, res = ev(p, x)
        history, it = [], 0
        while True:
            history.append(res)
            if p == full and res <= tol:
                break
            if it >= max_iter:
                break
            if ladder.at_floor(p, full, res):
                p = ladder.raised(p, full)
                F, J, out, res = ev(p, x)
                history.pop()
                continue
            try:
                step = mpmath.lu_solve(J, mpmath.matrix(F))
            except ZeroDivisionError:
                raise NoConvergence("fixed-point Newton", mpmath.nstr(res, 5), mpmath.nstr(tol, 5), it,
                                    singular) from None
            pn = ladder.after_step(p, full, res)
            lam, accepted = mpmath.mpf(1), False
            for _ in range(steps):
                xn = tuple(x[i] - lam * step[i] for i in range(n))
                try:
                    Fn, Jn, outn, resn = ev(pn, xn)
                except SymfactorError:
                    lam /= 2
                    continue
                if resn < res or resn <= tol:
                    accepted = True
                    break
                lam /= 2
            it += 1
            if not accepted:
                break
            x, F, J, out, res, p = xn, Fn, Jn, outn, resn, pn
        if p != full:
            F, J, out, res = ev(full, x)
            history.append(res)
        return NewtonResult(x=x, residual=res, iterations=it, history=tuple(history), dps=full, tol=tol,
                            evaluation=out)
