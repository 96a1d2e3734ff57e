"""Ball-arithmetic proofs for any HybridModel (numeric/ball/hybrid_{flow,map,proof}.py, issue 12 + 10).

Independent routes: the proved boxes and eigenvalue enclosures (dps 30, Arb) must contain the
fixed point, the eigenvalues and the stance time computed by the MPFR engine
(numeric/hybrid_fixed_point.py) at dps 60; the two-phase SLIP written as a TOML model must
contain the fixed point of the SLIP's own engine (numeric/fixed_point.py).  Honesty: a shifted
box, a wrongly claimed class, a weakened remainder and a start not proved on its guard all fail;
the undamped oscillator (a curve of fixed points, eigenvalue 1) is not proved unique.
"""

import json
from pathlib import Path

import mpmath
import pytest
from flint import acb, arb

from symfactor.numeric.ball import prove_fixed_point, prove_hybrid_fixed_point, to_ball, workprec
from symfactor.numeric.ball.arith import BallError
from symfactor.numeric.ball.hybrid_flow import flow_to_guard
from symfactor.numeric.ball.hybrid_map import BallHybridMap
from symfactor.numeric.hybrid_fixed_point import fixed_points
from symfactor.proofs.cli import main
from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models.lls import lls
from symfactor.symbolic.models.model_file import load_model_file
from symfactor.symbolic.models.oscillator import threshold_oscillator

DATA = Path(__file__).parent / "data"
#: starting points of the MPFR Newton (6 digits; the Newton does the rest) and the class to prove
GAITS = {"A": (("-0.179346", "1.364177"), "asymptotically stable"),
         "B": (("-0.760639", "5.155379"), "unstable")}


@pytest.fixture(scope="module")
def lls_gait():
    cache = {}

    def get(name):
        if name not in cache:
            guess, _ = GAITS[name]
            proof = prove_hybrid_fixed_point(lls(), guess=list(guess), dps=30)
            # the MPFR engine at twice the digits (Newton from the box centre, its own dps-60 residual)
            (ref,) = fixed_points(lls(), dps=60, guess=list(proof.center))
            cache[name] = (proof, ref)
        return cache[name]

    return get


def _contains(ball_or_acb, value) -> bool:
    with workprec(400):
        if isinstance(ball_or_acb, acb):
            return ball_or_acb.contains(acb(to_ball(mpmath.re(value)), to_ball(mpmath.im(value))))
        return ball_or_acb.contains(to_ball(value))


@pytest.mark.parametrize("name", ["A", "B"])
def test_lls_gait_is_proved_and_contains_the_dps60_mpfr_fixed_point(lls_gait, name):
    proof, ref = lls_gait(name)
    assert proof.verdict == "proved" and proof.existence, proof.reason
    assert proof.stability == GAITS[name][1]
    assert float(proof.radius) <= 1e-20 and proof.dps == 30
    assert ref.dps == 60 and ref.residual < mpmath.mpf(10) ** -55
    with workprec(400):
        box = [arb(c, proof.radius) for c in proof.center]
        assert all(_contains(b, x) for b, x in zip(box, ref.x)), (proof.center, ref.x)
        assert len(proof.eigenvalues) == 2
        for lam in ref.eigenvalues:  # each dps-60 eigenvalue in exactly one enclosure
            assert sum(_contains(e, lam) for e in proof.eigenvalues) == 1, (lam, proof.eigenvalues)
        assert _contains(proof.det, ref.det)
    # the stance (event) time at the centre encloses the dps-60 MPFR stance time
    t_mid, t_rad = proof.details["event_times"][0]
    with workprec(400):
        assert arb(t_mid, float(t_rad) * 2 + 1e-29).contains(to_ball(ref.times[0]))
    assert proof.details["starts_on_guard"] == [True]  # g(Sigma(c)) = 0 proved symbolically
    d = proof.to_dict("lls")
    for key in ("id", "model", "policy", "params", "statement", "verdict", "box", "eigenvalue_enclosures",
                "stability", "reason", "seconds"):
        assert key in d
    json.dumps(d)


def test_prove_fixed_point_dispatches_a_hybrid_model(lls_gait):
    proof, ref = lls_gait("A")
    again = prove_fixed_point(lls(), center=proof.center, dps=30)
    assert again.verdict == "proved" and again.stability == proof.stability
    with pytest.raises(InvalidParameter):
        prove_fixed_point(lls(), "not a policy")


def test_honesty_shifted_box_fails(lls_gait):
    proof, _ = lls_gait("A")
    with workprec(200):
        c = [arb(v) for v in proof.center]
        shifted = [c[0] + 8 * proof.radius, c[1]]  # the fixed point is 8 radii away: outside the box
    p = prove_hybrid_fixed_point(lls(), center=shifted, dps=30)
    assert p.verdict == "not proved" and not p.existence
    assert "Krawczyk" in p.reason and p.details["krawczyk_offset"] > 1


def test_honesty_wrong_claim_fails(lls_gait):
    proof, _ = lls_gait("A")
    p = prove_hybrid_fixed_point(lls(), center=proof.center, dps=30, claim="unstable")
    assert p.verdict == "not proved" and p.existence and p.stability == "asymptotically stable"
    assert "not the claimed" in p.reason


def test_honesty_weakened_remainder_fails(lls_gait):
    proof, _ = lls_gait("A")
    """Every Taylor remainder ball inflated 1e6-fold (still rigorous, but DP(X) about 1e13 times wider):
    K(X) no longer fits in X."""
    p = prove_hybrid_fixed_point(lls(), center=proof.center, dps=30, remainder_factor=10 ** 6)
    assert p.verdict == "not proved" and not p.existence, p.reason
    assert "Krawczyk" in p.reason and p.details["krawczyk_contraction"] > 1


def test_start_on_the_guard_is_not_assumed(lls_gait):
    """From the same touchdown ball, the flow refuses to start when the t = 0 root is not proved
    excluded (start_on_guard=False: the guard's sign at the start contains 0)."""
    proof, _ = lls_gait("A")
    bm = BallHybridMap(lls(), prec=100)
    leg = bm._legs[0]
    with workprec(100):
        x0 = [row[0] for row in bm._sigma(*[arb(v) for v in proof.center])]
        with pytest.raises(BallError, match="start before the guard"):
            flow_to_guard(leg.bt, leg.bt_var, leg.event, leg.field, x0, prec=100, order=30, start_on_guard=False)
        fl = flow_to_guard(leg.bt, leg.bt_var, leg.event, leg.field, x0, prec=100, order=30, start_on_guard=True)
        assert fl.newton_contracted and fl.t > 0


def test_lls_stance_flow_enclosure_contains_mpmath_odefun():
    """The validated flow of the LLS stance field (its Taylor tape on balls, 100 bits) from a touchdown
    state to t = 2^-7 contains mpmath.odefun's value (the SymPy field lambdified to mpmath, 36 digits)."""
    import sympy as sp

    from symfactor.numeric.ball.hybrid_flow import validated_flow

    model = lls()
    bm = BallHybridMap(model, prec=100)
    leg = bm._legs[0]
    field = sp.lambdify(list(model.first_phase.state), [model.bind(e) for e in model.first_phase.field], "mpmath")
    sigma = sp.lambdify(list(model.section().coordinates), [model.bind(e) for e in model.section().sigma], "mpmath")
    c = ["-0.179346155063", "1.364177114273"]
    with workprec(100):
        x0 = [row[0] for row in bm._sigma(*[arb(v) for v in c])]
        _t, xs, steps, _ = validated_flow(leg.bt, 6, x0, 100, 25, t_end=arb(2) ** -7)
    assert steps >= 2 and max(float(v.rad()) for v in xs) < 1e-25
    with mpmath.workdps(36):
        y = mpmath.odefun(lambda t, u: field(*u), 0, sigma(*[mpmath.mpf(v) for v in c]))(mpmath.mpf(2) ** -7)
        assert all(_contains(b, v) for b, v in zip(xs, y)), [(b.str(30), v) for b, v in zip(xs, y)]


def test_toml_slip_two_phases_contains_the_slip_engine_fixed_point():
    """slip2d.toml (stance + flight phases, reset, flight guard not at its start) at k = 1/2 against
    the SLIP's own MPFR engine and policy (49)."""
    from symfactor.numeric.fixed_point import find_fixed_point
    from symfactor.symbolic.models import slip2d
    from symfactor.symbolic.policy import rhex

    model = load_model_file(DATA / "slip2d.toml").with_params(kk="1/2")
    proof = prove_hybrid_fixed_point(model, guess=["0.8759", "-0.0852"], dps=30)
    assert proof.verdict == "proved", proof.reason
    assert proof.details["starts_on_guard"] == [True, False]
    ref = find_fixed_point(slip2d(), rhex(omega=14, k="1/2", alpha_A="pi"), dps=30)
    assert proof.stability == ref.stability == "asymptotically stable"
    with workprec(300):
        assert all(arb(c, proof.radius).contains(to_ball(x)) for c, x in zip(proof.center, ref.x))


def test_oscillator_curve_of_fixed_points_is_not_proved_unique():
    """Undamped, unsheared threshold oscillator: the fixed points form a curve (an eigenvalue 1), so
    no box isolates one; the proof must fail at Krawczyk, with 1 inside an eigenvalue enclosure."""
    p = prove_hybrid_fixed_point(threshold_oscillator(), guess=["0.5", "0.3"], dps=30)
    assert p.verdict == "not proved" and not p.existence and "Krawczyk" in p.reason
    assert p.details["starts_on_guard"] == [False]
    assert any(e.real.contains(1) or abs(e.real - 1) < arb("1e-15") for e in p.eigenvalues)


def test_cli_prove_model_lls(capsys, lls_gait):
    proof, _ = lls_gait("A")
    assert main(["prove", "--model", "lls", "--guess=-0.179346,1.364177", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    (p,) = obj["proofs"]
    assert p["verdict"] == "proved" and p["stability"] == "asymptotically stable" and p["id"] == "lls.energy"
    assert p["box"]["center"] == list(proof.center)
    assert obj["summary"]["proved"] == 1


@pytest.mark.parametrize("argv, needle", [
    (["--guess", "1,2,3"], "--guess"),
    (["--policy", "t"], "--policy"),
    (["--section", "nope"], "--section"),
    (["--param", "k=-1", "--guess=-0.17,1.36"], "k"),
    (["--only", "fig3a.*"], "--only"),
])
def test_cli_prove_model_bad_input_is_one_line_exit_2(capsys, argv, needle):
    assert main(["prove", "--model", "lls", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err and "Traceback" not in err


def test_integer_power_of_a_ball_centred_at_zero_is_finite():
    """python-flint's ``arb ** 3`` is nan for a ball with midpoint exactly 0; the compiled power is a
    ball containing every value (the hardening-spring field (r - 1)^3 at liftoff, r = 1)."""
    import sympy as sp

    from symfactor.numeric.ball.arith import compile_expr

    x = sp.Symbol("x", real=True)
    with workprec(80):
        for expr, lo, hi in (((x - 1) ** 3, -1e-30, 1e-30), ((x - 1) ** 4, 0, 1e-40)):
            v = compile_expr(expr, [x])(arb(1, arb(10) ** -10))
            assert v.is_finite() and v.contains(arb(lo)) and v.contains(arb(hi)), (expr, v)
