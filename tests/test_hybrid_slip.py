"""The general engine runs the SLIP view: HybridMap(slip_hybrid_view(...), policy=...) against the SLIP engine.

Two independent engines of the same return map R = Pi o F2_hat o F1_hat o Sigma (24):

* numeric/return_map.ReturnMap: the stance integrator of numeric/stance.py, G_hat, Pi, then the
  flight map of numeric/flight.py (flow (17) written in Python, touchdown (19) on h2, Jacobian by
  the implicit-function theorem written out for the SLIP);
* numeric/hybrid_map.HybridMap on the HybridModel view: stance by events.flow_to_guard on tapes
  compiled from the view's field, flight by the view's declared closed-form flow composed with the
  guard z - cos(phi) and the bound policy (its first root by numeric/first_root), the Jacobian by
  the generic chain (variational equations, event-time corrections with the policy's x0 dependence).

Compared: R and DR at several section points for (49) at k = 1/2 and k = 1 (slip2d) and (52)
(slip3d); the fixed point of numeric/hybrid_fixed_point on the view against
numeric/fixed_point.find_fixed_point's symmetric fixed point (E0 = 2.1, gamma = 13, omega = 14);
the generic map's variational Jacobian against central finite differences of the generic map.
"""

from __future__ import annotations

from decimal import Decimal

import mpmath
import pytest
import sympy as sp
from hypothesis import example, given
from hypothesis import strategies as st

from symfactor.numeric.flight import CallablePolicy, compile_policy
from symfactor.numeric.fixed_point import find_fixed_point
from symfactor.numeric.hybrid_fixed_point import fixed_points
from symfactor.numeric.hybrid_map import HybridMap, _legs
from symfactor.numeric.return_map import ReturnMap
from symfactor.symbolic.errors import InvalidParameter, InvalidPolicy, SymfactorError
from symfactor.symbolic.models import slip2d, slip3d
from symfactor.symbolic.models.hybrid import FLOW_TIME, Guard, HybridModel, Phase, Section, Transition, real_symbols
from symfactor.symbolic.models.oscillator import threshold_oscillator
from symfactor.symbolic.models.slip_view import slip_hybrid_view
from symfactor.symbolic.policy import Policy, body_constant, leg_retraction, rhex

DPS = 30
M2, M3 = slip2d(), slip3d()
V2, V3 = slip_hybrid_view(M2), slip_hybrid_view(M3)
#: (52) with the Fig. 5 caption's beta (see tests/test_numeric_fixed_point.py)
P52 = body_constant(sp.pi / 2 - sp.Rational(10562, 10000))

POINTS_2D = [("0.8772", "-0.0764"), ("0.9", "-0.15"), ("0.85", "-0.3")]
POINTS_3D = [("0.8717363", "-0.0025350", "-0.1327134", "-0.0191010"), ("0.86", "0.01", "-0.2", "0.05")]


def _no_policy_model():
    return threshold_oscillator()


def _max_diff(a, b):
    return max(abs(u - v) for u, v in zip(a, b))


def _max_mat_diff(A, B):
    return max(abs(A[i, j] - B[i, j]) for i in range(A.rows) for j in range(A.cols))


def _agree(view, model, policy, x, dps=DPS):
    e = HybridMap(view, dps=dps, policy=policy)(x, jacobian=True)
    r = ReturnMap(model, policy, dps=dps).R(x, jacobian=True)
    with mpmath.workdps(dps):
        tol = mpmath.mpf(10) ** -(dps - 3)
        scale = max(1, max(abs(r.jacobian[i, j]) for i in range(r.jacobian.rows) for j in range(r.jacobian.cols)))
        assert _max_diff(e.x, r.x) < tol, (x, e.x, r.x)
        assert _max_mat_diff(e.jacobian, r.jacobian) < tol * scale, (x, e.jacobian, r.jacobian)
        # the phase times are the stance and flight durations of the SLIP engine
        assert abs(e.times[1] - r.flight.t) < tol
        assert max(abs(v) for v in e.event_residuals) < mpmath.mpf(10) ** -(dps - 1)
    return e, r


@pytest.mark.parametrize("k", [sp.Rational(1, 2), sp.Integer(1)], ids=["k=1/2", "k=1"])
@pytest.mark.parametrize("x", POINTS_2D, ids=lambda x: ",".join(x))
def test_slip2d_view_R_and_DR_equal_the_slip_engine(k, x):
    _agree(V2, M2, rhex(14, k, sp.pi), x)


@pytest.mark.parametrize("x", POINTS_3D, ids=lambda x: ",".join(x))
def test_slip3d_view_R_and_DR_equal_the_slip_engine_policy_52(x):
    _agree(V3, M3, P52, x)


def test_compiled_policy_and_policy_give_the_same_map():
    """The CompiledPolicy of the SLIP's policy compiler (its bound expression) binds the view too."""
    pol = rhex(14, sp.Rational(1, 2), sp.pi)
    x = POINTS_2D[1]
    a = HybridMap(V2, dps=20, policy=pol)(x).x
    b = HybridMap(V2, dps=20, policy=compile_policy(M2, pol))(x).x
    c = HybridMap(V2, dps=20, policy={"phi": pol})(x).x
    assert a == b == c


def test_view_fixed_point_equals_find_fixed_point_49():
    """(49) k = 1 at the paper's E0 = 2.1, gamma = 13, omega = 14: Newton of the generic engine from a
    rough start vs the SLIP engine's symmetric fixed point from its own scan of symmetric orbits."""
    pol = rhex(14, 1, sp.pi)
    ref = find_fixed_point(M2, pol, dps=DPS)
    (hp,) = fixed_points(V2, dps=DPS, policy=pol, guess=("0.88", "-0.08"))
    with mpmath.workdps(DPS):
        tol = mpmath.mpf(10) ** -(DPS - 3)
        assert _max_diff(hp.x, ref.x) < tol
        assert hp.residual <= mpmath.mpf(10) ** -DPS
        assert _max_mat_diff(hp.jacobian, ref.jacobian) < tol * 10
        assert abs(hp.det - ref.det) < tol * 10
        ea = sorted(hp.eigenvalues, key=lambda v: (float(v.real), float(v.imag)))
        eb = sorted(ref.eigenvalues, key=lambda v: (float(v.real), float(v.imag)))
        assert max(abs(a - b) for a, b in zip(ea, eb)) < mpmath.mpf(10) ** -(DPS - 6)
    assert hp.stability == ref.stability


@pytest.mark.parametrize("view, policy, x", [(V2, rhex(14, sp.Rational(1, 2), sp.pi), POINTS_2D[0]),
                                              (V3, P52, POINTS_3D[1])], ids=["slip2d-49", "slip3d-52"])
def test_view_variational_jacobian_equals_finite_differences(view, policy, x):
    """DP from the variational equations and the event-time corrections vs central differences of P
    itself (dps 40, step 1e-12: truncation ~1e-24, rounding ~1e-28)."""
    dps = 40
    P = HybridMap(view, dps=dps, policy=policy)
    J = P(x, jacobian=True).jacobian
    with mpmath.workdps(dps):
        h = mpmath.mpf(10) ** -12
        x0 = [mpmath.mpf(v) for v in x]
        for j in range(len(x0)):
            up = list(x0)
            dn = list(x0)
            up[j] += h
            dn[j] -= h
            fu, fd = P(up).x, P(dn).x
            for i in range(len(x0)):
                fdij = (fu[i] - fd[i]) / (2 * h)
                assert abs(fdij - J[i, j]) < mpmath.mpf(10) ** -18 * max(1, abs(J[i, j])), (i, j, fdij, J[i, j])


def test_policy_binding_refusals():
    with pytest.raises(InvalidParameter, match="policy variables"):
        HybridMap(V2, dps=20)
    with pytest.raises(InvalidParameter, match="a policy for the variable 'phi'"):
        _legs(V2)  # the legs of an unbound model (as a caller of the private helper would build them)
    with pytest.raises(InvalidParameter, match="no policy variables"):
        HybridMap(_no_policy_model(), dps=20, policy=rhex(14, 1, sp.pi))
    with pytest.raises(InvalidParameter, match="active_after"):
        HybridMap(V2, dps=20, policy=leg_retraction(2, 14))
    cp = CallablePolicy(lambda t, x: 14 * t, lambda t, x: 14, lambda t, x: (0, 0))
    with pytest.raises(InvalidParameter, match="CallablePolicy"):
        HybridMap(V2, dps=20, policy=compile_policy(M2, cp))
    with pytest.raises(InvalidParameter, match="policy variable of model"):
        HybridMap(V2, dps=20, policy={"psi": rhex(14, 1, sp.pi)})
    with pytest.raises(InvalidPolicy, match="unknown variables"):  # a pitch variable on the 2DoF view
        HybridMap(V2, dps=20, policy=Policy.from_string("14*t + theta0 + pi"))
    with pytest.raises(InvalidPolicy, match="no value"):
        HybridMap(V2, dps=20, policy=Policy(sp.Symbol("w", real=True) * sp.Symbol("t", real=True) + sp.pi))


# ----------------------------------------------------------------------------- not a SLIP: the threshold oscillator
Q, P_, QS, PS, Q0, S = real_symbols(["q", "p", "qs", "ps", "q0", "s"])
T = FLOW_TIME


def _oscillator_closed_memory():
    """The Section-2 oscillator (k = 1, c0 = 3/5, c1 = 1/2) with its memory variables q0, s and the
    closed-form flow of its harmonic field declared: a closed-form phase without a policy."""
    flow = (Q * sp.cos(T) + P_ * sp.sin(T), -Q * sp.sin(T) + P_ * sp.cos(T), Q0, S + T)
    ph = Phase("oscillator", (Q, P_, Q0, S), (P_, -Q, sp.Integer(0), sp.Integer(1)), flow=flow)
    guard = Guard("threshold", Q + Q0 - sp.Rational(3, 5) - S / 2, -1)
    sec = Section("start", (QS, PS), (QS, PS, QS, sp.Integer(0)), (Q, -P_))
    return HybridModel(name="osc-closed", parameters=(), phases=(ph,), cycle=(Transition("oscillator", guard, t_max=12),),
                       sections=(sec,))


def _oscillator_policy():
    """The same oscillator on (q, p) alone: the threshold q = phi(t, q0) a policy variable."""
    flow = (Q * sp.cos(T) + P_ * sp.sin(T), -Q * sp.sin(T) + P_ * sp.cos(T))
    ph = Phase("oscillator", (Q, P_), (P_, -Q), flow=flow)
    guard = Guard("threshold", Q - sp.Symbol("phi", real=True), -1, policy="phi")
    sec = Section("start", (QS, PS), (QS, PS), (Q, -P_))
    return HybridModel(name="osc-policy", parameters=(), phases=(ph,), cycle=(Transition("oscillator", guard, t_max=12),),
                       sections=(sec,))


@pytest.mark.parametrize("x", [("0.9", "0.1"), ("0.7", "-0.3")], ids=lambda x: ",".join(x))
def test_oscillator_integrated_closed_form_and_policy_routes_agree(x):
    """Three routes to the oscillator's map: Taylor integration with memory variables (the built-in
    model), the declared closed-form flow with the same memory variables, and the closed-form flow
    on (q, p) with the threshold as a policy phi(t, q0) = c0 + c1 t - k q0."""
    dps = 30
    ref = HybridMap(threshold_oscillator(), dps=dps)(x, jacobian=True)
    closed = HybridMap(_oscillator_closed_memory(), dps=dps)(x, jacobian=True)
    pol = Policy(sp.Rational(3, 5) + T / 2 - Q0, name="threshold policy")
    viapol = HybridMap(_oscillator_policy(), dps=dps, policy=pol)(x, jacobian=True)
    with mpmath.workdps(dps):
        tol = mpmath.mpf(10) ** -(dps - 3)
        for e in (closed, viapol):
            assert _max_diff(e.x, ref.x) < tol
            assert _max_mat_diff(e.jacobian, ref.jacobian) < tol * 10
            assert abs(e.times[0] - ref.times[0]) < tol
        # the event time independently: q(t) = q0 cos t + p0 sin t = c0 + c1 t - q0, by mpmath.findroot
        q0, p0 = (mpmath.mpf(v) for v in x)
        te = mpmath.findroot(lambda t: q0 * mpmath.cos(t) + p0 * mpmath.sin(t) - mpmath.mpf(3) / 5 - t / 2 + q0,
                             ref.times[0])
        assert abs(te - viapol.times[0]) < tol


# ----------------------------------------------------------------------------- both engines, anywhere on the section
_MAPS: dict = {}


def _pair(k):
    if k not in _MAPS:
        pol = rhex(14, k, sp.pi)
        _MAPS[k] = (HybridMap(V2, dps=20, policy=pol), ReturnMap(M2, pol, dps=20))
    return _MAPS[k]


@given(k=st.sampled_from([sp.Rational(1, 2), sp.Integer(1), sp.Integer(2)]),
       z=st.decimals("0.3", "0.999", places=4), zd=st.decimals("-1.5", "1.5", places=4))
@example(k=sp.Rational(1, 2), z=Decimal("0.8328"), zd=Decimal("-1.4937"))  # touchdown only after the COM hit the ground
@example(k=sp.Rational(1, 2), z=Decimal("0.4629"), zd=Decimal("-0.8074"))  # z reaches 0 during stance
def test_view_and_slip_engine_agree_or_both_refuse(k, z, zd):
    """Over the section (z, zd) in [0.3, 0.999] x [-1.5, 1.5]: both engines give the same R (dps 20),
    or both refuse the point (a fall, a stance that does not start, a toe below ground, ...).  The
    examples are points where the view without its domain z > 0 gave a number the SLIP engine
    refuses."""
    H, R = _pair(k)
    x = (str(z), str(zd))
    try:
        a = H(x).x
    except SymfactorError:
        a = None
    try:
        b = R.R(x).x
    except SymfactorError:
        b = None
    assert (a is None) == (b is None), (x, a, b)
    if a is not None:
        with mpmath.workdps(20):
            assert _max_diff(a, b) < mpmath.mpf(10) ** -17


# ----------------------------------------------------------------------------- a user's TOML SLIP
_TOML_SLIP = """
name = "slip2d-toml"
[parameters.gamma]
default = "13"
positive = true
[parameters.E0]
default = "21/10"
positive = true

[[phases]]
name = "stance"
positions = ["y", "z"]
velocities = ["yd", "zd"]
energy = "(yd^2 + zd^2)/2 + z + gamma/2*(sqrt(y^2 + z^2) - 1)^2"
domain = ["z"]

[[phases]]
name = "flight"
state = ["y", "z", "yd", "zd"]
field = ["yd", "zd", "0", "-1"]
flow = ["y + yd*t", "z + zd*t - t^2/2", "yd", "zd - t"]
domain = ["z"]

[[cycle]]
phase = "stance"
guard = "y^2 + z^2 - 1"
direction = 1
target = "flight"

[[cycle]]
phase = "flight"
guard = "z - cos(phi)"
policy = "phi"
direction = -1

[[sections]]
name = "touchdown"
coordinates = ["zt", "zdt"]
sigma = ["-sqrt(1 - zt^2)", "zt", "sqrt(2*(E0 - zt) - zdt^2)", "zdt"]
pi = ["z", "zd"]
"""


def test_toml_slip_with_policy_equals_the_slip_engine():
    """A SLIP written by a user as TOML (stance field derived from its energy, flight flow and the
    domain z > 0 declared, the leg angle a policy variable) in the general engine equals slip2d in
    the SLIP engine, R and DR, for (49) k = 1."""
    from symfactor.symbolic.models.model_file import model_from_toml

    from symfactor.symbolic.models.model_file import ModelFileError

    model = model_from_toml(_TOML_SLIP)
    assert [ph.domain for ph in model.phases] == [(sp.Symbol("z", real=True),)] * 2
    with pytest.raises(ModelFileError, match=r"phases\[1\]\.domain"):
        model_from_toml(_TOML_SLIP.replace('domain = ["z"]\n\n[[cycle]]', 'domain = "z"\n\n[[cycle]]'))
    with pytest.raises(ModelFileError, match="unknown name"):
        model_from_toml(_TOML_SLIP.replace('domain = ["z"]\n\n[[cycle]]', 'domain = ["w"]\n\n[[cycle]]'))
    pol = rhex(14, 1, sp.pi)
    x = POINTS_2D[1]
    e = HybridMap(model, dps=DPS, policy=pol)(x, jacobian=True)
    r = ReturnMap(M2, pol, dps=DPS).R(x, jacobian=True)
    with mpmath.workdps(DPS):
        tol = mpmath.mpf(10) ** -(DPS - 3)
        assert _max_diff(e.x, r.x) < tol
        assert _max_mat_diff(e.jacobian, r.jacobian) < tol * 10


def test_view_fixed_point_equals_find_fixed_point_52():
    """slip3d with (52): the generic engine's Newton from a rounded start vs the SLIP engine's fixed point
    (dps 20; the Fig. 5 point of tests/test_numeric_fixed_point.py, singular and asymptotically stable)."""
    dps = 20
    ref = find_fixed_point(M3, P52, guess=POINTS_3D[0], dps=dps)
    (hp,) = fixed_points(V3, dps=dps, policy=P52, guess=("0.87", "0", "-0.13", "-0.02"))
    with mpmath.workdps(dps):
        tol = mpmath.mpf(10) ** -(dps - 3)
        assert _max_diff(hp.x, ref.x) < tol
        assert _max_mat_diff(hp.jacobian, ref.jacobian) < tol * 10
        assert abs(hp.det - ref.det) < tol * 10
    assert hp.stability == ref.stability == "asymptotically stable" and hp.singular == ref.singular is True
