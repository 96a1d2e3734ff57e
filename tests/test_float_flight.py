"""The float64 flight kernels (numeric/float_flight.py) against independent routes: the MPFR flight
map numeric/flight.py at dps 30 (interval-arithmetic bracketing, mpmath Newton, symbolic
derivatives), the numpy/brentq rule of the NumericPolicy route, and central differences."""

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from symfactor.numeric import flight
from symfactor.numeric.fast import FastReturnMap, _lambdify_policy, float_policy
from symfactor.symbolic.errors import InvalidPolicy, NoTouchdown
from symfactor.symbolic.models import slip2d, slip3d, t as t_sym, z0 as z0_sym
from symfactor.symbolic.policy import Policy, body_constant, constant_angle, rhex, rhex_family

R49 = rhex(14, sp.Rational(3, 4), sp.pi)
C44 = constant_angle(sp.pi / 2 - sp.Rational(11, 10))  # (44), active after the apex
B52 = body_constant(sp.pi / 2 - sp.Rational(10562, 10000))  # (52), 3DoF
F53 = rhex_family(sp.Rational(1, 2), 12 * t_sym + sp.pi)  # (53) with a concrete profile, 3DoF

CASES = [
    (slip2d(), R49, ("0.85", "0.35")),
    (slip2d(), R49, ("0.9", "0.05")),
    (slip2d(), C44, ("0.89", "0.2")),
    (slip2d(), C44, ("0.8", "0.6")),
    (slip3d(), B52, ("0.87", "0.0025", "0.13", "0.019")),
    (slip3d(), F53, ("0.86", "-0.01", "0.3", "0.2")),
]


@pytest.mark.parametrize("model, policy, x0", CASES)
def test_kernel_touchdown_agrees_with_mpfr_flight(model, policy, x0):
    """Flight time, touchdown state, leg angle and D F2 vs numeric/flight.py at 30 digits: ~1e-14."""
    fm = FastReturnMap(model, policy)
    assert fm._flight is not None  # the machine-code route, not the lambdify fallback
    t, x, J, res, phi = fm.touchdown(np.array([float(v) for v in x0]), jacobian=True)
    hp = flight.touchdown(model, policy, x0, dps=30, jacobian=True)
    assert abs(t - float(hp.t)) < 1e-14
    assert np.max(np.abs(x - np.array([float(v) for v in hp.x]))) < 1e-14
    assert abs(math.remainder(phi - float(hp.phi), 2 * math.pi)) < 1e-14
    Jh = np.array(hp.jacobian.tolist(), dtype=float)
    assert np.max(np.abs(J - Jh)) < 1e-13 * max(1.0, np.max(np.abs(Jh)))
    assert abs(res) < 1e-14
    if policy.active_after == "apex":
        assert t > float(x0[1 if model.dof == 2 else 2])  # the root after the apex t_A = zd0


def test_apex_policy_ignores_roots_before_the_apex():
    """(44) from a liftoff state whose toe would cross the ground before the apex: the MPFR route
    and the kernel both take the first root after t_A = zd0, and both refuse a toe below ground then."""
    model = slip2d()
    x0 = ("0.93", "0.45")
    fm = FastReturnMap(model, C44)
    hp = flight.touchdown(model, C44, x0, dps=30)
    t = fm.touchdown(np.array([0.93, 0.45]))[0]
    assert t > 0.45 and abs(t - float(hp.t)) < 1e-14
    with pytest.raises(NoTouchdown):
        flight.touchdown(model, C44, ("0.8", "0.3"), dps=30)
    with pytest.raises(NoTouchdown):
        fm.touchdown(np.array([0.8, 0.3]))


@pytest.mark.parametrize("model, policy, x0", CASES)
def test_kernel_R2_equals_the_numeric_policy_rule(model, policy, x0):
    """The kernel is the NumericPolicy (numpy grid + brentq + Newton) rule step for step: 1e-13."""
    a = FastReturnMap(model, policy)
    b = FastReturnMap(model, _lambdify_policy(model, policy))
    x = a.G(np.array([float(v) for v in x0]))
    ra, rb = a.R2(x, jacobian=True), b.R2(x, jacobian=True)
    assert np.max(np.abs(ra.x - rb.x)) < 1e-13 and abs(ra.t - rb.t) < 1e-13
    assert np.max(np.abs(ra.jacobian - rb.jacobian)) < 1e-13 * max(1.0, np.max(np.abs(rb.jacobian)))
    assert abs(ra.phi - rb.phi) < 1e-13


@settings(max_examples=40, deadline=None)
@given(st.floats(0.80, 0.97), st.floats(-0.5, -0.02), st.floats(0.4, 1.3))
def test_kernel_batch_equals_numeric_policy_at_random_states(z, zd, k):
    """Random (49) states: the batched kernel R2 (values, Jacobians, failures) equals the NumericPolicy route."""
    pol = rhex(14, sp.Rational(str(round(k, 6))), sp.pi)
    a = FastReturnMap(slip2d(), pol)
    b = FastReturnMap(slip2d(), _lambdify_policy(slip2d(), pol))
    X = np.array([[z, zd], [z, -zd], [z, np.nan], [-0.1, zd]])
    ra, rb = a.R2_batch(X, jacobian=True), b.R2_batch(X, jacobian=True)
    assert [type(s) for s in ra.status] == [type(s) for s in rb.status]
    ok = ra.ok
    assert np.array_equal(ok, rb.ok)
    assert np.allclose(ra.x[ok], rb.x[ok], atol=1e-13, rtol=0)
    assert np.allclose(ra.jacobian[ok], rb.jacobian[ok], atol=1e-12, rtol=0)


def test_kernel_jacobian_matches_central_differences():
    fm = FastReturnMap(slip2d(), R49)
    x = np.array([0.88, -0.08])
    J = fm.R2(x, jacobian=True).jacobian
    h = 1e-6
    Jn = np.column_stack([(fm.R2(x + h * e).x - fm.R2(x - h * e).x) / (2 * h) for e in np.eye(2)])
    assert np.max(np.abs(J - Jn)) < 1e-7


def test_policy_not_finite_on_the_grid_is_refused_like_the_numeric_route():
    """A leg angle that turns NaN later in the flight window (sqrt of a negative: not total in t)
    is an InvalidPolicy on both routes, even if the toe touches down before."""
    pol = Policy(sp.pi + 3 * t_sym + sp.sqrt(sp.Rational(1, 2) - t_sym) - sp.sqrt(sp.Rational(1, 2)), {}, "liftoff", "sqrt")
    x0 = np.array([0.9, 0.1])
    a = FastReturnMap(slip2d(), pol)
    assert a._flight is not None and a._flight.address[3] == 0
    with pytest.raises(InvalidPolicy):
        a.touchdown(x0)
    with pytest.raises(InvalidPolicy):
        FastReturnMap(slip2d(), _lambdify_policy(slip2d(), pol)).touchdown(x0)


def test_parameter_values_share_one_compiled_policy():
    m = slip2d()
    p1, p2 = float_policy(m, rhex(14, 1, sp.pi)), float_policy(m, rhex(9, sp.Rational(1, 3), sp.pi / 2))
    assert np.array_equal(p1.address, p2.address) and p1.parameters == ("alpha_A", "k", "omega")
    assert np.array_equal(p2.P, [math.pi / 2, 1 / 3, 9.0])
    with pytest.raises(InvalidPolicy):
        float_policy(m, rhex(14, None, sp.pi))  # k has no value
    with pytest.raises(InvalidPolicy):
        float_policy(m, B52)  # theta0 with a 2DoF model


def test_unsupported_function_falls_back_to_lambdify():
    pol = Policy(sp.pi + 14 * t_sym + sp.Abs(z0_sym - sp.Rational(9, 10)), {}, "liftoff", "abs")
    fm = FastReturnMap(slip2d(), pol)
    assert fm._flight is None
    hp = flight.touchdown(slip2d(), pol, ("0.88", "0.08"), dps=30)
    assert abs(fm.touchdown(np.array([0.88, 0.08]))[0] - float(hp.t)) < 1e-13


def test_mid_stance_curve_does_not_lambdify_again(monkeypatch):
    fm = FastReturnMap(slip2d(), R49)
    first = fm.mid_stance_curve([0.8, 0.9])

    def boom(*a, **k):
        raise AssertionError("lambdify called again")

    monkeypatch.setattr(sp, "lambdify", boom)
    again = FastReturnMap(slip2d(), R49)
    assert again._flight is not None
    second = fm.mid_stance_curve([0.8, 0.9])
    assert np.array_equal(first.x, second.x)
