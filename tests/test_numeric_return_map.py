"""Tests of symfactor.numeric.return_map: Sigma/Pi/G, R1, R2, R, Jacobians, stride, apex map."""

import mpmath
import pytest
import sympy as sp
from hypothesis import example, given, settings, strategies as st

from symfactor.numeric.return_map import ReturnMap
from symfactor.proofs.printed import y_a_appendix_b_speed
from symfactor.symbolic.errors import EnergyTooLow, InvalidParameter, InvalidState
from symfactor.symbolic.models import slip2d, slip3d, t
from symfactor.symbolic.policy import rhex, rhex_family

M2 = slip2d()
M3 = slip3d()
RM2 = ReturnMap(M2, rhex(14, 1, sp.pi), dps=30)
XBAR_APPROX = ("0.87716", "-0.07642")


def _close(a, b, digits):
    return all(abs(u - v) <= mpmath.mpf(10) ** (-digits) * max(1, abs(v)) for u, v in zip(a, b))


# ------------------------------------------------------------------ involutions
@given(z=st.floats(0.5, 0.99), zd=st.floats(-2, 2))
def test_G_is_an_involution(z, zd):
    x = (mpmath.mpf(z), mpmath.mpf(zd))
    assert RM2.G(RM2.G(x)) == x
    xh = (mpmath.mpf(-0.3), mpmath.mpf(z), mpmath.mpf(1.1), mpmath.mpf(zd))
    assert RM2.G_hat(RM2.G_hat(xh)) == xh


@settings(max_examples=10)
@given(z=st.floats(0.7, 0.97), zd=st.floats(-0.9, 0.6))
@example(z=0.96875, zd=0.5)  # the leg lengthens at touchdown: refused
@example(z=0.9375, zd=0.5)  # a 0.05-long "bounce" stance ending with the COM still behind the toe
def test_R1_is_an_involution_2dof(z, zd):
    """Section 3.1.1: R1 o R1 = id at random touchdown states (R1 from stance integration).

    The involution needs Sigma o Pi = id on G_hat(liftoff) (Section 2.4.3), i.e. y_LO > 0; for a
    stance that ends with the COM still behind the toe R1 o R1 != id, and the result says so.
    """
    with mpmath.workdps(38):
        x = (mpmath.mpf(z), mpmath.mpf(zd))
        y0, z0, yd0, zd0 = RM2.Sigma(x)
        if y0 * yd0 + z0 * zd0 >= 0:  # the leg lengthens at touchdown: no stance, R1 undefined
            with pytest.raises(InvalidState, match="not compressing"):
                RM2.R1(x)
            return
        once = RM2.R1(x)
        back = RM2.R1(once.x).x
        if once.lifts_back:
            assert _close(back, x, 27)
        else:
            # y_LO < 0, so Sigma o Pi o G_hat(x_LO) = (y_LO, z_LO, |yd_LO|, -zd_LO).  When yd_LO < 0
            # this is the image of x_LO under the mechanical reversor (q, qd) -> (q, -qd), which is
            # also a time-reversal symmetry of (13): R1 o R1 = id still holds.  When yd_LO > 0 it is
            # the image under no symmetry of the flow and the involution fails.
            assert once.stance.x[0] < 0
            if once.stance.x[2] < 0:
                assert _close(back, x, 27)
            else:
                assert not _close(back, x, 6)


def test_R1_is_an_involution_3dof():
    rm = ReturnMap(M3, rhex_family(1, sp.pi + 12 * t), dps=20)
    with mpmath.workdps(28):
        x = tuple(mpmath.mpf(v) for v in ("0.88", "0.02", "-0.2", "0.1"))
        assert _close(rm.R1(rm.R1(x).x).x, x, 18)


_ALPHA = st.builds(
    lambda w, a, b, c: sp.pi + w * t + sp.Rational(a) * sp.sin(sp.Rational(b) * t) + sp.Rational(c) * t**2,
    st.integers(10, 16), st.fractions(-1, 1, max_denominator=10), st.fractions(0, 3, max_denominator=4),
    st.fractions(-2, 2, max_denominator=4),
)


@settings(max_examples=12)
@given(alpha=_ALPHA, z=st.floats(0.82, 0.93), th=st.floats(-0.1, 0.1), zd=st.floats(-0.6, -0.1),
       thd=st.floats(-0.8, 0.8))
@example(alpha=sp.pi + 10 * t, z=0.90625, th=0.0, zd=-0.5625, thd=0.0)  # near miss at t = 0.25
def test_R2_is_an_involution_for_family_53_with_k_1(alpha, z, th, zd, thd):
    """Appendix A / Lemma 2: for (53) with k = 1 and any alpha(t), the forward flight time t1
    solves the reversed threshold equation, h2(G F2(G x), t1) = 0; when t1 is also its FIRST root
    (the minimality assumption of Lemma 2), R2 o R2 = id (3DoF).  A near miss of the toe in the
    forward flight can make an earlier root appear in the reversed one; then R2 o R2 != id."""
    from symfactor.numeric.flight import h2

    rm = ReturnMap(M3, rhex_family(1, alpha), dps=30)
    with mpmath.workdps(38):
        x = tuple(mpmath.mpf(v) for v in (z, th, zd, thd))
        once = rm.R2(x)
        t1 = once.flight.t
        assert abs(h2(rm.compiled, rm.G(once.x), t1)) < mpmath.mpf(10) ** -30  # Lemma 2 condition
        twice = rm.R2(once.x)
        if abs(twice.flight.t - t1) < mpmath.mpf(10) ** -25:
            assert _close(twice.x, x, 27)
        else:
            assert twice.flight.t < t1  # minimality fails: an earlier touchdown in reverse


def test_R2_is_not_an_involution_for_family_53_with_k_2():
    """Negative control: k != 1 breaks the involution (Appendix A)."""
    rm = ReturnMap(M3, rhex_family(2, sp.pi + 12 * t), dps=30)
    with mpmath.workdps(38):
        x = tuple(mpmath.mpf(v) for v in ("0.88", "0.05", "-0.3", "0.2"))
        twice = rm.R2(rm.R2(x).x).x
        assert max(abs(u - v) for u, v in zip(twice, x)) > mpmath.mpf("1e-4")


# ------------------------------------------------------------------ section maps
def test_Sigma_lies_on_section_and_Pi_inverts_it():
    with mpmath.workdps(38):
        x = (mpmath.mpf("0.9"), mpmath.mpf("-0.3"))
        xh = RM2.Sigma(x)
        assert abs(xh[0] ** 2 + xh[1] ** 2 - 1) < mpmath.mpf(10) ** -35 and xh[0] < 0 and xh[2] > 0
        E = sp.lambdify(M2.state, M2.energy(), "mpmath")
        assert abs(E(*xh) - mpmath.mpf(21) / 10) < mpmath.mpf(10) ** -35
        assert RM2.Pi(xh) == x


def test_Sigma_refuses_off_section_and_low_energy():
    with pytest.raises(InvalidState, match="off the Poincare section"):
        RM2.Sigma(("1.0", "-0.1"))
    with pytest.raises(InvalidState, match="off the Poincare section"):
        RM2.Sigma(("-0.2", "-0.1"))
    with pytest.raises(EnergyTooLow, match="too low"):
        RM2.Sigma(("0.9", "-2.5"))
    with pytest.raises(InvalidParameter):
        RM2.Sigma(("0.9",))


# ------------------------------------------------------------------ Jacobians
def _fd(f, x, h):
    n = len(x)
    cols = []
    for j in range(n):
        xp, xm = list(x), list(x)
        xp[j] += h
        xm[j] -= h
        fp, fm = f(xp), f(xm)
        cols.append([(fp[i] - fm[i]) / (2 * h) for i in range(len(fp))])
    J = mpmath.matrix(len(cols[0]), n)
    for j in range(n):
        for i in range(len(cols[0])):
            J[i, j] = cols[j][i]
    return J


@pytest.mark.parametrize("which", ["Sigma", "R1", "R2", "R"])
def test_jacobians_match_central_differences_2dof(which):
    """Chain-rule Jacobians vs central differences of the maps at 50 digits (h = 1e-14)."""
    rm50 = ReturnMap(M2, rhex(14, sp.Rational(1, 2), sp.pi), dps=50)
    x = ("0.86", "-0.2")
    with mpmath.workdps(58):
        x = tuple(mpmath.mpf(v) for v in x)
        if which == "Sigma":
            J = rm50.DSigma(x)
            f = rm50.Sigma
        else:
            J = getattr(rm50, which)(x, jacobian=True).jacobian
            f = lambda v: getattr(rm50, which)(v).x  # noqa: E731
        Jfd = _fd(f, x, mpmath.mpf(10) ** -14)
        assert mpmath.mnorm(J - Jfd, 1) < mpmath.mpf(10) ** -22


def test_R_jacobian_matches_central_differences_3dof():
    rm = ReturnMap(M3, rhex_family(1, sp.pi + 12 * t), dps=20)
    with mpmath.workdps(28):
        x = tuple(mpmath.mpf(v) for v in ("0.88", "0.02", "-0.2", "0.1"))
        J = rm.R(x, jacobian=True).jacobian
        Jfd = _fd(lambda v: rm.R(v).x, x, mpmath.mpf(10) ** -9)
        assert mpmath.mnorm(J - Jfd, 1) < mpmath.mpf(10) ** -13


# ------------------------------------------------------------------ composition, stride, precision
def test_R_equals_projected_full_stride_without_involutions():
    """R = R2 o R1 (24) vs Pi o S_hat o Sigma (21)-(22), which uses no G."""
    with mpmath.workdps(38):
        x = ("0.9", "-0.25")
        s = RM2.stride(x)
        r = RM2.R(x)
        assert _close(s.x, r.x, 28)
        assert abs(s.next_state[0] ** 2 + s.next_state[1] ** 2 - 1) < mpmath.mpf(10) ** -28
        assert s.step > 0 and s.t_flight == r.flight.t
        E = sp.lambdify(M2.state, M2.energy(), "mpmath")
        for state in (s.liftoff, s.next_state):  # energy conserved (V = 0 on zeta = 1)
            assert abs(E(*state) - mpmath.mpf(21) / 10) < mpmath.mpf(10) ** -29
        y_, z_, yd_, zd_ = s.touchdown  # flight energy (no spring) before the toe reset
        assert abs((yd_**2 + zd_**2) / 2 + z_ - mpmath.mpf(21) / 10) < mpmath.mpf(10) ** -29


def test_dps_30_and_60_agree_to_28_digits():
    a = ReturnMap(M2, rhex(14, 2, sp.pi), dps=30).R(("0.9", "-0.25"), jacobian=True)
    b = ReturnMap(M2, rhex(14, 2, sp.pi), dps=60).R(("0.9", "-0.25"), jacobian=True)
    assert a.dps == 30 and b.dps == 60
    with mpmath.workdps(60):
        assert _close(a.x, b.x, 28)
        assert mpmath.mnorm(a.jacobian - b.jacobian, 1) < mpmath.mpf(10) ** -27


# ------------------------------------------------------------------ apex map (Appendix B)
def test_apex_map_uses_liftoff_speed_and_differs_from_printed_formula():
    """y_A from the flow (17) started at the integrated liftoff state vs T_A (Appendix B)."""
    with mpmath.workdps(38):
        x = ("0.9", "-0.25")  # far from a symmetric fixed point
        a = RM2.apex(x)
        s = RM2.stride(x)
        y_lo, z_lo, yd_lo, zd_lo = s.liftoff
        assert abs(a.yd_liftoff - mpmath.sqrt(2 * (mpmath.mpf(21) / 10 - z_lo) - zd_lo**2)) < mpmath.mpf(10) ** -28  # energy
        assert abs(a.y_liftoff - mpmath.sqrt(1 - z_lo**2)) < mpmath.mpf(10) ** -28  # ahead of the toe here
        assert abs(a.y_A - (y_lo + yd_lo * zd_lo)) < mpmath.mpf(10) ** -28
        assert abs(a.z_A - (z_lo + zd_lo * zd_lo - zd_lo**2 / 2)) < mpmath.mpf(10) ** -28
        assert abs(a.u_A - (s.t_flight - zd_lo)) < mpmath.mpf(10) ** -28  # eq. (56)
        assert abs(y_a_appendix_b_speed(a.yd_touchdown, z_lo, zd_lo, mpmath.sqrt) - a.y_A) > mpmath.mpf("1e-3")  # printed: off


def test_apex_printed_and_correct_agree_at_symmetric_fixed_point():
    from symfactor.numeric.fixed_point import find_fixed_point

    fp = find_fixed_point(M2, rhex(14, 1, sp.pi), guess=XBAR_APPROX, dps=30)
    a = RM2.apex(fp.x)
    with mpmath.workdps(30):
        assert abs(y_a_appendix_b_speed(a.yd_touchdown, a.liftoff[0], a.t_apex, mpmath.sqrt) - a.y_A) < mpmath.mpf(10) ** -27


def test_apex_after_a_bounce_uses_the_liftoff_position_behind_the_toe():
    """A short stance from x = (0.6, -0.6) lifts off BEHIND the toe moving backwards (y_LO < 0,
    ydot_LO < 0).  Independent route: scipy's DOP853 on the stance field written here by hand
    (V = 13/2 (zeta - 1)^2), event zeta = 1, then y_A = y_LO + ydot_LO t_A with t_A = zd_LO."""
    import numpy as np
    from scipy.integrate import solve_ivp

    x = ("0.6", "-0.6")
    a = RM2.apex(x, flight=False)

    def rhs(_t, u):
        y, z, yd, zd = u
        r = np.hypot(y, z)
        f = -13.0 * (r - 1) / r
        return [yd, zd, f * y, -1 + f * z]

    def leave(_t, u):
        return np.hypot(u[0], u[1]) - 1

    leave.terminal, leave.direction = True, 1
    z0, zd0 = 0.6, -0.6
    u0 = [-np.sqrt(1 - z0**2), z0, np.sqrt(2 * (2.1 - z0) - zd0**2), zd0]
    sol = solve_ivp(rhs, (0, 10), u0, method="DOP853", events=leave, rtol=1e-13, atol=1e-13)
    y_lo, z_lo, yd_lo, zd_lo = sol.y_events[0][0]
    assert y_lo < -0.2 and yd_lo < 0 and zd_lo > 0
    assert abs(float(a.y_liftoff) - y_lo) < 1e-9 and abs(float(a.yd_liftoff) - yd_lo) < 1e-9
    assert abs(float(a.y_A) - (y_lo + yd_lo * zd_lo)) < 1e-9
    assert abs(float(a.z_A) - (z_lo + zd_lo**2 / 2)) < 1e-9
    # the paper's sqrt(1 - z_LO^2) would put the apex ahead of the toe instead
    assert float(a.y_A) < 0 < np.sqrt(1 - z_lo**2) + abs(yd_lo) * zd_lo


def test_apex_refused_when_the_com_falls_at_liftoff():
    """x = (0.9, -1.5): deep compression, liftoff with zd_LO < 0 (checked with the stance itself)."""
    from symfactor.numeric.fast import FastReturnMap

    assert RM2.R1(("0.9", "-1.5")).stance.x[3] < 0
    with pytest.raises(InvalidState, match="zd_LO = .* <= 0"):
        RM2.apex(("0.9", "-1.5"), flight=False)
    with pytest.raises(InvalidState, match="zd_LO = .* <= 0"):
        FastReturnMap(M2, rhex(14, 1, sp.pi)).apex((0.9, -1.5))
