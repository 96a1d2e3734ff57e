"""Root and spectrum enclosures of :mod:`symfactor.numeric.ball.roots`, against mpmath's
eigenvalues at 60 digits (an independent route) and the 2 x 2 closed forms written here."""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
import sympy as sp
from flint import acb, arb

from symfactor.numeric.ball.arith import workprec
from symfactor.numeric.ball.roots import charpoly_eigenvalues, poly_roots, unit_circle_spectrum

PREC = 200


def _ball_matrix(A, rad=1e-30):
    return [[arb(mpmath.nstr(mpmath.mpf(v), 40), rad) for v in row] for row in A]


def _mp_eigs(A):
    with mpmath.workdps(60):
        E, _ = mpmath.eig(mpmath.matrix([[mpmath.mpf(v) for v in row] for row in A]))
        return [mpmath.mpc(e) for e in E]


def _contains(enc: acb, z) -> bool:
    with workprec(PREC):  # the 60-digit value (imaginary part of a real one ~1e-60) as a ball of radius 1e-50
        return bool(enc.real.overlaps(arb(mpmath.nstr(z.real, 55), 1e-50))
                    and enc.imag.overlaps(arb(mpmath.nstr(z.imag, 55), 1e-50)))


def _same(a: acb, b: acb) -> bool:
    """The same ball (midpoint and radius), not just overlapping."""
    return all(u.mid() == v.mid() and u.rad() == v.rad() for u, v in ((a.real, b.real), (a.imag, b.imag)))


def _one_to_one(encs, eigs) -> bool:
    """Every mpmath eigenvalue in exactly one enclosure, every enclosure holding exactly one."""
    hits = [[_contains(e, z) for e in encs] for z in eigs]
    return all(sum(h) == 1 for h in hits) and all(sum(col) == 1 for col in zip(*hits))


@pytest.mark.parametrize("n, seed", [(2, 1), (3, 2), (4, 3), (5, 4), (6, 5)])
def test_charpoly_eigenvalues_enclose_mpmath_eigenvalues(n, seed):
    A = np.random.default_rng(seed).normal(size=(n, n))
    with workprec(PREC):  # (conjugate() rounds to the working precision)
        encs = charpoly_eigenvalues(_ball_matrix(A.tolist()))
        assert encs is not None and len(encs) == n
        assert _one_to_one(encs, _mp_eigs(A.tolist()))
        # a real approximate root is enclosed as a real interval; complex ones come in conjugate pairs
        assert all(e.imag == 0 or any(_same(f, e.conjugate()) for f in encs) for e in encs)
        assert max(float(max(e.real.rad(), e.imag.rad())) for e in encs) < 1e-20


def test_poly_roots_real_roots_and_refusals():
    with workprec(PREC):
        coeffs = [arb(c) for c in (-6, 11, -6, 1)]  # (x - 1)(x - 2)(x - 3)
        roots = poly_roots(coeffs)
        assert [e.imag == 0 for e in roots] == [True] * 3
        assert sorted(int(e.real.unique_fmpz()) for e in roots if e.real.unique_fmpz() is not None) == [1, 2, 3]
        assert poly_roots([arb(c) for c in (4, -4, 1)]) is None  # (x - 2)^2: a double root is not isolated
        wide = poly_roots([arb(-2, 0.5), arb(0), arb(1)])  # x^2 - c, c in [1.5, 2.5]: every root in the ball
        assert all(any(e.real.contains(arb(v).sqrt() * sg) for e in wide) for v in ("1.5", "2.5") for sg in (1, -1))
        assert poly_roots([arb(1, 2), arb(0), arb(1)]) is None  # the ball holds x^2 - 1 and x^2 + 3


def _exact_ball_matrix(A):
    """Arb balls (radius ~1e-60) of an exact SymPy matrix."""
    return [[arb(int(v.p)) / arb(int(v.q)) for v in A.row(i)] for i in range(A.rows)]


def _mp_eigs_exact(A):
    with mpmath.workdps(60):
        E, _ = mpmath.eig(mpmath.matrix([[mpmath.mpf(int(v.p)) / int(v.q) for v in A.row(i)] for i in range(A.rows)]))
        return [mpmath.mpc(e) for e in E]


def _rotation(c, s):
    return sp.Matrix([[c, -s], [s, c]])


ROT_A = _rotation(sp.Rational(3, 5), sp.Rational(4, 5))      # exact rotations: det 1, |lambda| = 1
ROT_B = _rotation(sp.Rational(-5, 13), sp.Rational(12, 13))


def test_unit_circle_spectrum_2x2_is_the_discriminant_test():
    A = sp.Matrix([[2, 3], [1, 2]]) * ROT_A * sp.Matrix([[2, 3], [1, 2]]).inv()  # det 1, trace 6/5
    with workprec(PREC):
        J = _exact_ball_matrix(A)
        eigs, mus, disc = unit_circle_spectrum(J)
        tr = J[0][0] + J[1][1]
        s = (4 - tr * tr).sqrt() / 2
        assert len(mus) == 1 and mus[0].overlaps(tr) and float(mus[0].rad()) <= 1.01 * float(tr.rad()) + 1e-55
        assert disc[0] < 0 and disc[0].overlaps(tr * tr - 4)
        assert all(e.overlaps(f) for e, f in zip(eigs, [acb(tr / 2, s), acb(tr / 2, -s)]))
        assert _one_to_one(eigs, _mp_eigs_exact(A))


def test_unit_circle_spectrum_4x4_elliptic_and_refusals():
    P = sp.Matrix([[2, 1, 0, 1], [0, 1, 3, -1], [1, 0, 1, 2], [-1, 2, 0, 1]])
    ell = P * sp.diag(ROT_A, ROT_B) * P.inv()
    with workprec(PREC):
        eigs, mus, disc = unit_circle_spectrum(_exact_ball_matrix(ell))
        assert eigs is not None and len(eigs) == 4 and all(v < 0 for v in disc)
        assert all(abs(e).overlaps(arb(1)) and not e.imag.contains(0) for e in eigs)
        assert _one_to_one(eigs, _mp_eigs_exact(ell))
        # mu = lambda + 1/lambda = 2 cos: the two traces -10/13 and 6/5
        assert all(m.contains(arb(w.p) / w.q) for m, w in zip(mus, (sp.Rational(-10, 13), sp.Rational(6, 5))))
        # a hyperbolic pair (2, 1/2): the reciprocal spectrum is not on the unit circle
        hyp = P * sp.diag(ROT_A, sp.diag(2, sp.Rational(1, 2))) * P.inv()
        eigs, why, _ = unit_circle_spectrum(_exact_ball_matrix(hyp))
        assert eigs is None and "mu^2 - 4" in why
        eigs, why, _ = unit_circle_spectrum(_exact_ball_matrix(sp.eye(3)))
        assert eigs is None and "odd dimension" in why
