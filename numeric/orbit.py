"""Orbits of the return map: iterate R = R2 o R1 (eq. (24)) for N strides.

A fall (energy too low for a touchdown state, no liftoff, no touchdown, COM at or below the
ground, a touchdown off the Poincare section (20)) ends the orbit with ``status="fell"`` and a
message naming the stride and the reason; it is never raised.  Invalid input (wrong length,
non-numeric entries, bad ``strides`` or ``dps``) is raised as a
:class:`~symfactor.symbolic.errors.SymfactorError`.
"""

from __future__ import annotations

from dataclasses import dataclass

import mpmath
from mpmath import mp

from symfactor.symbolic.errors import EnergyTooLow, InvalidParameter, InvalidState, NoLiftoff, NoTouchdown
from symfactor.symbolic.models import SlipModel

from ._util import check_dps, fmt_vector
from .flight import to_mpf_vector
from .return_map import ReturnMap

__all__ = ["Orbit", "orbit"]

_FALLS = (EnergyTooLow, InvalidState, NoLiftoff, NoTouchdown)


@dataclass(frozen=True)
class Orbit:
    """An orbit of R.

    Attributes
    ----------
    points : tuple of tuple of mpf
        ``x_0, R(x_0), R^2(x_0), ...`` (reduced touchdown states), including the start.
    status : {"ok", "fell"}
    message : str
        Empty for ``"ok"``; otherwise the stride at which the runner fell and why.
    dps : int
    fell_at : int or None
        Index of the stride that failed (1-based), if any.
    """

    points: tuple
    status: str
    message: str
    dps: int = 30
    fell_at: int | None = None

    @property
    def strides(self) -> int:
        """Number of completed strides."""
        return len(self.points) - 1


def orbit(model: SlipModel, policy, x0, strides: int, *, dps: int = 30) -> Orbit:
    """Iterate the return map ``strides`` times from the touchdown state ``x0``.

    Parameters
    ----------
    model : SlipModel
    policy : Policy or CallablePolicy
    x0 : sequence
        Reduced touchdown state ``(z, zd)`` or ``(z, theta, zd, thetad)``.
    strides : int
        Number of strides (>= 0).
    dps : int

    Returns
    -------
    Orbit

    Raises
    ------
    InvalidParameter
        Malformed ``x0``, ``strides`` or ``dps``.
    """
    check_dps(dps)
    if isinstance(strides, bool) or not isinstance(strides, int) or strides < 0:
        raise InvalidParameter("strides", strides, "a non-negative integer number of strides")
    rm = ReturnMap(model, policy, dps=dps)
    with mp.workdps(dps + 8):
        x = to_mpf_vector(x0, rm.n, "x0")
        # the start must be a valid touchdown state: raise for invalid input, not a "fall"
        rm.Sigma(x)
        points = [x]
        for k in range(1, strides + 1):
            try:
                r = rm.R(x)
                if not r.flight.on_section:
                    raise InvalidState(
                        f"touchdown with the COM ahead of the toe (y = sin(phi) = "
                        f"{mpmath.nstr(r.flight.y_touchdown, 8)} > 0), off the Poincare section (20)"
                    )
                if not r.x[0] > 0:
                    raise InvalidState(f"COM at or below the ground at touchdown (z = {mpmath.nstr(r.x[0], 8)})")
            except _FALLS as exc:
                msg = f"fell in stride {k} from x={fmt_vector(x)}: {exc}"
                return Orbit(points=tuple(points), status="fell", message=msg, dps=dps, fell_at=k)
            x = r.x
            points.append(x)
        return Orbit(points=tuple(points), status="ok", message="", dps=dps)
