"""Tests of the Taylor-mode AD tape (numeric/taylor.py) against SymPy series (an independent route)."""

import math

import gmpy2
import mpmath
import pytest
import sympy as sp

from symfactor.numeric.taylor import (cached_tape, compile_tape, horner, mpfr_context, prec_bits, to_mpf,
                                      to_mpfr)
from symfactor.symbolic.errors import InvalidExpression, InvalidParameter, SymfactorError

x, w = sp.symbols("x w", real=True)
X0 = sp.Rational(3, 10)
ORDER = 9

FUNCTIONS = [
    x**2 * sp.sin(x),
    sp.cos(3 * x) / (1 + x**2),
    sp.exp(-x) * sp.log(2 + x),
    sp.sqrt(1 + x) + (1 + x) ** sp.Rational(-3, 2),
    sp.atan(x / 2) + sp.asin(x) + sp.acos(x / 3),
    sp.tan(x) + (2 + x) ** sp.Rational(1, 3),
    x**7 - 3 / x,
    sp.pi * x + sp.sqrt(2),
    2**x,
]


def _sympy_coeffs(expr, order):
    ser = sp.series(expr.subs(x, X0 + w), w, 0, order + 1).removeO()
    return [sp.N(ser.coeff(w, k), 50) for k in range(order + 1)]


@pytest.mark.parametrize("expr", FUNCTIONS, ids=str)
def test_map_tape_matches_sympy_series(expr):
    tape = compile_tape([expr], [x], mode="map")
    with mpfr_context(prec_bits(40)):
        inp = [to_mpfr(X0), gmpy2.mpfr(1)] + [gmpy2.mpfr(0)] * (ORDER - 1)
        got = tape.series([inp], ORDER)[0]
        assert len(got) == ORDER + 1
        ref = _sympy_coeffs(expr, ORDER)
        for k, (g, r) in enumerate(zip(got, ref)):
            err = abs(g - to_mpfr(r))
            assert err <= gmpy2.mpfr(10) ** -35 * max(1, abs(to_mpfr(r))), (k, g, r)


@pytest.mark.parametrize("expr", FUNCTIONS[:6], ids=str)
def test_float_kind_agrees_with_mpfr(expr):
    tape = compile_tape([expr], [x], mode="map")
    inp_f = [0.3, 1.0] + [0.0] * 5
    got_f = tape.series([inp_f], 6, kind="float")[0]
    with mpfr_context(120):
        inp = [gmpy2.mpfr("0.3"), gmpy2.mpfr(1)] + [gmpy2.mpfr(0)] * 5
        got = tape.series([inp], 6)[0]
    for a, b in zip(got_f, got):
        assert math.isclose(a, float(b), rel_tol=1e-12, abs_tol=1e-12)


def test_ode_mode_exponential_and_harmonic_oscillator():
    # x' = x: coefficients 1/k!; (x, w)' = (w, -x): cos and -sin.
    tape = compile_tape([x], [x])
    with mpfr_context(200):
        c = tape.series([gmpy2.mpfr(1)], 30)[0]
        for k in range(31):
            assert abs(c[k] - gmpy2.mpfr(1) / gmpy2.fac(k)) <= gmpy2.mpfr(2) ** -190
        osc = compile_tape([w, -x], [x, w])
        cx, cw = osc.series([gmpy2.mpfr(1), gmpy2.mpfr(0)], 40)
        tau = gmpy2.mpfr("0.25")
        assert abs(horner(cx, tau) - gmpy2.cos(tau)) < gmpy2.mpfr(10) ** -50
        assert abs(horner(cw, tau) + gmpy2.sin(tau)) < gmpy2.mpfr(10) ** -50


def test_ode_two_variable_nonlinear_against_sympy():
    # x' = x*w, w' = -x^2 : compare with the Taylor coefficients from repeated Lie derivatives.
    f = [x * w, -x**2]
    tape = compile_tape(f, [x, w])
    a0, b0 = sp.Rational(1, 2), sp.Rational(1, 3)
    coeffs = [[a0], [b0]]
    terms = [x, w]
    for k in range(1, 8):
        terms = [sp.diff(T, x) * f[0] + sp.diff(T, w) * f[1] for T in terms]
        for i in range(2):
            coeffs[i].append(terms[i].subs({x: a0, w: b0}) / sp.factorial(k))
    with mpfr_context(150):
        got = tape.series([to_mpfr(a0), to_mpfr(b0)], 7)
    for i in range(2):
        for k in range(8):
            assert abs(float(got[i][k]) - float(coeffs[i][k])) < 1e-14


def test_point_evaluation_and_cache():
    tape = cached_tape(("test", "rosen"), lambda: compile_tape([(1 - x) ** 2 + 100 * (w - x**2) ** 2], [x, w], mode="map"))
    assert cached_tape(("test", "rosen"), lambda: None) is tape
    with mpfr_context(80):
        assert tape([gmpy2.mpfr(1), gmpy2.mpfr(1)])[0] == 0
        assert tape([gmpy2.mpfr(0), gmpy2.mpfr(0)])[0] == 1


def test_unsupported_function_and_unknown_symbol_raise():
    with pytest.raises(InvalidExpression, match="sinh"):
        compile_tape([sp.sinh(x)], [x], mode="map")
    with pytest.raises(InvalidExpression, match="unknown symbols"):
        compile_tape([x + sp.Symbol("q")], [x], mode="map")
    with pytest.raises(InvalidParameter, match="right-hand sides"):
        compile_tape([x, x], [x])
    with pytest.raises(InvalidParameter, match="mode"):
        compile_tape([x], [x], mode="pde")
    with pytest.raises(InvalidParameter, match="'exprs'.*SymPy expression"):  # text is never sympified (eval)
        compile_tape(["__import__('os').getcwd()"], [x], mode="map")
    with pytest.raises(InvalidParameter, match="'aux'.*SymPy expression"):
        compile_tape([x], [x], mode="ode", aux=["x"])


def test_conversions_roundtrip_and_errors():
    with mpmath.mp.workdps(50):
        v = mpmath.mpf(1) / 7
        with mpfr_context(prec_bits(50)):
            r = to_mpfr(v)
            back = to_mpf(r)
        assert back == v
        assert to_mpf(to_mpfr(0)) == 0
    with mpfr_context(100):
        assert to_mpfr("0.5") == gmpy2.mpfr(1) / 2
        assert to_mpfr(sp.Rational(1, 4)) == gmpy2.mpfr("0.25")
        for bad in ("abc", float("nan"), True, 1j, None):
            with pytest.raises(SymfactorError):
                to_mpfr(bad, "xhat0[0]")
    with pytest.raises(InvalidParameter, match="dps"):
        prec_bits(2)


def test_context_is_local():
    before = gmpy2.get_context().precision
    with mpfr_context(500):
        assert gmpy2.get_context().precision == 500
    assert gmpy2.get_context().precision == before


def test_aux_outputs_share_the_tape():
    """An ODE tape with an auxiliary function returns its series (here g = x^2 + w^2 - 1 on the
    harmonic oscillator, constant along solutions) equal to the map-mode composition."""
    ode = compile_tape([w, -x], [x, w], aux=[x**2 + w**2 - 1, x * w])
    g = compile_tape([x**2 + w**2 - 1, x * w], [x, w], mode="map")
    with mpfr_context(150):
        states, aux = ode.series_aux([gmpy2.mpfr("0.6"), gmpy2.mpfr("0.8")], 20)
        ref = g.series(states, 20)
        assert len(aux[0]) == 21
        for a, b in zip(aux, ref):
            for u, v in zip(a, b):
                assert abs(u - v) < gmpy2.mpfr(2) ** -140
        assert abs(aux[0][0]) < gmpy2.mpfr(2) ** -140
        assert all(abs(c) < gmpy2.mpfr(2) ** -140 for c in aux[0][1:])  # conserved quantity
        # x*w = sin(2t)*(-0.48)... first coefficient d/dt (x w) = w^2 - x^2 = 0.28
        assert abs(aux[1][1] - gmpy2.mpfr("0.28")) < gmpy2.mpfr(2) ** -140
    with pytest.raises(InvalidParameter, match="aux"):
        compile_tape([x], [x], mode="map", aux=[x])


def test_unrolled_and_loop_code_give_the_same_coefficients(monkeypatch):
    """Both code paths of the tape (unrolled for small orders, loop otherwise) agree to rounding."""
    import symfactor.numeric.codegen_mpfr as codegen_mpfr
    import symfactor.numeric.taylor as taylor
    from symfactor.symbolic.models import slip3d

    model = slip3d()
    f = list(model.stance_field())
    x0 = ["-0.48", "0.877", "0.01", "1.56", "-0.076", "0.02"]
    results = {}
    for limit in (10**9, 0):
        monkeypatch.setattr(codegen_mpfr, "UNROLL_MAX_PRODUCTS", limit)
        tape = taylor.compile_tape(f, list(model.state), aux=[model.state[0] ** 2 + model.state[1] ** 2 - 1])
        with taylor.mpfr_context(taylor.prec_bits(40)):
            x = [taylor.to_mpfr(v) for v in x0]
            state, aux = tape.series_aux(x, 18)
            results[limit] = [[taylor.to_mpf(c) for c in row] for row in (*state, *aux)]
    with mpmath.workdps(40):
        worst = max(abs(a - b) / max(1, abs(a)) for ra, rb in zip(results[10**9], results[0]) for a, b in zip(ra, rb))
    assert worst < mpmath.mpf(10) ** -38
