"""Section 3.4: output map (37), operator (40) from det DF2 = 0, eq. (51), constant body-frame policies."""

import mpmath
import pytest
import sympy as sp

from symfactor.numeric.flight import touchdown
from symfactor.proofs.findings import findings
from symfactor.proofs.printed import COEFFICIENT_51
from symfactor.symbolic.body_frame import body_frame_pde, body_output_map, coefficient_counterexample, singularity_operator
from symfactor.symbolic.derivation import get, identity_holds
from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models import slip2d, slip3d, t, theta0, thetad0, z0, zd0
from symfactor.symbolic.policy import body_constant, rhex_family

M3 = slip3d()


def test_operator_40_derived_from_det():
    L, _ = singularity_operator(M3)
    assert {k: sp.simplify(v) for k, v in L.coefficients.items()} == {
        t: 1, z0: -zd0, theta0: -thetad0, zd0: 1, thetad0: 0}
    L2, _ = singularity_operator(slip2d())
    assert dict(L2.coefficients) == {t: 1, z0: -zd0, zd0: 1}


def test_operator_annihilates_apex_invariants_42():
    L, _ = singularity_operator(M3)
    for inv in (t - zd0, thetad0, z0 + zd0**2 / 2, theta0 + thetad0 * zd0):
        assert sp.simplify(L(inv)) == 0


def test_globally_singular_policy_has_zero_det_numerically():
    # Independent route: the numeric layer's D F2 (implicit-function theorem) for (52), L phi = 0,
    # against (53) with k = 2 where L phi != 0.
    L, _ = singularity_operator(M3)
    sing = body_constant(sp.Rational(10562, 10000))
    assert sp.simplify(L(sing.bound(M3))) == 0
    other = rhex_family(k=2, profile=14 * t + sp.pi)
    assert sp.simplify(L(other.bound(M3))) != 0
    with mpmath.workdps(30):
        x0 = ["0.9", "0.05", "0.3", "0.2"]
        d_sing = mpmath.det(touchdown(M3, sing, x0, dps=30, jacobian=True).jacobian)
        d_other = mpmath.det(touchdown(M3, other, x0, dps=30, jacobian=True).jacobian)
        assert abs(d_sing) < mpmath.mpf(10) ** -25
        assert abs(d_other) > mpmath.mpf(10) ** -3


def test_output_map_37_and_rate_against_finite_differences():
    geo = body_output_map()
    CB = geo["C_B"]
    assert identity_holds(CB[0], sp.acos(z0) + theta0, [z0, theta0], [(0.1, 0.9), (-0.5, 0.5)])
    assert identity_holds(CB[1], -zd0 / sp.sqrt(1 - z0**2) + thetad0, [z0, zd0, thetad0])
    # Leg angle about the toe along the liftoff trajectory: psi(t) = atan(y(t)/z(t)).
    with mpmath.workdps(30):
        zz, zzd, yyd = mpmath.mpf("0.9"), mpmath.mpf("0.3"), mpmath.mpf("1.4")
        yy = mpmath.sqrt(1 - zz**2)
        psi = lambda s: mpmath.atan((yy + yyd * s) / (zz + zzd * s - s**2 / 2))  # noqa: E731
        rate = mpmath.diff(psi, 0)
        printed_rate = -zzd / yy
        zeta_rate = yy * yyd + zz * zzd
        assert abs(rate - (yyd * zz - yy * zzd)) < mpmath.mpf(10) ** -20
        assert abs(rate - printed_rate - zz * zeta_rate / yy) < mpmath.mpf(10) ** -20
        assert abs(rate - printed_rate) > 0.1  # (37) is not the kinematic rate when zetadot != 0
    with pytest.raises(InvalidParameter, match="3DoF"):
        body_output_map(slip2d())


def test_eq51_coefficient_and_lost_square():
    pde = body_frame_pde()
    derived = (z0**2 - 1 + zd0**2 * z0) / (1 - z0**2) ** sp.Rational(3, 2)
    assert identity_holds(pde["coefficient"], derived, [z0, zd0], [(0.1, 0.95), (-1, 1)])
    assert not identity_holds(pde["coefficient"], COEFFICIENT_51, [z0, zd0], [(0.1, 0.95), (-1, 1)])
    assert pde["L_theta"] == 0
    assert sp.simplify(pde["L_phiB"] + pde["C_B"][1]) == 0 and pde["L_t"] == 1


def test_coefficient_not_a_function_of_body_coordinates():
    ce = coefficient_counterexample()
    assert ce["C_B"][0] == ce["C_B"][1]
    assert ce["values"][0] != ce["values"][1]
    # independent numeric evaluation of (37) and of the derived coefficient at both states
    for st in ce["states"]:
        zz, zzd, th, thd = (sp.N(st[v], 30) for v in (z0, zd0, theta0, thetad0))
        assert abs(sp.acos(zz) + th - 1) < 1e-25
        assert abs(-zzd / sp.sqrt(1 - zz**2) + thd) < 1e-25


def test_derivation_records():
    d = get("body_frame")
    assert d.proved
    assert [f.verdict for f in findings("body_frame")] == ["typo", "typo", "discrepancy"]


def test_conclusion_persists_with_kinematic_leg_rate():
    from symfactor.symbolic.body_frame import kinematic_rate_variant

    kin = kinematic_rate_variant()
    assert abs(kin["det"]) > 1e-3
    # all three states share the body coordinates
    assert len({(s["phi_B0"], s["K"]) for s in kin["states"]}) == 1
