"""Policies: parsing, binding of parameters, the paper's catalogue."""

import pytest
import sympy as sp

from symfactor.symbolic import policy as pol
from symfactor.symbolic.errors import InvalidExpression, InvalidParameter, InvalidPolicy
from symfactor.symbolic.models import slip2d, slip3d, t, theta0, thetad0, z0, zd0


def test_from_string_matches_catalogue_49():
    p = pol.Policy.from_string("omega*t + k*acos(z0) + alpha_A", {"omega": 14, "k": 1, "alpha_A": sp.pi})
    assert sp.simplify(p.bound() - pol.rhex(14, 1, sp.pi).bound()) == 0


def test_missing_parameter_is_named():
    with pytest.raises(InvalidPolicy, match=r"\['k'\]"):
        pol.rhex(14, None, sp.pi).bound()


def test_raibert_uses_model_energy():
    expr = pol.raibert(sp.Rational(1, 5), sp.Rational(1, 10), 1).bound(slip2d())
    zA = z0 + zd0**2 / 2
    assert sp.simplify(sp.sin(2 * sp.pi - expr) - (sp.sqrt(2 * (sp.Rational(21, 10) - zA)) / 10
                        + (sp.sqrt(2 * (sp.Rational(21, 10) - zA)) - 1) / 10)) == 0


def test_pitch_variables_refused_for_2dof():
    with pytest.raises(InvalidPolicy, match="no pitch"):
        pol.body_constant(1).bound(slip2d())
    assert pol.body_constant(1).bound(slip3d()).free_symbols == {t, theta0, thetad0}


def test_apex_policies_are_marked():
    assert pol.constant_angle(1).active_after == "apex"
    assert pol.leg_retraction(1, 2).active_after == "apex"
    assert pol.apex_clock().active_after == "apex"
    assert pol.rhex(14, 1, 0).active_after == "liftoff"
    with pytest.raises(InvalidParameter):
        pol.Policy(t, {}, "touchdown")


def test_unsafe_policy_text_refused():
    with pytest.raises(InvalidExpression):
        pol.Policy.from_string("__import__('os')")
