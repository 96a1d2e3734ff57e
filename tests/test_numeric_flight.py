"""Tests of symfactor.numeric.flight: flow (17), touchdown event (19), Jacobian of F2."""

import mpmath
import pytest
import sympy as sp
from hypothesis import given, strategies as st

from symfactor.numeric.flight import CallablePolicy, compile_policy, flight_flow, h2, touchdown
from symfactor.symbolic.errors import InvalidParameter, InvalidPolicy, InvalidState, NoTouchdown, SymfactorError
from symfactor.symbolic.models import slip2d, slip3d, t, z0
from symfactor.symbolic.policy import Policy, leg_retraction, rhex, rhex_family

M2 = slip2d()
M3 = slip3d()
RHEX1 = rhex(14, 1, sp.pi)


def _mp(v):
    return mpmath.mpf(str(v))


@given(z=st.floats(0.3, 1.5), zd=st.floats(-2, 2), th=st.floats(-0.5, 0.5), thd=st.floats(-2, 2),
       tt=st.floats(-1, 1))
def test_flight_flow_matches_symbolic_flow(z, zd, th, thd, tt):
    """Closed-form flow (17) on reduced coordinates vs the model's symbolic full-state flow."""
    start = [sp.Rational(0), sp.Rational(z), sp.Rational(th), sp.Rational(1), sp.Rational(zd), sp.Rational(thd)]
    sym = M3.flight_flow(sp.Rational(tt), start)
    with mpmath.workdps(30):
        num = flight_flow(tuple(mpmath.mpf(v) for v in (z, th, zd, thd)), mpmath.mpf(tt))
        expect = [sym[1], sym[2], sym[4], sym[5]]
        for a, b in zip(num, expect):
            assert abs(a - mpmath.mpf(sp.N(b, 40))) < mpmath.mpf(10) ** -28


def _dense_first_sign_change(cp, x0, t0, t1, n=4000):
    """Independent route: first sign change of h2 on a dense uniform grid in mpmath."""
    prev = h2(cp, x0, t0 + (t1 - t0) / n)
    for i in range(2, n + 1):
        tt = t0 + (t1 - t0) * i / n
        cur = h2(cp, x0, tt)
        if (cur > 0) != (prev > 0):
            return tt
        prev = cur
    return None


@pytest.mark.parametrize("omega", [14, 60, 250])
def test_touchdown_is_the_first_root_and_residual_verified(omega):
    pol = rhex(omega, 1, sp.pi)
    cp = compile_policy(M2, pol)
    with mpmath.workdps(30):
        x0 = (mpmath.mpf("0.9"), mpmath.mpf("0.4"))
        r = touchdown(M2, pol, x0, dps=30)
        assert abs(h2(cp, x0, r.t)) < mpmath.mpf(10) ** -29
        assert r.residual == h2(cp, x0, r.t) or abs(r.residual) < mpmath.mpf(10) ** -29
        t_fall = x0[1] + mpmath.sqrt(x0[1] ** 2 + 2 * x0[0])
        dense = _dense_first_sign_change(cp, x0, mpmath.mpf(0), t_fall)
        assert dense is not None and abs(dense - r.t) <= t_fall / 4000 + mpmath.mpf(10) ** -20
        # touchdown state is on the toe circle: z(t) = cos(phi)
        assert abs(r.x[0] - mpmath.cos(r.phi)) < mpmath.mpf(10) ** -29


@pytest.mark.parametrize("center", ["0.2", "0.2037", "0.4111", "0.77"])
def test_narrow_early_dip_is_not_missed(center):
    """A policy whose toe dips below the ground for a short time early in flight.

    phi = pi*(1 - b(t)) with a narrow bump b makes cos(phi) = -cos(pi b) jump up to +1 briefly
    near t = center (width ~0.004); the true first root is inside that dip.  The interval
    bracketing must find it wherever the bump sits.
    """
    c = sp.Rational(center)
    expr = sp.pi - sp.pi * sp.exp(-((t - c) / sp.Rational(2, 1000)) ** 2)
    pol = Policy(expr, {}, "liftoff", "narrow dip")
    cp = compile_policy(M2, pol)
    assert cp.phi_iv is not None  # the rigorous path is used for SymPy policies
    with mpmath.workdps(30):
        x0 = (mpmath.mpf("0.9"), mpmath.mpf("0.3"))
        r = touchdown(M2, pol, x0, dps=30)
        cm = mpmath.mpf(center)
        assert cm - mpmath.mpf("0.01") < r.t < cm
        assert abs(h2(cp, x0, r.t)) < mpmath.mpf(10) ** -28
        dense = _dense_first_sign_change(cp, x0, cm - mpmath.mpf("0.05"), cm + mpmath.mpf("0.05"), n=2000)
        assert abs(dense - r.t) < mpmath.mpf("1e-4")


@pytest.mark.parametrize("amplitude,early", [("1.5", False), ("2.6", True)])
def test_dip_counts_only_if_toe_reaches_ground(amplitude, early):
    """phi = pi + 4 t + A bump(t - 0.2): A = 1.5 brings the toe near but not onto the ground
    (cos(pi + 2.3) = 0.67 < z(0.2) = 0.94); A = 2.6 makes it touch inside the dip."""
    bump = sp.exp(-((t - sp.Rational(1, 5)) / sp.Rational(3, 1000)) ** 2)
    pol = Policy(sp.pi + 4 * t + sp.Rational(amplitude) * bump, {}, "liftoff", "dip")
    with mpmath.workdps(30):
        r = touchdown(M2, pol, ("0.9", "0.3"), dps=30)
        assert (r.t < mpmath.mpf("0.2")) is early
        if not early:
            assert r.t > mpmath.mpf("0.5")


def _fd_jacobian(f, x, h):
    n = len(x)
    J = mpmath.matrix(n, n)
    for j in range(n):
        xp = list(x)
        xm = list(x)
        xp[j] += h
        xm[j] -= h
        fp, fm = f(xp), f(xm)
        for i in range(n):
            J[i, j] = (fp[i] - fm[i]) / (2 * h)
    return J


@pytest.mark.parametrize("model,policy,x0", [
    (M2, RHEX1, ("0.88", "0.1")),
    (M2, rhex(14, sp.Rational(33, 10), sp.pi), ("0.85", "0.3")),
    (M2, Policy(sp.pi + 9 * t + sp.Rational(1, 2) * sp.acos(z0) + sp.sin(3 * t) / 5, {}, "liftoff", "mix"), ("0.9", "0.5")),
    (M3, rhex_family(1, sp.pi + 12 * t), ("0.87", "0.05", "0.2", "0.3")),
    (M3, rhex_family(2, sp.pi + 12 * t + sp.sin(t)), ("0.87", "0.05", "0.2", "-0.4")),
])
def test_flight_jacobian_matches_central_differences(model, policy, x0):
    """Implicit-function Jacobian and grad t vs central differences at 50 digits (h = 1e-15)."""
    with mpmath.workdps(50):
        x0 = tuple(mpmath.mpf(v) for v in x0)
        r = touchdown(model, policy, x0, dps=30, jacobian=True)
        h = mpmath.mpf(10) ** -15

        def F(x):
            return touchdown(model, policy, x, dps=50).x

        def T(x):
            return [touchdown(model, policy, x, dps=50).t]

        Jfd = _fd_jacobian(F, x0, h)
        assert mpmath.mnorm(r.jacobian - Jfd, 1) < mpmath.mpf(10) ** -25
        n = len(x0)
        for j in range(n):
            xp, xm = list(x0), list(x0)
            xp[j] += h
            xm[j] -= h
            g = (T(xp)[0] - T(xm)[0]) / (2 * h)
            assert abs(g - r.grad_t[j]) < mpmath.mpf(10) ** -25


def test_callable_policy_agrees_with_symbolic_policy():
    def phi(tt, x):
        return 14 * tt + mpmath.acos(x[0]) + mpmath.pi

    cp = CallablePolicy(phi, lambda tt, x: mpmath.mpf(14),
                        lambda tt, x: (-1 / mpmath.sqrt(1 - x[0] ** 2), mpmath.mpf(0)), max_rate=14)
    with mpmath.workdps(30):
        a = touchdown(M2, cp, ("0.88", "0.1"), dps=30, jacobian=True)
        b = touchdown(M2, RHEX1, ("0.88", "0.1"), dps=30, jacobian=True)
        assert abs(a.t - b.t) < mpmath.mpf(10) ** -29
        assert mpmath.mnorm(a.jacobian - b.jacobian, 1) < mpmath.mpf(10) ** -27


def test_precision_30_vs_60_agree_to_28_digits():
    a = touchdown(M2, RHEX1, ("0.88", "0.1"), dps=30, jacobian=True)
    b = touchdown(M2, RHEX1, ("0.88", "0.1"), dps=60, jacobian=True)
    assert a.dps == 30 and b.dps == 60
    with mpmath.workdps(60):
        assert abs(a.t - b.t) < mpmath.mpf(10) ** -28
        for u, v in zip(a.x, b.x):
            assert abs(u - v) < mpmath.mpf(10) ** -28
    assert mpmath.mp.dps == 15


def test_apex_policy_holds_toe_clear_before_apex():
    """Leg retraction (46): the formula would put the toe on the ground before t_A = zd0."""
    pol = leg_retraction(sp.Rational(5), 2)  # phi = 5 + 2 (t - zd0); cos(5) = 0.28
    cp = compile_policy(M2, pol)
    with mpmath.workdps(30):
        x0 = (mpmath.mpf("0.9"), mpmath.mpf("0.5"))
        r = touchdown(M2, pol, x0, dps=30)
        assert r.t > x0[1] and r.t_start == x0[1]
        dense = _dense_first_sign_change(cp, x0, x0[1], x0[1] + mpmath.sqrt(x0[1] ** 2 + 2 * x0[0]))
        assert abs(dense - r.t) < mpmath.mpf("1e-3")


def test_apex_policy_below_ground_at_activation_is_refused():
    pol = leg_retraction(0, 2)  # phi(t_A) = 0: toe one leg length below the COM at apex
    with pytest.raises(NoTouchdown, match="below ground at activation"):
        touchdown(M2, pol, ("0.9", "0.3"), dps=30)


def test_toe_below_ground_at_liftoff_is_refused():
    pol = Policy(sp.Integer(0) * t, {}, "liftoff", "leg straight down")  # cos(0) = 1 > z0
    with pytest.raises(NoTouchdown, match="below ground at liftoff") as e:
        touchdown(M2, pol, ("0.9", "0.3"), dps=30)
    assert "0.9" in str(e.value)


def test_toe_never_reaching_ground_is_refused():
    pol = Policy(sp.pi + 0 * t, {}, "liftoff", "leg straight up")
    with pytest.raises(NoTouchdown, match="never reaches the ground"):
        touchdown(M2, pol, ("0.9", "0.3"), dps=30)


def test_bad_inputs_raise_symfactor_errors():
    with pytest.raises(InvalidParameter, match="x0"):
        touchdown(M2, RHEX1, ("0.9",), dps=30)
    with pytest.raises(InvalidParameter, match="x0"):
        touchdown(M2, RHEX1, ("0.9", "abc"), dps=30)
    with pytest.raises(InvalidState, match="z0"):
        touchdown(M2, RHEX1, ("-0.1", "0.3"), dps=30)
    with pytest.raises(InvalidParameter, match="dps"):
        touchdown(M2, RHEX1, ("0.9", "0.3"), dps=3)
    with pytest.raises(InvalidPolicy, match="no value"):
        touchdown(M2, rhex(14, None, sp.pi), ("0.9", "0.3"), dps=30)
    with pytest.raises(InvalidPolicy, match="undefined function"):
        touchdown(M3, rhex_family(1), ("0.9", "0", "0.3", "0"), dps=30)
    with pytest.raises(SymfactorError):  # acos(z0) undefined for z0 > 1
        touchdown(M2, RHEX1, ("1.2", "0.3"), dps=30)
