"""Enclosures of R1, R2, R = R2 o R1 and their Jacobians over a box (eq. (24)) in ball arithmetic.

The same factorisation as :class:`symfactor.numeric.return_map.ReturnMap`, built from the
model's own data (so any :class:`SlipModel` and SymPy policy the engine supports):

.. math:: R_1 = \\Pi\\,\\hat G\\,\\hat F_1\\,\\Sigma, \\qquad R_2 = F_2\\,G, \\qquad
          DR_1 = \\Pi\\hat G\\, D\\hat F_1\\, D\\Sigma, \\qquad DR_2(x) = DF_2(Gx)\\,G .

``Sigma`` (23) and ``D Sigma`` are compiled from the model's SymPy lift, ``G_hat``, ``G`` and
``Pi`` are read from the model's matrices and coordinates.  Each map takes a list of balls (a
box) and returns balls containing the image (and Jacobian) of every point of the box.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from flint import arb

from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models import SlipModel, y as Y_SYM

from .arith import BallError, compile_matrix, to_ball, workprec
from .flight import ball_touchdown
from .stance import ball_stance

__all__ = ["BallMap", "BallReturnMap"]


@dataclass(frozen=True)
class BallMap:
    """Image balls of R1, R2 or R over a box.

    Attributes
    ----------
    x : tuple of arb
    jacobian : list of lists of arb or None
    stance, flight : BallStance / BallFlight or None
    factors : (BallMap, BallMap) or None
        For R: the R1 and R2 results.
    """

    x: tuple
    jacobian: list | None
    stance: object = None
    flight: object = None
    factors: tuple | None = None

    @property
    def lifts_back(self) -> bool:
        """``y_LO > 0`` proved for every state of the box (Sigma o Pi = id on G_hat(liftoff), Sec. 2.4.3)."""
        return self.stance is None or bool(self.stance.x[0] > 0)


def _matmul(A, B):
    return [[sum((A[i][k] * B[k][j] for k in range(len(B))), arb(0)) for j in range(len(B[0]))] for i in range(len(A))]


class BallReturnMap:
    """The factored return map on balls.

    Parameters
    ----------
    model : SlipModel
    policy : Policy
    prec : int
        Arb precision in bits.
    order : int, optional
        Taylor order of the stance integrator.
    remainder_factor : number, optional
        Honesty tests only: inflate the Taylor remainder balls.
    """

    def __init__(self, model: SlipModel, policy, *, prec: int = 140, order: int | None = None, remainder_factor=None):
        if not isinstance(model, SlipModel):
            raise InvalidParameter("model", model, "a SlipModel")
        self.model = model
        self.policy = policy
        self.prec = prec
        self.order = order
        self.remainder_factor = remainder_factor
        self.n = len(model.reduced)
        red = list(model.reduced)
        state = list(model.state)
        sig = model.Sigma()
        self._sigma = compile_matrix(sig, red)
        self._dsigma = compile_matrix(sig.jacobian(sp.Matrix(red)), red)
        self._pi = [state.index(s) for s in red]
        self._ghat = [int(model.G_hat[i, i]) for i in range(len(state))]
        self._g = [int(model.G[i, i]) for i in range(self.n)]
        self._iy = state.index(Y_SYM)

    def _box(self, x):
        if len(x) != self.n:
            raise InvalidParameter("x", x, f"{self.n} balls {self.model.coordinate_names}")
        return [to_ball(v, "x") for v in x]

    def Sigma(self, x):
        """Lift (23) of a box of reduced touchdown states (``0 < z < 1`` and ``ydot^2 > 0`` proved)."""
        with workprec(self.prec):
            X = self._box(x)
            if not (X[0] > 0 and X[0] < 1):
                raise BallError("touchdown section", f"0 < z < 1 not proved for z = {X[0]}")
            return [row[0] for row in self._sigma(*X)]

    def R1(self, x, jacobian: bool = False) -> BallMap:
        """Stance factor ``R1 = Pi G_hat F1_hat Sigma`` on a box."""
        with workprec(self.prec):
            X = self._box(x)
            xh = self.Sigma(X)
            for v in xh:
                if not v.is_finite():
                    raise BallError("touchdown lift", "Sigma not finite (ydot^2 <= 0?)")
            # D R1 = Pi G_hat (D F1_hat D Sigma): the variational flow of the n/2 columns of D Sigma only
            st = ball_stance(self.model, xh, prec=self.prec, order=self.order, jacobian=jacobian,
                             remainder_factor=self.remainder_factor, columns=self._dsigma(*X) if jacobian else None)
            full = [g * v for g, v in zip(self._ghat, st.x)]
            out = tuple(full[i] for i in self._pi)
            J = None
            if jacobian:
                PG = [[arb(self._ghat[j]) if j == self._pi[i] else arb(0) for j in range(len(full))] for i in range(self.n)]
                J = _matmul(PG, st.jacobian)
            return BallMap(x=out, jacobian=J, stance=st)

    def R2(self, x, jacobian: bool = False) -> BallMap:
        """Flight factor ``R2 = F2 G`` on a box."""
        with workprec(self.prec):
            X = self._box(x)
            x0 = [g * v for g, v in zip(self._g, X)]
            fl = ball_touchdown(self.model, self.policy, x0, jacobian=jacobian)
            J = None
            if jacobian:
                J = [[fl.jacobian[i][j] * self._g[j] for j in range(self.n)] for i in range(self.n)]
            return BallMap(x=fl.x, jacobian=J, flight=fl)

    def R(self, x, jacobian: bool = False) -> BallMap:
        """``R = R2 o R1`` on a box, with ``DR = DR2(R1(X)) DR1(X)`` when ``jacobian``."""
        with workprec(self.prec):
            r1 = self.R1(x, jacobian)
            r2 = self.R2(r1.x, jacobian)
            J = _matmul(r2.jacobian, r1.jacobian) if jacobian else None
            return BallMap(x=r2.x, jacobian=J, stance=r1.stance, flight=r2.flight, factors=(r1, r2))
