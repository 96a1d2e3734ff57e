"""Tests of the Taylor stance integrator (numeric/stance.py) against independent routes:
two precisions, scipy DOP853, central finite differences, Liouville, energy, time reversal (14)
and the involution property of the stance map (Section 3.1.1)."""

import gmpy2
import mpmath
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from symfactor.numeric.stance import (LIFTOFF, Event, _first_upward_root_bracket, integrate_stance,
                                      stance_flow, taylor_order)
from symfactor.numeric.taylor import mpfr_context
from symfactor.symbolic.errors import InvalidParameter, InvalidState, NoLiftoff, SymfactorError
from symfactor.symbolic.models import slip2d, slip3d

M2 = slip2d()
M3 = slip3d()
MNR = slip2d(potential="gamma/2*(zeta-1)^2*(1+2*psi^2) + (zeta-1)^3", name="nonradial")


def touchdown2(z0, zd0, model=M2, dps=40):
    """Sigma (23) at high precision: y = -sqrt(1 - z^2), ydot = +sqrt(2(E0 - z) - zdot^2)."""
    with mpmath.mp.workdps(dps):
        E0 = mpmath.mpf(model.E0.p) / model.E0.q
        z0, zd0 = mpmath.mpf(z0), mpmath.mpf(zd0)
        return [-mpmath.sqrt(1 - z0**2), z0, mpmath.sqrt(2 * (E0 - z0) - zd0**2), zd0]


def touchdown3(z0, th0, zd0, thd0, dps=40):
    with mpmath.mp.workdps(dps):
        z0, th0, zd0, thd0 = map(mpmath.mpf, (z0, th0, zd0, thd0))
        I = mpmath.mpf(489) / 1000
        yd = mpmath.sqrt(2 * (mpmath.mpf(21) / 10 - z0) - zd0**2 - I * thd0**2)
        return [-mpmath.sqrt(1 - z0**2), z0, th0, yd, zd0, thd0]


def energy(model, x):
    import sympy as sp
    E = sp.lambdify(list(model.state), model.energy(), "mpmath")
    return E(*x)


X2 = touchdown2("0.8772", "-0.0764")


def G_hat(model, x):
    d = [-1, 1, -1, 1, -1, 1] if model.dof == 3 else [-1, 1, 1, -1]
    with mpmath.mp.workdps(300):  # sign flips must not round the mpf inputs
        return [v if s == 1 else -v for s, v in zip(d, x)]


def test_dps30_vs_dps60_and_energy():
    a = integrate_stance(M2, X2, dps=30)
    b = integrate_stance(M2, touchdown2("0.8772", "-0.0764", dps=80), dps=60)
    assert a.dps == 30 and b.dps == 60 and a.steps > 0
    with mpmath.mp.workdps(60):
        assert abs(a.t - b.t) < mpmath.mpf(10) ** -28
        for u, v in zip(a.x, b.x):
            assert abs(u - v) < mpmath.mpf(10) ** -28
        assert abs(energy(M2, b.x) - mpmath.mpf("2.1")) < mpmath.mpf(10) ** -58
        assert abs(b.event_residual) < mpmath.mpf(10) ** -58
        # the returned residual is the re-evaluated zeta - 1
        assert abs(mpmath.sqrt(b.x[0] ** 2 + b.x[1] ** 2) - 1) < mpmath.mpf(10) ** -58
        assert b.t > 0 and b.x[3] > 0  # extending at liftoff


def _rhs2(model):
    import sympy as sp
    return sp.lambdify(list(model.state), list(model.stance_field()), "math")


@pytest.mark.parametrize("model, x0", [(M2, X2), (MNR, touchdown2("0.9", "-0.3", MNR)),
                                       (M3, touchdown3("0.9", "0.01", "-0.1", "0.2"))],
                         ids=["slip2d", "nonradial", "slip3d"])
def test_against_scipy_dop853(model, x0):
    f = _rhs2(model)
    ev = lambda t, x: x[0] ** 2 + x[1] ** 2 - 1  # noqa: E731
    ev.direction = 1
    ev.terminal = True
    # scipy may report the root at t = 0; the first event after t = 1e-3 is liftoff
    r = integrate_stance(model, x0, dps=30)
    x0f = [float(v) for v in x0]
    sol = solve_ivp(lambda t, x: f(*x), (0, 5), x0f, method="DOP853", rtol=1e-13, atol=1e-13,
                    events=ev, first_step=1e-4)
    te = [t for t in sol.t_events[0] if t > 1e-3][0]
    assert abs(te - float(r.t)) < 1e-10
    xe = sol.y_events[0][list(sol.t_events[0]).index(te)]
    assert np.allclose(xe, [float(v) for v in r.x], atol=1e-10)
    with mpmath.mp.workdps(30):
        assert abs(energy(model, r.x) - energy(model, x0)) < mpmath.mpf(10) ** -28


def test_against_mpmath_odefun():
    """mpmath's own Taylor integrator (an independent implementation) at dps 20."""
    import sympy as sp
    f = sp.lambdify(list(M2.state), list(M2.stance_field()), "mpmath")
    with mpmath.mp.workdps(20):
        x0 = [mpmath.mpf(v) for v in X2]
        sol = mpmath.odefun(lambda t, x: f(*x), 0, x0)
        ref = sol(mpmath.mpf("0.3"))
    got = stance_flow(M2, X2, "0.3", dps=20)
    with mpmath.mp.workdps(20):
        for u, v in zip(got, ref):
            assert abs(u - v) < mpmath.mpf(10) ** -17


def test_midstance_start_inside_the_circle():
    # y = 0, zd = 0, zeta < 1 (footnote 12): liftoff time equals the touchdown -> midstance time.
    with mpmath.mp.workdps(40):
        z = mpmath.mpf("0.8")
        yd = mpmath.sqrt(2 * (mpmath.mpf("2.1") - z - 13 * (z - 1) ** 2 / 2))
    r = integrate_stance(M2, [0, z, yd, 0], dps=30)
    back = integrate_stance(M2, G_hat(M2, [0, z, yd, 0]), dps=30)  # mirror image: G fixes the state
    with mpmath.mp.workdps(30):
        assert abs(r.t - back.t) < mpmath.mpf(10) ** -27
        # time reversal: the mid-stance state is G-symmetric, so flowing back reaches G(liftoff)
        xb = stance_flow(M2, [0, z, yd, 0], -r.t, dps=30)
        for u, v in zip(xb, G_hat(M2, r.x)):
            assert abs(u - v) < mpmath.mpf(10) ** -26


def test_stm_liouville_and_variational_vs_finite_differences():
    # Interior base point (so that +-h perturbations stay inside zeta < 1).
    xm = stance_flow(M2, X2, "0.05", dps=60)
    r = integrate_stance(M2, xm, dps=30, jacobian=True)
    with mpmath.mp.workdps(30):
        assert abs(mpmath.det(r.stm) - 1) < mpmath.mpf(10) ** -27  # Hamiltonian flow: det Phi = 1
    h = mpmath.mpf(10) ** -16
    n = 4
    with mpmath.mp.workdps(60):
        xm = [mpmath.mpf(v) for v in xm]
        for j in range(n):
            xp = list(xm); xp[j] += h
            xq = list(xm); xq[j] -= h
            rp = integrate_stance(M2, xp, dps=60)
            rq = integrate_stance(M2, xq, dps=60)
            for i in range(n):
                fd = (rp.x[i] - rq.x[i]) / (2 * h)
                assert abs(fd - r.jacobian[i, j]) < mpmath.mpf(10) ** -25, (i, j)
            fdt = (rp.t - rq.t) / (2 * h)
            assert abs(fdt - r.grad_t[0, j]) < mpmath.mpf(10) ** -25
        # D F1 = Phi + f grad t; and grad g . (D F1 column) = 0 (the image stays on zeta = 1)
        for j in range(n):
            assert abs(2 * r.x[0] * r.jacobian[0, j] + 2 * r.x[1] * r.jacobian[1, j]) < mpmath.mpf(10) ** -27


def test_variational_touchdown_along_the_section_2dof():
    """D F1 applied to the tangent of the circle zeta = 1 at a touchdown state vs a central
    difference of touchdown states moved exactly along the circle."""
    r = integrate_stance(M2, X2, dps=30, jacobian=True)
    h = mpmath.mpf(10) ** -15
    with mpmath.mp.workdps(60):
        a0 = mpmath.asin(-mpmath.mpf(X2[0]))

        def moved(da):
            a = a0 + da
            return [-mpmath.sin(a), mpmath.cos(a), X2[2], X2[3]]
        rp = integrate_stance(M2, moved(h), dps=60)
        rq = integrate_stance(M2, moved(-h), dps=60)
        v = [-X2[1], X2[0], 0, 0]  # d/da (-sin a, cos a)
        for i in range(4):
            jv = sum(r.jacobian[i, k] * v[k] for k in range(4))
            assert abs((rp.x[i] - rq.x[i]) / (2 * h) - jv) < mpmath.mpf(10) ** -24, i


def test_variational_3dof_touchdown_velocity_directions():
    x0 = touchdown3("0.9", "0.01", "-0.1", "0.2", dps=60)
    r = integrate_stance(M3, x0, dps=25, jacobian=True)
    with mpmath.mp.workdps(25):
        assert abs(mpmath.det(r.stm) - 1) < mpmath.mpf(10) ** -22  # div f = 0 (Liouville)
    h = mpmath.mpf(10) ** -12
    with mpmath.mp.workdps(40):
        x0 = [mpmath.mpf(v) for v in x0]
        for j in (2, 4):  # theta and zdot directions keep zeta(x0) = 1
            xp = list(x0); xp[j] += h
            xq = list(x0); xq[j] -= h
            rp, rq = integrate_stance(M3, xp, dps=40), integrate_stance(M3, xq, dps=40)
            for i in range(6):
                assert abs((rp.x[i] - rq.x[i]) / (2 * h) - r.jacobian[i, j]) < mpmath.mpf(10) ** -18


@pytest.mark.parametrize("model", [M2, MNR, M3], ids=["slip2d", "nonradial", "slip3d"])
def test_block_jacobian_equals_sympy_jacobian(model):
    """The hand-derived block form [[0, 1], [-M^-1 H, 0]] vs SymPy's jacobian of (13)."""
    import sympy as sp
    from symfactor.numeric.stance import _field_jacobian
    X = list(model.state)
    J1 = _field_jacobian(model)
    J2 = sp.Matrix(list(model.stance_field())).jacobian(X)
    pt = dict(zip(X, [sp.Rational(-3, 10), sp.Rational(9, 10), sp.Rational(1, 50), 1, sp.Rational(-1, 5), sp.Rational(1, 3)]))
    for a, b in zip(J1, J2):
        assert abs(sp.N((a - b).subs(pt), 30)) < 1e-25


STATE = st.tuples(st.floats(-0.35, 0.35), st.floats(0.82, 0.95), st.floats(0.5, 1.8), st.floats(-0.8, 0.8))


@pytest.mark.parametrize("model", [M2, MNR], ids=["slip2d", "nonradial"])
@given(x=STATE, time=st.floats(-0.3, 0.3))
def test_time_reversal_2dof(model, x, time):
    """G f^t = f^{-t} G (14) for the stance flow."""
    lhs = G_hat(model, stance_flow(model, x, time, dps=20))
    rhs = stance_flow(model, G_hat(model, x), -time, dps=20)
    for u, v in zip(lhs, rhs):
        assert abs(u - v) < 1e-17


@given(x=st.tuples(st.floats(-0.3, 0.3), st.floats(0.85, 0.95), st.floats(-0.05, 0.05),
                   st.floats(0.8, 1.6), st.floats(-0.5, 0.5), st.floats(-0.3, 0.3)),
       time=st.floats(-0.2, 0.2))
def test_time_reversal_3dof(x, time):
    lhs = G_hat(M3, stance_flow(M3, x, time, dps=20))
    rhs = stance_flow(M3, G_hat(M3, x), -time, dps=20)
    for u, v in zip(lhs, rhs):
        assert abs(u - v) < 1e-16


@given(z0=st.floats(0.85, 0.97), zd0=st.floats(-0.6, -0.05))
def test_stance_map_involution_2dof(z0, zd0):
    """G F1 G F1 (x) = x at touchdown states (Section 3.1.1)."""
    x0 = touchdown2(repr(z0), repr(zd0))
    r1 = integrate_stance(M2, x0, dps=25)
    r2 = integrate_stance(M2, G_hat(M2, r1.x), dps=25)
    with mpmath.mp.workdps(25):
        back = G_hat(M2, r2.x)
        for u, v in zip(back, x0):
            assert abs(u - v) < mpmath.mpf(10) ** -22
        assert abs(r1.t - r2.t) < mpmath.mpf(10) ** -22


def test_stance_map_involution_3dof():
    x0 = touchdown3("0.92", "-0.02", "-0.3", "0.1")
    r1 = integrate_stance(M3, x0, dps=25)
    r2 = integrate_stance(M3, G_hat(M3, r1.x), dps=25)
    with mpmath.mp.workdps(25):
        for u, v in zip(G_hat(M3, r2.x), x0):
            assert abs(u - v) < mpmath.mpf(10) ** -22


def test_event_polynomial_grazing_pair_is_not_missed():
    """P < 0 at both ends of the step but > 0 on (0.4, 0.41): found by the Descartes bound."""
    with mpfr_context(120):
        m = gmpy2.mpfr
        # P(t) = -(t - 0.4)(t - 0.41) = -t^2 + 0.81 t - 0.164
        c = [m("-0.164"), m("0.81"), m(-1)]
        br = _first_upward_root_bracket(c, m(1))
        assert br is not None and br[0] <= m("0.4") <= br[1]
        # no roots: -(t^2 + 1)
        assert _first_upward_root_bracket([m(-1), m(0), m(-1)], m(1)) is None
        # first of three upward/downward roots 0.1 (up), 0.11 (down), 0.5 (up)
        import sympy as sp
        t = sp.Symbol("t")
        coeffs = sp.Poly(sp.expand((t - sp.Rational(1, 10)) * (t - sp.Rational(11, 100)) * (t - sp.Rational(1, 2))), t).all_coeffs()[::-1]
        c = [m(str(sp.N(a, 40))) for a in coeffs]
        br = _first_upward_root_bracket(c, m(1))
        assert br[0] <= m("0.1") <= br[1] and br[1] < m("0.11")


def test_grazing_touchdown_compresses_by_gravity():
    """Zero radial velocity at touchdown: tau is divided out twice, zeta'' < 0 decides."""
    with mpmath.mp.workdps(50):
        z0 = mpmath.mpf("0.9")
        y0 = -mpmath.sqrt(1 - z0**2)
        yd = mpmath.mpf("0.5")  # speed^2 < z: zeta'' = speed^2 - z < 0 at touchdown
        x0 = [y0, z0, yd, -y0 * yd / z0]
    r = integrate_stance(M2, x0, dps=30)
    ref = integrate_stance(M2, x0, dps=45)
    with mpmath.mp.workdps(30):
        assert r.t > mpmath.mpf("0.01")
        assert r.x[0] * r.x[2] + r.x[1] * r.x[3] > 0  # a genuine upward crossing at liftoff
        assert abs(r.t - ref.t) < mpmath.mpf(10) ** -27
        assert abs(energy(M2, r.x) - energy(M2, x0)) < mpmath.mpf(10) ** -27


def test_order_from_precision():
    assert taylor_order(30) == 41 and taylor_order(100) > taylor_order(50) > taylor_order(15)
    assert LIFTOFF.direction == 1
    with pytest.raises(InvalidParameter, match="direction"):
        Event(LIFTOFF.function, -1)


def test_errors():
    with pytest.raises(InvalidState, match="zeta"):
        integrate_stance(M2, [0, "1.1", 1, 0])
    with pytest.raises(InvalidState, match="not compressing"):
        x = list(X2); x[2] = -x[2]; x[3] = -x[3]
        integrate_stance(M2, x)
    with pytest.raises(InvalidState, match="order 2"):  # grazing, and zeta'' > 0: extends at once
        with mpmath.mp.workdps(50):
            z0 = mpmath.mpf("0.9")
            y0 = -mpmath.sqrt(1 - z0**2)
            xg = [y0, z0, mpmath.mpf(1), -y0 / z0]
        integrate_stance(M2, xg)
    with pytest.raises(NoLiftoff) as e:
        integrate_stance(M2, X2, t_max="0.2")
    assert e.value.t_max == 0.2 and len(e.value.last_state) == 4
    weak = slip2d(gamma=2)
    with pytest.raises(InvalidState, match="collapsed"):
        integrate_stance(weak, touchdown2("0.9", "-1.0", weak))
    with pytest.raises(InvalidParameter, match="xhat0"):
        integrate_stance(M2, X2[:3])
    with pytest.raises(InvalidParameter, match=r"xhat0\[z\]"):
        integrate_stance(M2, [X2[0], "one", X2[2], X2[3]])
    with pytest.raises(InvalidParameter, match="dps"):
        integrate_stance(M2, X2, dps=3)
    with pytest.raises(InvalidParameter, match="t_max"):
        integrate_stance(M2, X2, t_max=-1)
    with pytest.raises(InvalidParameter, match="model"):
        integrate_stance("slip2d", X2)
    with pytest.raises(SymfactorError):
        stance_flow(M2, X2, "soon")


def test_precision_does_not_leak():
    before = gmpy2.get_context().precision
    with mpmath.mp.workdps(15):
        r = integrate_stance(M2, X2, dps=50)
    assert mpmath.mp.dps == 15 and gmpy2.get_context().precision == before
    # the result carries 50 digits: it differs from its own 15-digit rounding
    with mpmath.mp.workdps(50):
        assert r.dps == 50 and abs(r.t - mpmath.mpf(float(r.t))) > mpmath.mpf(10) ** -45


def test_docstring_examples_run():
    import doctest

    import symfactor.numeric.stance as stance
    assert doctest.testmod(stance).failed == 0


def test_event_refuses_text():
    with pytest.raises(InvalidParameter, match="'function'.*SymPy expression"):
        Event("__import__('os').getcwd()")


def test_repeated_stance_is_memoised_and_keyed_by_its_inputs():
    """The memo returns the stored result only for the same exact start, dps, jacobian and t_max."""
    from symfactor.numeric import stance as st_mod
    from symfactor.symbolic.models import slip2d as _s2

    m = _s2()
    with mpmath.workdps(30):
        zz, zd = mpmath.mpf("0.8772"), mpmath.mpf("-0.0764")
        x0 = [-mpmath.sqrt(1 - zz**2), zz, mpmath.sqrt(2 * (mpmath.mpf("2.1") - zz) - zd**2), zd]
    st_mod.clear_cache()
    a = st_mod.integrate_stance(m, x0, dps=20)
    assert st_mod.integrate_stance(m, x0, dps=20) is a
    assert st_mod.integrate_stance(m, x0, dps=21) is not a
    assert st_mod.integrate_stance(m, x0, dps=20, t_max=30) is not a
    with mpmath.workdps(30):
        x1 = list(x0)
        x1[3] = x1[3] + mpmath.mpf(10) ** -12
    b = st_mod.integrate_stance(m, x1, dps=20)
    assert b is not a and b.t != a.t
    st_mod.clear_cache()
    c = st_mod.integrate_stance(m, x0, dps=20)
    assert c is not a and c.t == a.t and c.x == a.x
