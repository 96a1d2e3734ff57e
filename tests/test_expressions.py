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


# ----------------------------------------------------------------------------- limits (issue 8)
from symfactor.symbolic.expressions import (MAX_DEPTH, MAX_LOG10, MAX_TOWER, check_real,  # noqa: E402
                                            expression_names)


@st.composite
def _chain(draw):
    """A random chain of + - * / over small integers and t, with its value built independently."""
    n = draw(st.integers(1, 300))
    ops = draw(st.lists(st.sampled_from("+-*/"), min_size=n, max_size=n))
    leaves = draw(st.lists(st.one_of(st.integers(1, 9), st.just("t")), min_size=n + 1, max_size=n + 1))
    return "".join(f"{a}{op}" for a, op in zip(leaves, ops)) + str(leaves[-1])


@given(_chain())
def test_long_chains_equal_sympys_own_reading(text):
    # independent route: SymPy's parser on the same (trusted, generated) text, evaluated without limits
    reference = sp.sympify(text, locals={"t": t})
    assert sp.simplify(parse_expression(text, VARS) - reference) == 0


@pytest.mark.parametrize("n", [1, 2, 3, 1000, 1999])
def test_sign_chains_are_flattened(n):
    assert parse_expression("-" * n + "t", VARS) == (-1) ** n * t


def test_depth_limit_counts_nesting_not_chain_length():
    ok = "sin(" * (MAX_DEPTH - 1) + "t" + ")" * (MAX_DEPTH - 1)
    assert parse_expression(ok, VARS).count(sp.sin) == MAX_DEPTH - 1
    with pytest.raises(InvalidExpression, match=f"nested {MAX_DEPTH + 1} levels deep"):
        parse_expression("sin(" + ok + ")", VARS)
    with pytest.raises(InvalidExpression, match="levels deep"):
        parse_expression("**".join(["t"] * (MAX_DEPTH + 1)), VARS)


def test_power_tower_limit():
    tower = "**".join(["t"] * (MAX_TOWER + 1))
    assert parse_expression(tower, VARS).has(t)
    with pytest.raises(InvalidExpression, match=f"nests {MAX_TOWER + 1} powers with a non-constant exponent"):
        parse_expression(tower + "**t", VARS)


@pytest.mark.parametrize("text, log10", [("(9**64)**4", 256 * 0.9542425094), ("2**996", 996 * 0.3010299957),
                                         ("exp(690)", 690 / 2.302585093), ("1/(7**354)", -354 * 0.84509804)])
def test_constants_within_magnitude_are_exact(text, log10):
    value = parse_constant(text)
    assert value.is_number and abs(float(sp.log(abs(value), 10)) - log10) < 1e-6


@pytest.mark.parametrize("text", ["(9**64)**5", "2**997", "exp(691)", "1/(7**356)", "((((9**64)**64)**64)**64)",
                                  "(9**-64)**64**2", "exp(exp(exp(10)))", "sin(700*sqrt(-1))", "10**300*10",
                                  "1e-301", "2**(2**(2**(2**(2**10))))"])
def test_constants_beyond_magnitude_are_refused_quickly(text):
    import time

    start = time.monotonic()
    with pytest.raises(InvalidExpression, match="magnitude"):
        parse_expression(text, VARS)
    assert time.monotonic() - start < 1.0
    # the bound itself: SymPy's own (unbounded) value confirms the magnitude is beyond 10**300
    if text in ("2**997", "exp(691)", "1/(7**356)", "10**300*10", "1e-301"):
        exact = sp.sympify(text.replace("1e-301", "10**-301"))
        assert abs(float(sp.log(abs(exact), 10))) > MAX_LOG10


@pytest.mark.parametrize("text", ["log(0)", "0**-1", "tan(pi/2)", "t + log(1-1)", "0**(-1/2)", "log(0*t)"])
def test_infinite_constants_are_refused_as_such(text):
    with pytest.raises(InvalidExpression, match="infinite or undefined constant"):
        parse_expression(text, VARS)


@pytest.mark.parametrize("text, exponent", [("(t**64)**64", "4096"), ("t**(9**64)", "9**64"), ("t**65", "65"),
                                            ("t**(100*sqrt(-1))", "100")])
def test_exponents_of_variable_bases_are_bounded(text, exponent):
    import re

    with pytest.raises(InvalidExpression, match=re.escape(exponent)):
        parse_expression(text, VARS)


@pytest.mark.parametrize("text, char, name", [("\u043emega", "\u043e", "CYRILLIC SMALL LETTER O"),
                                              ("t\u2212z0", "\u2212", "MINUS SIGN"),
                                              ("t\x00", "\x00", "U+0000")])
def test_non_ascii_characters_are_named(text, char, name):
    with pytest.raises(InvalidExpression) as info:
        parse_expression(text, {**VARS, "omega": t})
    assert name in info.value.reason and repr(char) in info.value.reason
    assert "mega" not in info.value.reason


def test_expression_names_reads_the_parser_not_a_regex():
    assert expression_names("omega*t + k*acos(z0)") == {"omega", "t", "k", "acos", "z0"}
    with pytest.raises(InvalidExpression, match="CYRILLIC"):
        expression_names("\u043emega*t")


def test_param_names_must_be_ascii():
    with pytest.raises(InvalidParameter, match="CYRILLIC SMALL LETTER O"):
        parse_params(["\u043emega=1"])


@pytest.mark.parametrize("text", ["t + acos(z0)", "sqrt(1 - z0**2)*t", "t*(-1)**2", "log(2)*t"])
def test_check_real_accepts_real_functions(text):
    check_real(parse_expression(text, VARS))


@pytest.mark.parametrize("text, needle", [("t + sqrt(-1)", "imaginary unit"), ("t*2**(100*sqrt(-1))", "imaginary"),
                                          ("t + acos(2)", "acos(2)"), ("t*(-8)**(1/3)", "not real"),
                                          ("t*log(-2)", "imaginary")])
def test_check_real_refuses_complex(text, needle):
    with pytest.raises(InvalidExpression, match=needle.replace("(", r"\(").replace(")", r"\)")):
        check_real(parse_expression(text, VARS), text, "policy")


def test_check_real_refuses_infinite():
    with pytest.raises(InvalidExpression, match="infinite"):
        check_real(t + sp.zoo)


def test_long_input_is_shortened_in_the_message():
    text = "+".join(["t"] * 600) + "+log(0)"
    with pytest.raises(InvalidExpression) as info:
        parse_expression(text, VARS)
    assert len(str(info.value)) < 500 and f"({len(text)} characters)" in str(info.value)


@pytest.mark.parametrize("text", ["((975326.4763311376/270842.2007298204)^(975326.4763311376/270842.2007298204))",
                                  "2**0.3333", "(6**(1/999))**(1/999)", "sqrt(6)**(1/700)"])
def test_exact_roots_of_high_order_are_refused_before_sympy_builds_them(text):
    # the first took SymPy over 3 GB before this limit (root extraction by factoring)
    import time

    from symfactor.symbolic.expressions import MAX_ROOT

    start = time.monotonic()
    with pytest.raises(InvalidExpression, match=f"exact root of order .* at most {MAX_ROOT}"):
        parse_expression(text, VARS)
    assert time.monotonic() - start < 1.0


@pytest.mark.parametrize("text, value", [("2**0.333", sp.Integer(2) ** sp.Rational(333, 1000)),
                                         ("9.81**0.5", sp.sqrt(sp.Rational(981, 100))),
                                         ("t**0.12345", t ** sp.Rational(2469, 20000))])
def test_roots_within_the_limit_are_exact(text, value):
    assert parse_expression(text, VARS) == value


@pytest.mark.parametrize("text", ["acos(cos(10**300))*t", "asin(sin(10**300))"])
def test_constants_sympy_cannot_decide_are_refused(text):
    # SymPy fails inside its cache with an AttributeError (an undecidable comparison); found by the CLI fuzz
    with pytest.raises(InvalidExpression, match="SymPy cannot evaluate"):
        parse_expression(text, VARS)
