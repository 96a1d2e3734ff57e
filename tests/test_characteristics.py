"""Tests of symfactor.symbolic.characteristics: PDE (40), invariants (41)-(43), the classifier."""

import mpmath
import pytest
import sympy as sp
from hypothesis import given, strategies as st

from symfactor.proofs import findings_characteristics as fc
from symfactor.proofs import printed
from symfactor.proofs.findings import findings
from symfactor.symbolic import characteristics as ch
from symfactor.symbolic.derivation import get
from symfactor.symbolic.flight_map import det_flight_map_direct, reduced_flow
from symfactor.symbolic.models import slip2d, t, theta0, thetad0, z0, zd0
from symfactor.symbolic.policy import Policy, rhex


@pytest.mark.parametrize("key", ["singular_pde", "characteristics", "singular_touchdown", "singular_catalogue"])
def test_derivations_are_proved(key):
    assert get(key).proved


def test_operator_coefficients_derived_from_det():
    op = ch.pde_operator(3).as_dict()
    assert op == {t: 1, z0: -zd0, zd0: 1, theta0: -thetad0, thetad0: 0}
    assert ch.pde_operator(2).as_dict() == {t: 1, z0: -zd0, zd0: 1}
    f = {x.ref: x.verdict for x in findings("singular_pde")}
    assert f["eq. (40)"] == "typo" and f["eq. (40), necessity"] == "discrepancy"


def test_invariants_annihilated_and_independent():
    inv = ch.characteristic_invariants(3)
    op = ch.pde_operator(3)
    exprs = [inv[k] for k in ("t - t_A", "z_A", "theta_A", "thetad_A")]
    for e in exprs:
        assert sp.simplify(op(e)) == 0
    J = sp.Matrix(exprs).jacobian([t, z0, zd0, theta0, thetad0])
    assert J.rank() == 4
    # a non-invariant is not annihilated (negative control)
    assert sp.simplify(op(z0)) != 0 and sp.simplify(op(theta0)) != 0


def test_touchdown_time_general_solution():
    sol = ch.touchdown_time_solution(3)
    assert sol["rhs"] == 1 and sp.simplify(sol["M_of_particular"] - 1) == 0
    assert all(sp.simplify(e) == 0 for e in sol["M_of_invariants"])


@pytest.mark.parametrize("label,singular", [("(44)", True), ("(45)", True), ("(46)", True), ("(47)", True),
                                            ("(49) k=1/6", False), ("(49) k=1", False), ("(49) k=33/10", False),
                                            ("(52)", True), ("(53) k=0", False), ("(53) k=1", False)])
def test_catalogue_classification(label, singular):
    rows = get("singular_catalogue").result
    res = rows[label]
    assert res.globally_singular is singular
    if singular:
        assert res.residual == 0 and res.counterexample is None
    else:
        assert res.counterexample is not None and res.residual != 0


def test_rhex_counterexample_is_a_real_touchdown_with_nonzero_det():
    """Independent re-check of the counterexample: h2 = 0 at t and the direct det there != 0."""
    m, pol = slip2d(), rhex(14, sp.Rational(1, 2), sp.pi)
    res = ch.classify_singular(m, pol)
    ce = res.counterexample
    assert ce["t_is_touchdown"]
    vals = {z0: sp.Rational(ce["z0"]), zd0: sp.Rational(ce["zd0"]), t: sp.Float(ce["t"], 25)}
    h2 = reduced_flow(2, t)[0] - sp.cos(pol.bound(m))
    assert abs(sp.N(h2.subs(vals), 25)) < 1e-15
    assert abs(sp.N(det_flight_map_direct(m, pol).subs(vals), 25)) > 1e-3
    assert res.sensing["velocity_sensing"] is False and res.sensing["uses"] == ["z0"]


def test_apex_form_of_body_frame_policy():
    res = get("singular_catalogue").result["(52)"]
    u, thA, thdA = sp.symbols("u theta_A thetad_A", real=True)
    beta = sp.Rational(5281, 5000)
    assert sp.simplify(res.apex_form - (2 * sp.pi - beta - thA - thdA * u)) == 0


def test_sensing_of_singular_2dof_policies_needs_velocity():
    for label in ("(44)", "(45)", "(46)", "(47)"):
        assert get("singular_catalogue").result[label].sensing["velocity_sensing"]


coef = st.integers(-9, 9).map(lambda n: sp.Rational(n, 4))


@given(a=coef, b=coef, c=coef)
def test_functions_of_invariants_are_globally_singular(a, b, c):
    u, zA = t - zd0, z0 + zd0**2 / 2
    pol = Policy(a * u + b * sp.sin(zA) + c * u * zA + 3)
    assert ch.classify_singular(slip2d(), pol).globally_singular


@given(a=coef.filter(lambda v: v != 0), b=coef)
def test_negative_control_position_feedback_is_not_singular(a, b):
    pol = Policy(a * z0 + b * t + 5)
    res = ch.classify_singular(slip2d(), pol)
    assert not res.globally_singular and res.counterexample is not None


def test_precision_is_restored():
    ch.classify_singular(slip2d(), rhex(14, 2, sp.pi), dps=50)
    assert mpmath.mp.dps == 15


def test_verdicts_follow_the_computation(monkeypatch):
    """Negative controls: a changed printed/derived form changes the verdict (nothing typed in)."""
    d = get("singular_pde")
    monkeypatch.setattr(printed, "OPERATOR_40", printed.OPERATOR_40_OVERDOT)
    assert {f.ref: f.verdict for f in fc.singular_pde(d)}["eq. (40)"] == "agrees"
    monkeypatch.setattr(printed, "OPERATOR_40", {t: 1, z0: 1, zd0: 0, theta0: 0, thetad0: 0})
    monkeypatch.setattr(printed, "OPERATOR_40_OVERDOT", {t: 1, z0: 2, zd0: 0, theta0: 0, thetad0: 0})
    assert {f.ref: f.verdict for f in fc.singular_pde(d)}["eq. (40)"] == "discrepancy"
    real = ch.characteristic_invariants
    monkeypatch.setattr(ch, "characteristic_invariants", lambda dof: {**real(dof), "z_A": z0 + zd0**2})
    d = ch.derive_characteristics()
    assert fc.characteristics(d)[0].verdict == "discrepancy" and not d.proved


def test_catalogue_finding_text_is_computed_from_the_classification():
    """The derived side of the Section 3.3.1 finding lists what classify_singular found, not a typed label."""
    from types import SimpleNamespace as NS

    text = fc._classification_latex({"(44)": NS(globally_singular=True), "(49) k=1": NS(globally_singular=False),
                                     "(49) k=2": NS(globally_singular=True)})
    assert text.index("(44)") < text.index("not") and r"k \in \{2\}" in text and r"k \in \{1\}" in text
    f = findings("singular_catalogue")[0]
    rows = get("singular_catalogue").result
    assert f.derived == fc._classification_latex(rows) and "(52)" in f.derived.split("not")[0]
