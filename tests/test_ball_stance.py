"""Ball stance integrator (numeric/ball/stance.py, taylor.py, arith.py) against independent routes.

* the validated flow encloses ``mpmath.odefun``'s value at 40 digits (an independent Taylor
  integrator of the field written out here, not the project's tape);
* the liftoff time, state and Jacobian (event-time corrected) enclose the MPFR engine's values
  computed independently at dps 60, for 2DoF and 3DoF;
* over a box, the enclosures contain the MPFR values at sample points of the box;
* exact conversion: an mpf enters as the same dyadic number (no double rounding).
"""

import flint
import mpmath
import pytest
from flint import arb
from mpmath import mp

from symfactor.numeric.ball.arith import BallError, compile_expr, to_ball, workprec
from symfactor.numeric.ball.stance import ball_flow, ball_stance
from symfactor.numeric.stance import integrate_stance
from symfactor.symbolic.models import slip2d, slip3d

PREC = 140


def _touchdown_2d(z0, zd0, E0="2.1", dps=70):
    with mp.workdps(dps):
        z0, zd0 = mpmath.mpf(z0), mpmath.mpf(zd0)
        return [-mpmath.sqrt(1 - z0 ** 2), z0, mpmath.sqrt(2 * (mpmath.mpf(E0) - z0) - zd0 ** 2), zd0]


def _inside(ball, value, slack=0):
    """``value`` (mpf) lies in ``ball`` widened by ``slack`` (the independent route's own error)."""
    with workprec(PREC):
        return arb(ball.mid(), ball.rad() + to_ball(mpmath.mpf(slack))).contains(to_ball(value))


def test_mpf_enters_exactly():
    with mp.workdps(50):
        v = mpmath.mpf(1) / 3
        with workprec(PREC):
            b = to_ball(v)
            assert b.rad() == 0 and b.is_exact()
            # the same dyadic number: subtracting the mpf's own mantissa*2^exp gives exactly 0
            sign, man, exp, _ = v._mpf_
            assert b == arb((flint.fmpz(int(man)), int(exp)))
    with pytest.raises(Exception, match="float"):
        to_ball(0.1)


def test_compiled_rational_is_not_a_double():
    import sympy as sp

    f = compile_expr(sp.Rational(1, 6) * sp.Symbol("x"), [sp.Symbol("x")])
    with workprec(200):
        v = f(arb(6))
        assert v.contains(1) and v.rad() < arb(2) ** -190


def test_flow_encloses_odefun_at_40_digits():
    model = slip2d()
    x0 = _touchdown_2d("0.8772", "-0.0764")
    T = mpmath.mpf("0.25")
    gamma = 13
    with mp.workdps(45):
        def F(t, s):
            yy, zz, vy, vz = s
            zeta = mpmath.sqrt(yy * yy + zz * zz)
            w = gamma * (zeta - 1) / zeta
            return [vy, vz, -w * yy, -1 - w * zz]

        sol = mpmath.odefun(F, 0, [mpmath.mpf(v) for v in x0])
        ref = sol(T)
    with mp.workdps(70):
        enc = ball_flow(model, x0, T, prec=PREC)
    for b, v in zip(enc, ref):
        assert _inside(b, v, slack="1e-38"), (b, v)
        assert b.rad() < arb(10) ** -33


@pytest.fixture(scope="module")
def mpfr60_2d():
    x0 = _touchdown_2d("0.8772", "-0.0764")
    return x0, integrate_stance(slip2d(), x0, dps=60, jacobian=True)


def test_liftoff_encloses_mpfr_dps60(mpfr60_2d):
    x0, ref = mpfr60_2d
    r = ball_stance(slip2d(), x0, prec=PREC, jacobian=True)
    assert r.newton_contracted
    assert _inside(r.t, ref.t) and r.t.rad() < arb(10) ** -35
    for b, v in zip(r.x, ref.x):
        assert _inside(b, v)
    for i in range(4):
        for j in range(4):
            assert _inside(r.jacobian[i][j], ref.jacobian[i, j])
            assert _inside(r.stm[i][j], ref.stm[i, j])
    assert max(float(v.rad()) for row in r.jacobian for v in row) < 1e-25


def test_box_enclosure_contains_sample_points():
    """Over a box of touchdown states (radius 1e-12 in z, zd), the liftoff enclosure contains the
    MPFR liftoff of points of the box (corners), each computed on its own at dps 60."""
    model = slip2d()
    zc, zdc = mpmath.mpf("0.8772"), mpmath.mpf("-0.0764")
    r = mpmath.mpf(2) ** -40
    with workprec(PREC):
        Z = arb(to_ball(zc), to_ball(r))
        ZD = arb(to_ball(zdc), to_ball(r))
        box = [-(1 - Z * Z).sqrt(), Z, (2 * (to_ball("21/10") - Z) - ZD * ZD).sqrt(), ZD]
        enc = ball_stance(model, box, prec=PREC)
    for dz in (-r, r):
        for dzd in (r, -r):
            with mp.workdps(70):
                x0 = _touchdown_2d(zc + dz, zdc + dzd)
            ref = integrate_stance(model, x0, dps=60)
            assert _inside(enc.t, ref.t)
            for b, v in zip(enc.x, ref.x):
                assert _inside(b, v)


def _touchdown_3d():
    with mp.workdps(70):
        z0, th, zd, thd = (mpmath.mpf(v) for v in ("0.8717", "-0.0025", "-0.1327", "-0.0191"))
        E0, I = mpmath.mpf(21) / 10, mpmath.mpf(489) / 1000
        return [-mpmath.sqrt(1 - z0 ** 2), z0, th, mpmath.sqrt(2 * (E0 - z0) - zd ** 2 - I * thd ** 2), zd, thd]


def test_3dof_liftoff_state_encloses_mpfr_dps60():
    model = slip3d()
    x0 = _touchdown_3d()
    ref = integrate_stance(model, x0, dps=60)
    r = ball_stance(model, x0, prec=PREC)
    assert _inside(r.t, ref.t) and r.t.rad() < arb(10) ** -30
    for b, v in zip(r.x, ref.x):
        assert _inside(b, v)


@pytest.mark.slow
def test_3dof_liftoff_jacobian_encloses_mpfr_dps60():
    model = slip3d()
    with mp.workdps(70):
        z0, th, zd, thd = (mpmath.mpf(v) for v in ("0.8717", "-0.0025", "-0.1327", "-0.0191"))
        E0, I = mpmath.mpf(21) / 10, mpmath.mpf(489) / 1000
        x0 = [-mpmath.sqrt(1 - z0 ** 2), z0, th, mpmath.sqrt(2 * (E0 - z0) - zd ** 2 - I * thd ** 2), zd, thd]
    ref = integrate_stance(model, x0, dps=60, jacobian=True)
    r = ball_stance(model, x0, prec=PREC, jacobian=True)
    assert _inside(r.t, ref.t)
    for b, v in zip(r.x, ref.x):
        assert _inside(b, v)
    for i in range(6):
        for j in range(6):
            assert _inside(r.jacobian[i][j], ref.jacobian[i, j])


def test_weakened_remainder_widens_the_enclosure():
    """The remainder bound is what makes the enclosure tight: inflating it by 1e20 costs 20 digits."""
    x0 = _touchdown_2d("0.8772", "-0.0764")
    tight = ball_stance(slip2d(), x0, prec=PREC)
    loose = ball_stance(slip2d(), x0, prec=PREC, remainder_factor=10 ** 20)
    assert loose.t.rad() > tight.t.rad() * 10 ** 15
    assert loose.t.overlaps(tight.t)


def test_off_section_start_is_refused_by_name():
    from symfactor.symbolic.errors import InvalidParameter

    with mp.workdps(40):
        x0 = [mpmath.mpf(0), mpmath.mpf("0.9"), mpmath.mpf(1), mpmath.mpf(0)]  # zeta = 0.9: not on zeta = 1
    with pytest.raises(InvalidParameter, match="x0"):
        ball_stance(slip2d(), x0, prec=PREC)


def test_extending_touchdown_has_no_certified_liftoff_at_t0():
    """On zeta = 1 but extending (d zeta^2/dt > 0): the t = 0 root cannot be divided out with a
    negative g', so no liftoff is certified (the MPFR path refuses it too) -- an error, not t = 0."""
    with mp.workdps(70):
        z0, zd0 = mpmath.mpf("0.9"), mpmath.mpf("0.5")
        x0 = [mpmath.sqrt(1 - z0 ** 2), z0, mpmath.mpf(1), zd0]  # y > 0, yd > 0: leg extending
    with pytest.raises(BallError):
        ball_stance(slip2d(), x0, prec=PREC)


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=6, deadline=None)
@given(z=st.integers(8300, 9500), zd=st.integers(-3000, 0), frac=st.integers(1, 16))
def test_validated_step_encloses_the_flow_inside_the_step(z, zd, frac):
    """Property: for a touchdown state on the section and a point tau inside one validated step
    (not only its end), the step's enclosure ``x(tau)`` contains the MPFR flow at dps 50."""
    from symfactor.numeric.ball.stance import ball_tapes, order_for
    from symfactor.numeric.ball.taylor import validated_step
    from symfactor.numeric.stance import stance_flow

    model = slip2d()
    x0 = _touchdown_2d(mpmath.mpf(z) / 10000, mpmath.mpf(zd) / 10000)
    ts, _tv = ball_tapes(model)
    with workprec(PREC):
        X = [to_ball(v) for v in x0]
        h = arb(2) ** -5
        enc = validated_step(ts, X, h, order_for(PREC))
        tau = h * frac / 16
        got = enc.at(tau)
    with mp.workdps(60):
        ref = stance_flow(model, x0, mpmath.mpf(frac) / 16 / 32, dps=50)
    for b, v in zip(got, ref):
        assert _inside(b, v, slack="1e-48")
