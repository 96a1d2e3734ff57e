"""Working precision: the one validation of a requested ``dps``, the guard digits, and their scope.

Owns the precision policy of the numeric layers, so that every guard is stated once, with its
reason, and every result can say at what precision it was computed.

* :func:`check_dps` -- the ONE validation of a requested number of decimal digits.  The Python API
  accepts ``DPS_MIN..DPS_MAX``; the command line passes its narrower documented bounds
  (``symfactor.proofs.cli_common.DPS_RANGE``) to the same function.
* The guards, each named by what it protects:

  ``MAP_GUARD_DIGITS`` (8 digits)
      A composed map (``ReturnMap``: ``Sigma``, the stance, ``G``, the flight, ``Pi``, and the
      Jacobian chain) and the Newton solvers on it (fixed points, orbits, continuation) work this
      many digits above the requested ``dps``: the rounding of the composition and of the linear
      solve with ``D R - I`` (condition numbers up to ~1e6 near folds) stays below ``10^-dps``.
      The flight map is one of the composed pieces: it is called with the *requested* ``dps`` and
      adds this same guard itself, so inside the map it runs at the map's working precision, not
      at ``dps + 16`` (the guard used to be added twice).
  ``INTEGRATOR_GUARD_BITS`` (24 bits, ~7 digits)
      The MPFR Taylor integrator (stance, hybrid phases) carries this many bits above the digits it
      is asked for: the rounding accumulated over its steps (hundreds of steps of order ~50, each a
      few hundred operations) stays below its truncation tolerance.  It is a different error
      source from the map guard (truncation and rounding inside one flow, not the composition), so
      a map asks its integrator for its working digits and the integrator adds these bits.
  ``TAYLOR_MARGIN_DIGITS`` (4 digits)
      The Jorba-Zou order is chosen for a per-step truncation tolerance ``10^-(digits + 4)``: four
      digits for the truncation error accumulated over the steps.
  ``FD_GUARD_DIGITS`` (10 digits)
      The bifurcation refinement differentiates by forward differences with step
      ``10^-(wp // 2)``, which loses half the working digits; it asks its maps for
      ``dps + FD_GUARD_DIGITS`` digits (the maps then add their own ``MAP_GUARD_DIGITS``).
  ``BALL_GUARD_BITS`` (40 bits, ~12 digits)
      The ball-arithmetic proofs (:mod:`symfactor.numeric.ball`) enclose ``R(c)`` at the box
      centre at ``ceil(dps log2 10) + 40`` bits (:func:`ball_bits`): that enclosure decides the
      Krawczyk offset, so it must be far tighter than the box (radius ``~10^-(dps-10)``) after the
      radius growth over the stance's steps.
  ``CONVERSION_GUARD_DIGITS`` (10 digits)
      An exact constant (SymPy) becomes an mpf (or an mpf a SymPy Float, or a value is converted
      to SI units) through a decimal string of this many digits above the current precision, so
      that the decimal rounding is far below the binary one.
  ``REFERENCE_GUARD_DIGITS`` (5 digits)
      A claim of ``symfactor check`` that builds its own reference value (a stance integrated for
      a structural identity: an R1 fixed point, a time-reversed flow) computes it this many digits
      above the checked ``dps``: its own error (``~10^-(dps+4)``) is then nine digits below the
      claims' tolerance ``10^-(dps-5)``.

* :class:`Precision` -- a frozen record of one computation's precisions (requested, map working,
  Newton, integrator bits, and the guards used); results put its :meth:`Precision.to_dict` in
  their JSON under ``"precision"``, next to the ``"dps"`` they already carry.
* :meth:`Precision.scope` -- the context manager that scopes mpmath's ``mp.dps`` and gmpy2's
  context precision to the working precision and restores both.

The ball-arithmetic path (:mod:`symfactor.numeric.ball`) states its bits in bits (python-flint's
``ctx.prec``, scoped by ``symfactor.numeric.ball.arith.workprec``).
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass

import gmpy2
from mpmath import mp

from symfactor.symbolic.errors import InvalidParameter

__all__ = ["DPS_MIN", "DPS_MAX", "MAP_GUARD_DIGITS", "INTEGRATOR_GUARD_BITS", "TAYLOR_MARGIN_DIGITS",
           "FD_GUARD_DIGITS", "BALL_GUARD_BITS", "CONVERSION_GUARD_DIGITS", "REFERENCE_GUARD_DIGITS", "check_dps",
           "digits_to_bits", "ball_bits", "Precision"]

#: Range of a requested precision accepted by the Python API (decimal digits).
DPS_MIN = 10
DPS_MAX = 2000

#: Digits a composed map and the Newton solvers on it work above the requested ``dps``.
MAP_GUARD_DIGITS = 8
#: Bits the MPFR Taylor integrator carries above the digits it is asked for.
INTEGRATOR_GUARD_BITS = 24
#: Digits of truncation margin in the Taylor order (per-step tolerance ``10^-(digits + 4)``).
TAYLOR_MARGIN_DIGITS = 4
#: Digits the forward-difference bifurcation refinement asks of its maps above ``dps``.
FD_GUARD_DIGITS = 10
#: Arb bits above the centre's digits for the enclosure of ``R`` at a proof's box centre.
BALL_GUARD_BITS = 40
#: Digits above the current precision of the decimal string through which an exact constant becomes an mpf.
CONVERSION_GUARD_DIGITS = 10
#: Digits above the checked ``dps`` at which a claim computes its own reference value.
REFERENCE_GUARD_DIGITS = 5


def check_dps(dps, name: str = "dps", *, lo: int = DPS_MIN, hi: int = DPS_MAX, note: str = "") -> int:
    """Refuse a precision that is not an integer number of decimal digits in ``[lo, hi]``.

    Parameters
    ----------
    dps : object
        The requested precision.
    name : str
        The parameter's name in the message (``"dps"``, ``"--dps"``, ...).
    lo, hi : int
        The accepted range; the Python API's ``DPS_MIN..DPS_MAX`` unless a boundary (the command
        line) documents a narrower one.
    note : str
        Why the range is what it is, appended to the message in parentheses.

    Returns
    -------
    int
        ``dps`` itself.

    Raises
    ------
    InvalidParameter
        Naming ``name``, the value received and the range expected.
    """
    if isinstance(dps, bool) or not isinstance(dps, int) or not lo <= dps <= hi:
        why = f" ({note})" if note else ""
        raise InvalidParameter(name, dps, f"an integer number of decimal digits between {lo} and {hi}{why}")
    return dps


def digits_to_bits(digits: int, guard_bits: int = INTEGRATOR_GUARD_BITS) -> int:
    """``ceil(digits log2 10) + guard_bits``: the MPFR precision carrying ``digits`` decimal digits."""
    return int(math.ceil(digits * math.log2(10))) + guard_bits


def ball_bits(dps: int) -> int:
    """Arb bits of a ball proof's centre enclosure for an MPFR centre of ``dps`` digits (``BALL_GUARD_BITS`` above)."""
    return digits_to_bits(dps, BALL_GUARD_BITS)


@dataclass(frozen=True)
class Precision:
    """The precisions of one computation, derived once from the requested ``dps``.

    Attributes
    ----------
    dps : int
        Requested decimal digits: what the result promises (residual tolerance ``10^-dps``,
        decimal strings at ``dps`` digits).
    map_guard : int
        Digits the map evaluations work above ``dps`` (``MAP_GUARD_DIGITS`` for a ``ReturnMap``; 0
        for a ``HybridMap``, whose integrator is asked for ``dps`` digits directly).
    newton_guard : int
        Digits the Newton solver's updates and linear solves work above ``dps``.
    integrator_guard_bits : int
        Bits the Taylor integrator carries above the map's working digits.

    Examples
    --------
    >>> p = Precision.request(30)
    >>> p.working_dps, p.newton_dps, p.integrator_bits
    (38, 38, 151)
    """

    dps: int
    map_guard: int = MAP_GUARD_DIGITS
    newton_guard: int = MAP_GUARD_DIGITS
    integrator_guard_bits: int = INTEGRATOR_GUARD_BITS

    def __post_init__(self):
        for name in ("dps", "map_guard", "newton_guard", "integrator_guard_bits"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise InvalidParameter(name, v, "a non-negative integer")

    @classmethod
    def request(cls, dps, name: str = "dps", **guards) -> "Precision":
        """The precision of a computation asked for ``dps`` digits, validated by :func:`check_dps`."""
        return cls(check_dps(dps, name), **guards)

    @property
    def working_dps(self) -> int:
        """Digits the map evaluations (and the flight root) work at: ``dps + map_guard``."""
        return self.dps + self.map_guard

    @property
    def newton_dps(self) -> int:
        """Digits of Newton's updates and linear solves: ``dps + newton_guard``."""
        return self.dps + self.newton_guard

    @property
    def integrator_bits(self) -> int:
        """MPFR bits of the Taylor integrator inside the map: ``working_dps`` digits + the integrator's guard bits."""
        return digits_to_bits(self.working_dps, self.integrator_guard_bits)

    @contextmanager
    def scope(self, digits: int | None = None):
        """Scope mpmath to ``digits`` (default :attr:`working_dps`) and gmpy2 to :attr:`integrator_bits`.

        Both are restored on exit, also on an exception (nothing leaks to the caller).
        """
        d = self.working_dps if digits is None else digits
        with mp.workdps(d), gmpy2.context(gmpy2.get_context(), precision=self.integrator_bits):
            yield self

    def to_dict(self) -> dict:
        """JSON-ready record: requested and working digits, integrator bits, and the guards used."""
        return {"dps": self.dps, "working_dps": self.working_dps, "newton_dps": self.newton_dps,
                "integrator_bits": self.integrator_bits,
                "guards": {"map_digits": self.map_guard, "newton_digits": self.newton_guard,
                           "integrator_bits": self.integrator_guard_bits,
                           "taylor_margin_digits": TAYLOR_MARGIN_DIGITS}}
