"""Tests of the double-precision path against independent routes (high precision, involution,
energy, finite differences) and of its error handling."""

import math

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from symfactor.numeric.fast import FastReturnMap, NumericPolicy
from symfactor.symbolic.errors import (EnergyTooLow, InvalidParameter, InvalidPolicy, InvalidState, NoTouchdown,
                                       SymfactorError)
from symfactor.symbolic.models import slip2d, slip3d
from symfactor.symbolic.policy import Policy, apex_clock, body_constant, constant_angle, rhex

K1 = rhex(14, 1, sp.pi)


@pytest.fixture(scope="module")
def fm2():
    return FastReturnMap(slip2d(), K1)


def _f(seq):
    return np.array([float(v) for v in seq])


def _fm(m):
    return np.array(m.tolist(), dtype=float)


@pytest.mark.parametrize("x", [(0.8771595, -0.0764225), (0.9, -0.3), (0.85, -0.6)])
def test_fast_agrees_with_high_precision_return_map(fm2, x):
    from symfactor.numeric.return_map import ReturnMap

    hp = ReturnMap(slip2d(), K1, dps=30)
    for name in ("R1", "R2", "R"):
        a = getattr(fm2, name)(x, jacobian=True)
        b = getattr(hp, name)(x, jacobian=True)
        assert np.max(np.abs(a.x - _f(b.x))) < 1e-13, name  # float64 Taylor vs MPFR Taylor
        assert np.max(np.abs(a.jacobian - _fm(b.jacobian))) < 1e-13, name


def test_fast_agrees_with_high_precision_3dof():
    from symfactor.numeric.return_map import ReturnMap

    pol = body_constant(sp.pi / 2 - sp.Rational(10562, 10000))
    x = (0.8717363, -0.0025350, -0.1327134, -0.0191010)
    a = FastReturnMap(slip3d(), pol).R(x, jacobian=True)
    b = ReturnMap(slip3d(), pol, dps=30).R(x, jacobian=True)
    assert np.max(np.abs(a.x - _f(b.x))) < 1e-13
    assert np.max(np.abs(a.jacobian - _fm(b.jacobian))) < 1e-13 * max(1.0, np.max(np.abs(a.jacobian)))


def test_fixed_point_matches_high_precision_newton(fm2):
    from symfactor.numeric.fixed_point import find_fixed_point

    fp = fm2.fixed_point((0.8772, -0.0764))
    hp = find_fixed_point(slip2d(), K1, dps=25, guess=("0.8772", "-0.0764"))
    assert np.max(np.abs(fp.x - _f(hp.x))) < 1e-12
    ev_hp = sorted((complex(v) for v in hp.eigenvalues), key=lambda c: (c.real, c.imag))
    ev = sorted((complex(v) for v in fp.eigenvalues), key=lambda c: (c.real, c.imag))
    assert max(abs(p - q) for p, q in zip(ev, ev_hp)) < 1e-10
    assert fp.symmetric and fp.stability == "neutral"
    assert sorted(np.real(fp.R1_eigenvalues).round(9)) == [-1.0, 1.0]


@settings(max_examples=10, deadline=None)
@given(z=st.floats(0.82, 0.97), zd=st.floats(-0.9, -0.05))
def test_R1_is_an_involution(fm2, z, zd):
    """Section 3.1.1: R1 o R1 = id (independent of how the stance is integrated)."""
    x = np.array([z, zd])
    r = fm2.R1(x)
    if not (0 < r.x[0] < 1) or r.x[1] >= 0:
        return  # liftoff not a valid touchdown state of the section
    back = fm2.R1(r.x)
    assert np.max(np.abs(back.x - x)) < 1e-12


def test_energy_is_conserved_through_the_stance(fm2):
    m = slip2d()
    full = fm2.Sigma((0.9, -0.4))
    t, xl, _ = fm2.stance(full)
    V = float(m.V.subs({sp.Symbol("y", real=True): xl[0], sp.Symbol("z", real=True): xl[1]}))
    E = 0.5 * (xl[2] ** 2 + xl[3] ** 2) + xl[1] + V
    assert abs(E - float(m.E0)) < 1e-13
    assert abs(xl[0] ** 2 + xl[1] ** 2 - 1) < 1e-14  # event residual re-evaluated


def test_event_residuals_are_reported(fm2):
    r = fm2.R((0.88, -0.1))
    assert abs(fm2.R1((0.88, -0.1)).residual) < 1e-14  # zeta^2 - 1 at liftoff
    assert abs(fm2.R2((0.88, -0.1)).residual) < 1e-13  # h2 at touchdown
    assert r.residual < 1e-13 and math.sin(r.phi) < 0  # COM behind the new toe


def test_jacobian_matches_central_differences(fm2):
    x = np.array([0.88, -0.2])
    J = fm2.jacobian(x)
    h = 1e-6
    fd = np.column_stack([(fm2.R(x + h * e).x - fm2.R(x - h * e).x) / (2 * h) for e in np.eye(2)])
    assert np.max(np.abs(J - fd)) < 1e-7 * max(1, np.max(np.abs(J)))


def test_batch_equals_single(fm2):
    X = np.array([[0.88, -0.2], [0.9, -0.5], [0.95, -0.1]])
    rb = fm2.R_batch(X, jacobian=True)
    for i, x in enumerate(X):
        r = fm2.R(x, jacobian=True)
        assert np.max(np.abs(rb.x[i] - r.x)) < 1e-14
        assert np.max(np.abs(rb.jacobian[i] - r.jacobian)) < 1e-12


def test_batch_reports_failures_per_row(fm2):
    rb = fm2.R_batch([[0.88, -0.2], [0.5, -2.0], [1.2, -0.1]])
    assert rb.status[0] == "ok"
    assert isinstance(rb.status[1], EnergyTooLow)
    assert isinstance(rb.status[2], InvalidState)
    assert np.all(np.isnan(rb.x[1:]))


def test_bad_input_raises_clear_errors(fm2):
    with pytest.raises(EnergyTooLow, match="E0"):
        fm2.R((0.5, -2.0))
    with pytest.raises(InvalidState, match="outside"):
        fm2.R((1.0, -0.1))
    with pytest.raises(InvalidParameter, match="'x'"):
        fm2.R((0.9,))
    with pytest.raises(InvalidParameter):
        FastReturnMap("slip2d", K1)
    with pytest.raises(InvalidPolicy, match="undefined function"):
        FastReturnMap(slip2d(), apex_clock())
    # toe below the ground at liftoff: phi = 0 puts the toe at z = 1 above the COM... below ground
    low = Policy.from_string("0")
    with pytest.raises(NoTouchdown, match="toe below the ground"):
        FastReturnMap(slip2d(), low).R2((0.9, 0.3))
    with pytest.raises(NoTouchdown, match="apex"):  # constant angle above apex height
        FastReturnMap(slip2d(), constant_angle(sp.Rational(1, 10))).R2((0.9, -0.2))


def test_numeric_policy_equals_symbolic_policy():
    om, k = 14.0, 1.0
    pol = NumericPolicy(lambda t, x0: om * np.asarray(t) + k * math.acos(x0[0]) + math.pi,
                        lambda t, x0: np.full_like(np.asarray(t, dtype=float), om),
                        lambda t, x0: [-k / math.sqrt(1 - x0[0] ** 2), 0.0])
    a = FastReturnMap(slip2d(), pol).R((0.88, -0.2), jacobian=True)
    b = FastReturnMap(slip2d(), K1).R((0.88, -0.2), jacobian=True)
    assert np.max(np.abs(a.x - b.x)) < 1e-14 and np.max(np.abs(a.jacobian - b.jacobian)) < 1e-12


def test_orbit_stops_on_a_fall(fm2):
    o = fm2.orbit((0.82, -1.45), 50)
    assert o.status == "fell" and "stride" in o.message
    assert len(o.points) < 51
    ok = fm2.orbit((0.88, -0.08), 5)
    assert ok.status == "ok" and ok.points.shape == (6, 2)
    with pytest.raises(InvalidParameter):
        fm2.orbit((0.88, -0.08), -1)


def test_symmetric_fixed_points_lie_on_both_factors(fm2):
    roots = fm2.symmetric_fixed_points()
    assert len(roots) >= 1
    for x in roots:
        assert np.max(np.abs(fm2.R1(x).x - x)) < 1e-11
        assert np.max(np.abs(fm2.R2(x).x - x)) < 1e-11


def test_precision_is_not_touched(fm2):
    fm2.R((0.88, -0.2))
    assert mpmath.mp.dps == 15


@settings(max_examples=6, deadline=None)
@given(k=st.sampled_from(["1/6", "1/2", "1", "2", "33/10"]), dz=st.floats(-0.02, 0.02), dzd=st.floats(-0.1, 0.1))
def test_fast_equals_high_precision_at_random_states(k, dz, dzd):
    """Property: the double-precision R and D_xR agree with the dps-30 path to ~1e-12."""
    from symfactor.numeric.return_map import ReturnMap

    pol = rhex(14, sp.Rational(k), sp.pi)
    x = (0.877 + dz, -0.08 + dzd)
    fm = FastReturnMap(slip2d(), pol)
    try:
        a = fm.R(x, jacobian=True)
    except SymfactorError as exc:
        with pytest.raises(type(exc)):
            ReturnMap(slip2d(), pol, dps=30).R(x)
        return
    b = ReturnMap(slip2d(), pol, dps=30).R(x, jacobian=True)
    assert np.max(np.abs(a.x - _f(b.x))) < 1e-12
    assert np.max(np.abs(a.jacobian - _fm(b.jacobian))) < 1e-11 * max(1.0, np.max(np.abs(a.jacobian)))


@pytest.mark.parametrize("x", [(0.88, -0.1), (0.6, -0.6)])  # the second: a bounce, y_LO < 0
def test_apex_equals_high_precision_apex(fm2, x):
    from symfactor.numeric.return_map import ReturnMap

    a = ReturnMap(slip2d(), K1, dps=20).apex([str(v) for v in x], flight=False)
    assert np.allclose(fm2.apex(x), [float(a.y_A), float(a.z_A)], rtol=0, atol=1e-9)


def test_default_scan_finds_every_mpfr_symmetric_candidate():
    """(49) at k = 3/4, omega = 14: the default mid-stance grid finds each symmetric fixed point of
    the MPFR adaptive scan (symmetric_candidates), including the one at z_m ~ 0.509 below the old
    grid's 0.5-0.999 range of resolution."""
    from symfactor.numeric.fixed_point import symmetric_candidates

    pol = rhex(14, sp.Rational(3, 4), sp.pi)
    mp = symmetric_candidates(slip2d(), pol)
    fast = FastReturnMap(slip2d(), pol).symmetric_fixed_points()
    assert len(fast) == len(mp) and any(float(zm[0]) < 0.52 for _x, zm in mp)
    for x, _zm in mp:
        assert min(np.max(np.abs(f - _f(x))) for f in fast) < 1e-9
