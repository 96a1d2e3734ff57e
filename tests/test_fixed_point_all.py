"""Every symmetric fixed point of a scan, the adaptive scan, and fixed points that are not symmetric (issue 8, item 5).

Independent route: the return map R of slip2d under policy (49) is re-implemented HERE in double
precision with scipy -- stance by ``solve_ivp`` (DOP853) of the hand-written field of
L = (yd^2 + zd^2)/2 - z - gamma/2 (zeta - 1)^2 with a leg-length event, flight in closed form (17)
with the first root of (19) bracketed on a fine grid and refined by ``brentq`` -- sharing no code
with symfactor.numeric.
"""

import json
import math

import mpmath
import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from symfactor.numeric.fixed_point import find_fixed_point, find_fixed_points, symmetric_candidates
from symfactor.numeric.return_map import ReturnMap
from symfactor.proofs import cli
from symfactor.symbolic.errors import NoTouchdown
from symfactor.symbolic.models import slip2d, slip3d
from symfactor.symbolic.policy import Policy, body_constant

# the regression case of issue 8: an unstable symmetric fixed point near (0.8939, -0.0534)
E0, GAMMA, OMEGA, K = "2.2514", "14.935", "15.673", "2.1568"
M = slip2d(E0=E0, gamma=GAMMA)
POL = Policy.from_string("omega*t + k*acos(z0) + alpha_A", {"omega": OMEGA, "k": K, "alpha_A": "pi"}, "liftoff")


def scipy_return_map(x, E0=float(E0), gamma=float(GAMMA), omega=float(OMEGA), k=float(K), alpha=math.pi):
    """R(x) for slip2d under (49), independently of symfactor (float64, scipy)."""
    z, zd = x
    y, yd = -math.sqrt(1 - z * z), math.sqrt(2 * (E0 - z) - zd * zd)

    def field(_t, u):
        Y, Z, YD, ZD = u
        r = math.hypot(Y, Z)
        f = gamma * (1 - r) / r
        return [YD, ZD, f * Y, f * Z - 1]

    def leg(_t, u):
        return math.hypot(u[0], u[1]) - 1

    leg.terminal, leg.direction = True, 1
    sol = solve_ivp(field, (0, 10), [y, z, yd, zd], method="DOP853", rtol=1e-13, atol=1e-13, events=leg,
                    first_step=1e-6)
    (Y, Z, YD, ZD), = sol.y_events[0]
    z0, zd0 = Z, ZD

    def h2(t):
        return z0 + zd0 * t - t * t / 2 - math.cos(omega * t + k * math.acos(z0) + alpha)

    ts = np.linspace(1e-9, zd0 + math.sqrt(zd0 * zd0 + 2 * z0), 20001)
    hs = [h2(t) for t in ts]
    i = next(j for j in range(len(ts) - 1) if hs[j] > 0 >= hs[j + 1] or hs[j] < 0 <= hs[j + 1])
    t = brentq(h2, ts[i], ts[i + 1], xtol=1e-15)
    return z0 + zd0 * t - t * t / 2, zd0 - t


@pytest.fixture(scope="module")
def all_fixed_points():
    info = {}
    fps, failures = find_fixed_points(M, POL, dps=20, report=info)
    return fps, failures, info


def test_regression_fixed_point_is_found_by_the_adaptive_scan(all_fixed_points):
    fps, failures, info = all_fixed_points
    near = [fp for fp in fps if abs(fp.x[0] - mpmath.mpf("0.8939")) < 1e-3 and abs(fp.x[1] + mpmath.mpf("0.0534")) < 1e-3]
    assert len(near) == 1 and not failures
    fp = near[0]
    assert fp.symmetric and fp.stability == "unstable" and not fp.singular and fp.residual <= mpmath.mpf(10) ** -20
    # independent check: the scipy return map maps x_bar to itself
    xb = (float(fp.x[0]), float(fp.x[1]))
    rx = scipy_return_map(xb)
    assert max(abs(a - b) for a, b in zip(rx, xb)) < 1e-9
    # ... and it is not a trivial identity: a nearby point moves
    rx2 = scipy_return_map((xb[0] + 1e-3, xb[1]))
    assert max(abs(a - b) for a, b in zip(rx2, (xb[0] + 1e-3, xb[1]))) > 1e-4
    # the residual re-evaluated at a different precision by the MPFR return map
    with mpmath.workdps(30):
        r = ReturnMap(M, POL, dps=30).R(fp.x)
        assert max(abs(a - b) for a, b in zip(r.x, fp.x)) < mpmath.mpf(10) ** -18
    assert info["refined"] > 0 and info["scanned"] == 40 + info["refined"]


def test_uniform_40_point_grid_misses_it_and_a_fine_grid_agrees_with_the_adaptive_scan(all_fixed_points):
    fps, _, _ = all_fixed_points
    coarse = symmetric_candidates(M, POL, points=40, refine=0)
    assert not any(abs(x[0] - mpmath.mpf("0.8939")) < 1e-3 for x, _ in coarse)  # the old behaviour
    fine = symmetric_candidates(M, POL, points=400, refine=0)  # 10x denser uniform grid, no refinement
    assert len(fine) == len(fps) >= 2
    with mpmath.workdps(20):
        for (x, _), fp in zip(fine, fps):
            assert max(abs(a - b) for a, b in zip(x, fp.x)) < mpmath.mpf(10) ** -10
    # each is a fixed point of the independent scipy map, and they are distinct
    for fp in fps:
        xb = (float(fp.x[0]), float(fp.x[1]))
        assert max(abs(a - b) for a, b in zip(scipy_return_map(xb), xb)) < 1e-9
    assert len({round(float(fp.x[1]), 6) for fp in fps}) == len(fps)


def test_cli_all_returns_an_array_of_contract_objects(capsys, monkeypatch):
    monkeypatch.setattr(cli, "COMMANDS", {"fixed-point": "cmd_numeric"})
    code = cli.main(["fixed-point", "--policy", "omega*t + k*acos(z0) + alpha_A", "--param", f"omega={OMEGA}",
                     "--param", f"k={K}", "--param", "alpha_A=pi", "--E0", E0, "--gamma", GAMMA, "--dps", "20",
                     "--all", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    objs = json.loads(out)
    keys = {"x", "coordinates", "residual", "iterations", "eigenvalues", "det", "stability", "singular",
            "symmetric", "symmetry_residual", "dps", "apex", "precision"}
    assert isinstance(objs, list) and len(objs) >= 2 and all(set(o) == keys for o in objs)
    assert all(o["precision"]["dps"] == 20 and o["precision"]["working_dps"] > 20 for o in objs)
    assert any(abs(float(o["x"][0]) - 0.8939) < 1e-3 and o["stability"] == "unstable" for o in objs)
    code = cli.main(["fixed-point", "--policy", "omega*t + k*acos(z0) + alpha_A", "--param", f"omega={OMEGA}",
                     "--param", f"k={K}", "--param", "alpha_A=pi", "--E0", E0, "--gamma", GAMMA, "--dps", "15",
                     "--refine", "0", "--json"])
    _, err = capsys.readouterr()
    assert code == 2 and "no symmetric fixed point found" in err  # uniform grid only: the old miss, reported


def test_non_symmetric_fixed_point_is_reported_not_refused():
    """3DoF, (52) with beta = 1.07 inserted literally: a fixed point of R that is not on Fix(R1)."""
    m, pol = slip3d(), body_constant(sp.Rational(107, 100))
    fp = find_fixed_point(m, pol, guess=("0.630032013470", "-0.180798108314", "-0.975661721823", "-0.171623644276"), dps=16)
    assert fp.residual <= mpmath.mpf(10) ** -16 and fp.symmetric is False and fp.to_dict()["symmetric"] is False
    assert fp.singular  # (52) is globally singular
    rm = ReturnMap(m, pol, dps=16)
    with mpmath.workdps(16):
        r1 = rm.R1(fp.x).x  # independent evaluation: R1(x) != x although R(x) = x
        assert max(abs(a - b) for a, b in zip(r1, fp.x)) > mpmath.mpf("0.01")
        assert abs(fp.R1_residual - max(abs(a - b) for a, b in zip(r1, fp.x))) < mpmath.mpf(10) ** -12
        assert max(abs(a - b) for a, b in zip(rm.R(fp.x).x, fp.x)) < mpmath.mpf(10) ** -14


def test_symmetry_check_survives_an_undefined_R2(monkeypatch):
    """If R2(x_bar) cannot be evaluated (toe below ground at G x_bar), symmetric is False with the reason.

    R2 is made to fail only after Newton has converged, i.e. exactly in the symmetry check.
    """
    import symfactor.numeric.fixed_point as fpm

    real_r2, real_newton = ReturnMap.R2, fpm._newton
    state = {"converged": False, "raised": 0}

    def newton(*a, **kw):
        out = real_newton(*a, **kw)
        state["converged"] = True
        return out

    def r2(self, x, jacobian=False):
        if state["converged"]:
            state["raised"] += 1
            raise NoTouchdown("toe below ground at liftoff (injected)")
        return real_r2(self, x, jacobian=jacobian)

    monkeypatch.setattr(fpm, "_newton", newton)
    monkeypatch.setattr(ReturnMap, "R2", r2)
    pol = Policy.from_string("omega*t + k*acos(z0) + alpha_A", {"omega": "14", "k": "1", "alpha_A": "pi"}, "liftoff")
    fp = find_fixed_point(slip2d(), pol, guess=("0.8772", "-0.0764"), dps=20)
    assert state["raised"] == 1
    assert fp.symmetric is False and "injected" in fp.symmetry_note and fp.R2_residual is None
    assert fp.R1_residual < mpmath.mpf(10) ** -15 and fp.symmetry_residual == fp.R1_residual
    assert fp.to_dict()["symmetric"] is False and fp.stability == "neutral"


def test_scan_reports_progress_for_every_orbit():
    calls = []
    info = {}
    symmetric_candidates(M, POL, points=12, refine=2, report=info, progress=lambda d, n: calls.append((d, n)))
    assert [d for d, _ in calls] == list(range(1, info["scanned"] + 1))
    assert all(n == 12 + 4 * 12 for _, n in calls) and info["scanned"] <= 12 + 48
