"""The precision-ladder Newton of numeric/newton.py against mpmath.findroot (an independent solver)."""

import mpmath
import pytest
from mpmath import mp

from symfactor.numeric.newton import Ladder, newton
from symfactor.symbolic.errors import NoConvergence


def _system(calls):
    def evaluate(p, x):
        calls.append(p)
        with mp.workdps(p + 8):
            a, b = x
            F = [a**2 + b**2 - 2, mpmath.exp(a - 1) - b]
            J = mpmath.matrix([[2 * a, 2 * b], [mpmath.exp(a - 1), -1]])
        return F, J, ("at", p)
    return evaluate


def test_ladder_newton_matches_findroot_and_ends_at_full_precision():
    calls = []
    nr = newton(_system(calls), ("1.3", "0.7"), dps=60, tol=mpmath.mpf(10) ** -60, max_iter=30)
    assert nr.converged and nr.dps == 60 and nr.evaluation == ("at", 60)
    assert calls[0] == 15 and calls[-1] == 60 and calls == sorted(calls)  # the precision only rises
    with mp.workdps(70):
        ref = mpmath.findroot(lambda a, b: [a**2 + b**2 - 2, mpmath.exp(a - 1) - b], (mpmath.mpf("1.3"), mpmath.mpf("0.7")))
        assert max(abs(nr.x[i] - ref[i]) for i in range(2)) < mpmath.mpf(10) ** -55
    assert nr.history[-1] == nr.residual and nr.residual <= mpmath.mpf(10) ** -60


def test_ladder_start_is_configurable_and_the_limit_reports_no_convergence():
    calls = []
    nr = newton(_system(calls), ("1.3", "0.7"), dps=40, tol=mpmath.mpf(10) ** -40, max_iter=1, ladder=Ladder(start=30))
    assert calls[0] == 30 and nr.iterations == 1 and not nr.converged and nr.dps == 40


def test_singular_jacobian_raises_with_the_hint():
    def evaluate(p, x):
        return [x[0] - 1, x[0] - 1], mpmath.matrix([[1, 0], [1, 0]]), None
    with pytest.raises(NoConvergence, match="degenerate here"):
        newton(evaluate, (0, 0), dps=20, tol=mpmath.mpf(10) ** -20, max_iter=5, singular="degenerate here")
