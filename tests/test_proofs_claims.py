"""Every registered claim runs (no ``failed``, nothing refuted unexpectedly), key verdicts are
what the paper and our derivations say, and each theorem-level check turns ``refuted`` when fed
a system that breaks its hypothesis (negative controls)."""

import mpmath
import pytest
import sympy as sp

from symfactor.proofs import claims_appendix as ca
from symfactor.proofs import claims_framework as cf
from symfactor.proofs import claims_slip as cs
from symfactor.proofs.claims_shared import model2, rhex_policy
from symfactor.proofs.registry import CheckContext, all_claims, get_claim, run_claim

CTX = CheckContext(30)
_OUTCOMES = {}


def outcome(cid):
    if cid not in _OUTCOMES:
        _OUTCOMES[cid] = run_claim(get_claim(cid), CTX)
    return _OUTCOMES[cid]


@pytest.mark.parametrize("cid", [c.id for c in all_claims()])
def test_claim_runs_and_is_not_unexpected(cid):
    o = outcome(cid)
    assert o.result.verdict != "failed", o.result.note
    assert not o.unexpected, f"{cid}: {o.result.verdict}: {o.result.note}"
    assert o.result.note


@pytest.mark.parametrize("cid, verdict", [
    ("fig3a.det-vs-eq50", "confirmed"), ("num.xbar.appC", "confirmed"), ("num.lambda1", "confirmed"),
    ("num.dzeta-0.6829", "discrepancy"), ("num.dh2-6.6551", "discrepancy"), ("eq18.flight-symmetries", "discrepancy"),
    ("eq50.k-intervals", "discrepancy"), ("eq44.touchdown-height", "discrepancy"), ("appB.T_A", "discrepancy"),
    ("thm4.point-liouville.toy", "confirmed"), ("thm4.point-liouville.toy-k", "refuted"),
    ("sec3.1.1.R1-involution", "confirmed"), ("sec3.1.1.R1-involution.P2-broken", "refuted"),
    ("fig5.stable-3dof", "proved"), ("sec3.3.2.stability-classes", "proved"),
    ("num.fig2-region", "confirmed"), ("appB.decoupling", "confirmed"), ("sec3.4.no-deadbeat", "confirmed"),
    ("thm1.liouville.toy-damped", "refuted"), ("lemma1.toy-sheared", "refuted"),
])
def test_key_verdicts(cid, verdict):
    assert outcome(cid).result.verdict == verdict, outcome(cid).result.note


def test_fig3a_agreement_is_at_least_25_digits_at_dps30():
    r = outcome("fig3a.det-vs-eq50").result
    assert mpmath.mpf(r.abs_difference) < mpmath.mpf("1e-25")


def test_printed_number_readings_explain_the_digits():
    """0.6829 and -6.6551 are reproduced only by the mixed/printed readings at the rounded x-bar."""
    z, zd = mpmath.mpf("0.8772"), mpmath.mpf("-0.0764")
    from symfactor.proofs.claims_numbers import dh2_readings, dzeta_readings

    rz = dzeta_readings(z, zd)
    assert abs(rz["mixed: |ȳ|ẏ̄ + z̄ż̄ with the touchdown ż̄"] - mpmath.mpf("0.6829")) < 5e-5
    assert abs(rz["dζ/dt at liftoff (y = +√(1−z²), ż = −ż̄)"] - mpmath.mpf("0.6829")) > 0.1
    rh = dh2_readings(z, zd)
    assert abs(rh["printed formula (first term −ż̄)"] - mpmath.mpf("-6.6551")) < 5e-5


# ------------------------------------------------------------------------------ negative controls
def test_theorem4_check_turns_refuted_for_a_broken_threshold():
    with mpmath.mp.workdps(30):
        assert cf.check_theorem4(cf.toy(k="1")).verdict == "confirmed"
        assert cf.check_theorem4(cf.toy(k="0.8")).verdict == "refuted"


def test_theorem3_check_turns_refuted_for_a_non_involution():
    with mpmath.mp.workdps(30):
        assert cf.check_involution_det(cf.toy(k="1")).verdict == "confirmed"
        assert cf.check_involution_det(cf.toy(k="0.8")).verdict == "refuted"


def test_lemma1_lemma2_lemma3_checks_turn_refuted():
    with mpmath.mp.workdps(30):
        bad = cf.toy(k="1.2")
        assert cf.check_lemma2(bad).verdict == "refuted"
        assert cf.check_lemma1(bad).verdict == "refuted"
        assert cf.check_lemma3(bad).verdict == "refuted"
        assert cf.check_lemma1(cf.toy(shear="0.05")).verdict == "refuted"


def test_definition2_check_turns_refuted_for_a_non_reversible_field():
    with mpmath.mp.workdps(30):
        assert cf.check_reversibility(cf.toy()).verdict == "proved"
        assert cf.check_reversibility(cf.toy(damping="0.1")).verdict == "refuted"


def test_liouville_check_turns_refuted_for_a_dissipative_flow():
    with mpmath.mp.workdps(30):
        assert cf.check_liouville_flow(cf.toy(damping="0.2")).verdict == "refuted"


def test_lemma2_toy_symbolic_residual_is_derived_not_typed():
    assert cf.lemma2_symbolic(1) == 0
    assert cf.lemma2_symbolic(sp.Rational(13, 10)) != 0


def test_toy_jacobian_matches_finite_differences():
    with mpmath.mp.workdps(30):
        s = cf.toy(k="1.3")
        x = (mpmath.mpf("0.48"), mpmath.mpf("0.25"))
        J, Jfd = s.jacobian_S(x), s.fd_jacobian_S(x)
        assert max(abs(J[i, j] - Jfd[i, j]) for i in range(2) for j in range(2)) < mpmath.mpf("1e-20")


def test_stance_involution_check_turns_refuted_without_P2():
    assert cs.check_R1_involution(model2(), 20, points=1).verdict == "confirmed"
    assert cs.check_R1_involution(cs.p2_broken_model(), 20, points=1).verdict == "refuted"


def test_flight_involution_check_turns_refuted_for_k_ne_1():
    x = (mpmath.mpf("0.8772"), mpmath.mpf("-0.0764"))
    assert ca.check_R2_involution(model2(), rhex_policy("1"), 20, x, (0.01, 0.02), n=1).verdict == "confirmed"
    assert ca.check_R2_involution(model2(), rhex_policy("3"), 20, x, (0.01, 0.02), n=1).verdict == "refuted"


def test_stance_symmetry_check_fails_for_p2_broken_potential():
    assert cs.stance_symmetry_check(model2()).holds
    assert not cs.stance_symmetry_check(cs.p2_broken_model()).holds


def test_relabelled_and_new_controls_are_registered_as_negative_controls():
    assert get_claim("lemma1.toy-sheared").expected_refuted and "Lemma 1" in get_claim("lemma1.toy-sheared").ref
    assert get_claim("thm1.liouville.toy-damped").expected_refuted
    assert "Theorem 1" in get_claim("thm1.liouville.toy-damped").ref
    with pytest.raises(KeyError):
        get_claim("thm4.point-liouville.toy-sheared")


def test_liouville_check_agrees_with_the_closed_form_determinant():
    """det Φ(t) = exp(-c t) for the damped toy: the refuted note's first determinant is that value."""
    with mpmath.mp.workdps(30):
        r = cf.check_liouville_flow(cf.toy(damping="0.2"))
        assert r.verdict == "refuted"
        assert mpmath.nstr(mpmath.exp(mpmath.mpf("-0.06")), 12) in r.note


def test_minimal_feasible_energy_of_the_fig2_box_matches_a_grid_search():
    import numpy as np

    from symfactor.proofs.claims_numbers import min_feasible_energy
    from symfactor.proofs.figures import X_BOX

    e_min, corner = min_feasible_energy()
    Z, D = np.meshgrid(np.linspace(*X_BOX[0], 201), np.linspace(*X_BOX[1], 201))
    assert abs(float(e_min) - float(np.max(Z + D**2 / 2))) < 1e-12
    assert e_min == sp.Rational(423, 200) and corner == (sp.Rational(99, 100), sp.Rational(-3, 2))


def test_apex_decoupling_compares_apex_states_whose_touchdown_y_really_differs():
    """The numeric route of appB.decoupling is not vacuous: the two apex states reach touchdown at
    different y (relative to the old toe), and only the reset Σ makes the next apex coincide."""
    r = outcome("appB.decoupling").result
    assert "touchdown y differs by 0.27" in r.note
    assert mpmath.mpf(r.abs_difference) < mpmath.mpf("1e-25")
    assert "[0, 0, 0, 0]" in r.computed_value
