"""Tests of symfactor.numeric.orbit."""

import mpmath
import pytest
import sympy as sp

from symfactor.numeric.orbit import orbit
from symfactor.numeric.return_map import ReturnMap
from symfactor.symbolic.errors import InvalidParameter, InvalidState
from symfactor.symbolic.models import slip2d, t
from symfactor.symbolic.policy import Policy, rhex

M2 = slip2d()


def test_orbit_points_are_iterates_of_R():
    pol = rhex(14, 1, sp.pi)
    o = orbit(M2, pol, ("0.88", "-0.1"), 4, dps=30)
    assert o.status == "ok" and o.message == "" and o.strides == 4 and o.dps == 30
    rm = ReturnMap(M2, pol, dps=30)
    with mpmath.workdps(38):
        x = tuple(mpmath.mpf(v) for v in ("0.88", "-0.1"))
        for p in o.points[1:]:
            x = rm.R(x).x
            assert all(abs(a - b) < mpmath.mpf(10) ** -30 for a, b in zip(p, x))


def test_k1_orbit_stays_on_a_closed_curve_near_fixed_point():
    """Fig. 3(d)/Appendix C: for k = 1 the distance to x_bar stays bounded above and below."""
    from symfactor.numeric.fixed_point import find_fixed_point

    pol = rhex(14, 1, sp.pi)
    fp = find_fixed_point(M2, pol, guess=("0.8772", "-0.0764"), dps=20)
    o = orbit(M2, pol, (fp.x[0] + mpmath.mpf("0.003"), fp.x[1]), 30, dps=20)
    d = [max(abs(p[0] - fp.x[0]), abs(p[1] - fp.x[1])) for p in o.points]
    assert o.status == "ok" and min(d[1:]) > mpmath.mpf("3e-4") and max(d) < mpmath.mpf("3e-2")


def test_fall_is_a_status_not_an_exception():
    pol = Policy(sp.Rational(31, 10) + 0 * t, {}, "liftoff", "leg up")  # the toe never comes down
    o = orbit(M2, pol, ("0.9", "-0.2"), 5, dps=20)
    assert o.status == "fell" and o.fell_at == 1 and len(o.points) == 1
    assert "stride 1" in o.message and "never reaches the ground" in o.message


def test_invalid_input_raises():
    pol = rhex(14, 1, sp.pi)
    with pytest.raises(InvalidParameter, match="strides"):
        orbit(M2, pol, ("0.88", "-0.1"), -1)
    with pytest.raises(InvalidParameter, match="x0"):
        orbit(M2, pol, ("0.88",), 3)
    with pytest.raises(InvalidState):
        orbit(M2, pol, ("1.3", "-0.1"), 3)


def test_strides_are_capped_and_the_stream_matches_the_orbit():
    from symfactor.numeric.orbit import MAX_STRIDES, iter_orbit

    pol = rhex(14, 1, sp.pi)
    for bad in (MAX_STRIDES + 1, 10**12, 2.0, True):
        with pytest.raises(InvalidParameter, match="strides"):
            orbit(M2, pol, ("0.88", "-0.1"), bad)
        with pytest.raises(InvalidParameter, match="strides"):
            next(iter_orbit(M2, pol, ("0.88", "-0.1"), bad))
    items = list(iter_orbit(M2, pol, ("0.88", "-0.1"), 2, dps=20))
    o = orbit(M2, pol, ("0.88", "-0.1"), 2, dps=20)
    assert [k for k, _ in items[:-1]] == [0, 1, 2] and items[-1] == o
    assert tuple(x for _, x in items[:-1]) == o.points
