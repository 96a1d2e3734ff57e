"""Tests of symfactor.numeric.fixed_point on the 2DoF example of Section 3.3.2 and the 3DoF model.

Independent route for |det DR(x_bar)|: det D F2(G x_bar) derived HERE by implicit
differentiation of (19) in SymPy from the policy's partial derivatives, with t_TD = 2 zd0 and
sin(phi_TD) = -sqrt(1 - z0^2) at a symmetric fixed point (this is eq. (50) for policy (49)).
"""

import functools

import mpmath
import pytest
import sympy as sp

from symfactor.numeric.fixed_point import (NoSymmetricFixedPoint, _with_param, classify, continuation, find_fixed_point,
                                          symmetric_candidates)
from symfactor.numeric.return_map import ReturnMap
from symfactor.symbolic.errors import InvalidParameter, NoConvergence
from symfactor.symbolic.models import slip2d, slip3d, t, z0, zd0
from symfactor.symbolic.policy import body_constant, rhex

M2 = slip2d()
KS = [sp.Rational(1, 6), sp.Rational(1, 2), sp.Integer(1), sp.Integer(2), sp.Rational(33, 10)]


def det_DF2_symmetric(model, policy):
    """det D F2(G x_bar) as a function of the touchdown fixed point (z_bar, zd_bar)."""
    phi = policy.bound(model)
    S = sp.Symbol("S")  # sin(phi) at touchdown
    zt = z0 + zd0 * t - t**2 / 2
    ht = sp.diff(zt, t) + S * sp.diff(phi, t)
    grad = [-(sp.diff(zt, v) + S * sp.diff(phi, v)) / ht for v in (z0, zd0)]
    flow = sp.Matrix([zt, zd0 - t])
    DF = flow.jacobian(sp.Matrix([z0, zd0])) + sp.diff(flow, t) * sp.Matrix([grad])
    det = DF.det().subs(S, -sp.sqrt(1 - z0**2)).subs(t, 2 * zd0)
    zb, zdb = sp.symbols("zb zdb", real=True)
    return sp.lambdify((zb, zdb), det.subs({z0: zb, zd0: -zdb}, simultaneous=True), modules="mpmath")


@pytest.fixture(scope="module")
def fixed_points_30():
    return {k: find_fixed_point(M2, rhex(14, k, sp.pi), dps=30) for k in KS}


@pytest.mark.parametrize("k", KS, ids=str)
def test_symmetric_fixed_point_and_det_agree_with_eq50_at_dps30(fixed_points_30, k):
    fp = fixed_points_30[k]
    assert fp.dps == 30 and fp.symmetric and fp.residual <= mpmath.mpf(10) ** -30
    with mpmath.workdps(30):
        e50 = det_DF2_symmetric(M2, rhex(14, k, sp.pi))(fp.x[0], fp.x[1])
        assert abs(abs(fp.det) - abs(e50)) <= mpmath.mpf(10) ** -25 * abs(e50)
        # (35): |det DR1| = 1 at the symmetric fixed point; R1 eigenvalues +-1 (Appendix C)
        assert abs(abs(mpmath.det(fp.R1_jacobian)) - 1) < mpmath.mpf(10) ** -25
        ev = sorted(mpmath.re(v) for v in fp.R1_eigenvalues)
        assert abs(ev[0] + 1) < mpmath.mpf(10) ** -25 and abs(ev[1] - 1) < mpmath.mpf(10) ** -25
        # complex pair: |lambda|^2 = det
        assert all(abs(mpmath.im(v)) > mpmath.mpf("0.1") for v in fp.eigenvalues)
        assert abs(abs(fp.eigenvalues[0]) ** 2 - fp.det) < mpmath.mpf(10) ** -25


def test_stability_classes_follow_eq50(fixed_points_30):
    cls = {k: fixed_points_30[k].stability for k in KS}
    assert cls[KS[0]] == cls[KS[1]] == "asymptotically stable"
    assert cls[1] == "neutral"
    assert cls[2] == cls[KS[4]] == "unstable"


@functools.lru_cache(maxsize=None)
def independent_symmetric_fixed_point(k: str, zm_start: str = "0.85", dps: int = 20):
    """Symmetric fixed point of slip2d() under (49) with omega = 14, alpha_A = pi, by a route that
    shares no code with symfactor.numeric.

    The stance field is written here by hand from L = (yd^2 + zd^2)/2 - z - gamma/2 (zeta - 1)^2
    (E0 = 21/10, gamma = 13); mpmath.odefun integrates it from the mid-stance state
    (0, z_m, sqrt(2 (E0 - z_m - V)), 0) to the first zeta = 1 (bracketed on a 0.05 grid, then
    mpmath.findroot); the flight is symmetric when the toe lands at t = 2 zd0, where the COM is back
    at z0: h2(x0, 2 zd0) = z0 - cos(2 omega zd0 + k acos(z0) + pi) = 0, solved for z_m by
    mpmath.findroot (secant from ``zm_start``).  The touchdown fixed point is G x0 = (z0, -zd0).

    Returns ((z_bar, zd_bar), z_m) as mpf at ``dps`` digits.
    """
    with mpmath.workdps(dps):
        E0, g, w = mpmath.mpf(21) / 10, mpmath.mpf(13), mpmath.mpf(14)
        kk = mpmath.mpf(sp.Rational(k).p) / sp.Rational(k).q

        def rhs(_t, u):
            y, z, yd, zd = u
            r = mpmath.sqrt(y * y + z * z)
            f = -g * (r - 1) / r  # -V'(r)/r
            return [yd, zd, f * y, -1 + f * z]

        def liftoff(zm):
            yd = mpmath.sqrt(2 * (E0 - zm - g / 2 * (zm - 1) ** 2))
            sol = mpmath.odefun(rhs, 0, [mpmath.mpf(0), zm, yd, mpmath.mpf(0)])

            def ev(t):
                u = sol(t)
                return u[0] ** 2 + u[1] ** 2 - 1

            a, h = mpmath.mpf(0), mpmath.mpf("0.05")
            while ev(a + h) < 0:
                a += h
            T = mpmath.findroot(ev, (a, a + h), solver="anderson")
            u = sol(T)
            return u[1], u[3]

        def h2_symmetric(zm):
            z0, zd0 = liftoff(zm)
            return z0 - mpmath.cos(2 * w * zd0 + kk * mpmath.acos(z0) + mpmath.pi)

        zs = mpmath.mpf(zm_start)
        zm = mpmath.findroot(h2_symmetric, (zs, zs + mpmath.mpf("0.001")), solver="secant")
        z0, zd0 = liftoff(zm)
        return (+z0, -zd0), +zm


@pytest.mark.parametrize("k", ["1", "2"])
def test_fixed_point_agrees_with_independent_odefun_findroot_route(fixed_points_30, k):
    """find_fixed_point (Taylor stance, scan + Newton at dps 30) vs odefun + findroot at dps 20."""
    (zb, zdb), zm = independent_symmetric_fixed_point(k)
    fp = fixed_points_30[sp.Integer(k)]
    with mpmath.workdps(30):
        assert abs(fp.x[0] - zb) < mpmath.mpf(10) ** -15 and abs(fp.x[1] - zdb) < mpmath.mpf(10) ** -15
        assert abs(fp.midstance[0] - zm) < mpmath.mpf(10) ** -12  # the scan found the same orbit


def test_newton_converges_quadratically_from_a_rough_guess():
    fp = find_fixed_point(M2, rhex(14, 1, sp.pi), guess=("0.8772", "-0.0764"), dps=30)
    h = fp.history
    assert len(h) >= 3 and h[-1] <= mpmath.mpf(10) ** -30
    for a, b in zip(h[:-1], h[1:]):
        assert b <= 10 * a**2  # quadratic: e_{k+1} <= C e_k^2


def test_dps30_vs_dps50_and_det_at_dps50():
    fp50 = find_fixed_point(M2, rhex(14, 1, sp.pi), dps=50)
    fp30 = find_fixed_point(M2, rhex(14, 1, sp.pi), guess=("0.8772", "-0.0764"), dps=30)
    with mpmath.workdps(50):
        assert all(abs(a - b) < mpmath.mpf(10) ** -28 for a, b in zip(fp30.x, fp50.x))
        e50 = det_DF2_symmetric(M2, rhex(14, 1, sp.pi))(fp50.x[0], fp50.x[1])
        assert abs(abs(fp50.det) - abs(e50)) <= mpmath.mpf(10) ** -45
        assert fp50.residual <= mpmath.mpf(10) ** -50


@pytest.mark.slow
@pytest.mark.parametrize("k", [KS[0], KS[4]], ids=str)
def test_eq50_agreement_at_dps50(k):
    fp = find_fixed_point(M2, rhex(14, k, sp.pi), dps=50)
    with mpmath.workdps(50):
        e50 = det_DF2_symmetric(M2, rhex(14, k, sp.pi))(fp.x[0], fp.x[1])
        assert abs(abs(fp.det) - abs(e50)) <= mpmath.mpf(10) ** -45 * abs(e50)
        assert fp.symmetric


def test_candidates_are_symmetric_orbits():
    cands = symmetric_candidates(M2, rhex(14, 1, sp.pi), points=24, limit=1)
    assert cands
    rm = ReturnMap(M2, rhex(14, 1, sp.pi), dps=20)
    x, _ = cands[0]
    with mpmath.workdps(20):
        assert max(abs(a - b) for a, b in zip(rm.R(x).x, x)) < mpmath.mpf("1e-10")


def test_continuation_in_k_reuses_previous_point(fixed_points_30):
    res = continuation(M2, rhex(14, KS[1], sp.pi), "k", [KS[1], KS[2]], guess=fixed_points_30[KS[0]].x, dps=30)
    for k, fp in res:
        with mpmath.workdps(30):
            assert all(abs(a - b) < mpmath.mpf(10) ** -28 for a, b in zip(fp.x, fixed_points_30[k].x))
    with pytest.raises(InvalidParameter, match="param"):
        continuation(M2, rhex(14, 1, sp.pi), "nope", [1], dps=30)


def test_newton_failure_reports_residual_and_tolerance():
    with pytest.raises(NoConvergence, match=r"residual .* > tolerance"):
        find_fixed_point(M2, rhex(14, 1, sp.pi), guess=("0.8772", "-0.0764"), dps=30, max_iter=1)
    with pytest.raises(InvalidParameter, match="guess"):
        find_fixed_point(M2, rhex(14, 1, sp.pi), guess=("0.8772",), dps=30)


def test_classify():
    assert classify([mpmath.mpc(0.5, 0.1)], mpmath.mpf("0.26"), mpmath.mpf("1e-20")) == ("asymptotically stable", False)
    assert classify([mpmath.mpc(1.2, 0)], mpmath.mpf("1.2"), mpmath.mpf("1e-20")) == ("unstable", False)
    assert classify([mpmath.mpc(0, 1)], mpmath.mpf(1), mpmath.mpf("1e-20")) == ("neutral", False)
    assert classify([mpmath.mpc(0.5, 0), mpmath.mpc(0, 0)], mpmath.mpf(0), mpmath.mpf("1e-20")) == (
        "asymptotically stable", True)
    assert classify([mpmath.mpc(1.5, 0), mpmath.mpc(0, 0)], mpmath.mpf(0), mpmath.mpf("1e-20")) == ("unstable", True)


def test_3dof_body_frame_policy_fixed_point_is_singular_and_stable():
    """Fig. 5 model with (52).  beta = pi/2 - 1.0562: the caption's z0 = cos(theta0 + pi/2 - beta).

    With the printed beta = 1.0562 inserted literally into (52)/(19) the touchdown height would be
    cos(beta + theta) ~ 0.49, below every liftoff height of the symmetric stance orbits (see
    test_3dof_literal_beta_has_no_symmetric_candidate).
    """
    m = slip3d()
    pol = body_constant(sp.pi / 2 - sp.Rational(10562, 10000))
    guess = ("0.8717363", "-0.0025350", "-0.1327134", "-0.0191010")
    fp = find_fixed_point(m, pol, guess=guess, dps=20)
    assert fp.symmetric and fp.singular and fp.stability == fp.eigen_stability == "asymptotically stable"
    assert fp.to_dict()["stability"] == "asymptotically stable" and fp.to_dict()["singular"] is True
    with mpmath.workdps(20):
        # touchdown height from (19): z = cos(phi_TD) with phi_TD = 2 pi - beta - theta_TD
        beta = mpmath.pi / 2 - mpmath.mpf("1.0562")
        assert abs(fp.x[0] - mpmath.cos(beta + fp.x[1])) < mpmath.mpf(10) ** -18


@pytest.mark.slow
def test_3dof_literal_beta_has_no_symmetric_candidate():
    assert symmetric_candidates(slip3d(), body_constant(sp.Rational(10562, 10000)), points=12, dps=12) == []


def test_continuation_in_model_energy(fixed_points_30):
    """Continuation along E0 (a model parameter); each point is a symmetric fixed point."""
    res = continuation(M2, rhex(14, 1, sp.pi), "E0", ["2.1", "2.2"], guess=fixed_points_30[1].x, dps=20)
    (e1, fp1), (e2, fp2) = res
    assert fp1.symmetric and fp2.symmetric and fp1.stability == fp2.stability == "neutral"
    with mpmath.workdps(20):
        assert abs(fp1.x[0] - fixed_points_30[1].x[0]) < mpmath.mpf(10) ** -19
        assert abs(fp2.x[0] - fp1.x[0]) > mpmath.mpf("1e-4")  # the fixed point moved with E0


@pytest.mark.parametrize("k", KS, ids=str)
def test_det_agrees_with_symbolic_layers_eq50(fixed_points_30, k):
    """Cross-layer: |det DR(x_bar)| vs symfactor.symbolic.flight_map.eq50 at the same x_bar."""
    from symfactor.symbolic.flight_map import eq50

    fp = fixed_points_30[k]
    with mpmath.workdps(30):
        e = eq50(fp.x[0], fp.x[1], mpmath.mpf(k.p) / k.q, 14, dps=40)
        assert abs(abs(fp.det) - abs(e)) <= mpmath.mpf(10) ** -25 * abs(e)


def test_energy_too_low_for_any_symmetric_orbit_names_E0():
    """E0 below min_z (z + gamma/2 (z - 1)^2) = 25/26 (at z = 12/13, by hand): InvalidParameter('E0')."""
    with pytest.raises(InvalidParameter, match="'E0'") as info:
        find_fixed_point(slip2d(E0="1/2"), rhex(14, 1, sp.pi), dps=20)
    assert info.value.received == sp.Rational(1, 2)
    assert mpmath.nstr(mpmath.mpf(25) / 26, 8) in str(info.value) and "residual" not in str(info.value)
    with pytest.raises(InvalidParameter, match="'E0'"):
        symmetric_candidates(slip2d(E0="0.96"), rhex(14, 1, sp.pi), points=8)


def test_no_candidate_message_counts_the_scan_instead_of_a_fake_residual():
    with pytest.raises(NoSymmetricFixedPoint) as info:  # family exists, but no stride completes
        find_fixed_point(slip2d(E0="1"), rhex(14, 1, sp.pi), dps=20)
    e = info.value
    msg = str(e)
    assert isinstance(e, NoConvergence) and msg.startswith("no symmetric fixed point found")
    assert f"{e.scanned} mid-stance orbits scanned ({e.refined} added by the adaptive refinement)" in msg
    assert "0 sign changes" in msg and "residual" not in msg and "tolerance" not in msg
    assert (e.scanned - e.refined, e.sign_changes, e.found) == (40, 0, 0)
    with pytest.raises(NoSymmetricFixedPoint, match=r"only \d+ symmetric fixed-point candidates? found, candidate index 9"):
        find_fixed_point(M2, rhex(14, 1, sp.pi), dps=20, candidate=9)


def test_with_param_parses_values_exactly_and_never_sympifies_strings():
    pol = rhex(14, 1, sp.pi)
    assert _with_param(M2, pol, "k", "3.3")[1].params["k"] == sp.Rational(33, 10)
    assert _with_param(M2, pol, "k", 0.1)[1].params["k"] == sp.Rational(1, 10)
    assert _with_param(M2, pol, "k", 2)[1].params["k"] == sp.Integer(2)
    assert _with_param(M2, pol, "k", sp.Rational(1, 6))[1].params["k"] == sp.Rational(1, 6)
    assert _with_param(M2, pol, "E0", "pi/2")[0].E0 == sp.pi / 2
    for bad in ("__import__('os').system('true')", "k + 1", True, float("nan"), 1j, None):
        with pytest.raises(InvalidParameter, match="'k'"):
            _with_param(M2, pol, "k", bad)


@pytest.mark.parametrize("kw,name", [
    ({"tol": "abc"}, "tol"), ({"tol": "-1e-5"}, "tol"), ({"tol": 0}, "tol"), ({"tol": float("nan")}, "tol"),
    ({"tol": "2"}, "tol"), ({"tol": True}, "tol"), ({"tol": [1]}, "tol"),
    ({"points": 0}, "points"), ({"points": 1}, "points"), ({"points": -3}, "points"), ({"points": 10**9}, "points"),
    ({"points": 2.5}, "points"), ({"refine": -1}, "refine"), ({"refine": 99}, "refine"),
    ({"max_iter": 0}, "max_iter"), ({"max_iter": 10**9}, "max_iter"), ({"candidate": -1}, "candidate"),
    ({"candidate": 41}, "candidate"), ({"dps": 10**6}, "dps"),
])
def test_api_refuses_bad_arguments_with_the_projects_own_error(kw, name):
    """Issue 8, item 1: every bad keyword gives InvalidParameter(name, received, expected), before any work."""
    from symfactor.symbolic.errors import SymfactorError

    with pytest.raises(InvalidParameter) as info:
        find_fixed_point(M2, rhex(14, 1, sp.pi), **{"dps": 20, **kw})
    e = info.value
    assert isinstance(e, SymfactorError) and e.name == name and e.expected and str(e).startswith(f"parameter {name!r}")


def test_api_limits_of_the_scan_and_continuation():
    from symfactor.numeric.fixed_point import find_fixed_points

    for bad in (0, 1, -3, 10**6):
        with pytest.raises(InvalidParameter, match="'points'"):
            symmetric_candidates(M2, rhex(14, 1, sp.pi), points=bad)
    with pytest.raises(InvalidParameter, match="'budget'"):
        symmetric_candidates(M2, rhex(14, 1, sp.pi), points=8, budget=-1)
    with pytest.raises(InvalidParameter, match="'limit'"):
        symmetric_candidates(M2, rhex(14, 1, sp.pi), points=8, limit=0)
    with pytest.raises(InvalidParameter, match="'tol'"):
        find_fixed_points(M2, rhex(14, 1, sp.pi), tol="x")
    with pytest.raises(InvalidParameter, match="'values'"):
        continuation(M2, rhex(14, 1, sp.pi), "k", "1")
    with pytest.raises(InvalidParameter, match="'values'"):
        continuation(M2, rhex(14, 1, sp.pi), "k", 5)
    with pytest.raises(InvalidParameter, match="'values'"):
        continuation(M2, rhex(14, 1, sp.pi), "k", iter(range(10**9)))  # unbounded: refused, not consumed
    with pytest.raises(InvalidParameter, match="'param'"):
        continuation(M2, rhex(14, 1, sp.pi), 3, [1])
    with pytest.raises(InvalidParameter, match="'max_iter'"):
        continuation(M2, rhex(14, 1, sp.pi), "k", [1], max_iter=-2)


def test_tol_accepts_numbers_and_strings_and_is_honoured():
    fp = find_fixed_point(M2, rhex(14, 1, sp.pi), guess=("0.8772", "-0.0764"), dps=20, tol="1e-12")
    assert fp.residual <= mpmath.mpf("1e-12") and fp.tol == mpmath.mpf("1e-12")
    fp = find_fixed_point(M2, rhex(14, 1, sp.pi), guess=("0.8772", "-0.0764"), dps=20, tol=1e-12)
    assert fp.residual <= mpmath.mpf("1e-12")


@pytest.mark.parametrize("call,name", [
    (lambda: find_fixed_point(M2, rhex(14, 1, sp.pi), guess=5, dps=15), "guess"),
    (lambda: find_fixed_point(M2, rhex(14, 1, sp.pi), guess=["nan", "0.1"], dps=15), "guess"),
    (lambda: find_fixed_point("slip2d", rhex(14, 1, sp.pi), dps=15), "model"),
    (lambda: find_fixed_point(M2, "t", dps=15), "policy"),
    (lambda: find_fixed_point(M2, rhex(14, 1, sp.pi), dps="30"), "dps"),
    (lambda: find_fixed_point(M2, rhex(14, 1, sp.pi), dps=15, tol=mpmath.mpc(1, 1)), "tol"),
    (lambda: find_fixed_point(M2, rhex(14, 1, sp.pi), dps=15, tol=sp.Symbol("x")), "tol"),
    (lambda: continuation(M2, rhex(14, 1, sp.pi), "k", None), "values"),
])
def test_api_refuses_hostile_objects(call, name):
    with pytest.raises(InvalidParameter) as info:
        call()
    assert info.value.name == name
