"""Orbits of the return map: iterate R = R2 o R1 (eq. (24)) for N strides.

A fall (energy too low for a touchdown state, no liftoff, no touchdown, COM at or below the
ground, a touchdown off the Poincare section (20)) ends the orbit with ``status="fell"`` and a
message naming the stride and the reason; it is never raised.  Invalid input (wrong length,
non-numeric entries, bad ``strides`` or ``dps``) is raised as a
:class:`~symfactor.symbolic.errors.SymfactorError`.

:func:`iter_orbit` yields the points one by one (for streaming and progress displays);
:func:`orbit` collects them.  At most ``MAX_STRIDES`` strides per call: each stride is a Taylor
stance integration at working precision (roughly 5-50 ms at 20-30 digits), so the cap bounds a
call to about an hour; longer studies belong to the double-precision path.
"""

from __future__ import annotations

from dataclasses import dataclass

import mpmath
from mpmath import mp

from symfactor.symbolic.errors import EnergyTooLow, InvalidParameter, InvalidState, NoLiftoff, NoTouchdown
from symfactor.symbolic.models import SlipModel

from ._util import check_dps, fmt_vector
from .flight import to_mpf_vector
from .precision import Precision
from .return_map import ReturnMap

__all__ = ["Orbit", "orbit", "iter_orbit", "MAX_STRIDES"]

#: Upper bound of ``strides`` (API and ``orbit --strides``).
MAX_STRIDES = 100_000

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
    precision : Precision or None
        The precisions the strides were computed at (the return map's).
    """

    points: tuple
    status: str
    message: str
    dps: int = 30
    fell_at: int | None = None
    precision: Precision | None = None

    def to_dict(self) -> dict:
        """The ``orbit`` JSON contract: ``points`` (decimal strings at ``dps``), ``status``, ``message``,
        plus ``dps`` and ``precision`` (:meth:`Precision.to_dict`, or None)."""
        return {"points": [[mpmath.nstr(v, self.dps) for v in p] for p in self.points], "status": self.status,
                "message": self.message, "dps": self.dps,
                "precision": None if self.precision is None else self.precision.to_dict()}

    @property
    def strides(self) -> int:
        """Number of completed strides."""
        return len(self.points) - 1


def _check_strides(strides) -> int:
    if isinstance(strides, bool) or not isinstance(strides, int) or not 0 <= strides <= MAX_STRIDES:
        raise InvalidParameter("strides", strides, f"an integer number of strides between 0 and {MAX_STRIDES}")
    return strides


def iter_orbit(model: SlipModel, policy, x0, strides: int, *, dps: int = 30):
    """Yield ``(k, x_k)`` for ``k = 0, 1, ...`` (``x_0`` the start), then a final :class:`Orbit`.

    The generator validates its input before the first item (so bad input raises at the first
    ``next``), yields each point as soon as its stride is computed, and ends with the complete
    :class:`Orbit` (status ``"ok"`` or ``"fell"``) as its last item.

    Raises
    ------
    InvalidParameter
        Malformed ``x0``, ``strides`` (0..``MAX_STRIDES``) or ``dps``.
    InvalidState, EnergyTooLow
        ``x0`` is not a valid touchdown state.
    """
    check_dps(dps)
    _check_strides(strides)
    rm = ReturnMap(model, policy, dps=dps)
    with mp.workdps(rm.precision.working_dps):
        x = to_mpf_vector(x0, rm.n, "x0")
        # the start must be a valid touchdown state: raise for invalid input, not a "fall"
        rm.Sigma(x)
    points = [x]
    yield 0, x
    for k in range(1, strides + 1):
        with mp.workdps(rm.precision.working_dps):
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
                yield Orbit(points=tuple(points), status="fell", message=msg, dps=dps, fell_at=k, precision=rm.precision)
                return
        x = r.x
        points.append(x)
        yield k, x
    yield Orbit(points=tuple(points), status="ok", message="", dps=dps, precision=rm.precision)


def orbit(model: SlipModel, policy, x0, strides: int, *, dps: int = 30) -> Orbit:
    """Iterate the return map ``strides`` times from the touchdown state ``x0``.

    Parameters
    ----------
    model : SlipModel
    policy : Policy or CallablePolicy
    x0 : sequence
        Reduced touchdown state ``(z, zd)`` or ``(z, theta, zd, thetad)``.
    strides : int
        Number of strides, ``0 <= strides <= MAX_STRIDES`` (100000).
    dps : int

    Returns
    -------
    Orbit

    Raises
    ------
    InvalidParameter
        Malformed ``x0``, ``strides`` or ``dps``.
    """
    last = None
    for last in iter_orbit(model, policy, x0, strides, dps=dps):
        pass
    return last
