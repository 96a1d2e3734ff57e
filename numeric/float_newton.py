"""The float64 Newton on ``R(x) = x``: one batched iteration for every double-precision caller.

Owns :func:`float_newton` (and its result :class:`FloatNewton`): Newton's method with the exact
Jacobian on a batch of starts at once, each row its own iteration.  The callers differ only in
their options, not in their code:

* :meth:`symfactor.numeric.fast.FastReturnMap.fixed_point` -- one start, a backtracking line
  search (``line_search=True``), failures raised (``errors="raise"``);
* the float64 atlas solver of :mod:`symfactor.numeric.sweep` -- many warm starts, no line search,
  a step longer than ``max_step`` refused as a jump to another branch, a failing row dropped.

The map is a callable ``evaluate(X, jacobian) -> (RX, J, ok)`` on a ``(k, n)`` array of states:
``RX`` the images, ``J`` the ``(k, n, n)`` Jacobians (``None`` without ``jacobian``), ``ok`` a
boolean per row (``False``: the map failed there); it may raise
:class:`~symfactor.symbolic.errors.SymfactorError` for the whole call.  The MPFR Newton with the
precision ladder is :mod:`symfactor.numeric.newton`; this one is its double-precision sibling.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symfactor.symbolic.errors import InvalidParameter, SymfactorError

__all__ = ["FloatNewton", "float_newton", "line_search"]


@dataclass(frozen=True)
class FloatNewton:
    """Per-row outcome of :func:`float_newton` (``B`` starts, ``n`` coordinates).

    Attributes
    ----------
    x : ndarray, shape (B, n)
        The last iterate (after the last step when the iterations ran out).
    residual : ndarray, shape (B,)
        ``max |R(x) - x|`` at the last evaluation of each row (``inf`` if never evaluated).
    jacobian : ndarray, shape (B, n, n)
        ``D R`` at that evaluation (NaN if never evaluated).
    converged : ndarray of bool, shape (B,)
        ``residual <= tol`` (``x`` is then the evaluated point).
    active : ndarray of bool, shape (B,)
        Still iterating when ``max_iter`` ran out (``x`` one step past the evaluated point).
    iterations : ndarray of int, shape (B,)
        The number of the iteration of the last evaluation.
    """

    x: np.ndarray
    residual: np.ndarray
    jacobian: np.ndarray
    converged: np.ndarray
    active: np.ndarray
    iterations: np.ndarray


def line_search(evaluate, x, dx, res: float) -> float:
    """The damping of the step ``dx`` from ``x``: halve from 1 until the residual drops below ``res``.

    A trial at ``lam < 0.1`` that evaluates is accepted whatever its residual; a trial whose map
    fails (raises or ``ok`` false) is halved again, down to ``lam <= 1e-3`` (then ``2**-10``).
    """
    lam = 1.0
    while lam > 1e-3:
        try:
            xn = x + lam * dx
            RX, _, ok = evaluate(xn[None, :], False)
            if ok[0] and (float(np.max(np.abs(RX[0] - xn))) < res or lam < 0.1):
                break
        except SymfactorError:
            pass
        lam *= 0.5
    return lam


def float_newton(evaluate, X, *, tol: float, max_iter: int, max_step: float = np.inf, damped: bool = False,
                 errors: str = "drop") -> FloatNewton:
    """Newton's method on ``R(x) = x`` from each row of ``X``, all active rows in one ``evaluate`` call.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(X, jacobian) -> (RX, J, ok)`` (module docstring).
    X : array_like, shape (B, n) or (n,)
        The starts.
    tol : float
        A row has converged when ``max |R(x) - x| <= tol``.
    max_iter : int
        Evaluations per row at most.
    max_step : float
        A Newton step longer than this in the max-norm (or not finite) ends the row, unconverged.
    damped : bool
        Damp each step by :func:`line_search` (one extra evaluation per trial and row).
    errors : {"drop", "raise"}
        ``"drop"``: a raising ``evaluate`` ends every active row, a singular ``D R - I`` ends its
        row; ``"raise"``: both propagate (the caller reports them).

    Returns
    -------
    FloatNewton
    """
    if errors not in ("drop", "raise"):
        raise InvalidParameter("errors", errors, "'drop' or 'raise'")
    X = np.array(X, dtype=float, ndmin=2)
    B, n = X.shape
    eye = np.eye(n)
    active, ok = np.ones(B, dtype=bool), np.zeros(B, dtype=bool)
    res, J = np.full(B, np.inf), np.full((B, n, n), np.nan)
    its = np.zeros(B, dtype=int)
    for it in range(1, max_iter + 1):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        try:
            RX, JX, good = evaluate(X[idx], True)
        except SymfactorError:
            if errors == "raise":
                raise
            active[idx] = False
            break
        F = RX - X[idx]
        rs = np.max(np.abs(F), axis=1)
        good = np.asarray(good, dtype=bool) & np.isfinite(rs)
        active[idx[~good]] = False
        res[idx[good]], J[idx[good]], its[idx[good]] = rs[good], JX[good], it
        conv = good & (rs <= tol)
        ok[idx[conv]] = True
        active[idx[conv]] = False
        for j in np.flatnonzero(good & ~conv):
            b = idx[j]
            try:
                dx = np.linalg.solve(J[b] - eye, -F[j])
            except np.linalg.LinAlgError:
                if errors == "raise":
                    raise
                active[b] = False
                continue
            if not np.all(np.isfinite(dx)) or np.max(np.abs(dx)) > max_step:
                active[b] = False
                continue
            lam = line_search(evaluate, X[b], dx, float(rs[j])) if damped else 1.0
            X[b] = X[b] + lam * dx
    return FloatNewton(X, res, J, ok, active, its)
