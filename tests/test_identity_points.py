"""identity_holds' point evaluation (mpmath-compiled, evalf fallback) against SymPy's adaptive
evalf of the substituted expression, and its decisions on identities and near-identities."""

import random

import sympy as sp

from symfactor.symbolic.derivation import _evaluator, identity_holds

x, y = sp.symbols("x y", real=True)
U = sp.Function("U")


def _points(n=6):
    rng = random.Random(7)
    return [{x: sp.Rational(rng.randint(-900, 900), 1000), y: sp.Rational(rng.randint(-900, 900), 1000)}
            for _ in range(n)]


def test_compiled_value_matches_evalf():
    expr = sp.sqrt(2 + x**2) * sp.sin(y) / (3 + sp.cos(x * y)) - sp.Rational(1, 3) * sp.exp(x) + sp.pi * y
    value = _evaluator(expr, [x, y])
    for p in _points():
        assert abs(value(p) - complex(sp.N(expr.subs(p), 40))) < 1e-40


def test_identities_and_near_identities():
    assert identity_holds(sp.sin(x + y), sp.sin(x) * sp.cos(y) + sp.cos(x) * sp.sin(y), [x, y])
    assert not identity_holds(sp.sin(x) ** 2 + sp.cos(x) ** 2, 1 + sp.Rational(1, 10**20) * x, [x, y])
    # a term the compiled form cannot evaluate (an undefined function) is not a number: not proved
    assert not identity_holds(U(x), 0, [x])
    # a symbol outside ``symbols`` leaves a non-number: not proved
    assert not identity_holds(x + y, x, [x])


def test_fallback_for_undefined_function_is_evalf():
    value = _evaluator(U(x) + x, [x])
    assert value(_points(1)[0]) is None
