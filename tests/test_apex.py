"""Appendix B: T_A from the flight flow, the printed y_A, eq. (56), decoupling of A_z, A_y."""

import mpmath
import sympy as sp

from symfactor.numeric.return_map import ReturnMap
from symfactor.numeric.stance import integrate_stance
from symfactor.proofs.findings import findings
from symfactor.proofs.printed import y_a_appendix_b, y_a_appendix_b_speed
from symfactor.symbolic.apex import (E0, apex_decoupling, apex_from_liftoff, apex_speed_condition,
                                     apex_time_relation, u, z_LO, zd_LO)
from symfactor.symbolic.derivation import get
from symfactor.symbolic.models import slip2d, slip3d, z, zd
from symfactor.symbolic.policy import rhex

M2 = slip2d()


def test_apex_from_flow_against_numeric_flight():
    ap = apex_from_liftoff(M2)
    assert ap["t_A"] == zd_LO
    with mpmath.workdps(30):
        zl, zdl = mpmath.mpf("0.9"), mpmath.mpf("0.35")
        yl, ydl = mpmath.sqrt(1 - zl**2), mpmath.sqrt(2 * (mpmath.mpf(21) / 10 - zl) - zdl**2)
        tA = mpmath.findroot(lambda s: zdl - s, 0.1)  # zdot(t) = 0 on the flight
        subs = {z_LO: sp.Float(str(zl), 30), zd_LO: sp.Float(str(zdl), 30)}
        assert abs(mpmath.mpf(str(sp.N(ap["y_A"].subs(subs), 30))) - (yl + ydl * tA)) < mpmath.mpf(10) ** -25
        assert abs(mpmath.mpf(str(sp.N(ap["z_A"].subs(subs), 30))) - (zl + zdl * tA - tA**2 / 2)) < mpmath.mpf(10) ** -25


def test_printed_yA_differs_after_an_asymmetric_stance():
    # A touchdown state whose stance is not symmetric (numeric stance integration).
    with mpmath.workdps(30):
        x = (mpmath.mpf("0.9"), mpmath.mpf("-0.5"))
        xhat = [-mpmath.sqrt(1 - x[0] ** 2), x[0], mpmath.sqrt(2 * (mpmath.mpf(21) / 10 - x[0]) - x[1] ** 2), x[1]]
        lo = integrate_stance(M2, xhat, dps=30).x
        zl, zdl = lo[1], lo[3]
        vals = {z: x[0], zd: x[1], z_LO: zl, zd_LO: zdl, E0: mpmath.mpf(21) / 10}
        num = lambda e: mpmath.mpf(str(sp.N(e.subs({k: sp.Float(str(v), 35) for k, v in vals.items()}), 30)))  # noqa: E731
        cond = apex_speed_condition(2)
        derived = num(apex_from_liftoff(M2)["y_A"].subs(E0, sp.Rational(21, 10)))
        printed = num(y_a_appendix_b(z, zd, sp.Rational(21, 10), z_LO, zd_LO))
        assert abs(num(cond["condition"])) > 1e-3 and abs(derived - printed) > 1e-3
        assert abs((derived - printed) - num(cond["difference"])) < mpmath.mpf(10) ** -20
        # The numeric layer's apex map (independent implementation) uses the liftoff speed.
        ap = ReturnMap(M2, rhex(14, 1, sp.pi), dps=30).apex(x)
        assert abs(ap.y_A - derived) < mpmath.mpf(10) ** -20
        assert abs(y_a_appendix_b_speed(ap.yd_touchdown, ap.liftoff[0], ap.t_apex, mpmath.sqrt) - printed) < mpmath.mpf(10) ** -20


def test_condition_holds_on_symmetric_stance_only():
    for dof in (2, 3):
        c = apex_speed_condition(dof)
        assert c["factor_ok"] and c["symmetric_ok"]
    c = apex_speed_condition(2)
    assert c["condition"].subs({z_LO: z + sp.Rational(1, 10), zd_LO: -zd}) != 0  # z_LO != z


def test_eq56():
    for m in (M2, slip3d()):
        rel = apex_time_relation(m)
        assert rel["flow_ok"] and sp.simplify(rel["u_A"] - (u - zd_LO)) == 0


def test_apex_maps_independent_of_yA():
    dec = apex_decoupling()
    assert dec["independent"]
    yA = sp.Symbol("y_A", real=True)
    assert sp.diff(dec["touchdown_y"], yA) == 1  # y relative to the old toe does depend on y_A


def test_derivation_record():
    d = get("apex_sections")
    assert d.proved
    assert [f.verdict for f in findings("apex_sections")] == ["discrepancy", "agrees"]
