"""Fixed-point proofs (numeric/ball/proof.py, krawczyk.py, return_map.py, flight.py; proofs/prove.py).

Independent routes: the MPFR engine at dps 60 (find_fixed_point, ReturnMap) must lie inside the
ball enclosures; the honesty tests break one hypothesis each and require "not proved":
a false stability claim (k = 2 claimed stable), a box shifted off the fixed point, and a
weakened (inflated) Taylor remainder bound.
"""

import json

import mpmath
import pytest
import sympy as sp
from flint import arb
from mpmath import mp

from symfactor.numeric.ball.arith import to_ball, workprec
from symfactor.numeric.ball.proof import prove_fixed_point
from symfactor.numeric.ball.return_map import BallReturnMap
from symfactor.numeric.fixed_point import find_fixed_point
from symfactor.numeric.return_map import ReturnMap
from symfactor.proofs.cli import main
from symfactor.symbolic.models import slip2d
from symfactor.symbolic.policy import rhex


def _pol(k):
    return rhex(14, sp.Rational(k), sp.pi)


@pytest.fixture(scope="module")
def centre_half():
    return find_fixed_point(slip2d(), _pol("1/2"), dps=30).x


@pytest.fixture(scope="module")
def proof_half(centre_half):
    return prove_fixed_point(slip2d(), _pol("1/2"), dps=30, center=centre_half, claim="asymptotically stable",
                             keep_jacobian=True)


def test_half_is_proved_stable_and_box_contains_dps60_fixed_point(proof_half):
    p = proof_half
    assert p.verdict == "proved" and p.existence and p.stability == "asymptotically stable"
    assert float(p.radius) <= 1e-20
    ref = find_fixed_point(slip2d(), _pol("1/2"), dps=60)
    with workprec(p.prec):
        for c, v in zip(p.center, ref.x):
            assert abs(to_ball(c) - to_ball(v)) < p.radius
        for lam in ref.eigenvalues:  # MPFR eigenvalues (dps 60) inside some eigenvalue enclosure
            assert any(e.real.contains(to_ball(mpmath.re(lam))) and e.imag.contains(to_ball(mpmath.im(lam)))
                       for e in p.eigenvalues)
        # DR over the box contains the dps-60 Jacobian at the fixed point
        for i in range(2):
            for j in range(2):
                assert p.jacobian[i][j].contains(to_ball(ref.jacobian[i, j]))
    d = p.to_dict("k=1/2")
    assert set(d) >= {"id", "model", "policy", "params", "statement", "verdict", "box", "eigenvalue_enclosures",
                      "stability", "reason", "seconds"}
    json.dumps(d)


def test_R1_R2_box_enclosures_contain_dps60_values(centre_half):
    """R1, R2, R and their Jacobians over a box of radius 2^-50 contain the MPFR (dps 60) values at
    a corner of the box, computed independently."""
    brm = BallReturnMap(slip2d(), _pol("1/2"), prec=140)
    r = mpmath.mpf(2) ** -50
    with mp.workdps(70):
        corner = [mpmath.mpf(centre_half[0]) + r, mpmath.mpf(centre_half[1]) - r]
    with workprec(140):
        box = [arb(to_ball(v), to_ball(r)) for v in centre_half]
        enc = brm.R(box, jacobian=True)
    rm = ReturnMap(slip2d(), _pol("1/2"), dps=60)
    ref = rm.R(corner, jacobian=True)
    r1, r2 = ref.factors
    with workprec(140):
        for b, v in zip(enc.x, ref.x):
            assert b.contains(to_ball(v))
        for b, v in zip(enc.factors[0].x, r1.x):
            assert b.contains(to_ball(v))
        for i in range(2):
            for j in range(2):
                assert enc.jacobian[i][j].contains(to_ball(ref.jacobian[i, j]))
                assert enc.factors[0].jacobian[i][j].contains(to_ball(r1.jacobian[i, j]))
                assert enc.factors[1].jacobian[i][j].contains(to_ball(r2.jacobian[i, j]))
        assert enc.flight.t.contains(to_ball(r2.flight.t))


def test_k1_is_proved_linearly_neutral():
    p = prove_fixed_point(slip2d(), _pol("1"), dps=30)
    assert p.verdict == "proved", p.reason
    assert p.stability == "linearly neutral (elliptic)"
    d = p.details
    assert d["R2_involution"] == "proved" and d["R1_involution"] == "proved"
    with workprec(p.prec):
        # the neutral eigenvalue enclosures are e^{+-i theta}: modulus 1 within their radius
        for e in p.eigenvalues:
            assert abs(e).contains(1)
    assert "det DR(x*) = 1 exactly" in p.reason


def test_honesty_false_stability_claim_for_k2_fails():
    p = prove_fixed_point(slip2d(), _pol("2"), dps=30, claim="asymptotically stable")
    assert p.existence  # the fixed point itself is proved ...
    assert p.verdict == "not proved" and p.stability == "unstable"  # ... the claimed class is not
    assert "not the claimed" in p.reason


def test_honesty_shifted_box_fails(centre_half):
    with mp.workdps(40):
        shifted = [mpmath.mpf(centre_half[0]) + mpmath.mpf("1e-18"), mpmath.mpf(centre_half[1])]
    p = prove_fixed_point(slip2d(), _pol("1/2"), dps=30, center=shifted)
    assert p.verdict == "not proved" and not p.existence
    assert "Krawczyk" in p.reason


def test_honesty_weakened_remainder_fails(centre_half):
    """The remainder balls inflated 1e5-fold: every enclosure is still computed, but DR(X) and R(c) are
    too wide for K(X) to fit in X."""
    p = prove_fixed_point(slip2d(), _pol("1/2"), dps=30, center=centre_half, remainder_factor=10 ** 5)
    assert p.verdict == "not proved" and not p.existence
    assert "Krawczyk" in p.reason and p.details["krawczyk_contraction"] > 1


@pytest.mark.slow
def test_fig5_3dof_is_proved_stable_and_singular():
    from symfactor.proofs.prove import PAPER_GAITS, prove_gait

    obj = prove_gait(next(g for g in PAPER_GAITS if g.id == "fig5.3dof"))
    assert obj["verdict"] == "proved" and obj["stability"] == "asymptotically stable", obj["reason"]
    assert obj["details"]["singular"] and len(obj["eigenvalue_enclosures"]) == 4


def test_det_misleading_gait_is_proved_unstable():
    from symfactor.proofs.prove import PAPER_GAITS, prove_gait

    gait = next(g for g in PAPER_GAITS if g.id == "det-misleads.2dof")
    obj = prove_gait(gait)
    assert obj["verdict"] == "proved" and obj["stability"] == "unstable", obj["reason"]
    assert "< 1 and a real eigenvalue" in obj["reason"]


def test_cli_prove_json_and_out(tmp_path, capsys):
    rc = main(["prove", "--only", "fig3a.k=33/10", "--json", "--out", str(tmp_path / "o")])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert [p["id"] for p in out["proofs"]] == ["fig3a.k=33/10"]
    assert out["proofs"][0]["stability"] == "unstable" and out["summary"]["proved"] == 1
    assert json.loads((tmp_path / "o" / "proofs.json").read_text())["summary"]["total"] == 1


@pytest.mark.parametrize("argv, name", [
    (["prove", "--only", "nosuch"], "--only"),
    (["prove", "--dps", "3"], "--dps"),
    (["prove", "--guess", "0.8,0.1"], "--policy"),
    (["prove", "--policy", "omega*t", "--param", "omega=x"], "omega"),
])
def test_cli_prove_bad_input_exits_2_with_one_line(argv, name, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and name in err[0]


def test_apex_policy_user_gait_encloses_mpfr_eigenvalues():
    """Policy (44) (constant angle after apex, a user gait): proved, singular (det DR = 0 for (44)),
    and the MPFR eigenvalues at dps 50 lie in the enclosures."""
    from symfactor.symbolic.policy import constant_angle

    pol = constant_angle(sp.Rational(1, 2))
    p = prove_fixed_point(slip2d(), pol, dps=30)
    assert p.verdict == "proved" and p.stability == "unstable" and p.details["singular"], p.reason
    ref = find_fixed_point(slip2d(), pol, dps=50)
    with workprec(p.prec):
        for lam in ref.eigenvalues:
            assert any(e.real.contains(to_ball(mpmath.re(lam))) for e in p.eigenvalues)


@pytest.mark.parametrize("k, alpha", [("1/2", sp.pi), ("1", 0)])
def test_touchdown_enclosure_contains_mpfr_dps60(k, alpha):
    """Flight map enclosures vs the MPFR touchdown at dps 60, including the policy (49) with k = 1,
    alpha_A = 0 whose h2(0, x0) = 0 identically (toe on the ground at liftoff: the t = 0 root is
    divided out, and the first root after it is certified)."""
    from symfactor.numeric.ball.flight import ball_touchdown
    from symfactor.numeric.flight import touchdown

    pol = rhex(14, sp.Rational(k), alpha)
    x0 = ("0.88", "0.19")
    ref = touchdown(slip2d(), pol, x0, dps=60, jacobian=True)
    with workprec(140):
        enc = ball_touchdown(slip2d(), pol, [to_ball(v) for v in x0], jacobian=True)
        assert enc.t.contains(to_ball(ref.t)) and enc.t.rad() < arb(10) ** -35
        for i in range(2):
            assert enc.x[i].contains(to_ball(ref.x[i]))
            for j in range(2):
                assert enc.jacobian[i][j].contains(to_ball(ref.jacobian[i, j]))


def test_jacobian_pass_precision_does_not_change_the_theorem(centre_half, proof_half):
    """DR(X) enclosed at the full Arb precision (one pass) and at the default lower one: same verdict
    and class, overlapping Jacobian enclosures, the full-precision one the tighter."""
    from symfactor.numeric.ball.proof import jacobian_prec_for

    assert proof_half.details["jacobian_prec"] == jacobian_prec_for(30) < proof_half.prec
    full = prove_fixed_point(slip2d(), _pol("1/2"), dps=30, center=centre_half, claim="asymptotically stable",
                             keep_jacobian=True, jacobian_prec=proof_half.prec)
    assert (full.verdict, full.stability) == (proof_half.verdict, proof_half.stability) == ("proved", "asymptotically stable")
    with workprec(full.prec):
        for i in range(2):
            for j in range(2):
                lo, hi = proof_half.jacobian[i][j], full.jacobian[i][j]
                assert lo.overlaps(hi) and hi.rad() < lo.rad()
