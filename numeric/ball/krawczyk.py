"""The Krawczyk operator for ``F(x) = R(x) - x`` on a box (existence and uniqueness of a fixed point).

For a box ``X = x_c + [-r, r]^n``, a ball enclosure ``F(x_c)`` of ``F`` at the centre, an
enclosure ``J`` of ``DF(X) = DR(X) - I`` over the box and any real matrix ``C``:

.. math:: K(X) = x_c - C\\,F(x_c) + (I - C\\,J)(X - x_c).

Krawczyk's theorem (Krawczyk 1969; Moore 1977; Neumaier, *Interval Methods for Systems of
Equations*, Thm. 5.1.8): if ``K(X)`` lies in the interior of ``X`` then ``F`` has exactly one
zero in ``X``.  ``C`` is a midpoint inverse of ``J`` (its rounding errors do not matter: ``C``
is just some exact matrix).
"""

from __future__ import annotations

from dataclasses import dataclass

from flint import arb, arb_mat

__all__ = ["KrawczykResult", "krawczyk"]


@dataclass(frozen=True)
class KrawczykResult:
    """Outcome of one Krawczyk test.

    Attributes
    ----------
    contained : bool
        ``K(X)`` inside the interior of ``X`` (the theorem applies).
    K : list of arb
    box : list of arb
    contraction : float
        ``max_i rad(K_i) / r`` (below 1 is necessary for containment).
    offset : float
        ``max_i |mid K_i - x_c,i| / r``.
    """

    contained: bool
    K: list
    box: list
    contraction: float
    offset: float


def krawczyk(center, radius: arb, F_center, J) -> KrawczykResult:
    """Apply the Krawczyk test to ``X = center + [-radius, radius]^n``.

    Parameters
    ----------
    center : list of arb
        Exact centre (radius-0 balls).
    radius : arb
        Exact box radius.
    F_center : list of arb
        Enclosure of ``F(center)``.
    J : list of lists of arb
        Enclosure of ``DF`` over the box.
    """
    n = len(center)
    Jm = arb_mat(J)
    mid = arb_mat([[arb(Jm[i, j].mid()) for j in range(n)] for i in range(n)])
    Ci = mid.inv()
    C = arb_mat([[arb(Ci[i, j].mid()) for j in range(n)] for i in range(n)])
    Fc = arb_mat([[v] for v in F_center])
    D = arb_mat([[arb(0, radius)] for _ in range(n)])
    M = arb_mat([[arb(1 if i == j else 0) for j in range(n)] for i in range(n)]) - C * Jm
    Kc = arb_mat([[v] for v in center]) - C * Fc + M * D
    K = [Kc[i, 0] for i in range(n)]
    box = [arb(c, radius) for c in center]
    contained = all(b.contains_interior(k) for b, k in zip(box, K))
    r = float(radius)
    contraction = max(float(k.rad()) for k in K) / r
    offset = max(abs(float((k.mid() - c.mid()))) for k, c in zip(K, center)) / r
    return KrawczykResult(contained=contained, K=K, box=box, contraction=contraction, offset=offset)
