"""Fixed-point branches of a HybridModel along one parameter, and where their stability changes.

:func:`branch` follows a fixed point along parameter values (each Newton starts at the previous
point).  :func:`stability_change` locates the parameter value where the branch's spectral radius
crosses 1, by regula falsi (Illinois) on ``rho(p) - 1`` to ``1e-12`` by default (each evaluation a fixed point polished at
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

__all__ = ["branch", "stability_change", "StabilityChange"]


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
        ``"below"`` or ``"above"``: on which side of ``value`` the branch is asymptotically stable.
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

    with mp.workdps(dps + 8):
        def at(p, g):
            (fp,) = fixed_points(model.with_params(**{param: exact_number(p, param)}), dps=dps, guess=g)
            return fp, fp.spectral_radius - 1

        a, b = mpmath.mpf(exact_number(lo, param)), mpmath.mpf(exact_number(hi, param))
        fa_fp, fa = at(a, guess)
        fb_fp, fb = at(b, fa_fp.x)
        if fa * fb > 0:
            raise InvalidParameter(param, f"[{lo}, {hi}]", "an interval over which the spectral radius crosses 1 "
                                   f"(rho - 1 = {mpmath.nstr(fa, 5)} and {mpmath.nstr(fb, 5)})")
        stable_side = "below" if fa < 0 else "above"
        fp = fa_fp
        side = 0
        for _ in range(max_iter):
            if b - a <= tol:
                break
            m = b - fb * (b - a) / (fb - fa)  # regula falsi with the Illinois modification
            if not a < m < b:
                m = (a + b) / 2
            fp, fm = at(m, fp.x)
            if fm == 0:
                a = b = m
                break
            if fa * fm < 0:
                b, fb = m, fm
                if side == -1:
                    fa /= 2
                side = -1
            else:
                a, fa = m, fm
                if side == 1:
                    fb /= 2
                side = 1
        value = (a + b) / 2
        fp, _ = at(value, fp.x)
        crit = min(fp.eigenvalues, key=lambda e: abs(abs(e) - 1))
        if abs(mpmath.im(crit)) > mpmath.mpf(10) ** (-(dps // 2)):
            kind = "Neimark-Sacker"
        elif mpmath.re(crit) < 0:
            kind = "flip (period doubling)"
        else:
            kind = "fold"
        return StabilityChange(param, value, crit, kind, stable_side, fp, b - a)
