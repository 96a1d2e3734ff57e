"""Cross-layer property: the symbolic det D_xF_2 equals a finite-difference determinant.

For random smooth policies from a small grammar and random liftoff states, the touchdown
equation (19) is solved here with ``mpmath.findroot`` at 40 digits (independent of
``symfactor.numeric``), the flight map x0 -> f2^{t_TD(x0)}(x0) (closed form (17)) is
differentiated by a 6th-order central finite difference, and its determinant is compared with
:func:`symfactor.symbolic.flight_map.det_flight_map` evaluated at the computed touchdown time,
to 25 digits.
"""

import mpmath
import sympy as sp
from hypothesis import assume, given, strategies as st

from symfactor.symbolic.flight_map import det_flight_map
from symfactor.symbolic.models import slip2d, slip3d, t, theta0, thetad0, z0, zd0
from symfactor.symbolic.policy import Policy

DPS = 40
H = mpmath.mpf("1e-8")  # 6th-order stencil: truncation ~ h^6, rounding ~ 1e-40 / h
STENCIL = ((-3, -1), (-2, 9), (-1, -45), (1, 45), (2, -9), (3, 1))  # weights / (60 h)

rat = st.integers(-20, 20).map(lambda n: sp.Rational(n, 10))


@st.composite
def grammar(draw, dof):
    """Sums/products of a*t, b*z0, c*zd0 (d*theta0, e*thetad0), sin, cos, acos(z0)."""
    vars_ = [t, z0, zd0] + ([theta0, thetad0] if dof == 3 else [])
    def linear():
        return sum(draw(rat) * v for v in vars_)
    atoms = [linear, lambda: sp.sin(linear()), lambda: sp.cos(linear()), lambda: draw(rat) * sp.acos(z0),
             lambda: linear() * linear()]
    n = draw(st.integers(1, 3))
    expr = sp.Integer(0)
    for _ in range(n):
        expr += atoms[draw(st.integers(0, len(atoms) - 1))]()
    return expr


def _flow(x0, T, dof):
    if dof == 2:
        zz, vv = x0
        return [zz + vv * T - T**2 / 2, vv - T]
    zz, th, vv, thd = x0
    return [zz + vv * T - T**2 / 2, th + thd * T, vv - T, thd]


def _check(dof, g, state, tstar, branch, filt=assume):
    model = slip3d() if dof == 3 else slip2d()
    X = (z0, theta0, zd0, thetad0) if dof == 3 else (z0, zd0)
    subs = dict(zip(X, state))
    z_star = subs[z0] + subs[zd0] * tstar - tstar**2 / 2
    filt(abs(z_star) < sp.Rational(19, 20))
    # shift the policy so that the toe touches the ground at t* for the base state (exact)
    c = branch * sp.acos(z_star) - g.subs({**subs, t: tstar})
    policy = Policy(g + c, name="random")
    phi_f = sp.lambdify((t, *X), g + c, modules="mpmath")
    dphi_t = sp.lambdify((t, *X), sp.diff(g, t), modules="mpmath")
    with mpmath.mp.workdps(DPS):
        x_base = [mpmath.mpf(sp.Rational(v).p) / sp.Rational(v).q for v in state]
        def h(T, x):
            zz, vv = x[0], x[2 if dof == 3 else 1]
            return zz + vv * T - T**2 / 2 - mpmath.cos(phi_f(T, *x))
        def ht(T, x):
            vv = x[2 if dof == 3 else 1]
            return vv - T + mpmath.sin(phi_f(T, *x)) * dphi_t(T, *x)
        t0 = mpmath.mpf(sp.Rational(tstar).p) / sp.Rational(tstar).q
        filt(abs(ht(t0, x_base)) > mpmath.mpf("0.1"))  # transversal touchdown
        def touchdown(x):
            T = mpmath.findroot(lambda s: h(s, x), t0, tol=mpmath.mpf(10) ** (-2 * DPS + 6))
            for _ in range(2):  # Newton polish
                T -= h(T, x) / ht(T, x)
            assert abs(h(T, x)) < mpmath.mpf(10) ** (-DPS + 3)
            return T
        T_base = touchdown(x_base)
        n = len(x_base)
        J = mpmath.matrix(n, n)
        for j in range(n):
            col = [mpmath.mpf(0)] * n
            for k, w in STENCIL:
                x = list(x_base)
                x[j] += k * H
                F = _flow(x, touchdown(x), dof)
                for i in range(n):
                    col[i] += w * F[i]
            for i in range(n):
                J[i, j] = col[i] / (60 * H)
        fd = mpmath.det(J)
        det_fn = sp.lambdify((t, *X), det_flight_map(model, policy), modules="mpmath")
        sym = det_fn(T_base, *x_base)
        assert abs(sym - fd) <= mpmath.mpf(10) ** -25 * max(1, abs(sym)), (policy, state, sym, fd)
    return True


@given(g=grammar(2), zz=st.integers(60, 95), vv=st.integers(-50, 100), ts=st.integers(2, 15),
       branch=st.sampled_from([-1, 1]))
def test_symbolic_det_equals_finite_difference_det_2dof(g, zz, vv, ts, branch):
    assert _check(2, g, (sp.Rational(zz, 100), sp.Rational(vv, 100)), sp.Rational(ts, 10), branch)


@given(g=grammar(3), zz=st.integers(60, 95), th=st.integers(-20, 20), vv=st.integers(-50, 100),
       thd=st.integers(-50, 50), ts=st.integers(2, 15), branch=st.sampled_from([-1, 1]))
def test_symbolic_det_equals_finite_difference_det_3dof(g, zz, th, vv, thd, ts, branch):
    state = (sp.Rational(zz, 100), sp.Rational(th, 100), sp.Rational(vv, 100), sp.Rational(thd, 100))
    assert _check(3, g, state, sp.Rational(ts, 10), branch)


def test_rhex_policy_pinned_case():
    """Policy (49), k = 1/6, omega = 14, at a hand-picked state (pinned example)."""
    from symfactor.symbolic.policy import rhex
    g = rhex(14, sp.Rational(1, 6), 0).bound(slip2d())
    def require(cond):
        assert cond, "pinned example must be a valid transversal touchdown"
    assert _check(2, g, (sp.Rational(9, 10), sp.Rational(3, 10)), sp.Rational(1, 2), -1, filt=require)


def test_eq50_equals_numeric_return_map_determinant_at_fixed_points():
    """Eqs. (34), (35), (50) across layers: |det D_xR(xbar)| of the FULL return map (variational
    equations through stance and flight, symfactor.numeric) equals |eq. (50)| at its fixed point."""
    from symfactor.numeric.fixed_point import find_fixed_point
    from symfactor.symbolic.flight_map import eq50, k_intervals
    from symfactor.symbolic.models import z, zd
    from symfactor.symbolic.policy import rhex

    for k, stable in ((sp.Rational(1, 6), True), (sp.Rational(33, 10), False)):
        fp = find_fixed_point(slip2d(), rhex(14, k, sp.pi), dps=30)
        with mpmath.mp.workdps(30):
            d50 = eq50(fp.x[0], fp.x[1], k, 14, dps=30)
            assert abs(abs(fp.det) - abs(d50)) < mpmath.mpf(10) ** -20
        k_star = k_intervals()["k_star"].subs({z: sp.Float(fp.x[0], 30), zd: sp.Float(fp.x[1], 30),
                                               sp.Symbol("omega", real=True): 14})
        assert bool(k_star < k) and bool(k < 1) if stable else not (bool(k_star < k) and bool(k < 1))
        assert bool(abs(d50) < 1) is stable


def test_R2_eigenvalues_at_symmetric_fixed_point_are_one_and_minus_eq50():
    """Section 3.1.2 (2DoF): eig D_xR2(xbar) = {1, det D_xR2(xbar)} = {1, -det D_xF2(G xbar)} (eq. (34)),
    with D_xR2 from the numeric layer and det D_xF2(G xbar) from the derived eq. (50)."""
    from symfactor.numeric.fixed_point import find_fixed_point
    from symfactor.numeric.return_map import ReturnMap
    from symfactor.symbolic.flight_map import eq50
    from symfactor.symbolic.policy import rhex

    m, k = slip2d(), sp.Rational(1, 2)
    pol = rhex(14, k, sp.pi)
    fp = find_fixed_point(m, pol, dps=30)
    with mpmath.mp.workdps(30):
        J = ReturnMap(m, pol, dps=30).R2(fp.x, jacobian=True).jacobian
        ev = sorted(mpmath.eig(J)[0], key=lambda v: mpmath.re(v))
        d = eq50(fp.x[0], fp.x[1], k, 14, dps=30)
        tol = mpmath.mpf(10) ** -20
        assert abs(ev[1] - 1) < tol and abs(ev[0] + d) < tol
        assert abs(mpmath.det(J) + d) < tol


def test_R2_eigenvalues_3dof_at_a_fixed_point_of_R2():
    """Section 3.1.2 (3DoF): at a fixed point of R2 = F2 o G, eig D_xR2 = {1, 1, -1, -det D_xF2(G xbar)}.

    A fixed point is built by hand: liftoff x0 = (z0, theta0, zd0, thetad0) with theta0 = -thetad0 zd0 and a
    policy whose toe lands at t = 2 zd0 (sin phi < 0); then xbar = G x0.  D_xR2 is a 6th-order finite
    difference of x -> F2(G x) (touchdown by findroot at 40 digits), det D_xF2 the symbolic formula."""
    z_0, zd_0, thd_0 = sp.Rational(9, 10), sp.Rational(2, 5), sp.Rational(1, 5)
    th_0, T = -thd_0 * zd_0, 2 * zd_0
    g = sp.Rational(3, 2) * t + sp.Rational(1, 3) * theta0 + sp.Rational(1, 4) * zd0 * z0
    X = (z0, theta0, zd0, thetad0)
    base = {z0: z_0, theta0: th_0, zd0: zd_0, thetad0: thd_0}
    c = 2 * sp.pi - sp.acos(z_0) - g.subs({**base, t: T})
    pol = Policy(g + c)
    phi_f = sp.lambdify((t, *X), g + c, modules="mpmath")
    with mpmath.mp.workdps(DPS):
        def F2G(x):  # x = touchdown state (z, theta, zd, thetad); liftoff G x
            x0 = [x[0], -x[1], -x[2], x[3]]
            h = lambda s: x0[0] + x0[2] * s - s**2 / 2 - mpmath.cos(phi_f(s, *x0))  # noqa: E731
            Ts = mpmath.findroot(h, mpmath.mpf(4) / 5, tol=mpmath.mpf(10) ** (-2 * DPS + 6))
            return _flow(x0, Ts, 3)
        xbar = [mpmath.mpf(9) / 10, -mpmath.mpf(th_0.p) / th_0.q, -mpmath.mpf(2) / 5, mpmath.mpf(1) / 5]
        assert max(abs(a - b) for a, b in zip(F2G(xbar), xbar)) < mpmath.mpf(10) ** -35  # a fixed point
        J = mpmath.matrix(4, 4)
        for j in range(4):
            for k, w in STENCIL:
                x = list(xbar)
                x[j] += k * H
                F = F2G(x)
                for i in range(4):
                    J[i, j] += w * F[i] / (60 * H)
        ev = sorted(mpmath.eig(J)[0], key=lambda v: mpmath.re(v))
        det = sp.lambdify((t, *X), det_flight_map(slip3d(), pol), modules="mpmath")(
            mpmath.mpf(4) / 5, *[mpmath.mpf(v.p) / v.q for v in (z_0, th_0, zd_0, thd_0)])
        expected = sorted([mpmath.mpf(1), mpmath.mpf(1), mpmath.mpf(-1), -det], key=lambda v: mpmath.re(v))
        assert abs(det) > mpmath.mpf("0.01")  # non-degenerate example
        for a, b in zip(ev, expected):
            assert abs(a - b) < mpmath.mpf(10) ** -12  # double eigenvalue 1: eig error ~ sqrt(FD error)
