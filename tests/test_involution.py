"""Lemma 2 / Lemma 3 checkers, stance case (28), flight involution for (44), (49), (52), (53)."""

import mpmath
import pytest
import sympy as sp

from symfactor.numeric.flight import touchdown
from symfactor.symbolic.derivation import get
from symfactor.symbolic.errors import InvalidParameter, NoTouchdown
from symfactor.symbolic.involution import (DEFAULT_ALPHA, STATUSES, InvolutionResult, check_flight_involution,
                                           check_lemma2, flight_flow_reduced, lemma3_check, solve_touchdown,
                                           stance_lemma2_proof)
from symfactor.symbolic.models import slip2d, slip3d, t, z0, zd0
from symfactor.symbolic.policy import (Policy, alpha, body_constant, constant_angle, raibert, rhex,
                                       rhex_family)

M2, M3 = slip2d(), slip3d()


def _lemma2_residual_numeric(model, policy_expr, x0, T):
    """h2(G f^T x0, T) evaluated directly (independent of the symbolic elimination)."""
    f = sp.lambdify((t,) + tuple(model.liftoff), policy_expr, modules="mpmath")
    fl = [v for v in flight_flow_reduced(model, [sp.Float(v, 40) for v in x0], sp.Float(T, 40))]
    G = (1, -1, -1, 1) if model.dof == 3 else (1, -1)
    x1 = [mpmath.mpf(str(sp.N(g * v, 40))) for g, v in zip(G, fl)]
    zd_i = model.liftoff.index(zd0)
    return x1[0] + x1[zd_i] * T - T**2 / 2 - mpmath.cos(f(T, *x1))


def test_rhex_k1_is_involution_symbolically():
    r = check_flight_involution(M2, rhex(14, 1, sp.pi))
    assert r.involution and r.proved and r.condition == 0 and r.counterexample is None


@pytest.mark.parametrize("k", [sp.Rational(1, 6), sp.Rational(1, 2), 2, sp.Rational(33, 10)])
def test_rhex_k_not_1_counterexample_checked_independently(k):
    pol = rhex(14, k, sp.pi)
    r = check_flight_involution(M2, pol)
    assert not r.involution and r.condition != 0
    ce = r.counterexample
    x0 = [ce["z0"], ce["zd0"]]
    with mpmath.workdps(30):
        fl = touchdown(M2, pol, x0, dps=30)  # numeric layer's own touchdown solver
        assert abs(fl.t - mpmath.mpf(ce["t_TD"])) < mpmath.mpf(10) ** -25
        res = _lemma2_residual_numeric(M2, pol.bound(M2), x0, fl.t)
        assert abs(res - mpmath.mpf(ce["residual"])) < mpmath.mpf(10) ** -20
        assert abs(res) > mpmath.mpf(10) ** -4


def test_rhex_k1_R2_is_involution_numerically():
    # Independent route: R2 = F2 o G applied twice with the numeric layer's flight map.
    pol = rhex(14, 1, sp.pi)
    with mpmath.workdps(30):
        x = [mpmath.mpf("0.88"), mpmath.mpf("-0.2")]
        x1 = touchdown(M2, pol, [x[0], -x[1]], dps=30).x
        x2 = touchdown(M2, pol, [x1[0], -x1[1]], dps=30).x
        assert max(abs(a - b) for a, b in zip(x2, x)) < mpmath.mpf(10) ** -25
        # ... and it is not for k = 2 (negative control)
        pol2 = rhex(14, 2, sp.pi)
        x1 = touchdown(M2, pol2, [x[0], -x[1]], dps=30).x
        x2 = touchdown(M2, pol2, [x1[0], -x1[1]], dps=30).x
        assert max(abs(a - b) for a, b in zip(x2, x)) > mpmath.mpf(10) ** -6


def test_family53_k1_arbitrary_alpha_3dof():
    r = check_flight_involution(M3, rhex_family(k=1))
    assert alpha in {a.func for a in rhex_family(k=1).expr.atoms(sp.core.function.AppliedUndef)}
    assert r.involution and r.proved and r.counterexample is None


def test_family53_k_not_1_counterexample_with_concrete_alpha():
    r = check_flight_involution(M3, rhex_family(k=sp.Rational(1, 2)))
    assert not r.involution
    ce = r.counterexample
    assert ce["alpha"] == sp.sstr(DEFAULT_ALPHA)
    pol = rhex_family(k=sp.Rational(1, 2), profile=DEFAULT_ALPHA)
    x0 = [ce["z0"], ce["theta0"], ce["zd0"], ce["thetad0"]]
    with mpmath.workdps(30):
        fl = touchdown(M3, pol, x0, dps=30)
        assert abs(fl.t - mpmath.mpf(ce["t_TD"])) < mpmath.mpf(10) ** -25
        assert abs(_lemma2_residual_numeric(M3, pol.bound(M3), x0, fl.t)) > mpmath.mpf(10) ** -4


def test_family53_k1_numeric_residual_vanishes_at_real_touchdown():
    pol = rhex_family(k=1, profile=DEFAULT_ALPHA)
    x0 = ["0.9", "0.05", "0.3", "0.2"]
    with mpmath.workdps(30):
        T, s = solve_touchdown(M3, pol.bound(M3), x0, dps=30)
        assert s < 0
        assert abs(_lemma2_residual_numeric(M3, pol.bound(M3), x0, T)) < mpmath.mpf(10) ** -25


@pytest.mark.parametrize("model, policy", [
    (M3, body_constant(sp.Rational(10562, 10000))),
    (M2, constant_angle(1)),
    (M2, Policy(alpha(t - zd0), {}, "apex", "(47)")),
])
def test_other_policies_are_not_involutions(model, policy):
    r = check_flight_involution(model, policy)
    assert not r.involution and r.counterexample is not None
    assert abs(float(r.counterexample["residual"])) > 1e-4


def _R2_twice_defect(model, pol, x):
    """|R2(R2(x)) - x| with the numeric layer's flight map, R2 = F2 o G (independent route)."""
    G = (1, -1, -1, 1) if model.dof == 3 else (1, -1)
    with mpmath.workdps(30):
        x = [mpmath.mpf(v) for v in x]
        x1 = touchdown(model, pol, [g * v for g, v in zip(G, x)], dps=30).x
        x2 = touchdown(model, pol, [g * v for g, v in zip(G, x1)], dps=30).x
        return max(abs(a - b) for a, b in zip(x2, x))


def test_statuses_proved_and_refuted_carry_proved_flag():
    r1 = check_flight_involution(M2, rhex(14, 1, sp.pi))
    r2 = check_flight_involution(M2, rhex(14, 2, sp.pi))
    assert (r1.status, r1.proved, r1.evidence) == ("proved", True, None)
    assert (r2.status, r2.proved, r2.involution) == ("refuted", True, False)
    assert r2.evidence["valid"] >= 1 and float(r2.evidence["max_abs_residual"]) > 1e-4
    j = r2.to_json()
    assert {"involution", "condition", "counterexample", "proved", "status"} <= set(j) and j["status"] == "refuted"


def test_toe_below_ground_at_every_candidate_is_undecided_with_the_reason():
    """No candidate has a usable touchdown: undecided (not a false 'not an involution'), reason stated."""
    pol = rhex(14, sp.Rational(1, 6), 0)  # no alpha_A = pi: the leg points down at liftoff
    r = check_flight_involution(M2, pol)
    assert (r.status, r.involution, r.proved, r.counterexample) == ("undecided", False, False, None)
    assert r.condition != 0
    assert "toe at or below the ground" in r.proof and "candidates=[" not in r.proof
    assert r.evidence["valid"] == 0 and sum(r.evidence["rejected"].values()) == r.evidence["tried"] == 16
    # independent route: the numeric layer's touchdown refuses every candidate for the same reason
    for z_, zd_ in ((a, b) for a in ("0.9", "0.85", "0.95", "0.8") for b in ("0.3", "0.6", "0.1", "1.0")):
        with pytest.raises(NoTouchdown, match="below ground at liftoff"):
            touchdown(M2, pol, [z_, zd_], dps=20)


def test_raibert_without_apex_activation_is_undecided():
    r = check_flight_involution(M2, raibert(sp.Rational(1, 3), sp.Rational(1, 10), 1))
    assert r.status == "undecided" and not r.involution and r.evidence["valid"] == 0
    assert "--active-after apex" in r.proof  # the CLI option exists (proofs/cli_common.add_policy_options)


def test_no_counterexample_but_no_symbolic_zero_is_undecided():
    """asin(sqrt(1 - z0^2)) = acos(z0) only for z0 >= 0: simplify cannot show the condition vanishes."""
    pol = Policy(14 * t + sp.pi + sp.asin(sp.sqrt(1 - z0**2)), {}, "liftoff", "asin form of (49), k = 1")
    r = check_flight_involution(M2, pol)
    assert (r.status, r.involution, r.proved, r.counterexample) == ("undecided", False, False, None)
    assert r.condition != 0 and r.evidence["valid"] == r.evidence["tried"]
    assert float(r.evidence["max_abs_residual"]) < 1e-25
    assert "no counterexample found" in r.proof
    # independent route: R2 o R2 = id numerically (consistent with "no counterexample")
    assert _R2_twice_defect(M2, pol, ["0.88", "-0.2"]) < mpmath.mpf(10) ** -25


def test_policy_on_both_z0_and_zd0_gives_numerical_evidence_only():
    """phi = (49), k = 1, plus c z_A (apex height, invariant under flight and G): an involution,
    but phi depends on z0 and zd0, so the checker can only report numerical evidence."""
    zA = z0 + zd0**2 / 2
    pol = Policy(14 * t + sp.acos(z0) + sp.pi + zA / 10, {}, "liftoff", "(49) k=1 + z_A/10")
    r = check_flight_involution(M2, pol)
    assert (r.status, r.involution, r.proved) == ("numerical evidence", True, False)
    assert r.evidence["valid"] >= 1 and "not proved" in r.proof
    assert _R2_twice_defect(M2, pol, ["0.88", "-0.2"]) < mpmath.mpf(10) ** -25
    # negative control in the same branch: zd0**2 instead of zd0**2/2 is not flight-invariant
    bad = Policy(14 * t + sp.acos(z0) + sp.pi + (z0 + zd0**2) / 10, {}, "liftoff", "not invariant")
    rb = check_flight_involution(M2, bad)
    assert rb.status == "refuted" and rb.counterexample is not None
    assert _R2_twice_defect(M2, bad, ["0.88", "-0.2"]) > mpmath.mpf(10) ** -6


def test_inconsistent_results_are_refused():
    with pytest.raises(ValueError):
        InvolutionResult(True, sp.Integer(1), {"z0": "0.9"}, "x", True)
    with pytest.raises(ValueError):
        InvolutionResult(False, sp.Integer(1), None, "x", True)
    with pytest.raises(ValueError):
        InvolutionResult(False, sp.Integer(1), {"z0": "0.9"}, "x", False)
    assert {InvolutionResult(True, sp.Integer(0), None, "", True).status,
            InvolutionResult(True, sp.Integer(0), None, "", False).status,
            InvolutionResult(False, sp.Integer(1), {"z0": "1"}, "", True).status,
            InvolutionResult(False, sp.Integer(1), None, "", False).status} == set(STATUSES)


def test_malformed_candidates_are_refused():
    with pytest.raises(InvalidParameter, match="candidates"):
        check_flight_involution(M2, rhex(14, 2, sp.pi), candidates=[("0.9",)])
    with pytest.raises(InvalidParameter, match="candidates"):
        check_flight_involution(M2, rhex(14, 2, sp.pi), candidates=[])


def test_check_lemma2_general_with_negative_control():
    m = M2
    flow = flight_flow_reduced(m)
    G = sp.diag(1, -1)
    returns = lambda x, tt: flow.subs({z0: x[0], zd0: x[1]}, simultaneous=True).subs(t, tt)[0] - x[0]  # noqa: E731
    ok, res = check_lemma2(flow, G, returns, m.liftoff, t, solve_for=zd0)
    assert ok and all(r == 0 for r in res)
    fixed_height = lambda x, tt: flow.subs({z0: x[0], zd0: x[1]}, simultaneous=True).subs(t, tt)[0] - sp.Rational(1, 2)  # noqa: E731
    ok, res = check_lemma2(flow, G, fixed_height, m.liftoff, t, solve_for=zd0)
    assert not ok


def test_stance_case_28_structural():
    ok, chain = stance_lemma2_proof()
    assert ok
    assert sp.simplify(chain[1][0] + chain[1][1] * -1 - chain[1][0] + chain[1][1]) == 0


def test_lemma3_with_negative_control():
    u, v = sp.symbols("u v", real=True)
    G = sp.Matrix([[0, 1], [1, 0]])
    assert lemma3_check(sp.Matrix([u * sp.exp(2 * v), -v]), G, (u, v)) == (True, True)
    assert lemma3_check(sp.Matrix([u + v, v]), G, (u, v)) == (False, False)


def test_registered_derivations():
    for key in ("lemma2_stance", "lemma2_flight_family53", "lemma3"):
        assert get(key).proved, key
