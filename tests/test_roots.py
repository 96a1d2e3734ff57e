"""numeric/roots.py (Illinois regula falsi) against mpmath.findroot (an independent solver)."""

import mpmath
from mpmath import mp

from symfactor.numeric.roots import illinois


def test_illinois_matches_findroot_with_its_bracket_and_either_orientation():
    with mp.workdps(40):
        f = lambda x: mpmath.cos(x) - x  # noqa: E731
        ref = mpmath.findroot(f, mpmath.mpf("0.7"))
        for a, b in ((mpmath.mpf(0), mpmath.mpf(1)), (mpmath.mpf(1), mpmath.mpf(0))):
            br = illinois(f, a, b, f(a), f(b), xtol=mpmath.mpf(10) ** -30, ftol=mpmath.mpf(10) ** -35)
            assert abs(br.root - ref) < mpmath.mpf(10) ** -30 and abs(f(br.root)) <= mpmath.mpf(10) ** -35
        wide = illinois(f, mpmath.mpf(0), mpmath.mpf(1), f(0), f(1), xtol=mpmath.mpf("0.1"), max_iter=80)
        assert wide.width <= mpmath.mpf("0.1") and wide.a <= ref <= wide.b and wide.root == (wide.a + wide.b) / 2


def test_a_failed_evaluation_tries_the_midpoint_then_gives_up():
    with mp.workdps(30):
        calls = []

        def f(x):
            calls.append(x)
            return None if x < mpmath.mpf("0.6") else x - mpmath.mpf("0.75")

        br = illinois(f, mpmath.mpf(0), mpmath.mpf(1), mpmath.mpf("-0.1"), mpmath.mpf(1), xtol=mpmath.mpf(10) ** -20)
        assert br is None and len(calls) == 2 and calls[1] == mpmath.mpf("0.5")  # secant point, then the midpoint
        ok = illinois(lambda x: x - mpmath.mpf("0.75"), mpmath.mpf("0.5"), mpmath.mpf(1), mpmath.mpf("-0.25"),
                      mpmath.mpf("0.25"), xtol=mpmath.mpf(10) ** -20)
        assert ok.root == mpmath.mpf("0.75") and ok.width == 0
