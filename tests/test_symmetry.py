"""Time-reversal symmetries: checker of (7), (8); (14) generic; (18) solution set; Theorem 3."""

import mpmath
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from symfactor.proofs.findings import findings
from symfactor.symbolic.derivation import get
from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models import slip2d, slip3d, t, theta, y, z
from symfactor.symbolic.symmetry import (check_flow_symmetry, check_time_reversal,
                                         diagonal_time_reversals, generic_p2_potential,
                                         generic_stance_model, involution_jacobian_det)

R3 = [(-0.7, 0.7), (0.5, 1.2), (-0.5, 0.5), (-1, 1), (-1, 1), (-1, 1)]
R2 = [(-0.7, 0.7), (0.5, 1.2), (-1, 1), (-1, 1)]


@pytest.mark.parametrize("dof", [2, 3])
def test_eq14_holds_for_generic_p2_potential(dof):
    m = generic_stance_model(dof)
    G = (slip3d() if dof == 3 else slip2d()).G_hat
    res = check_time_reversal(m.stance_field(), m.state, G, ranges=R3 if dof == 3 else R2)
    assert res.holds and res.involution and res.counterexample is None
    assert all(e == 0 for e in res.residual)


def test_eq14_fails_when_p2_is_broken_with_counterexample():
    m = generic_stance_model(3, V=generic_p2_potential(3) + y * z)
    res = check_time_reversal(m.stance_field(), m.state, slip3d().G_hat, ranges=R3)
    assert not res.holds and res.counterexample is not None
    assert any(e != 0 for e in res.residual)


def test_counterexample_point_is_a_real_violation():
    # Concrete P2-violating potential; re-evaluate (7) at the reported point independently.
    V = (sp.sqrt(y**2 + z**2) - 1) ** 2 * (1 + y)
    m = generic_stance_model(2, V=V)
    G = slip2d().G_hat
    res = check_time_reversal(m.stance_field(), m.state, G, ranges=R2)
    assert not res.holds
    pt = {s: sp.Rational(res.counterexample["point"][str(s)]) for s in m.state}
    f = m.stance_field()
    X = sp.Matrix(m.state)
    lhs = (G * f).subs(pt)
    rhs = -f.subs(dict(zip(m.state, G * X.subs(pt))))
    gap = max(abs(complex(sp.N(a - b, 30))) for a, b in zip(lhs, rhs))
    assert gap > 1e-6


def test_not_an_involution_is_reported():
    m = slip2d()
    res = check_time_reversal(m.flight_field(), m.state, sp.diag(2, 1, 1, -1))
    assert not res.involution and not res


def test_bad_shape_is_refused():
    m = slip2d()
    with pytest.raises(InvalidParameter, match="G"):
        check_time_reversal(m.flight_field(), m.state, sp.eye(3))


def test_flight_diagonal_symmetries_are_four_not_two():
    m = slip3d()
    sols = set(diagonal_time_reversals(m.flight_field(), m.state))
    expected = {(a, 1, b, -a, -1, -b) for a in (1, -1) for b in (1, -1)}
    assert sols == expected
    printed_18 = {(-1, 1, -1, 1, -1, 1), (1, 1, 1, -1, -1, -1)}
    assert printed_18 < sols and len(sols - printed_18) == 2
    assert set(diagonal_time_reversals(slip2d().flight_field(), slip2d().state)) == {(1, 1, -1, -1), (-1, 1, 1, -1)}


def test_stance_diagonal_symmetries_generic_p2():
    m = generic_stance_model(3)
    assert set(diagonal_time_reversals(m.stance_field(), m.state, ranges=R3)) == {
        (1, 1, 1, -1, -1, -1), (-1, 1, -1, 1, -1, 1)}


def test_eq8_flight_flow_and_negative_control():
    m = slip3d()
    assert check_flow_symmetry(m.flight_flow(), m.state, m.G_hat)
    assert not check_flow_symmetry(m.flight_flow(), m.state, sp.eye(6))
    assert not check_flow_symmetry(m.flight_flow(), m.state, sp.diag(1, -1, 1, 1, 1, 1))


def test_eq8_stance_flow_numerically():
    # Independent route for (14): integrate the stance flow (numeric layer) and compare.
    from symfactor.numeric import stance

    m = slip3d()
    with mpmath.workdps(30):
        x = [mpmath.mpf(v) for v in ("-0.45", "0.88", "0.03", "1.1", "-0.2", "0.4")]
        G = [-1, 1, -1, 1, -1, 1]
        tau = mpmath.mpf("0.07")
        lhs = [g * v for g, v in zip(G, stance.stance_flow(m, x, tau, dps=30))]
        rhs = stance.stance_flow(m, [g * v for g, v in zip(G, x)], -tau, dps=30)
        assert max(abs(a - b) for a, b in zip(lhs, rhs)) < mpmath.mpf(10) ** -25
        # Negative control: a P2-breaking sign pattern is not a symmetry of the flow.
        G_bad = [1, 1, -1, -1, -1, 1]
        lhs = [g * v for g, v in zip(G_bad, stance.stance_flow(m, x, tau, dps=30))]
        rhs = stance.stance_flow(m, [g * v for g, v in zip(G_bad, x)], -tau, dps=30)
        assert max(abs(a - b) for a, b in zip(lhs, rhs)) > mpmath.mpf(10) ** -6


def test_theorem3_nonlinear_involution():
    u, v = sp.symbols("u v", real=True)
    prod, det, fixed = involution_jacobian_det(sp.Matrix([u * sp.exp(2 * v), -v]), (u, v))
    assert prod == sp.eye(2)
    assert fixed == [{v: 0}]
    assert sp.simplify(det.subs(v, 0)) == -1
    assert sp.simplify(det.subs(v, 1)) != -1  # not volume preserving away from Fix G


def test_registered_derivations_are_proved_with_findings():
    for key in ("time_reversal_stance", "time_reversal_flight", "flight_flow_symmetry", "involution_jacobian"):
        assert get(key).proved, key
    verdicts = [f.verdict for f in findings("time_reversal_flight")]
    assert verdicts == ["discrepancy"]
    # the text before (14) cites P3 where P2 alone is needed: a substantive slip, computed
    assert {f.verdict for f in findings("time_reversal_stance")} == {"agrees", "discrepancy"}

_coef = st.integers(-5, 5).map(lambda n: sp.Rational(n, 3))


@settings(max_examples=6, deadline=None)
@given(a=_coef, b=_coef, c=_coef, odd=st.integers(1, 4))
def test_time_reversal_holds_iff_potential_is_p2(a, b, c, odd):
    """Random polynomial potentials: even in (y, theta) -> (7) holds; plus an odd term -> fails."""
    V_even = a * y**2 + b * z * theta**2 + c * y * theta + z**3 / 5
    G = slip3d().G_hat
    ok = check_time_reversal(generic_stance_model(3, V=V_even).stance_field(), slip3d().state, G, ranges=R3)
    assert ok
    bad = check_time_reversal(generic_stance_model(3, V=V_even + odd * y * z**2).stance_field(),
                              slip3d().state, G, ranges=R3)
    assert not bad.holds and bad.counterexample is not None


def test_shared_flight_reversals_equal_a_direct_enumeration():
    """flight_time_reversals (cached, screened numerically then checked) against all 2^n sign
    matrices tested by exact substitution into (7)."""
    import itertools

    from symfactor.symbolic.models import slip_of_dof
    from symfactor.symbolic.symmetry import flight_time_reversals

    for dof in (2, 3):
        m = slip_of_dof(dof)
        f, X = m.flight_field(), sp.Matrix(m.state)
        direct = []
        for signs in itertools.product((1, -1), repeat=len(m.state)):
            G = sp.diag(*signs)
            if G * f + f.subs(dict(zip(m.state, G * X)), simultaneous=True) == sp.zeros(len(m.state), 1):
                direct.append(signs)
        assert flight_time_reversals(dof) == tuple(direct)
        assert flight_time_reversals(dof) is flight_time_reversals(dof)  # computed once


def test_shared_generic_stance_reversal_holds_and_matches_a_fresh_check():
    from symfactor.symbolic.symmetry import check_time_reversal, generic_stance_model, generic_stance_reversal

    for dof in (2, 3):
        shared = generic_stance_reversal(dof)
        assert shared is generic_stance_reversal(dof)
        m = generic_stance_model(dof)
        fresh = check_time_reversal(m.stance_field(), m.state, m.G_hat)  # other sample box
        assert shared.holds and shared.involution and bool(fresh)
        assert shared.residual == fresh.residual == sp.zeros(len(m.state), 1)
