"""Validated Taylor steps in ball arithmetic: the tape of :mod:`symfactor.numeric.taylor` run on ``arb``.

The Taylor tape compiled from the SymPy field (Moore/Jorba-Zou recurrences) is arithmetic
agnostic Python source; here it is executed with an Arb namespace (``sqrt -> arb.sqrt``, sums of
balls, the 1/k factors as exact integer balls, the tape's constants converted exactly by
:func:`~.arith.to_ball`).  Run on balls, it returns balls containing the Taylor coefficients of
every solution whose initial value lies in the input balls.

One validated step of size ``h`` from the state ball ``X`` (Lohner's two-stage method with the
Lagrange remainder):

1. **A priori enclosure.**  Find a box ``B`` with ``X + [0, h] f(B)`` contained in the interior
   of ``B`` (checked in ball arithmetic).  By Picard-Lindelof every solution from ``X`` exists
   on ``[0, h]`` and stays in ``B``.
2. **Truncation.**  For ``tau`` in ``[0, h]``,

   .. math:: x(\\tau) \\in \\sum_{k<p} x_k(X)\\,\\tau^k + x_p(B)\\,\\tau^p ,

   where ``x_k(b)`` is the ``k``-th normalised Taylor coefficient of the solution through ``b``;
   the last term is Lagrange's remainder ``x^{(p)}(\\xi)/p!`` (autonomous field, so it equals
   ``x_p(x(\\xi))`` with ``x(\\xi)`` in ``B``).

Wrapping is controlled by keeping boxes small: the coefficients are evaluated at the (thin)
state ball and only the remainder over the wide ``B``; the measured growth of the radii over a
stance is reported by the integrator (:class:`StepRecord.radius`).  No QR/Lohner frame is used.
"""

from __future__ import annotations

from dataclasses import dataclass
from operator import mul

import flint
from flint import arb

from symfactor.symbolic.errors import InvalidParameter

from .arith import BallError, to_ball, workprec

__all__ = ["BallTape", "StepEnclosure", "validated_step", "interval_0h"]

_TINY_REL = arb(2) ** -100  # inflation of the trial box (any size works: the box is then verified)
_TINY_ABS = arb(2) ** -200
#: Arb bits of the evaluations over the wide a priori box ``B`` (the Picard test's ``f(B)`` and the
#: remainder coefficient ``x_p(B)``).  ``B`` spans the whole step (width about ``h |f|``), so these
#: balls are wide from wrapping -- the remainder's radius exceeds its midpoint by ~1e10 and more --
#: and more bits do not tighten them; below ``flint.ctx.prec`` they are just as rigorous and cheaper.
WIDE_BITS = 64


def _fsum(terms):
    if not terms:
        return arb(0)
    s = terms[0]
    for v in terms[1:]:
        s = s + v
    return s


_INTS: dict = {}


def _ints(n: int):
    hit = _INTS.get(n)
    if hit is None or len(hit[0]) < n:
        hit = (tuple(arb(k) for k in range(n)), tuple(arb(-k) for k in range(n)))
        _INTS[n] = hit
    return hit


_NAMESPACE = {
    "sqrt": arb.sqrt, "exp": arb.exp, "log": arb.log, "sin_cos": arb.sin_cos, "atan": arb.atan,
    "asin": arb.asin, "fsum": _fsum, "mul": mul, "ints": _ints,
}


def _engine_names() -> set:
    """Names the engine's generated code may call (those of its MPFR arithmetic)."""
    try:
        from symfactor.numeric.numbers import namespace  # noqa: PLC0415 - the engine's arithmetic table
    except ImportError:  # older layout: the table lives on the Tape
        from symfactor.numeric.taylor import Tape  # noqa: PLC0415

        return set(Tape._namespace(None, "mpfr"))
    return set(namespace("mpfr"))


class BallTape:
    """A :class:`symfactor.numeric.taylor.Tape` evaluated on balls.

    Parameters
    ----------
    tape : Tape
        An ``"ode"`` tape (auxiliary outputs allowed and ignored).
    """

    def __init__(self, tape):
        self.tape = tape
        self.n = len(tape.inputs)
        missing = _engine_names() - set(_NAMESPACE) - {"zero"}
        if missing:
            raise InvalidParameter("tape", sorted(missing), "functions with a ball version (add them to "
                                   "symfactor.numeric.ball.taylor._NAMESPACE)")
        ns = dict(_NAMESPACE)
        ns["zero"] = arb(0)
        exec(compile(tape.source, "<ball taylor tape>", "exec"), ns)  # noqa: S102 - the project's own generated code
        self._run = ns["run"]
        self._consts: dict = {}

    def _constants(self):
        import flint

        key = flint.ctx.prec
        c = self._consts.get(key)
        if c is None:
            c = tuple(to_ball(k, "tape constant") for k in self.tape.constants)
            self._consts[key] = c
        return c

    def series(self, x, order: int):
        """Ball Taylor coefficients ``0..order`` of each state variable from the ball state ``x``."""
        out = self._run(list(x), order, self._constants())
        return out[0] if self.tape.aux else out

    def field(self, x):
        """The field ``f(x)`` on balls (order-1 coefficients)."""
        return [s[1] for s in self.series(x, 1)]


def interval_0h(h: arb) -> arb:
    """The ball ``[0, h]`` for an exact ``h > 0``."""
    half = h / 2
    return arb(half, half) if h.is_exact() else arb(0).union(h)


def _horner(coeffs, tau):
    acc = coeffs[-1]
    for c in reversed(coeffs[:-1]):
        acc = acc * tau + c
    return acc


@dataclass(frozen=True)
class StepEnclosure:
    """One validated step: ``x(tau)`` for ``tau`` in ``[0, h]`` is enclosed by :meth:`at`.

    Attributes
    ----------
    h : arb
        Exact step size.
    coeffs : list of lists of arb
        ``x_0 .. x_{p-1}`` at the start ball.
    remainder : list of arb
        ``x_p(B)`` (Lagrange remainder coefficient over the a priori box).
    box : list of arb
        The a priori enclosure ``B`` of the whole step.
    """

    h: arb
    coeffs: list
    remainder: list
    box: list

    def at(self, tau: arb, components=None):
        """Enclosure of ``x(tau)`` for ``tau`` (a ball inside ``[0, h]``)."""
        p = len(self.coeffs[0])
        tp = tau ** p
        idx = range(len(self.coeffs)) if components is None else components
        return [_horner(self.coeffs[i], tau) + self.remainder[i] * tp for i in idx]

    def end(self):
        return self.at(self.h)


def validated_step(bt: BallTape, x, h: arb, order: int, *, inflate: float = 0.1, tries: int = 12,
                   remainder_factor=None, coeffs=None):
    """One validated Taylor step (see the module docstring).

    Parameters
    ----------
    bt : BallTape
    x : list of arb
        State balls at the start of the step.
    h : arb
        Exact step size (> 0).
    order : int
        Truncation order ``p``.
    remainder_factor : arb, optional
        Multiplies the remainder ball's radius (honesty tests only: a weakened bound).
    coeffs : list, optional
        ``bt.series(x, order)`` when already computed (for the step-size choice).

    Returns
    -------
    StepEnclosure

    Raises
    ------
    BallError
        No a priori box was verified (the caller halves ``h``).
    """
    c = bt.series(x, order) if coeffs is None else coeffs
    f0 = [s[1] for s in c]
    H = interval_0h(h)
    # a priori box: X + [0, h] f(X), inflated, then Picard-iterated until it verifies
    B = []
    for xi, fi in zip(x, f0):
        b = xi + H * fi
        w = b.rad() * inflate + abs(b.mid()) * _TINY_REL + _TINY_ABS
        B.append(arb(b.mid(), b.rad() * (1 + inflate)) + arb(0, w))
    ok = False
    wide = min(flint.ctx.prec, WIDE_BITS)
    for _ in range(tries):
        with workprec(wide):
            fB = bt.field(B)
        N = [xi + H * fi for xi, fi in zip(x, fB)]
        if all(bi.contains_interior(ni) for bi, ni in zip(B, N)):
            ok = True
            break
        # components that verified keep their box; the others grow to their Picard image, doubled (a
        # component whose image depends only on the OTHER components then converges)
        B = [bi if bi.contains_interior(ni) else arb(ni.union(bi).mid(), ni.union(bi).rad() * 2) for ni, bi in zip(N, B)]
    if not ok:
        raise BallError("a priori enclosure", f"no box with X + [0, h] f(B) inside B for h = {h.mid()}")
    with workprec(wide):
        cB = bt.series(B, order)
    rem = [s[order] for s in cB]
    if remainder_factor is not None:
        rem = [arb(r.mid(), r.rad() * remainder_factor + abs(r.mid()) * remainder_factor) for r in rem]
    return StepEnclosure(h=h, coeffs=[s[:order] for s in c], remainder=rem, box=B)
