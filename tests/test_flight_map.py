"""Tests of symfactor.symbolic.flight_map: eqs. (30)-(35), (50) and the k-sets."""

import mpmath
import pytest
import sympy as sp

from symfactor.proofs import findings_flight as ff
from symfactor.proofs import printed as pr
from symfactor.proofs.findings import findings
from symfactor.proofs.verdict import finding_verdict
from symfactor.symbolic import flight_map as fm
from symfactor.symbolic.derivation import get, identity_holds
from symfactor.symbolic.errors import InvalidParameter, InvalidPolicy
from symfactor.symbolic.models import slip2d, slip3d, t, theta0, thetad0, z, z0, zd, zd0
from symfactor.symbolic.policy import Policy, body_constant, rhex

X2, X3 = [t, z0, zd0], [t, z0, theta0, zd0, thetad0]
R2 = [(0.2, 1.5), (0.5, 0.95), (0.1, 0.9)]
R3 = [(0.2, 1.5), (0.5, 0.95), (-0.2, 0.2), (0.1, 0.9), (-0.5, 0.5)]


def _agree(a, b, syms, ranges, points=6, seed=7):
    """a == b at random rational points, evaluated with mpmath at 30 digits (lambdify)."""
    import random
    fa, fb = (sp.lambdify(syms, e, modules="mpmath") for e in (a, b))
    rng = random.Random(seed)
    with mpmath.mp.workdps(30):
        for _ in range(points):
            pt = [mpmath.mpf(rng.randint(int(lo * 1000), int(hi * 1000))) / 1000 for lo, hi in ranges]
            va, vb = fa(*pt), fb(*pt)
            if abs(va - vb) > mpmath.mpf(10) ** -24 * max(1, abs(va)):
                return False
    return True


@pytest.mark.parametrize("key", ["flight_det", "flight_det_2d", "flight_det_relations", "det_factorisation", "rhex_det",
                                 "rhex_family_det"])
def test_derivations_are_proved(key):
    assert get(key).proved


def test_printed_30_and_31_lost_overdot_findings():
    verdicts = {f.ref: f.verdict for f in findings("flight_det")}
    assert verdicts == {"eq. (30)": "typo", "eq. (31)": "typo"}
    gd = fm.general_determinant(3)
    gp = fm._grad_placeholders(3)
    syms = list(gp.values()) + [z0, theta0, zd0, thetad0]
    # the printed (30) (derivative w.r.t. z0 first) is NOT the derived determinant; the corrected one is
    assert not identity_holds(gd.det_in_t.subs(gp), pr.eq30(3).subs(gp), syms, simplify=False)
    assert identity_holds(gd.det_in_t.subs(gp), fm._form_30(3).subs(gp), syms)


@pytest.mark.parametrize("policy", [rhex(14, sp.Rational(1, 6), sp.pi), Policy(sp.sin(3 * t) * z0 + zd0**2),
                                    Policy(t * zd0 + sp.acos(z0) / 3)])
def test_general_formula_equals_direct_jacobian_2dof(policy):
    m = slip2d()
    assert _agree(fm.det_flight_map(m, policy), fm.det_flight_map_direct(m, policy), X2, R2)
    assert _agree(fm.det_flight_map(m, policy, form="paper"), fm.det_flight_map(m, policy), X2, R2)


@pytest.mark.parametrize("policy", [body_constant(sp.Rational(21, 20)), Policy(2 * sp.acos(z0) + theta0 - thetad0 * t),
                                    Policy(theta0 * t + thetad0 * z0 + sp.cos(zd0 * t))])
def test_general_formula_equals_direct_jacobian_3dof(policy):
    m = slip3d()
    assert _agree(fm.det_flight_map(m, policy), fm.det_flight_map_direct(m, policy), X3, R3)


def test_det_is_one_when_touchdown_time_does_not_depend_on_state():
    """Section 3.1.2 remark: det = 1 iff t_TD is independent of x0 -- phi = acos(z(t)) + (t - 1)."""
    m = slip2d()
    # cos(phi) - z(t) vanishes at t = 1 for every state?  Use phi with h2 = (t - 1) g: a clock-only touchdown.
    pol = Policy(sp.acos(z0 + zd0 * t - t**2 / 2 - (t - 1)))
    d = fm.det_flight_map(m, pol).subs(t, 1)
    assert identity_holds(d, 1, [z0, zd0], [(0.5, 0.9), (-0.3, 0.3)])


def test_body_constant_policy_is_globally_singular():
    d = fm.det_flight_map(slip3d(), body_constant(sp.Rational(21, 20)))
    assert sp.simplify(d) == 0


def test_negative_control_wrong_formula_is_detected():
    """The comparison can fail: the printed (z0 instead of zd0) numerator gives another value."""
    m, pol = slip2d(), Policy(t * zd0 + sp.acos(z0) / 3)
    gd = fm.general_determinant(2)
    num_p, den_p = pr.eq31(gd)
    printed = 1 + fm._insert_policy(gd, pol.bound(m), num_p) / fm._insert_policy(gd, pol.bound(m), den_p)
    assert not _agree(printed, fm.det_flight_map_direct(m, pol), X2, R2)


def test_eigenvalues_at_fixed_point():
    for dof, expected in ((3, 4), (2, 2)):
        lam, cp, detF, DR = fm.eigenvalues_at_fixed_point(dof)
        roots = sp.roots(sp.Poly(sp.expand(cp), lam))
        assert sum(roots.values()) == expected
        assert sp.expand(-detF) in [sp.expand(r) for r in roots]
        assert roots.get(sp.Integer(1), 0) == (2 if dof == 3 else 1)
        # eigenvalues multiply to det DR2 = det G * det DF2
        G = slip3d().G if dof == 3 else slip2d().G
        assert sp.expand(DR.det() - G.det() * detF) == 0


def test_eq50_closed_form_matches_printed_and_is_rational_in_k():
    e = fm.eq50_expression()
    printed = pr.eq50(fm._K, fm._OMEGA)
    assert identity_holds(e, printed, [z, zd, fm._K, fm._OMEGA], [(-0.9, 0.9), (-1.5, -0.05), (-3, 3), (1, 20)])
    assert sp.cancel(e.subs(fm._K, 1)) == 1


def test_det_at_symmetric_fixed_point_matches_general_formula_on_a_real_symmetric_flight():
    """Build a symmetric flight (alpha_A chosen so the toe lands at t = 2 zd0) and compare."""
    zb, zdb, k, om = sp.Rational(87, 100), sp.Rational(-3, 10), sp.Rational(1, 6), sp.Integer(14)
    T = -2 * zdb
    alpha_A = 2 * sp.pi - sp.acos(zb) - om * T - k * sp.acos(zb)  # phi(T) = 2 pi - acos(zb): sin < 0
    pol = rhex(om, k, alpha_A)
    general = fm.det_flight_map(slip2d(), pol).subs({t: T, z0: zb, zd0: -zdb})
    with mpmath.mp.workdps(30):
        val = fm.eq50(str(zb), str(zdb), str(k), str(om), dps=30)
        assert abs(sp.N(general, 30) - sp.Float(val, 30)) < 1e-25
        assert abs(val - fm.eq50(zb, zdb, k, om)) < mpmath.mpf("1e-25")


def test_k_sets_closed_form_and_solve_univariate_inequality_agree():
    ki = fm.k_intervals()
    k_star = ki["k_star"]
    zb, zdb, om = sp.Rational(8772, 10000), sp.Rational(-764, 10000), 14
    sets = fm.k_intervals_at(zb, zdb, om)
    ks = k_star.subs({z: zb, zd: zdb, fm._OMEGA: om})
    assert sets["<1"] == sp.Interval.open(ks, 1)
    assert sets["=1"] == sp.FiniteSet(ks, 1)
    assert sets[">1"] == sp.Union(sp.Interval.open(-sp.oo, ks), sp.Interval.open(1, sp.oo))
    # numeric spot checks of |det| on each side, at 30 digits
    for kk, rel in ((0, -1), (sp.Rational(1, 6), -1), (1, 0), (2, 1), (ks - 1, 1), (ks + 1, -1), (ks, 0)):
        v = abs(sp.N(fm.eq50_expression().subs({z: zb, zd: zdb, fm._K: kk, fm._OMEGA: om}), 30))
        if rel == 0:
            assert abs(v - 1) < 1e-25
        else:
            assert (v - 1) * rel > 0


def test_printed_lower_bound_is_not_the_derived_one():
    d = get("rhex_det")
    f = {x.ref: x for x in findings("rhex_det")}["eq. (50), k-intervals"]
    assert f.verdict == "discrepancy"
    zb, zdb, om = sp.Rational(8772, 10000), sp.Rational(-764, 10000), 14
    printed = om * sp.sqrt(1 - zb**2) / zdb
    # at the printed bound |det| is not 1 (it is < 1): the printed bound is not a boundary
    v = sp.N(abs(fm.eq50_expression().subs({z: zb, zd: zdb, fm._K: printed, fm._OMEGA: om})), 30)
    assert v < 1 - sp.Rational(1, 10)


def test_negative_control_k_not_one_changes_det():
    for k in (sp.Rational(1, 6), 2, sp.Rational(33, 10)):
        v = fm.eq50("0.8772", "-0.0764", k, 14)
        assert abs(v - 1) > mpmath.mpf("1e-3")
    assert fm.eq50("0.8772", "-0.0764", 1, 14) == 1


@pytest.mark.parametrize("args,name", [(("1", "-0.1", 1, 14), "z_bar"), (("0.9", "0.1", 1, 14), "zd_bar"),
                                       (("0.9", "x", 1, 14), "eq50 arguments")])
def test_eq50_bad_input(args, name):
    with pytest.raises(InvalidParameter) as exc:
        fm.eq50(*args)
    assert exc.value.name == name
    assert mpmath.mp.dps == 15


def test_unbound_parameter_is_refused():
    with pytest.raises(InvalidPolicy):
        fm.det_flight_map(slip2d(), rhex())
    with pytest.raises(InvalidParameter):
        fm.det_flight_map(slip2d(), "t")


def test_finding_verdict_follows_the_checks():
    assert finding_verdict(True) == finding_verdict(True, False) == "agrees"
    assert finding_verdict(False, True) == "typo"
    assert finding_verdict(False) == finding_verdict(False, False) == "discrepancy"


def test_relations_verdicts_and_result_are_computed(monkeypatch):
    d = fm.derive_relations()
    assert d.result == {"det_G_3d": slip3d().G.det(), "det_G_2d": slip2d().G.det()}
    assert {f.ref: f.verdict for f in ff.flight_det_relations(d)}["eq. (34)"] == "agrees"
    # negative control: a wrong det DF2(G xbar) makes the eigenvalue comparison fail -> not "agrees"
    real = fm.eigenvalues_at_fixed_point
    monkeypatch.setattr(fm, "eigenvalues_at_fixed_point", lambda dof: (lambda r: (r[0], r[1], r[2] + 1, r[3]))(real(dof)))
    bad = fm.derive_relations()
    verdicts = {f.ref: f.verdict for f in ff.flight_det_relations(bad)}
    assert verdicts["Section 3.1.2, eigenvalues (2DoF)"] == verdicts["Section 3.1.2, eigenvalues (3DoF)"] == "discrepancy"
    assert verdicts["eq. (32)"] == verdicts["eq. (34)"] == "agrees" and not bad.proved


def test_k_intervals_at_takes_exact_strings_and_floats_without_sympify():
    ref = fm.k_intervals_at(sp.Rational(8772, 10000), sp.Rational(-764, 10000), 14)
    assert fm.k_intervals_at("0.8772", "-0.0764", "14") == ref
    assert fm.k_intervals_at(0.8772, -0.0764, 14.0) == ref
    for bad in ("__import__('os').system('true')", "z0", "0.8.7"):
        with pytest.raises(InvalidParameter) as exc:
            fm.k_intervals_at(bad, "-0.0764", 14)
        assert exc.value.name == "z_bar"
    with pytest.raises(InvalidParameter):
        fm.k_intervals_at("0.8772", "-0.0764", True)


@pytest.mark.parametrize("zb, zdb, om", [(sp.Rational(8772, 10000), sp.Rational(-764, 10000), 14),
                                         (sp.Rational(1, 2), sp.Rational(-1, 3), -5)])
def test_k_set_above_one_equals_solve_univariate_inequality(zb, zdb, om):
    """'>1' is formed as R minus the other two sets; here solved directly as N^2 - D^2 > 0."""
    N, D = sp.fraction(sp.together(fm.eq50_expression().subs({z: zb, zd: zdb, fm._OMEGA: om})))
    kk = sp.Symbol("k", real=True)
    q = (N**2 - D**2).subs(fm._K, kk)
    direct = sp.solve_univariate_inequality(q > 0, kk, relational=False)
    got = fm.k_intervals_at(zb, zdb, om)[">1"]
    assert got == direct and sp.srepr(got) == sp.srepr(direct)
