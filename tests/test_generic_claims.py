"""Lemmas 1-3 and Theorem 3 for any HybridModel (proofs.generic_claims, numeric.reversed_flow).

Each verdict is compared with an independent computation written here: the SLIP flight factor in
closed form (ballistic flight, touchdown by mpmath.findroot), the LLS stance by scipy solve_ivp of
the Newton-Euler equations (not the model's Lagrangian field), the oscillator's S against the
return map's own Jacobian (P = S there).
"""

import json
from pathlib import Path

import mpmath
import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from symfactor.numeric.hybrid_fixed_point import fixed_points
from symfactor.numeric.reversed_flow import ReversedFlow, observed_variables, restart_exprs
from symfactor.proofs.cli import main
from symfactor.proofs.generic_claims import factor_claims, generic_claims
from symfactor.symbolic.models.lls import lls
from symfactor.symbolic.models.model_file import model_from_toml
from symfactor.symbolic.models.oscillator import threshold_oscillator

DATA = Path(__file__).parent / "data"
DPS = 30
REVERSORS = """
[[reversors]]
name = "G stance"
phase = "stance"
map = ["-y", "z", "yd", "-zd"]

[[reversors]]
name = "G flight"
phase = "flight"
map = ["-y", "z", "yd", "-zd", "-s", "z0"]
"""
GUESS = {"1": ["0.8772", "-0.07642"], "1/2": ["0.8759", "-0.0852"]}


def _slip(kk):
    """tests/data/slip2d.toml with the stance and flight reversors declared, at policy gain ``kk``."""
    return model_from_toml((DATA / "slip2d.toml").read_text() + REVERSORS).with_params(kk=kk)


@pytest.fixture(scope="module")
def slip():
    cache = {}

    def get(kk):
        if kk not in cache:
            model = _slip(kk)
            (fp,) = fixed_points(model, dps=DPS, guess=GUESS[kk])
            cache[kk] = (model, fp, generic_claims(model, fp))
        return cache[kk]

    return get


def _rows(claims, ref, phase, reversor=None):
    out = [r for rf, st, r in claims if rf == ref and f"phase {phase!r}" in st and (reversor is None or reversor in st)]
    assert out, (ref, phase, [(rf, st) for rf, st, _ in claims])
    return out


def _flight_S(model, z0, zd0):
    """Closed-form flight factor on (z, zd) at liftoff: touchdown time t of
    z0 + zd0 t - t^2/2 = cos(omega t + kk acos(z0) + alpha_A), then S = (z(t), -zd(t))."""
    v = {k: mpmath.mpf(sp.Rational(val).p) / sp.Rational(val).q if val.is_Rational else mpmath.mpf(sp.N(val, 40))
         for k, val in model.values.items()}

    def h(t):
        return z0 + zd0 * t - t**2 / 2 - mpmath.cos(v["omega"] * t + v["kk"] * mpmath.acos(z0) + v["alpha_A"])

    # the first downward crossing after t = 0: a coarse scan, then findroot
    ts = [mpmath.mpf(j) / 2000 for j in range(1, 4000)]
    a = next(t for t, u in zip(ts, ts[1:]) if h(t) > 0 >= h(u))
    t = mpmath.findroot(h, (a, a + mpmath.mpf(1) / 2000), solver="anderson")
    return t, (z0 + zd0 * t - t**2 / 2, -(zd0 - t))


def test_restart_and_observed_variables_of_the_slip_flight_and_the_oscillator():
    model = _slip("1")
    y, z, yd, zd, s, z0 = model.phase("flight").state
    assert restart_exprs(model, 1)[0] == (y, z, yd, zd, 0, z)
    assert restart_exprs(model, 0)[0] == model.phase("stance").state
    assert observed_variables(model, 1) == (z, zd, s, z0)
    osc = threshold_oscillator()
    q, p, q0, s = osc.phases[0].state
    assert restart_exprs(osc, 0)[0] == (q, p, q, 0)


def test_slip_k1_lemmas_and_theorem3_confirmed_on_both_phases(slip):
    model, fp, claims = slip("1")
    for phase in ("stance", "flight"):
        for ref in ("Lemma 1", "Lemma 3", "Theorem 3", "Theorem 3 (section)"):
            (r,) = _rows(claims, ref, phase)
            assert r.verdict == "confirmed", (phase, ref, r)
    assert _rows(claims, "Lemma 2", "stance")[0].verdict == "proved"
    assert _rows(claims, "Lemma 2", "flight")[0].verdict == "confirmed"
    with mpmath.workdps(DPS):
        for phase in ("stance", "flight"):
            det = mpmath.mpf(_rows(claims, "Theorem 3", phase)[0].computed_value)
            assert abs(det + 1) < 1e-20  # an orientation-reversing involution at its fixed point


@pytest.mark.parametrize("kk", ["1", "1/2"])
def test_slip_flight_factor_against_the_closed_form(slip, kk):
    """The engine's S and S o S of the flight against the closed-form flight, at the fixed point's
    liftoff and one nearby; and det DS (Theorem 3's number) against finite differences of it."""
    model, fp, claims = slip(kk)
    rev = [r for r in model.verified_reversors() if r.phase == "flight"][0]
    rf = ReversedFlow(model, 1, rev, restart_exprs(model, 1)[0], dps=DPS)
    with mpmath.workdps(DPS):
        x, _ = rf.start(fp.x)
        x2, _ = rf.start((fp.x[0], fp.x[1] + mpmath.mpf("1e-3")))
        for start in (x, x2):
            s = rf.S(start)
            t, (z1, zd1) = _flight_S(model, start[1], start[3])
            assert abs(s.time - t) < 1e-25 and abs(s.end[1] - z1) < 1e-25 and abs(s.end[3] - zd1) < 1e-25
        _, back = _flight_S(model, *_flight_S(model, x2[1], x2[3])[1])
        defect = max(abs(back[0] - x2[1]), abs(back[1] - x2[3]))
        if kk == "1":
            assert defect < 1e-25
        else:
            assert defect > 1e-6  # R2 is not an involution for k = 1/2 (Appendix A)
        # d/d(z, zd) of the closed form at the fixed point's liftoff (S restricted to the starts)
        h = mpmath.mpf("1e-12")
        cols = []
        for e in ((h, 0), (0, h)):
            up = _flight_S(model, x[1] + e[0], x[3] + e[1])[1]
            dn = _flight_S(model, x[1] - e[0], x[3] - e[1])[1]
            cols.append([(a - b) / (2 * h) for a, b in zip(up, dn)])
        det_fd = cols[0][0] * cols[1][1] - cols[1][0] * cols[0][1]
        det = mpmath.mpf(_rows(claims, "Theorem 3", "flight")[0].computed_value)
        assert abs(det - det_fd) < 1e-10, (det, det_fd)
    want = "confirmed" if kk == "1" else "refuted"
    for ref in ("Lemma 1", "Lemma 2", "Lemma 3", "Theorem 3"):
        assert _rows(claims, ref, "flight")[0].verdict == want, ref


def test_slip_k_half_refutes_the_flight_involution_but_not_the_stance(slip):
    _, _, claims = slip("1/2")
    for ref in ("Lemma 1", "Lemma 3", "Theorem 3"):
        assert _rows(claims, ref, "stance")[0].verdict == "confirmed"
    r = _rows(claims, "Lemma 1", "flight")[0]
    assert r.verdict == "refuted" and float(r.abs_difference) > 1e-6
    assert abs(abs(float(_rows(claims, "Theorem 3", "flight")[0].computed_value)) - 1) > 1e-3


# ----------------------------------------------------------------------------- LLS
def _lls_rhs(d, m=0.0025, I=2.04e-7, eta0=0.01, k=3.5):
    """Newton-Euler stance equations, foot at the origin (force along the leg, clockwise torque)."""
    def rhs(_t, u):
        x, y, th, xd, yd, thd = u
        h = np.array([x + d * np.sin(th), y + d * np.cos(th)])
        eta = np.hypot(*h)
        F = -k * (eta - eta0) * h / eta
        r = h - np.array([x, y])
        return [xd, yd, thd, F[0] / m, F[1] / m, -(r[0] * F[1] - r[1] * F[0]) / I]

    def liftoff(t, u):
        x, y, th = u[:3]
        return np.hypot(x + d * np.sin(th), y + d * np.cos(th)) - eta0 if t > 1e-6 else -1.0

    liftoff.terminal, liftoff.direction = True, 1
    return rhs, liftoff


def _lls_S(d, G, x0):
    rhs, ev = _lls_rhs(d)
    sol = solve_ivp(rhs, (0, 1), x0, events=ev, rtol=1e-12, atol=1e-15, method="DOP853")
    return sol.t_events[0][0], np.array(G) * sol.y_events[0][0]


@pytest.fixture(scope="module")
def lls_claims():
    cache = {}

    def get(d):
        if d not in cache:
            model = lls(d=sp.Rational(d))
            guess = ["-0.17", "0.01"] if d == "0" else ["-0.17", "1.36"]
            (fp,) = fixed_points(model, dps=DPS, guess=guess)
            cache[d] = (model, fp, generic_claims(model, fp))
        return cache[d]

    return get


def test_lls_stance_involutions_hold_but_the_gait_is_not_their_fixed_point(lls_claims):
    model, fp, claims = lls_claims("-1/400")
    T = (1, 1, 1, -1, -1, -1)
    for name in ("velocity reversal", "mirror reversal"):
        assert _rows(claims, "Lemma 1", "left stance", name)[0].verdict == "confirmed"
        assert _rows(claims, "Lemma 2", "left stance", name)[0].verdict == "proved"
        assert _rows(claims, "Lemma 3", "left stance", name)[0].verdict == "confirmed"
        ((st, r),) = [(st, r) for rf, st, r in claims if rf == "Theorem 3" and name in st]
        assert r.verdict == "refuted" and st.endswith("(the hypothesis of Theorem 3)")
    # the fore-aft reversal fails for d != 0: the phase has it refuted, no factor rows for it
    assert not [st for rf, st, _ in claims if rf.startswith("Lemma") and "fore-aft" in st]
    # independent: T o F by solve_ivp of Newton-Euler, and T o F o T o F = id
    rev = [r for r in model.verified_reversors() if r.name == "velocity reversal"][0]
    rf = ReversedFlow(model, 0, rev, restart_exprs(model, 0)[0], dps=DPS)
    with mpmath.workdps(DPS):
        x, _ = rf.start(fp.x)
        s = rf.S(x)
        x = np.array([float(v) for v in x])
    t1, s1 = _lls_S(-0.0025, T, x)
    t2, s2 = _lls_S(-0.0025, T, s1)
    assert abs(t1 - float(s.time)) < 1e-10 and abs(t2 - t1) < 1e-10
    assert np.max(np.abs(s1 - np.array([float(v) for v in s.end])) / np.maximum(1, np.abs(s1))) < 1e-9
    assert np.max(np.abs(s2 - x) / np.maximum(1, np.abs(x))) < 1e-9
    defect = float(_rows(claims, "Theorem 3", "left stance", "velocity reversal")[0].abs_difference)
    assert abs(defect - np.max(np.abs(s1 - x))) < 1e-9


def test_lls_d0_fore_aft_involution_has_det_one_but_is_no_factor_of_the_section(lls_claims):
    model, fp, claims = lls_claims("0")
    assert fp.symmetric
    r = _rows(claims, "Theorem 3", "left stance", "fore-aft")[0]
    assert r.verdict == "confirmed" and "rank 5" in r.note
    sec = _rows(claims, "Theorem 3 (section)", "left stance", "fore-aft")[0]
    assert sec.verdict == "refuted" and float(sec.abs_difference) > 1e-3
    assert [r.verdict for rf, _, r in claims if rf == "Theorem 4"] == ["refuted"]
    # independent: a start of the section with omega perturbed is mapped off the section (theta != 0
    # after the fore-aft reversal; every section start has theta = 0)
    rev = [r for r in model.verified_reversors() if r.name == "fore-aft reversal"][0]
    rf = ReversedFlow(model, 0, rev, restart_exprs(model, 0)[0], dps=DPS)
    with mpmath.workdps(DPS):
        x, _ = rf.start((fp.x[0], fp.x[1] + mpmath.mpf("0.1")))
        x = np.array([float(v) for v in x])
    t1, s1 = _lls_S(0.0, (1, -1, -1, -1, 1, 1), x)
    assert x[2] == 0 and abs(s1[2] + x[5] * t1) < 1e-9 and abs(s1[2]) > 1e-4  # theta = -omega t


# ----------------------------------------------------------------------------- oscillator
def test_oscillator_theorem3_is_the_return_maps_det_and_damping_removes_the_hypothesis():
    model = threshold_oscillator()
    (fp,) = fixed_points(model, dps=DPS, guess=["0.5", "0.3"])
    claims = generic_claims(model, fp)
    for ref in ("Lemma 1", "Lemma 2", "Lemma 3", "Theorem 3", "Theorem 3 (section)"):
        assert _rows(claims, ref, "oscillator")[0].verdict == "confirmed", ref
    # the section declares no symmetry test: the row must not call the orbit non-symmetric (Theorem 3
    # just confirmed S(xbar) = xbar, i.e. a symmetric orbit)
    (sym,) = [(st, r) for rf, st, r in claims if rf == "Theorem 2; Definition 3"]
    assert "declares a symmetry test" in sym[0] and sym[1].computed_value == "no symmetry test"
    with mpmath.workdps(DPS):  # P = S on this section: the return map's own variational Jacobian
        det = mpmath.mpf(_rows(claims, "Theorem 3 (section)", "oscillator")[0].computed_value)
        assert abs(det - fp.det) < 1e-20
    damped = threshold_oscillator(damping=sp.Rational(1, 10))
    (r,) = [r for rf, st, r in factor_claims(damped, None, 0)]
    assert r.verdict == "refuted" and r.computed_value == "{'G = diag(1, -1)': False}"


def test_cli_models_claims_json_lists_the_new_claims(capsys):
    code = main(["models", "--model", "lls", "--claims", "--json", "--dps", "20", "--guess=-0.17,1.36"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and set(out) == {"model", "fixed_point", "claims"}
    refs = {c["ref"] for c in out["claims"]}
    assert {"Definition 2, eq. (7)", "invariants", "Theorem 1", "Theorem 2; Definition 3", "Lemma 1", "Lemma 2",
            "Lemma 3", "Theorem 3"} <= refs
    assert all(set(c) == {"ref", "statement", "verdict", "computed", "note"} for c in out["claims"])


def test_lemma2_is_eq12_at_t0_not_the_reflected_threshold_for_all_t(slip):
    """The paper's Lemma 2 is h(S x0, t0) = 0 (eq. (12)); the stronger h(S x0, t) = h(x0, t0 - t)
    fails for the clock policy (49) at k = 1 although (12) and Lemma 1 hold: closed form here."""
    model, fp, claims = slip("1")
    r = _rows(claims, "Lemma 2", "flight")[0]
    assert r.verdict == "confirmed" and "(fails)" in r.note
    rev = [g for g in model.verified_reversors() if g.phase == "flight"][0]
    rf = ReversedFlow(model, 1, rev, restart_exprs(model, 1)[0], dps=DPS)
    with mpmath.workdps(DPS):
        v = {k: mpmath.mpf(sp.N(val, 40)) for k, val in model.values.items()}
        x, _ = rf.start(fp.x)
        z0, zd0 = x[1], x[3]
        t0, (z1, zd1) = _flight_S(model, z0, zd0)

        def h(z, zd, t):  # threshold of a flight started at (z, zd) with the clock at 0 and z0 = z
            return z + zd * t - t**2 / 2 - mpmath.cos(v["omega"] * t + v["kk"] * mpmath.acos(z) + v["alpha_A"])

        assert abs(h(z1, zd1, t0)) < 1e-25  # eq. (12)
        assert abs(h(z1, zd1, t0 / 4) - h(z0, zd0, 3 * t0 / 4)) > 0.1  # the stronger form fails
        assert abs(rf.h(rf.S(x).end, t0 / 4) - h(z1, zd1, t0 / 4)) < 1e-25  # the engine's h, same number


def test_slip_stance_theorem3_section_det_against_finite_differences_of_S(slip):
    """det of DS on the section's starts (variational, restricted by B^+ DS B) against central
    differences of c -> (z, zd) of S(Sigma(c)) (S maps a touchdown state to a touchdown state)."""
    model, fp, claims = slip("1/2")
    rev = [r for r in model.verified_reversors() if r.phase == "stance"][0]
    rf = ReversedFlow(model, 0, rev, restart_exprs(model, 0)[0], dps=DPS)
    with mpmath.workdps(DPS):
        h = mpmath.mpf("1e-9")

        def S_hat(c):
            s = rf.S(rf.start(c)[0]).end
            return s[1], s[3]

        cols = []
        for j in range(2):
            e = [h if k == j else 0 for k in range(2)]
            up = S_hat([a + b for a, b in zip(fp.x, e)])
            dn = S_hat([a - b for a, b in zip(fp.x, e)])
            cols.append([(a - b) / (2 * h) for a, b in zip(up, dn)])
        det_fd = cols[0][0] * cols[1][1] - cols[1][0] * cols[0][1]
        det = mpmath.mpf(_rows(claims, "Theorem 3 (section)", "stance")[0].computed_value)
        assert abs(det - det_fd) < 1e-12 and abs(det + 1) < 1e-20


def test_hypothesis_rows_without_a_reversal_or_without_a_restart():
    plain = model_from_toml((DATA / "slip2d.toml").read_text())  # declares no reversors
    for i in (0, 1):
        ((ref, st, r),) = factor_claims(plain, None, i)
        assert r.verdict == "refuted" and "has a verified time reversal" in st and "declares no reversal" in r.note
    clocked = model_from_toml('''
name = "clocked"
[[phases]]
name = "p"
state = ["q", "p", "s"]
field = ["p", "-q", "1"]
[[cycle]]
phase = "p"
guard = "q + s - 2"
[[sections]]
name = "start"
coordinates = ["a", "b"]
sigma = ["a", "1", "a + b"]
pi = ["q", "p"]
[[reversors]]
name = "G"
phase = "p"
map = ["q", "-p", "-s"]
''')
    R, why = restart_exprs(clocked, 0)
    assert R is None and "memory variable s" in why
    ((_, st, r),) = factor_claims(clocked, None, 0)
    assert r.verdict == "refuted" and "restarted" in st and r.note == why


def test_flight_theorem3_det_at_two_precisions():
    """The k = 1/2 flight's det DS (a non-involution, |det| != 1) at dps 20 and 40 agrees to the 12 digits printed."""
    dets = []
    for dps in (20, 40):
        model = _slip("1/2")
        (fp,) = fixed_points(model, dps=dps, guess=GUESS["1/2"])
        with mpmath.workdps(dps):
            dets.append(mpmath.mpf(_rows(factor_claims(model, fp, 1), "Theorem 3", "flight")[0].computed_value))
    with mpmath.workdps(40):
        assert abs(dets[0] - dets[1]) < 1e-11  # the row prints 12 digits
        assert abs(abs(dets[1]) - 1) > 1e-3
