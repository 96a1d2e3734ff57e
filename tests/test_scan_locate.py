"""The locating scan of numeric/fixed_point.py: float64 vs MPFR grids, the lazy limited scan, and the
Newton ladder's residual hint.

Independent routes: the 3DoF candidates located on the float64 compiled core
(``locate="float64"``, numeric/fast.stance_float64) against the same scan run entirely at MPFR
precision (``locate="mpfr"``, numeric/stance.integrate_stance), and each candidate against
``R(x) = x`` of the MPFR return map; a limited scan against the unlimited one; the ladder with a
residual hint against the ladder without it and against ``mpmath.findroot``.
"""

import mpmath
import pytest
import sympy as sp
from mpmath import mp

from symfactor.numeric.fixed_point import find_fixed_point, symmetric_candidates
from symfactor.numeric.newton import newton
from symfactor.numeric.return_map import ReturnMap
from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models import slip2d, slip3d
from symfactor.symbolic.policy import Policy, body_constant
from test_newton import _system  # the same two-equation system as the ladder's own tests (tests/ is on sys.path)

BETA = sp.pi / 2 - sp.Rational(10562, 10000)  # Fig. 5, beta read from the horizontal
M3 = slip3d()


def _close(a, b, tol):
    return max(abs(u - v) for u, v in zip(a, b)) <= tol


def test_float64_located_3dof_candidate_is_the_mpfr_one():
    pol = body_constant(BETA)
    rf, rm = {}, {}
    cf = symmetric_candidates(M3, pol, limit=1, report=rf, locate="float64")
    cm = symmetric_candidates(M3, pol, limit=1, report=rm, locate="mpfr")
    assert len(cf) == len(cm) == 1
    with mp.workdps(20):
        (xf, pf), (xm, pm) = cf[0], cm[0]
        assert _close(xf, xm, mpmath.mpf(10) ** -13) and _close(pf, pm, mpmath.mpf(10) ** -13)
        # the same grid cells were visited and refined: only the arithmetic of the grid differs
        assert {k: rf[k] for k in ("scanned", "refined", "evaluated", "brackets")} == \
               {k: rm[k] for k in ("scanned", "refined", "evaluated", "brackets")}
        assert abs(rf["min_abs_h2"] - rm["min_abs_h2"]) < mpmath.mpf(10) ** -10
        R = ReturnMap(M3, pol, dps=20)
        assert _close(R.R(xf).x, xf, mpmath.mpf(10) ** -12)


def test_float64_located_root_is_finished_in_mpfr_to_a_fixed_point_of_R():
    """The float64-located root is finished by a quasi-Newton step in MPFR on the family's conditions:
    the candidate is a fixed point of the MPFR return map at dps 30 to ~1e-17 (the MPFR-located one
    only to ~1e-14), and one Newton step polishes it to the fixed point of the MPFR-located start."""
    pol = body_constant(BETA)
    (xf, _), = symmetric_candidates(M3, pol, limit=1, locate="float64")
    R = ReturnMap(M3, pol, dps=30)
    with mp.workdps(30):
        assert _close(R.R(xf).x, xf, mpmath.mpf(10) ** -16)
    a = find_fixed_point(M3, pol, dps=30, locate="float64")
    b = find_fixed_point(M3, pol, dps=30, locate="mpfr")
    assert a.iterations == 1 and a.residual <= mpmath.mpf(10) ** -30 and b.residual <= mpmath.mpf(10) ** -30
    with mp.workdps(30):
        assert _close(a.x, b.x, mpmath.mpf(10) ** -29)


def test_float64_and_mpfr_scans_agree_where_there_is_no_candidate():
    """The literal beta = 1.0562 (Fig. 5's vertical reading): no symmetric fixed point either way."""
    pol = body_constant(sp.Rational(10562, 10000))
    rf, rm = {}, {}
    assert symmetric_candidates(M3, pol, points=12, refine=2, report=rf, locate="float64") == []
    assert symmetric_candidates(M3, pol, points=12, refine=2, report=rm, locate="mpfr") == []
    assert rf["scanned"] == rm["scanned"] and rf["evaluated"] == rm["evaluated"] and rf["brackets"] == rm["brackets"] == 0
    with mp.workdps(20):
        assert abs(rf["min_abs_h2"] - rm["min_abs_h2"]) < mpmath.mpf(10) ** -10


def test_limited_scan_stops_early_with_the_first_candidate_of_the_full_scan():
    m = slip2d(E0="2.2514", gamma="14.935")
    pol = Policy.from_string("omega*t + k*acos(z0) + alpha_A", {"omega": "15.673", "k": "2.1568", "alpha_A": "pi"}, "liftoff")
    full, first = {}, {}
    every = symmetric_candidates(m, pol, report=full)
    one = symmetric_candidates(m, pol, limit=1, report=first)
    assert len(every) >= 2 and len(one) == 1
    assert one[0][0] == every[0][0] and one[0][1] == every[0][1]  # the same digits: the same decisions
    assert first["scanned"] < full["scanned"]


def test_locate_is_validated():
    with pytest.raises(InvalidParameter, match="locate"):
        symmetric_candidates(M3, body_constant(BETA), locate="float32")


def test_residual_hint_skips_the_rung_at_its_floor_and_keeps_every_iterate():
    with mp.workdps(40):
        ref = mpmath.findroot(lambda a, b: [a**2 + b**2 - 2, mpmath.exp(a - 1) - b], (mpmath.mpf("1.3"), mpmath.mpf("0.7")))
        guess = (mpmath.nstr(ref[0], 14), mpmath.nstr(ref[1], 14))  # |F| ~ 1e-13: at the 15-digit floor
    plain, hinted = [], []
    a = newton(_system(plain), guess, dps=30, tol=mpmath.mpf(10) ** -30, max_iter=10)
    b = newton(_system(hinted), guess, dps=30, tol=mpmath.mpf(10) ** -30, max_iter=10, residual_hint=mpmath.mpf(10) ** -13)
    assert plain[0] == 15 and hinted[0] == 30 and plain[1:] == hinted
    assert a.x == b.x and a.history == b.history and a.residual == b.residual and b.converged
    with mp.workdps(40):
        assert _close(b.x, ref, mpmath.mpf(10) ** -29)
    # a hint above the floor changes nothing
    late = []
    c = newton(_system(late), guess, dps=30, tol=mpmath.mpf(10) ** -30, max_iter=10, residual_hint=mpmath.mpf("1e-3"))
    assert late == plain and c.x == a.x


def test_scan_start_polishes_to_the_guess_start():
    """find_fixed_point from its own scan (ladder hinted) equals the polish of the same start given as a guess."""
    pol = body_constant(BETA)
    (x, _), = symmetric_candidates(M3, pol, limit=1)
    a = find_fixed_point(M3, pol, dps=30)
    b = find_fixed_point(M3, pol, guess=x, dps=30)
    assert a.x == b.x and a.residual == b.residual and a.eigenvalues == b.eigenvalues
