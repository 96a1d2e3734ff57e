"""The whitelist expression parser: exact values, refusal of everything unsafe."""

import pytest
import sympy as sp
from hypothesis import given, strategies as st

from symfactor.symbolic.errors import InvalidExpression, InvalidParameter, SymfactorError
from symfactor.symbolic.expressions import parse_constant, parse_expression, parse_params

t, z0 = sp.symbols("t z0", real=True)
VARS = {"t": t, "z0": z0}


def test_policy_expression_is_built_exactly():
    expr = parse_expression("14*t + k*acos(z0) + pi", VARS, {"k": sp.Rational(1, 6)})
    assert expr == 14 * t + sp.acos(z0) / 6 + sp.pi


@pytest.mark.parametrize("text, value", [("1/6", sp.Rational(1, 6)), ("3.3", sp.Rational(33, 10)),
                                          ("3*pi/2", 3 * sp.pi / 2), ("2^3", 8), ("-0.5", -sp.Rational(1, 2))])
def test_constants_are_exact(text, value):
    assert parse_constant(text) == value


@pytest.mark.parametrize("text", [
    '__import__("os").system("true")', "t.real", "lambda: 1", "[t][0]", "foo(t)", "x",
    "t if t else 1", "'abc'", "sin(t, t)", "sin(x=t)", "(t for t in t)", "t @ t", "t // 2",
    "sqrt.__class__", "exec('1')", "True", "1e999999**2**99",
])
def test_unsafe_or_malformed_is_refused(text):
    with pytest.raises(InvalidExpression) as info:
        parse_expression(text, VARS)
    assert isinstance(info.value, SymfactorError) and isinstance(info.value, ValueError)
    assert "\n" not in str(info.value)


def test_unknown_name_message_names_allowed_ones():
    with pytest.raises(InvalidExpression, match="unknown name 'zdot'.*allowed"):
        parse_expression("zdot*t", VARS)


@pytest.mark.parametrize("item", ["k", "=1", "sin=1", "k=t", "k=foo(1)", "_k=1"])
def test_bad_params_are_refused(item):
    with pytest.raises(InvalidParameter):
        parse_params([item])


def test_params_restricted_to_allowed_names():
    assert parse_params(["k=1/6", "omega = 14"]) == {"k": sp.Rational(1, 6), "omega": 14}
    with pytest.raises(InvalidParameter, match="known parameters"):
        parse_params(["kk=1"], allowed={"k"})


@given(st.integers(-10**6, 10**6), st.integers(1, 10**6))
def test_rationals_round_trip(p, q):
    assert parse_constant(f"{p}/{q}") == sp.Rational(p, q)


@pytest.mark.parametrize("value, expected", [("2.1", sp.Rational(21, 10)), (2.1, sp.Rational(21, 10)), (13, 13),
                                             (sp.pi, sp.pi)])
def test_exact_number_never_sympifies_strings(value, expected):
    from symfactor.symbolic.expressions import exact_number

    assert exact_number(value, "E0") == expected


@pytest.mark.parametrize("value", ["__import__('os').getpid()", True, float("nan"), sp.I, object()])
def test_exact_number_refuses(value):
    from symfactor.symbolic.expressions import exact_number

    with pytest.raises(InvalidParameter):
        exact_number(value, "E0")
