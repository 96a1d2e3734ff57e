"""The stance integrator's integer route (numeric/stance.py on Tape.series_aux_fixed).

Routes compared: the tape's integer coefficients against the same tape's mpfr-converted
coefficients (series_aux with step_bound_log2), the integer Horner step against an exact rational
evaluation of the same polynomial (fractions.Fraction), and the whole liftoff at dps 50 (integer
route on every step, checked to have run) against dps 70 and against mpmath.odefun + findroot.
"""

from fractions import Fraction

import gmpy2
import mpmath
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symfactor.numeric import stance
from symfactor.numeric.stance import _advance_fixed, _compiled, _var_tape, integrate_stance, taylor_order
from symfactor.numeric.taylor import mpfr_context, prec_bits
from symfactor.symbolic.models import slip2d

from test_tape_fixed import odefun_liftoff  # the same independent reference (tests/ is on sys.path)

M2 = slip2d()
DPS = 50


def touchdown(dps, z0="0.8772", zd0="-0.0764"):
    with mpmath.workdps(dps):
        z0, zd0 = mpmath.mpf(z0), mpmath.mpf(zd0)
        return [-mpmath.sqrt(1 - z0**2), z0, mpmath.sqrt(2 * (mpmath.mpf("2.1") - z0) - zd0**2), zd0]


def _start():
    return [gmpy2.mpfr(str(v)) for v in touchdown(DPS + 10)]


@pytest.mark.parametrize("jacobian", [False, True], ids=["stance", "stance+var"])
@pytest.mark.parametrize("sg", [-4, -3, -2])
def test_integer_coefficients_are_the_converted_ones(jacobian, sg):
    order = taylor_order(DPS)
    tape = _var_tape(M2, _compiled(M2)) if jacobian else _compiled(M2).stance
    with mpfr_context(prec_bits(DPS, 24)):
        x = _start() + ([gmpy2.mpfr(int(i == j)) for i in range(4) for j in range(4)] if jacobian else [])
        raw = tape.series_aux_fixed(x, order, sg)
        assert raw is not None
        F, ints, aux = raw
        series, gser = tape.series_aux(x, order, step_bound_log2=sg)
        one = gmpy2.mpfr(1)
        conv = [[v * gmpy2.mul_2exp(one, -(F + sg * k)) for k, v in enumerate(s)] for s in ints + aux]
        assert conv == list(series) + list(gser)


@pytest.mark.parametrize("s", ["0.999", "0.37", "-0.61", "1e-7"])
def test_integer_horner_against_exact_rational_evaluation(s):
    order, sg = taylor_order(DPS), -2
    tape = _compiled(M2).stance
    with mpfr_context(prec_bits(DPS, 24)):
        prec = gmpy2.get_context().precision
        F, ints, _aux = tape.series_aux_fixed(_start(), order, sg)
        tau = gmpy2.mpfr(s) * gmpy2.mpfr(2) ** sg
        got = _advance_fixed(ints, tau, F, sg)
        st = Fraction(int(tau.as_integer_ratio()[0]), int(tau.as_integer_ratio()[1])) / Fraction(2) ** sg
        for g, coeffs in zip(got, ints):
            exact = sum(Fraction(int(v), 2**F) * st**k for k, v in enumerate(coeffs))
            err = abs(Fraction(*(int(u) for u in g.as_integer_ratio())) - exact)
            assert err <= Fraction(order + 2, 2**F) + abs(exact) * Fraction(1, 2 ** (prec - 1)), (s, float(err))


def test_liftoff_on_the_integer_route_two_precisions_and_odefun(monkeypatch):
    calls = []
    real = stance._advance_fixed
    monkeypatch.setattr(stance, "_advance_fixed", lambda *a: calls.append(1) or real(*a))
    stance.clear_cache()
    a = integrate_stance(M2, touchdown(DPS + 10), dps=DPS, jacobian=True)
    b = integrate_stance(M2, touchdown(DPS + 10), dps=DPS)
    assert len(calls) >= 2 * a.steps - 2  # every step of both runs but possibly a long first one
    stance.clear_cache()
    monkeypatch.setattr(stance, "_advance_fixed", real)
    ref = integrate_stance(M2, touchdown(90), dps=70, jacobian=True)
    with mpmath.workdps(DPS + 20):
        tol = mpmath.mpf(10) ** -(DPS - 2)
        assert a.t == b.t and a.x == b.x and a.steps == b.steps
        assert abs(a.t - ref.t) < tol
        assert max(abs(u - v) for u, v in zip(a.x, ref.x)) < tol
        assert max(abs(a.stm[i, j] - ref.stm[i, j]) for i in range(4) for j in range(4)) < 100 * tol
    with mpmath.workdps(DPS + 5):
        x0 = touchdown(DPS + 10)
        te, xe = odefun_liftoff(x0, a.t)
        assert abs(te - a.t) < mpmath.mpf(10) ** -(DPS - 3)
        assert max(abs(u - v) for u, v in zip(xe, a.x)) < mpmath.mpf(10) ** -(DPS - 3)


_COEF = st.tuples(st.integers(-(2**60), 2**60), st.integers(-1150, 150))


@settings(max_examples=300, deadline=None)
@given(coeffs=st.lists(_COEF, min_size=2, max_size=70), hm=st.integers(0, 2**53), he=st.integers(-1100, 0),
       as_ints=st.booleans())
def test_double_filters_never_claim_a_false_bound(coeffs, hm, he, as_ints):
    """_float_negative / _float_positive (mpfr coefficients, or the integers of the fixed-point
    route) against the exact rational value of the bound they certify; wide exponent ranges so
    that the powers and products reach the subnormal doubles."""
    h = Fraction(hm, 2**53) * Fraction(2) ** he
    if as_ints:
        c = [gmpy2.mpz(m << max(e, 0)) for m, e in coeffs]
        exact_c = [Fraction(int(v)) for v in c]
    with mpfr_context(200):
        if not as_ints:
            c = [gmpy2.mpfr(m) * gmpy2.mpfr(2) ** e for m, e in coeffs]
            exact_c = [Fraction(*(int(u) for u in v.as_integer_ratio())) for v in c]
        hh = gmpy2.mpfr(hm) * gmpy2.mpfr(2) ** (he - 53)
        neg, pos = stance._float_negative(c, hh), stance._float_positive(c, hh)
    powers = [h**k for k in range(len(c))]
    if neg:
        assert exact_c[0] + sum(max(v, 0) * p for v, p in zip(exact_c[1:], powers[1:])) < 0
    if pos:
        assert exact_c[0] - sum(abs(v) * p for v, p in zip(exact_c[1:], powers[1:])) > 0


def test_double_filters_decide_the_clear_cases():
    with mpfr_context(200):
        c = [gmpy2.mpfr(-1), gmpy2.mpfr("0.1"), gmpy2.mpfr("0.1")]
        assert stance._float_negative(c, gmpy2.mpfr("0.5")) and not stance._float_positive(c, gmpy2.mpfr("0.5"))
        assert stance._float_positive([gmpy2.mpfr(1), gmpy2.mpfr("-0.1")], gmpy2.mpfr("0.5"))
        assert not stance._float_negative([gmpy2.mpfr(-1), gmpy2.mpfr(3)], gmpy2.mpfr("0.5"))
        assert stance._float_sums(c, gmpy2.mpfr(2), True) is None  # |h| > 1: the mpfr test decides
    assert stance._float_negative([gmpy2.mpz(-(2**300)), gmpy2.mpz(2**301)], 0.75) is False
    assert stance._float_negative([gmpy2.mpz(-(2**300)), gmpy2.mpz(2**301)], 0.5) is False  # equality: not < 0
    assert stance._float_negative([gmpy2.mpz(-(2**300)), gmpy2.mpz(2**301)], 0.49)
    assert stance._float_negative([gmpy2.mpz(-(2**1100)), 1], 0.1) is False  # beyond the doubles
