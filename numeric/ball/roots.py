"""Rigorous enclosures of all roots of a real ball polynomial, and the spectra built on them.

Owns three things, each for a matrix or polynomial of any size:

* :func:`poly_roots` -- every root of a real polynomial with ball coefficients (the same roots
  for every polynomial in the ball), by the one-dimensional Krawczyk operator around
  approximate roots;
* :func:`charpoly_eigenvalues` -- the eigenvalues of a ball matrix as the roots of its
  characteristic polynomial (the route that does not go through ``acb_mat.eig``);
* :func:`unit_circle_spectrum` -- the spectrum of a matrix whose characteristic polynomial is
  known to be self-reciprocal (``det = 1`` and the spectrum closed under ``lambda -> 1/lambda``,
  as for the linearisation of a reversible map at a symmetric fixed point), proved to lie on the
  unit circle through the Chebyshev (Dickson) reduction ``mu = lambda + 1/lambda``.

Theorem used (Krawczyk; Neumaier, *Interval Methods for Systems of Equations*, Thm. 5.1.8, in
one real or one complex variable): for a ball ``B`` around ``m``, any number ``Y`` and
``K(B) = m - Y p(m) + (1 - Y p'(B)) (B - m)``, ``K(B)`` inside the interior of ``B`` implies that
``p`` has a root in ``K(B)``.  (In the complex case the mean-value form holds because the
rectangle ``p'(B)`` is convex and contains ``p'`` on every segment in ``B``.)  A monic polynomial
of degree ``d`` with ``d`` pairwise disjoint such enclosures has exactly one simple root in each,
and no other root; a root whose enclosure is a real interval is real.
"""

from __future__ import annotations

import flint
import mpmath
from flint import acb, arb, arb_mat

__all__ = ["poly_roots", "charpoly", "charpoly_eigenvalues", "unit_circle_spectrum"]

#: Epsilon-inflations of the Krawczyk ball tried per root (each 16x wider than the last).
INFLATIONS = 6


def _horner(coeffs, x):
    """``p(x)`` and ``p'(x)`` for ``coeffs = [c0, c1, ..., cd]`` (arb or acb ``x``)."""
    p, dp = coeffs[-1] * 1, x * 0
    for c in reversed(coeffs[:-1]):
        dp = dp * x + p
        p = p * x + c
    return p, dp


def _inside(inner, outer) -> bool:
    if isinstance(outer, arb):
        return bool(outer.contains_interior(inner))
    return bool(outer.real.contains_interior(inner.real) and outer.imag.contains_interior(inner.imag))


def _enclose(coeffs, m, real: bool):
    """A Krawczyk enclosure of one root near the exact point ``m`` (arb if ``real``), or None."""
    num = arb if real else acb
    m = num(m)
    pm, dpm = _horner(coeffs, m)
    if dpm.contains(0):
        return None
    Y = 1 / num(dpm.mid()) if real else 1 / acb(dpm.real.mid(), dpm.imag.mid())
    Y = num(Y.mid()) if real else acb(Y.real.mid(), Y.imag.mid())
    # first radius: twice the Newton step plus a few ulps (the coefficients' radii are in p(m))
    r = arb((2 * abs(Y * pm) + arb(2) ** -(flint.ctx.prec - 8) * (1 + abs(m))).upper())
    for _ in range(INFLATIONS):
        B = arb(m, r) if real else acb(arb(m.real, r), arb(m.imag, r))
        _p, dpB = _horner(coeffs, B)
        K = m - Y * pm + (1 - Y * dpB) * (B - m)
        if _inside(K, B):
            return K
        r = arb((16 * r).upper())
    return None


def poly_roots(coeffs, *, real_tol=None):
    """All roots of the real ball polynomial ``c0 + c1 x + ... + cd x^d`` (``cd`` exact, nonzero).

    Parameters
    ----------
    coeffs : sequence of arb
        ``[c0, ..., cd]``; every real polynomial in the ball has its roots in the returned sets.
    real_tol : float, optional
        An approximate root with ``|Im| <= real_tol (1 + |root|)`` is enclosed as a real interval
        (default ``2^-(prec/2)``); the others as complex pairs ``z, conj(z)``.

    Returns
    -------
    list of acb or None
        ``d`` pairwise disjoint enclosures, real ones with an exactly zero imaginary part;
        ``None`` when the roots are not isolated (a multiple root, or too wide coefficients).
    """
    coeffs = [arb(c) for c in coeffs]
    d = len(coeffs) - 1
    if d < 1:
        return []
    prec = flint.ctx.prec
    tol = 2.0 ** -(prec / 2) if real_tol is None else real_tol
    digits = prec // 3 + 5
    with mpmath.workprec(prec):
        mids = [mpmath.mpf(c.mid().str(digits, radius=False)) for c in reversed(coeffs)]
        try:
            approx = mpmath.polyroots(mids, maxsteps=200, extraprec=prec)
        except mpmath.libmp.NoConvergence:
            return None
        approx = [mpmath.mpc(z) for z in (approx if isinstance(approx, list) else [approx])]
        starts = [(mpmath.nstr(z.real, digits), mpmath.nstr(z.imag, digits), abs(z.imag) <= tol * (1 + abs(z)))
                  for z in approx]
    out = []
    for re_, im_, real in starts:
        if real:
            K = _enclose(coeffs, arb(re_), True)
            if K is None:
                return None
            out.append(acb(K))
        elif not im_.startswith("-"):
            K = _enclose(coeffs, acb(re_, im_), False)
            if K is None:
                return None
            out += [K, K.conjugate()]
    if len(out) != d or any(out[i].overlaps(out[j]) for i in range(d) for j in range(i)):
        return None
    return out


def charpoly(J) -> list:
    """Coefficients ``[c0, ..., cn]`` (``cn = 1``) of ``det(lambda I - J)`` for the ball matrix ``J``."""
    p = arb_mat(J).charpoly()
    return [p[k] for k in range(p.degree() + 1)]


def charpoly_eigenvalues(J):
    """Eigenvalue enclosures of the real ball matrix ``J`` as the roots of its characteristic
    polynomial (:func:`poly_roots`; ``None`` if they are not isolated)."""
    return poly_roots(charpoly(J))


def _dickson(coeffs):
    """``q`` with ``lambda^-m p(lambda) = q(lambda + 1/lambda)`` for the self-reciprocal ``p`` of
    degree ``2m``, from the upper coefficients ``c_m, ..., c_2m`` (``lambda^k + lambda^-k = D_k(mu)``,
    ``D_0 = 2``, ``D_1 = mu``, ``D_{k+1} = mu D_k - D_{k-1}``)."""
    m = (len(coeffs) - 1) // 2
    D = [[arb(2)], [arb(0), arb(1)]]
    while len(D) <= m:
        a, b = D[-1], D[-2]
        nxt = [arb(0)] + a
        for i, v in enumerate(b):
            nxt[i] -= v
        D.append(nxt)
    q = [arb(0)] * (m + 1)
    q[0] = coeffs[m]
    for k in range(1, m + 1):
        for i, v in enumerate(D[k]):
            q[i] += coeffs[m + k] * v
    return q


def unit_circle_spectrum(J):
    """The spectrum of ``A`` in the ball matrix ``J``, GIVEN that ``det A = 1`` and that the spectrum
    of ``A`` is closed under ``lambda -> 1/lambda`` (so its characteristic polynomial ``p`` of even
    degree ``2m`` is self-reciprocal, ``p(lambda) = lambda^2m p(1/lambda)``).

    Then ``lambda^-m p(lambda) = q(mu)`` with ``mu = lambda + 1/lambda`` and ``q`` of degree
    ``m``; if the ``m`` roots ``mu_i`` of ``q`` are real, simple and ``mu_i^2 - 4 < 0``, every
    ``lambda`` is non-real with ``|lambda| = 1``: ``lambda = mu_i/2 +- i sqrt(1 - mu_i^2/4)``, all
    ``2m`` distinct (``A`` is elliptic).  For ``2 x 2`` this is the discriminant test: ``q(mu) =
    mu - tr A`` and ``mu^2 - 4 = tr^2 - 4 det``.

    Returns
    -------
    (list of acb, list of arb, list of arb) or (None, str, None)
        The eigenvalue enclosures, the enclosures of the ``mu_i`` and those of ``mu_i^2 - 4`` (all
        ``< 0``); or ``None``, the reason the statement is not proved, ``None``.
    """
    c = charpoly(J)
    n = len(c) - 1
    if n % 2:
        return None, f"odd dimension {n}: a self-reciprocal spectrum of odd size contains +-1 (not elliptic)", None
    mus = poly_roots(_dickson(c))
    if mus is None:
        return None, "the roots mu = lambda + 1/lambda of the reduced polynomial are not isolated", None
    if not all(v.imag == 0 for v in mus):
        return None, "a root mu = lambda + 1/lambda is not proved real", None
    mus = sorted((v.real for v in mus), key=lambda b: float(b.mid()))
    disc = [mu * mu - 4 for mu in mus]
    if not all(v < 0 for v in disc):
        return None, "mu^2 - 4 < 0 not proved for every root mu = lambda + 1/lambda", None
    eigs = []
    for mu in mus:
        s = (4 - mu * mu).sqrt() / 2
        eigs += [acb(mu / 2, s), acb(mu / 2, -s)]
    return eigs, mus, disc
