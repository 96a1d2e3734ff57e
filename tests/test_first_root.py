"""The one first-root service (numeric/first_root.py) against independent scans written here.

* A pair of close roots between two points of a coarse grid: the service (certified by interval
  enclosures) returns the FIRST root, equal to the first sign change of a dense mpmath scan
  refined by bisection in this file and to the known root; the coarse sign grid the service
  replaced steps over the pair and lands on a later root (the reason for certification).
* The same event as a SLIP touchdown (19): ``h2 = z(t) - cos(phi)`` with a policy built so that
  ``h2`` equals the test function, through numeric/flight.py, symbolic/involution.py and
  symbolic/hybrid_flight_map.py (all three must return the first root).
* The root at the start divided out, the expected start sign, no root, a domain edge after the
  root, a complex ``h`` and bad windows.
"""

import math

import mpmath
import pytest
import sympy as sp

from symfactor.numeric.first_root import IV_NAMESPACE, first_root, first_root_of_expression
from symfactor.numeric.flight import touchdown
from symfactor.symbolic.errors import InvalidParameter, NotReal
from symfactor.symbolic.models import slip2d, t, z0, zd0
from symfactor.symbolic.policy import Policy

#: Two roots c -+ d, 2e-3 apart, strictly between the grid points 0.20 and 0.21, then a third at T1.
C, D, T1 = sp.Rational(2053, 10000), sp.Rational(1, 1000), sp.Rational(5977, 10000)
G = ((t - C) ** 2 - D**2) * (T1 - t)
FIRST = C - D  # 0.2043, exactly


def _dense_first_root(f, a, b, step):
    """First sign change of ``f`` on a dense mpmath grid, refined by bisection (independent route)."""
    n = int(mpmath.ceil((b - a) / step))
    x0, f0 = a, f(a)
    for i in range(1, n + 1):
        x1 = a + (b - a) * i / n
        f1 = f(x1)
        if f0 * f1 <= 0:
            for _ in range(120):  # plain bisection of the cell
                xm = (x0 + x1) / 2
                if f(xm) * f0 > 0:
                    x0, f0 = xm, f(xm)
                else:
                    x1 = xm
            return (x0 + x1) / 2
        x0, f0 = x1, f1
    return None


def _coarse_first_root(f, a, b, cells):
    """The sign grid the removed searches used (sign of f at grid points only)."""
    prev = f(a + (b - a) / (10 * cells))
    for i in range(1, cells + 1):
        x = a + (b - a) * i / cells
        fx = f(x)
        if (fx > 0) != (prev > 0):
            return mpmath.findroot(f, (a + (b - a) * (i - 1) / cells, x), solver="anderson")
        prev = fx
    return None


def test_close_pair_of_roots_first_one_found_and_certified():
    with mpmath.workdps(30):
        f = sp.lambdify(t, G, modules="mpmath")
        dense = _dense_first_root(f, mpmath.mpf(0), mpmath.mpf(1), mpmath.mpf("2e-5"))
        coarse = _coarse_first_root(f, mpmath.mpf(0), mpmath.mpf(1), 100)
    fr = first_root_of_expression(G, t, 0, 1, dps=30)
    assert fr.certified and fr.start_sign == 1
    with mpmath.workdps(30):
        assert abs(fr.t - dense) < mpmath.mpf(10) ** -25
        assert abs(fr.t - mpmath.mpf(FIRST.p) / FIRST.q) < mpmath.mpf(10) ** -27
        assert abs(coarse - mpmath.mpf(T1.p) / T1.q) < mpmath.mpf(10) ** -20  # the grid skipped the pair
        assert abs(fr.residual) < mpmath.mpf(10) ** -27 and fr.slope < 0


def test_callables_with_and_without_interval_extensions():
    """first_root on plain callables: certified with enclosures; the double-precision scan alone is a
    heuristic (``certified`` False) that must still not skip the pair here (Hermite subdivision)."""
    f = sp.lambdify(t, G, modules="mpmath")
    g = sp.lambdify(t, sp.diff(G, t), modules="mpmath")
    f_iv = sp.lambdify(t, G, modules=[IV_NAMESPACE, "mpmath"])
    g_iv = sp.lambdify(t, sp.diff(G, t), modules=[IV_NAMESPACE, "mpmath"])
    with mpmath.workdps(40):
        want = mpmath.mpf(FIRST.p) / FIRST.q
    cert = first_root(f, g, 0, 1, dps=40, h_iv=f_iv, dh_iv=g_iv)
    heur = first_root(f, g, 0, 1, dps=40, step=0.01)
    assert cert.certified and not heur.certified
    with mpmath.workdps(40):
        assert abs(cert.t - want) < mpmath.mpf(10) ** -37
        assert abs(heur.t - want) < mpmath.mpf(10) ** -37


def test_every_layer_returns_the_first_touchdown_of_a_grazing_policy():
    """phi = 2 pi - acos(z(t) - g(t)) makes h2 = z - cos(phi) equal g: touchdown at c - d exactly."""
    m = slip2d()
    z_t = z0 + zd0 * t - t**2 / 2
    pol = Policy(2 * sp.pi - sp.acos(z_t - G), {}, "liftoff", "grazing")
    x0 = ("0.9", "0.3")
    with mpmath.workdps(30):
        want = mpmath.mpf(FIRST.p) / FIRST.q
        fl = touchdown(m, pol, x0, dps=30)
        assert abs(fl.t - want) < mpmath.mpf(10) ** -27 and fl.on_section
        from symfactor.symbolic.involution import solve_touchdown

        T, s = solve_touchdown(m, pol.bound(m), x0, dps=30)
        assert abs(T - want) < mpmath.mpf(10) ** -27 and s < 0
        from symfactor.symbolic.hybrid_flight_map import flight_phase, touchdown_time
        from symfactor.symbolic.models import builtin_model

        fp = flight_phase(builtin_model("slip2d"))
        assert [s_.name for s_ in fp.start] == ["y0", "z0", "yd0", "zd0"]
        state = dict(zip(fp.start, (sp.Integer(0), sp.Rational(9, 10), sp.Rational(1, 2), sp.Rational(3, 10))))
        Th = touchdown_time(fp, pol.bound(m), state, dps=30)
        assert abs(Th - want) < mpmath.mpf(10) ** -27


def test_root_at_the_start_is_divided_out():
    h = sp.sin(t) * (t - 2)  # h(0) = 0, negative just after, next root t = 2 (before pi)
    fr = first_root_of_expression(h, t, 0, 3, dps=30)
    assert fr.start_sign == -1 and fr.start_value == 0
    with mpmath.workdps(30):
        assert abs(fr.t - 2) < mpmath.mpf(10) ** -27
    # grazing start (h = dh/dt = 0): nothing is searched
    assert first_root_of_expression(t**2 * (t - 1), t, 0, 2, dps=30).start_sign == 0


def test_expected_sign_no_root_and_domain_edge():
    wrong = first_root_of_expression(1 - t, t, 0, 2, dps=20, expect_sign=-1)
    assert wrong.t is None and wrong.start_sign == 1 and not wrong.found
    none = first_root_of_expression(1 + t**2, t, 0, 5, dps=20)
    assert none.t is None and none.certified  # enclosures excluded every root
    # sqrt(1 - t) is complex beyond t = 1, after the root 3/4: the root is still found
    edge = first_root_of_expression(sp.sqrt(1 - t) - sp.Rational(1, 2), t, 0, 2, dps=20)
    with mpmath.workdps(20):
        assert abs(edge.t - mpmath.mpf("0.75")) < mpmath.mpf(10) ** -17
    d = edge.to_dict()
    assert set(d) >= {"t", "bracket", "residual", "certified", "start_sign", "dps"} and d["t"].startswith("0.75")


def test_complex_h_and_bad_window_are_refused():
    with pytest.raises(NotReal, match="not real"):
        first_root_of_expression(sp.acos(2 - t) - 1, t, 0, 3, dps=20)
    with pytest.raises(InvalidParameter, match="t_end"):
        first_root_of_expression(t - 1, t, 2, 1, dps=20)
    with pytest.raises(InvalidParameter, match="dps"):
        first_root_of_expression(t - 1, t, 0, 2, dps=3)
    assert math.isclose(float(first_root_of_expression(t - 1, t, 0, 2, dps=20).t), 1.0)


def test_refinement_reaches_working_precision_two_precisions():
    """A convex approach: Newton iterates stay on one side and the last rounded step lands on the
    bracket's end.  The dps 30 root must agree with the dps 60 one to ~1e-29 (an early version of
    the refinement restarted a bisection there and stopped 1e-28 off)."""
    h2 = z0 + zd0 * t - t**2 / 2 - sp.cos(3 * (t - zd0) ** 2 + 2 + t)
    params = {z0: sp.Rational(9, 10), zd0: sp.Rational(1, 2)}
    lo = first_root_of_expression(h2, t, sp.Rational(1, 2), 6, dps=30, params=params)
    hi = first_root_of_expression(h2, t, sp.Rational(1, 2), 6, dps=60, params=params)
    with mpmath.workdps(60):
        assert abs(lo.t - hi.t) < mpmath.mpf(10) ** -29 * abs(hi.t)
        assert abs(lo.residual) < mpmath.mpf(10) ** -29


def test_a_pair_closer_than_the_enclosures_resolve_is_not_certified():
    """Two crossings 1e-14 apart at t = 1/3 (h > 0 between 0 and 1/3): the enclosures cannot split
    them, so the answer must not be certified (it was t = None, 'no root', with certified True)."""
    a, d = sp.Rational(1, 3), sp.Rational(1, 10**14)
    fr = first_root_of_expression((t - a) * (t - a - d), t, 0, 1, dps=40)
    with mpmath.workdps(40):
        assert not fr.certified or (fr.t is not None and abs(fr.t - mpmath.mpf(a.p) / a.q) < mpmath.mpf(10) ** -30)


def test_the_expression_entry_point_refuses_a_string(capfd):
    """``first_root_of_expression`` lambdifies; a string would be evaluated, so it is refused."""
    with pytest.raises(InvalidParameter, match="SymPy expression"):
        first_root_of_expression('__import__("os").system("echo PWNED")', t, 0, 1, dps=20)
    assert "PWNED" not in capfd.readouterr().out
