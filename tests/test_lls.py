"""The Lateral Leg Spring through the generic engine: gaits, precision, Jacobians, invariants, mirror."""

import json

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings, strategies as st
from scipy.integrate import solve_ivp

from symfactor.numeric.events import flow_to_guard
from symfactor.numeric.hybrid_fixed_point import fixed_points
from symfactor.numeric.hybrid_map import HybridMap, _legs
from symfactor.numeric.taylor import mpfr_context, prec_bits, to_mpf, to_mpfr
from symfactor.proofs.cli import main
from symfactor.symbolic.models.lls import LLS_STATE, lls, lls_lagrangian

MODEL = lls()
x, y, theta, xd, yd, thetad = LLS_STATE


@pytest.fixture(scope="module")
def gaits_cli():
    import io
    from contextlib import redirect_stdout

    buf = io.StringIO()
    with redirect_stdout(buf):
        assert main(["fixed-point", "--model", "lls", "--all", "--json", "--dps", "20"]) == 0
    return json.loads(buf.getvalue())


def test_cli_all_returns_every_gait_with_the_contract_keys(gaits_cli):
    keys = {"x", "coordinates", "residual", "iterations", "eigenvalues", "det", "stability", "symmetric", "dps"}
    assert len(gaits_cli) >= 2
    for g in gaits_cli:
        assert keys <= set(g) and g["coordinates"] == ["delta", "omega"] and g["dps"] == 20
    assert {g["stability"] for g in gaits_cli} == {"asymptotically stable", "unstable"}


def test_dps20_and_dps40_agree_to_18_digits(gaits_cli):
    for g in gaits_cli:
        (fp40,) = fixed_points(MODEL, dps=40, guess=[v[:6] for v in g["x"]])
        with mpmath.workdps(40):
            for a, b in zip(g["x"], fp40.x):
                assert abs(mpmath.mpf(a) - b) <= mpmath.mpf(10) ** -18 * max(1, abs(b))
            for (re, _im), lam in zip(sorted(g["eigenvalues"], key=lambda e: float(e[0])),
                                      sorted(fp40.eigenvalues, key=lambda e: float(mpmath.re(e)))):
                assert abs(mpmath.mpf(re) - mpmath.re(lam)) <= mpmath.mpf(10) ** -16


def test_variational_and_finite_difference_jacobians_agree():
    P = HybridMap(MODEL, dps=40)
    x0 = [mpmath.mpf("-0.21"), mpmath.mpf("2.3")]
    J = P(x0, jacobian=True).jacobian
    with mpmath.workdps(40):
        h = mpmath.mpf(10) ** -12
        for j in range(2):
            xp, xm = list(x0), list(x0)
            xp[j] += h
            xm[j] -= h
            col = [(a - b) / (2 * h) for a, b in zip(P(xp).x, P(xm).x)]
            for i in range(2):
                assert abs(J[i, j] - col[i]) <= mpmath.mpf(10) ** -18 * max(1, abs(J[i, j]))


def test_full_section_has_the_extra_eigenvalue_one(gaits_cli):
    g = min(gaits_cli, key=lambda g: float(g["residual"]) if g["stability"] != "unstable" else 1)
    with mpmath.workdps(30):
        dl, om = (mpmath.mpf(v) for v in g["x"])
        vals = {k: mpmath.mpf(int(v.p)) / int(v.q) for k, v in MODEL.values.items() if v.is_Rational}
        v = mpmath.sqrt((2 * vals["E"] - vals["I"] * om**2) / vals["m"])
    ev = HybridMap(MODEL, "full", dps=30)([v, dl, om], jacobian=True)
    with mpmath.workdps(30):
        E, _ = mpmath.eig(ev.jacobian)
        assert min(abs(e - 1) for e in E) < mpmath.mpf(10) ** -20
        rest = sorted((mpmath.re(e) for e in E if abs(e - 1) > mpmath.mpf("1e-5")), key=float)
        ref = sorted((mpmath.mpf(e[0]) for e in g["eigenvalues"]), key=float)
        for a, b in zip(rest, ref):
            assert abs(a - b) < mpmath.mpf(10) ** -15


def _stance(model, state, dps=30):
    leg = _legs(model)[0]
    with mpfr_context(prec_bits(dps)):
        t, s, _ = flow_to_guard(leg.tape, 6, [to_mpfr(v) for v in state], +1, dps, t_max=leg.t_max)
        with mpmath.workdps(dps):
            return to_mpf(t), [to_mpf(v) for v in s[:6]]


def _touchdown(model, dl, om, dps=30):
    P = HybridMap(model, dps=dps)
    with mpfr_context(prec_bits(dps)):
        vals = P._sigma([to_mpfr(dl), to_mpfr(om)])
        with mpmath.workdps(dps):
            return [to_mpf(v) for v in vals]


touchdowns = st.tuples(st.decimals("-0.6", "0.4", places=3), st.decimals("-8", "8", places=2))


@settings(max_examples=8)
@given(touchdowns)
def test_energy_and_angular_momentum_about_the_foot_are_conserved(td):
    ph = MODEL.phases[0]
    E = sp.lambdify(ph.state, MODEL.bind(ph.invariants["energy"]), "mpmath")
    J = sp.lambdify(ph.state, MODEL.bind(ph.invariants["angular momentum about the foot"]), "mpmath")
    x0 = _touchdown(MODEL, str(td[0]), str(td[1]))
    _t, x1 = _stance(MODEL, x0)
    with mpmath.workdps(30):
        assert abs(E(*x1) - E(*x0)) <= mpmath.mpf(10) ** -26 * abs(E(*x0))
        assert abs(J(*x1) - J(*x0)) <= mpmath.mpf(10) ** -26 * max(abs(J(*x0)), mpmath.mpf(10) ** -8)
        assert abs(E(*x0) - mpmath.mpf(1) / 12800) <= mpmath.mpf(10) ** -26  # Sigma puts the state at energy E


@settings(max_examples=6)
@given(touchdowns)
def test_mirror_symmetry_of_the_stance(td):
    """The mirror x -> -x, theta -> -theta maps the stance orbit of a left foot onto a stance orbit."""
    x0 = _touchdown(MODEL, str(td[0]), str(td[1]))
    mirror = lambda s: [-s[0], s[1], -s[2], -s[3], s[4], -s[5]]  # noqa: E731
    t1, x1 = _stance(MODEL, x0)
    with mpmath.workdps(30):  # mpf negation rounds to the context precision
        xm = mirror(x0)
    t2, x2 = _stance(MODEL, xm)
    with mpmath.workdps(30):
        assert abs(t1 - t2) < mpmath.mpf(10) ** -26
        assert max(abs(a - b) for a, b in zip(mirror(x1), x2)) < mpmath.mpf(10) ** -24


def test_liftoff_against_an_independent_scipy_integration():
    ph = MODEL.phases[0]
    f = sp.lambdify(ph.state, [MODEL.bind(e) for e in ph.field], "numpy")
    g = sp.lambdify(ph.state, MODEL.bind(MODEL.cycle[0].guard.function), "numpy")
    x0 = _touchdown(MODEL, "-0.2", "1.5")
    t_ref, x_ref = _stance(MODEL, x0)
    ev = lambda t, s: g(*s)  # noqa: E731
    ev.direction, ev.terminal = 1, True
    sol = solve_ivp(lambda t, s: f(*s), (1e-9, 1.0), [float(v) for v in x0], method="DOP853", events=ev,
                    rtol=1e-12, atol=1e-15, first_step=1e-9)
    assert abs(sol.t_events[0][0] - float(t_ref)) < 1e-9
    assert np.allclose(sol.y_events[0][0], [float(v) for v in x_ref], rtol=1e-8, atol=1e-12)


def test_stance_field_is_newtons_law_for_the_leg_force():
    """Euler-Lagrange vs Newton-Euler: F = -k (eta - eta0) (h - f)/eta, torque (h - c) x F."""
    L, eta = lls_lagrangian()
    k, d, m, I = (sp.Symbol(n, real=True) for n in ("k", "d", "m", "I"))
    eta0 = sp.Symbol("eta0", real=True)
    h = sp.Matrix([x + d * sp.sin(theta), y + d * sp.cos(theta)])
    F = -k * (eta - eta0) * h / eta
    r = h - sp.Matrix([x, y])
    torque_cw = -(r[0] * F[1] - r[1] * F[0])  # theta is clockwise
    field = MODEL.phases[0].field
    for a, b in zip(field[3:], [F[0] / m, F[1] / m, torque_cw / I]):
        assert sp.simplify(a - b) == 0


def test_reversors_are_decided_and_the_fore_aft_one_needs_d_zero():
    holds = {r.name: r.holds for r in MODEL.verified_reversors()}
    assert holds == {"velocity reversal": True, "mirror reversal": True, "fore-aft reversal": False,
                     "left-right mirror": True}
    holds0 = {r.name: r.holds for r in lls(d=0).verified_reversors()}
    assert holds0["fore-aft reversal"] is True


def test_bad_parameter_exits_2_with_one_line(capsys):
    assert main(["fixed-point", "--model", "lls", "--param", "d=1", "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'d'" in err[0]


def test_param_named_like_a_constant_is_a_model_parameter(capsys):
    """The LLS energy is called E (Euler's number in the expression language): --param E=... sets it."""
    assert main(["fixed-point", "--model", "lls", "--param", "E=1/6400", "--param", "beta=4/5",
                 "--guess=-0.18,1.96", "--json", "--dps", "15"]) == 0
    g = json.loads(capsys.readouterr().out)
    assert float(g["residual"]) < 1e-15 and g["dps"] == 15
    (fp,) = fixed_points(lls(E=sp.Rational(1, 6400), beta=sp.Rational(4, 5)), dps=20, guess=g["x"])  # same gait, dps 20
    assert abs(float(fp.x[1]) - float(g["x"][1])) < 1e-13
    assert main(["fixed-point", "--model", "lls", "--param", "gamma=1", "--json"]) == 2


def test_orbit_command_converges_to_the_stable_gait(gaits_cli, capsys):
    """Iterating P (orbit) confirms the linear classification of the stable gait, and the ratio of
    successive deviations tends to its dominant eigenvalue."""
    stable = next(g for g in gaits_cli if g["stability"] == "asymptotically stable")
    assert main(["orbit", "--model", "lls", "--x0=-0.2,1.0", "--strides", "40", "--dps", "20", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["status"] == "ok" and len(obj["points"]) == 41
    with mpmath.workdps(20):
        xs = [mpmath.mpf(v) for v in stable["x"]]
        dev = [max(abs(mpmath.mpf(a) - b) for a, b in zip(p, xs)) for p in obj["points"]]
        lam = max(abs(mpmath.mpf(e[0])) for e in stable["eigenvalues"])
        assert dev[-1] < dev[0] * mpmath.mpf(10) ** -6
        assert abs(dev[-1] / dev[-2] - lam) < mpmath.mpf("0.02")
