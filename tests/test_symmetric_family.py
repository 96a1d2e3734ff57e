"""numeric/symmetric_family.py: the branches of the symmetric stance family and the roots on them,
against independent routes written here (scipy brentq on the exact footnote-12 curve; scipy fsolve
on the two 3DoF conditions from a grid of starts; the full map R)."""

import numpy as np
import pytest
import sympy as sp
from scipy.optimize import brentq, fsolve

from symfactor.numeric.fast import FastReturnMap
from symfactor.symbolic.models import slip2d, slip3d
from symfactor.symbolic.policy import body_constant, rhex


def _same_set(a, b, tol):
    return (len(a) == len(b) and all(np.min(np.max(np.abs(np.asarray(b) - x), axis=1)) < tol for x in a))


@pytest.mark.parametrize("k", [sp.Rational(1, 2), sp.Rational(3, 4), 1])
def test_2dof_roots_are_brentq_on_the_exact_curve(k):
    """Zero conditions in zero unknowns: one branch per run of the curve, and the roots are those
    of scipy brentq on the exact footnote-12 curve (sign changes on the same grid) to 1e-12."""
    fm = FastReturnMap(slip2d(), rhex(14, k, sp.pi))
    zm = np.linspace(0.005, 0.9995, 800)
    fam = fm.symmetric_family(zm, grade=None, bisect_dx=None)
    assert fam.k == 0 and all(b.extra.shape == (b.z.size, 0) for b in fam.branches)
    curve = fm.mid_stance_curve(zm).x
    for b in fam.branches:  # the branch points are the curve's points
        np.testing.assert_array_equal(b.x, curve[np.searchsorted(zm, b.z)])

    def cond(z):
        x = fm.mid_stance_curve([z]).x[0]
        X0 = x * np.array([1.0, -1.0])
        T = 2 * X0[1]
        return X0[0] + X0[1] * T - 0.5 * T * T - np.cos(float(fm._phi([T], [X0])[0]))

    g = np.array([cond(z) if np.isfinite(curve[i, 0]) else np.nan for i, z in enumerate(zm)])
    ref = []
    for i in np.flatnonzero(np.isfinite(g[:-1]) & np.isfinite(g[1:]) & (g[:-1] * g[1:] < 0)):
        x = fm.mid_stance_curve([brentq(cond, zm[i], zm[i + 1], xtol=1e-15)]).x[0]
        if np.max(np.abs(fm.R2(x).x - x)) < 1e-8:
            ref.append(x)
    got = fm.symmetric_fixed_points(zm)
    assert len(ref) >= 2
    assert _same_set(ref, got, 1e-12)


def test_3dof_roots_contain_fsolve_from_a_grid():
    """The 3DoF branch scan (pitch condition solved on each height, policy condition along the
    branches) contains every symmetric fixed point that scipy fsolve finds on the two conditions
    from a grid of mid-stance starts, and each root it returns is fixed by R and R1 to 1e-9."""
    fm = FastReturnMap(slip3d(), body_constant(sp.Rational(1, 2)))
    got = fm.symmetric_fixed_points()
    assert got
    for x in got:
        assert np.max(np.abs(fm.R(x).x - x)) < 1e-9
        assert np.max(np.abs(fm.R1(x).x - x)) < 1e-9

    def conds(p):
        c = fm.mid_stance_curve(np.array([p]))
        if c.status[0] != "ok":
            return np.array([1e3, 1e3])
        lo = fm.G(c.x[0])  # (z, theta, zd, thetad) at liftoff
        T = 2 * lo[2]
        h2 = lo[0] + lo[2] * T - 0.5 * T * T - np.cos(float(fm._phi([T], [lo])[0]))
        return np.array([lo[1] + lo[3] * lo[2], h2])

    ref = []
    for z0 in np.linspace(0.5, 0.98, 13):
        for t0 in np.linspace(-1.5, 1.5, 9):
            p, info, ier, _ = fsolve(conds, [z0, t0], full_output=True, xtol=1e-13)
            if ier != 1 or np.max(np.abs(info["fvec"])) > 1e-11:
                continue
            x = fm.mid_stance_curve(np.array([p])).x[0]
            try:
                if np.max(np.abs(fm.R(x).x - x)) < 1e-9 and not any(np.max(np.abs(x - r)) < 1e-8 for r in ref):
                    ref.append(x)
            except Exception:  # noqa: BLE001 - a start whose flight fails is no fixed point
                continue
    assert len(ref) >= 2
    for x in ref:
        assert np.min(np.max(np.abs(np.asarray(got) - x), axis=1)) < 1e-9
