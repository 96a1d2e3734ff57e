"""symbolic/zero.py: the cheap exact zero tests agree with sympy.simplify and with evaluation."""

import random

import mpmath
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from symfactor.symbolic.zero import is_zero, simplify_residual

x, y, z = sp.symbols("x y z", real=True)

IDENTITIES = [
    (x + y) ** 3 - (x**3 + 3 * x**2 * y + 3 * x * y**2 + y**3),
    1 / (x - 1) - 1 / (x + 1) - 2 / (x**2 - 1),
    sp.sqrt(1 - z**2) ** 2 + z**2 - 1,
    (sp.sqrt(1 - z**2) * x + y) ** 2 - (1 - z**2) * x**2 - 2 * x * y * sp.sqrt(1 - z**2) - y**2,
    sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1,  # needs simplify (trigonometric), not expand/cancel
    sp.exp(x + y) - sp.exp(x) * sp.exp(y),
]
NON_IDENTITIES = [
    (x + y) ** 2 - x**2 - y**2,
    1 / (x - 1) - 1 / (x + 1),
    sp.sqrt(1 - z**2) - (1 - z),
    sp.sin(x) ** 2 - sp.cos(x) ** 2,
    sp.sin(2 * x) - sp.sin(x) * sp.cos(x),
]


def _numerically_zero(e, trials=5):
    rng = random.Random(7)
    f = sp.lambdify((x, y, z), e, modules="mpmath")
    with mpmath.workdps(40):
        for _ in range(trials):
            pt = [mpmath.mpf(rng.randint(-800, 800)) / 1000 for _ in range(3)]
            if abs(f(*pt)) > mpmath.mpf(10) ** -30:
                return False
    return True


@pytest.mark.parametrize("e", IDENTITIES)
def test_identities_are_zero_as_simplify_and_evaluation_say(e):
    assert sp.simplify(e) == 0 and _numerically_zero(e)
    assert is_zero(e)
    assert simplify_residual(e) == 0


@pytest.mark.parametrize("e", NON_IDENTITIES)
def test_non_identities_are_not_zero_and_residual_is_simplify(e):
    assert not _numerically_zero(e)
    assert not is_zero(e)
    assert simplify_residual(e) == sp.simplify(e)


def test_numbers_and_non_expressions():
    assert is_zero(0) and is_zero(sp.Integer(0)) and not is_zero(sp.Rational(1, 3))
    assert simplify_residual(sp.Rational(1, 3)) == sp.Rational(1, 3)


poly = st.lists(st.integers(-5, 5), min_size=1, max_size=4)


@settings(max_examples=40, deadline=None)
@given(poly, poly, poly)
def test_random_rational_functions_agree_with_simplify(a, b, c):
    """p/q - r/q' built from random coefficients: is_zero(e) iff simplify(e) == 0."""
    P = sum(k * x**i for i, k in enumerate(a))
    Q = sum(k * x**i for i, k in enumerate(b)) + x**5 + 1  # never the zero polynomial
    R = sum(k * x**i for i, k in enumerate(c))
    for e in (P / Q - (P * R) / (Q * R) if R != 0 else P / Q - P / Q, P / Q - R / Q, sp.expand((P + R) * Q) - P * Q - R * Q):
        assert is_zero(e) == (sp.simplify(e) == 0)
