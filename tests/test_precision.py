"""Tests of symfactor.numeric.precision: one validation, guards stated once, recorded and scoped.

Results at two precisions (dps 30 and 50, each its own computation) agree to 28 digits, and a
closed form computed here by mpmath (a matrix exponential) agrees with the hybrid engine at both;
the precision each layer actually runs at (read inside the stance integrator and the flight root
while a return map is evaluated) is the one its result records; scopes restore mpmath and gmpy2;
requests outside the range are refused naming the parameter.
"""

import gmpy2
import mpmath
import pytest
import sympy as sp

from symfactor.numeric import flight, stance
from symfactor.numeric.fixed_point import find_fixed_point
from symfactor.numeric.hybrid_fixed_point import fixed_points
from symfactor.numeric.hybrid_map import HybridMap
from symfactor.numeric.orbit import orbit
from symfactor.numeric.precision import DPS_MAX, DPS_MIN, MAP_GUARD_DIGITS, Precision, check_dps
from symfactor.numeric.return_map import ReturnMap
from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models import slip2d
from symfactor.symbolic.models.hybrid import Guard, HybridModel, Parameter, Phase, Section, Transition, real_symbols
from symfactor.symbolic.policy import rhex

GUESS = ["0.8772", "-0.0764"]


def _agree(a, b, digits):
    with mpmath.workdps(digits + 10):
        return all(abs(mpmath.mpf(u) - mpmath.mpf(v)) <= mpmath.mpf(10) ** -digits * max(1, abs(mpmath.mpf(v)))
                   for u, v in zip(a, b))


@pytest.fixture(scope="module")
def slip_fixed_points():
    m, pol = slip2d(), rhex(14, 1, sp.pi)
    return {d: find_fixed_point(m, pol, guess=GUESS, dps=d) for d in (30, 50)}


def test_fixed_points_at_dps_30_and_50_agree_to_28_digits(slip_fixed_points):
    fp30, fp50 = slip_fixed_points[30], slip_fixed_points[50]
    assert _agree(fp30.x, fp50.x, 28)
    assert _agree([mpmath.re(v) for v in fp30.eigenvalues], [mpmath.re(v) for v in fp50.eigenvalues], 26)
    for d, fp in slip_fixed_points.items():
        rec = fp.to_dict()["precision"]
        assert fp.to_dict()["dps"] == d and rec["dps"] == d and rec["working_dps"] == d + MAP_GUARD_DIGITS
        assert rec == ReturnMap(slip2d(), rhex(14, 1, sp.pi), dps=d).precision.to_dict()


def test_each_layer_runs_at_the_precision_its_result_records(monkeypatch):
    """Inside ``R``: the stance integrates at the map's working digits (+ its own bits) and the flight
    root is refined at the map's working digits -- not 8 digits above them (the old stacked guard)."""
    seen = {"stance": set(), "flight": set()}
    run, h2 = stance._run, flight.h2

    def spy_run(model, x0, dps, **kw):
        seen["stance"].add((dps, gmpy2.get_context().precision))
        return run(model, x0, dps, **kw)

    def spy_h2(*a, **kw):
        seen["flight"].add(mpmath.mp.dps)
        return h2(*a, **kw)

    monkeypatch.setattr(stance, "_run", spy_run)
    monkeypatch.setattr(flight, "h2", spy_h2)
    stance.clear_cache()
    rm = ReturnMap(slip2d(), rhex(14, 1, sp.pi), dps=30)
    rm.R(GUESS, jacobian=True)
    p = rm.precision
    assert seen["stance"] == {(p.working_dps, p.integrator_bits)}
    assert seen["flight"] == {p.working_dps} == {30 + MAP_GUARD_DIGITS}
    # a flight asked for directly adds the same one guard
    seen["flight"].clear()
    flight.touchdown(slip2d(), rhex(14, 1, sp.pi), ["0.8772", "0.0764"], dps=30)
    assert seen["flight"] == {30 + MAP_GUARD_DIGITS}


def test_orbit_records_its_precision():
    o = orbit(slip2d(), rhex(14, 1, sp.pi), GUESS, 1, dps=20)
    d = o.to_dict()
    assert d["dps"] == 20 and d["precision"] == Precision(20).to_dict() and d["status"] == "ok"


q, p, s, qs, ps = real_symbols(["q", "p", "s", "qs", "ps"])
c, T, kick = real_symbols(["c", "T", "kick"])


def _kicked():
    """``P(x) = exp(A) x + (0, 1/2)``, ``A = [[0, 1], [-1, -1/5]]``: a strobed, kicked, damped oscillator."""
    flow = Phase("flow", (q, p, s), (p, -q - c * p, sp.Integer(1)))
    params = (Parameter("c", sp.Rational(1, 5), lo=0, hi=2), Parameter("T", 1, lo=sp.Rational(1, 2), hi=2),
              Parameter("kick", sp.Rational(1, 2), lo=-1, hi=1))
    sec = Section("strobe", (qs, ps), (qs, ps, sp.Integer(0)), (q, p + kick), box=((-2, 2), (-2, 2)))
    return HybridModel("kicked_precision", params, (flow,), (Transition("flow", Guard("s = T", s - T, +1), t_max=5),),
                       (sec,))


def test_hybrid_fixed_points_at_two_precisions_match_the_matrix_exponential():
    with mpmath.workdps(70):  # the closed form, independent of the engine
        M = mpmath.expm(mpmath.matrix([[0, 1], [-1, -mpmath.mpf(1) / 5]]))
        x = mpmath.lu_solve(mpmath.eye(2) - M, mpmath.matrix([0, mpmath.mpf(1) / 2]))
        exact = [x[0], x[1]]
    got = {}
    for d in (30, 50):
        (fp,) = fixed_points(_kicked(), dps=d, guess=["0.3", "0.4"])
        got[d] = fp.x
        assert _agree(fp.x, exact, d - 2)
        rec = fp.to_dict()["precision"]
        assert rec == HybridMap(_kicked(), None, d).precision.to_dict() and rec["working_dps"] == d
    assert _agree(got[30], got[50], 28)


def test_scope_restores_mpmath_and_gmpy2_also_on_error():
    before = (mpmath.mp.dps, gmpy2.get_context().precision)
    prec = Precision.request(40)
    with prec.scope():
        assert mpmath.mp.dps == 48 and gmpy2.get_context().precision == prec.integrator_bits
    with pytest.raises(ZeroDivisionError), prec.scope():
        1 / 0
    assert (mpmath.mp.dps, gmpy2.get_context().precision) == before


@pytest.mark.parametrize("bad", [DPS_MIN - 1, DPS_MAX + 1, 30.0, "30", True, None])
def test_a_request_outside_the_range_is_refused_naming_dps(bad):
    for call in (lambda: check_dps(bad), lambda: Precision.request(bad),
                 lambda: ReturnMap(slip2d(), rhex(14, 1, sp.pi), dps=bad), lambda: HybridMap(_kicked(), None, bad)):
        with pytest.raises(InvalidParameter, match=rf"'dps'.*between {DPS_MIN} and {DPS_MAX}"):
            call()
    assert check_dps(DPS_MIN) == DPS_MIN and check_dps(DPS_MAX) == DPS_MAX


def test_the_command_line_states_its_range_in_one_line(capsys):
    from symfactor.proofs.cli import main
    from symfactor.proofs.cli_common import DPS_RANGE

    lo, hi = DPS_RANGE
    for bad in (str(lo - 1), str(hi + 1)):
        assert main(["fixed-point", "--policy", "14*t + acos(z0) + pi", "--guess", "0.8772,-0.0764", "--dps", bad]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "--dps" in err and f"between {lo} and {hi}" in err and bad in err
