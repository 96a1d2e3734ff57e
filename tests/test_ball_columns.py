"""The variational flow of m columns (numeric/ball/stance.py ``columns=``, ball_column_tape) against
independent routes.

``ball_stance(..., columns=V)`` integrates ``Y' = Df Y`` from ``Y(0) = V`` (an ``n x m`` matrix)
instead of ``Phi(0) = I``; its ``jacobian`` must enclose ``D F1_hat V``:

* the MPFR engine's event-corrected Jacobian at dps 60 (``integrate_stance``, a full ``n x n``
  variational integration of its own), multiplied by ``V`` in mpmath, for 2DoF and 3DoF;
* the same product of the ball route with ``Phi(0) = I`` (the two enclosures must overlap);
* an exact ``V`` that picks columns gives those columns of the full Jacobian.
"""

import mpmath
import pytest
from flint import arb
from mpmath import mp

from symfactor.numeric.ball.arith import to_ball, workprec
from symfactor.numeric.ball.stance import ball_stance
from symfactor.numeric.stance import integrate_stance
from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models import slip2d, slip3d

PREC = 140


def _start(model):
    with mp.workdps(70):
        if len(model.state) == 4:
            z0, zd0 = mpmath.mpf("0.8772"), mpmath.mpf("-0.0764")
            return [-mpmath.sqrt(1 - z0 ** 2), z0, mpmath.sqrt(2 * (mpmath.mpf("2.1") - z0) - zd0 ** 2), zd0]
        z0, th, zd, thd = (mpmath.mpf(v) for v in ("0.8717", "-0.0025", "-0.1327", "-0.0191"))
        E0, inertia = mpmath.mpf(21) / 10, mpmath.mpf(489) / 1000
        return [-mpmath.sqrt(1 - z0 ** 2), z0, th, mpmath.sqrt(2 * (E0 - z0) - zd ** 2 - inertia * thd ** 2), zd, thd]


def _columns(n, m):
    """A dense n x m matrix of exact rationals (not a selection: every entry of D F1_hat enters)."""
    return [[mpmath.mpf(i + 2 * j + 1) / (3 + i + j) for j in range(m)] for i in range(n)]


@pytest.mark.parametrize("model", [slip2d(), slip3d()], ids=["2dof", "3dof"])
def test_columns_enclose_mpfr_jacobian_times_v(model):
    x0 = _start(model)
    n = len(x0)
    m = n // 2
    with mp.workdps(80):
        V = _columns(n, m)
        ref = integrate_stance(model, x0, dps=60, jacobian=True)
        JV = [[sum(ref.jacobian[i, k] * V[k][j] for k in range(n)) for j in range(m)] for i in range(n)]
    r = ball_stance(model, x0, prec=PREC, jacobian=True, columns=V)
    assert len(r.jacobian) == n and all(len(row) == m for row in r.jacobian)
    with workprec(PREC):
        slack = to_ball(mpmath.mpf(10) ** -45)  # the dps-60 reference's own error, far below the ball radii
        for i in range(n):
            for j in range(m):
                b = r.jacobian[i][j]
                assert arb(b.mid(), b.rad() + slack).contains(to_ball(JV[i][j])), (i, j)
        assert max(float(v.rad()) for row in r.jacobian for v in row) < 1e-25


def test_columns_agree_with_the_full_variational_flow():
    model = slip2d()
    x0 = _start(model)
    V = _columns(4, 2)
    cols = ball_stance(model, x0, prec=PREC, jacobian=True, columns=V)
    full = ball_stance(model, x0, prec=PREC, jacobian=True)
    with workprec(PREC):
        for i in range(4):
            for j in range(2):
                prod = sum((full.jacobian[i][k] * to_ball(V[k][j]) for k in range(4)), arb(0))
                assert prod.overlaps(cols.jacobian[i][j])
        # selecting columns 1 and 3 of the identity gives those columns of the full matrix
        sel = ball_stance(model, x0, prec=PREC, jacobian=True, columns=[[1 if k == c else 0 for c in (1, 3)]
                                                                        for k in range(4)])
        for i in range(4):
            for j, c in enumerate((1, 3)):
                assert sel.jacobian[i][j].overlaps(full.jacobian[i][c])
                assert sel.stm[i][j].overlaps(full.stm[i][c])
        assert cols.t.overlaps(full.t)


def test_columns_of_the_wrong_shape_are_refused_by_name():
    model = slip2d()
    with pytest.raises(InvalidParameter, match="columns"):
        ball_stance(model, _start(model), prec=PREC, jacobian=True, columns=[[1, 0]] * 3)
