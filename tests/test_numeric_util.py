"""Tests of symfactor.numeric._util: the one precision check, exact constants, vector formatting."""

from fractions import Fraction

import mpmath
import pytest
import sympy as sp

from symfactor.numeric import fixed_point, flight, orbit, return_map, stance
from symfactor.numeric._util import check_dps, exact_constant, fmt_vector, mp_const
from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models import slip2d
from symfactor.symbolic.policy import rhex


@pytest.mark.parametrize("bad", [9, 2001, 20.0, True, "30", None])
def test_check_dps_refuses_and_every_entry_point_uses_it(bad):
    with pytest.raises(InvalidParameter, match="'dps'.*between 10 and 2000"):
        check_dps(bad)
    assert check_dps(10) == 10 and check_dps(2000) == 2000
    m, pol = slip2d(), rhex(14, 1, sp.pi)
    calls = [lambda: stance.integrate_stance(m, ["-0.4", "0.9", "1.2", "-0.1"], dps=bad),
             lambda: flight.touchdown(m, pol, ["0.9", "0.1"], dps=bad),
             lambda: return_map.ReturnMap(m, pol, dps=bad),
             lambda: fixed_point.find_fixed_point(m, pol, guess=["0.88", "-0.08"], dps=bad),
             lambda: orbit.orbit(m, pol, ["0.88", "-0.08"], 1, dps=bad)]
    for call in calls:
        with pytest.raises(InvalidParameter, match="'dps'.*between 10 and 2000"):
            call()


def test_exact_constant_is_exact_and_never_evaluates_strings():
    assert exact_constant("3.3", "k") == sp.Rational(33, 10)
    assert exact_constant("1/6", "k") == sp.Rational(1, 6)
    assert exact_constant("3*pi/2", "k") == 3 * sp.pi / 2
    assert exact_constant(0.1, "k") == sp.Rational(1, 10)  # shortest decimal repr, not the binary double
    assert exact_constant(7, "k") == 7 and isinstance(exact_constant(7, "k"), sp.Integer)
    assert exact_constant(Fraction(2, 3), "k") == sp.Rational(2, 3)
    assert exact_constant(mpmath.mpf(0.375), "k") == sp.Rational(3, 8)
    assert exact_constant(sp.sqrt(2), "k") == sp.sqrt(2)
    for bad in ("__import__('os')", "x + 1", "I", True, float("inf"), 1j, sp.Symbol("a"), [1], mpmath.inf):
        with pytest.raises(InvalidParameter, match="'k'"):
            exact_constant(bad, "k")


def test_mp_const_at_the_current_precision():
    with mpmath.workdps(50):
        assert mp_const("21/10") == mpmath.mpf(21) / 10
        assert abs(mp_const(sp.pi) - mpmath.pi) < mpmath.mpf(10) ** -49
        assert abs(mp_const("sqrt(2)") ** 2 - 2) < mpmath.mpf(10) ** -48
    assert return_map.mp_const is mp_const  # still importable from its old place


def test_fmt_vector():
    assert fmt_vector([mpmath.mpf(1) / 3, mpmath.mpf(-2)]) == "(0.3333333333, -2.0)"
    assert fmt_vector([mpmath.mpf(1) / 3], 3) == "(0.333)"
