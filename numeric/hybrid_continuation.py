"""Fixed-point branches of a HybridModel along one parameter, and where their stability changes.

:func:`branch` follows a fixed point along parameter values (each Newton starts at the previous
point).  
:func:`stability_change` locates the parameter value where an eigenvalue modulus of the branch
crosses 1 (the stability changes when it is the spectral radius), by regula falsi (Illinois) on
``prod_i (|lambda_i| - 1)`` to ``1e-12`` by default (each evaluation a fixed point polished at
``dps``), and names the type from the critical eigenvalue: ``-1`` flip (period doubling),
``+1`` fold (saddle-node / transcritical / pitchfork: one real eigenvalue through 1), a complex
pair Neimark-Sacker.
"""

from __future__ import annotations

from dataclasses import dataclass

import mpmath
from mpmath import mp

from symfactor.symbolic.errors import InvalidParameter, NoConvergence
from symfactor.symbolic.expressions import exact_number

from .hybrid_fixed_point import fixed_points
from .precision import MAP_GUARD_DIGITS
from .roots import illinois

__all__ = ["branch", "crossings", "stability_change", "StabilityChange"]


def _crossing_function(fp):
    """``prod_i (|lambda_i| - 1)``: continuous in the parameter, changes sign when one modulus crosses 1."""
    out = mpmath.mpf(1)
    for e in fp.eigenvalues:
        out *= abs(e) - 1
    return out


def crossings(br, ztol=None) -> list:
    """Index pairs ``(i, j)`` of a branch bracketing a crossing of an eigenvalue modulus through 1:
    ``j = i + 1`` for a sign change of :func:`_crossing_function`, ``j = i`` for a point where it
    vanishes to ``ztol`` (default ``10^-(dps-6)``) between points of opposite signs."""
    if not br:
        return []
    ztol = mpmath.mpf(10) ** (-(br[0][1].dps - 6)) if ztol is None else ztol
    f = [_crossing_function(fp) for _v, fp in br]
    sign = [0 if abs(v) <= ztol else (1 if v > 0 else -1) for v in f]
    out = []
    for i in range(len(f) - 1):
        if sign[i] and sign[i + 1] and sign[i] != sign[i + 1]:
            out.append((i, i + 1))
        elif sign[i] == 0 and 0 < i and sign[i - 1] and sign[i + 1] and sign[i - 1] != sign[i + 1]:
            out.append((i, i))
    return out


def branch(model, param: str, values, guess, *, dps: int = 20) -> list:
    """``[(value, HybridFixedPoint)]`` along ``values`` of ``param`` from ``guess``; stops at the
    first value where Newton fails (the branch ends or turns)."""
    out = []
    g = guess
    for v in values:
        try:
            (fp,) = fixed_points(model.with_params(**{param: exact_number(v, param)}), dps=dps, guess=g)
        except NoConvergence:
            break
        out.append((v, fp))
        g = fp.x
    return out


@dataclass(frozen=True)
class StabilityChange:
    """Where a branch's spectral radius crosses 1.

    Attributes
    ----------
    param, value : str, mpf
        The parameter and its critical value (to ``tol``).
    eigenvalue : mpc
        The critical eigenvalue at ``value``.
    kind : str
        ``"flip (period doubling)"``, ``"fold"`` or ``"Neimark-Sacker"``.
    stable_side : str
        ``"below"``, ``"above"`` or ``"neither"``: where the branch is asymptotically stable.
    fixed_point : HybridFixedPoint
        The fixed point at ``value``.
    tol : mpf
    """

    param: str
    value: object
    eigenvalue: object
    kind: str
    stable_side: str
    fixed_point: object
    tol: object

    def to_dict(self) -> dict:
        d = self.fixed_point.dps
        with mp.workdps(d):
            return {"param": self.param, "value": mpmath.nstr(self.value, d), "tol": mpmath.nstr(self.tol, 3),
                    "eigenvalue": [mpmath.nstr(mpmath.re(self.eigenvalue), d), mpmath.nstr(mpmath.im(self.eigenvalue), d)],
                    "kind": self.kind, "stable_side": self.stable_side, "fixed_point": self.fixed_point.to_dict()}


def stability_change(model, param: str, lo, hi, guess, *, dps: int = 20, tol=None, max_iter: int = 60) -> StabilityChange:
    """The value of ``param`` in ``[lo, hi]`` where the branch through ``guess`` (a fixed point at
    ``lo``) changes stability.

    Raises
    ------
    InvalidParameter
        The spectral radius minus 1 does not change sign between ``lo`` and ``hi``.
    """
    tol = mpmath.mpf(10) ** (-min(12, dps - 4)) if tol is None else mpmath.mpf(tol)

    with mp.workdps(dps + MAP_GUARD_DIGITS):  # the bisection on the crossing function: Newton's guard
        def at(p, g):
            (fp,) = fixed_points(model.with_params(**{param: exact_number(p, param)}), dps=dps, guess=g)
            return fp, _crossing_function(fp)

        a, b = mpmath.mpf(exact_number(lo, param)), mpmath.mpf(exact_number(hi, param))
        fa_fp, fa = at(a, guess)
        ztol = mpmath.mpf(10) ** (-(dps - 6))
        if abs(fa) <= ztol:  # the crossing is at a grid point
            b, fb, fb_fp = a, fa, fa_fp
        else:
            fb_fp, fb = at(b, fa_fp.x)
        if abs(fb) <= ztol:
            a, fa = b, fb
        if fa * fb > 0:
            raise InvalidParameter(param, f"[{lo}, {hi}]", "an interval over which an eigenvalue modulus crosses 1 "
                                   f"(prod(|lambda| - 1) = {mpmath.nstr(fa, 5)} and {mpmath.nstr(fb, 5)})")
        side_lo = fixed_points(model.with_params(**{param: exact_number(a - mpmath.mpf(10) ** -6, param)}),
                               dps=dps, guess=fa_fp.x)[0].stability if a == b else fa_fp.stability
        side_hi = fixed_points(model.with_params(**{param: exact_number(b + mpmath.mpf(10) ** -6, param)}),
                               dps=dps, guess=fb_fp.x)[0].stability if a == b else fb_fp.stability
        stable_side = ("below" if side_lo == "asymptotically stable" else
                       "above" if side_hi == "asymptotically stable" else "neither")
        last = {"fp": fa_fp}

        def f(m):
            last["fp"], fm = at(m, last["fp"].x)
            return fm

        br = illinois(f, a, b, fa, fb, xtol=tol, max_iter=max_iter)  # regula falsi, Illinois modification
        a, b, value = br.a, br.b, br.root
        fp, _ = at(value, last["fp"].x)
        crit = min(fp.eigenvalues, key=lambda e: abs(abs(e) - 1))
        if abs(mpmath.im(crit)) > mpmath.mpf(10) ** (-(dps // 2)):
            kind = "Neimark-Sacker"
        elif mpmath.re(crit) < 0:
            kind = "flip (period doubling)"
        else:
            kind = "fold"
        return StabilityChange(param, value, crit, kind, stable_side, fp, b - a)
