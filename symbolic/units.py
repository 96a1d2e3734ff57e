"""SI units of the SLIP and the dimensionless model of Section 2.4.1: the conversion, exactly.

A planar SLIP of mass ``m`` [kg], leg stiffness ``k`` [N/m], leg rest length ``l0`` [m] under
gravity ``g`` [m/s^2] has the energy (height ``Z`` above the ground, leg length ``r``)

.. math:: E = \\tfrac12 m (\\dot Y^2 + \\dot Z^2) + m g Z + \\tfrac12 k (r - l_0)^2 .

With lengths in units of ``l0`` (``z = Z / l0``), time in units of ``T = sqrt(l0 / g)``
(``t = t_SI / T``), hence speeds in units of ``sqrt(g l0)`` and energy in units of ``m g l0``,

.. math:: E / (m g l_0) = \\tfrac12 (\\dot y^2 + \\dot z^2) + z + \\tfrac{\\gamma}{2} (\\zeta - 1)^2,
          \\qquad \\gamma = k l_0 / (m g), \\qquad E_0 = E / (m g l_0),

which is the model's Lagrangian ``(yd^2 + zd^2)/2 - z - gamma/2 (zeta - 1)^2`` with gravity's
zero at the ground (derived here, with ``l0 = zeta_0``, ``E0 = E~ / (m~ g~ zeta~_0)`` and
``I = I~ / (m zeta_0^2)``; how this compares with the scalings of Sec. 2.4.1 is the audit's,
:mod:`symfactor.proofs.findings_model`).  An apex state (height ``H``, forward speed ``V``, vertical
speed 0, leg unloaded) has ``E0 = H / l0 + V^2 / (2 g l0)``.

Every value is an exact SymPy number (user strings through the whitelist parser), so the
conversion loses nothing; :meth:`SlipUnits.to_dict` states it.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .errors import InvalidParameter
from .expressions import exact_number

__all__ = ["SlipUnits", "STANDARD_GRAVITY", "SI_LIMITS", "attack_angle_policy_angle"]

#: Standard gravity [m/s^2] (the default of ``--gravity``).
STANDARD_GRAVITY = sp.Rational(980665, 100000)

#: Accepted ranges (exclusive bounds) of the SI inputs: wide enough for insects to elephants and
#: for other planets, narrow enough that the dimensionless constants stay representable.
SI_LIMITS = {
    "mass": (sp.Rational(1, 10**6), sp.Integer(10**6)),          # kg
    "stiffness": (sp.Rational(1, 10**3), sp.Integer(10**9)),     # N/m
    "leg_length": (sp.Rational(1, 10**4), sp.Integer(10**3)),    # m
    "gravity": (sp.Rational(1, 10**3), sp.Integer(10**3)),       # m/s^2
    "energy": (sp.Integer(0), sp.Integer(10**12)),               # J
    "apex_height": (sp.Integer(0), sp.Integer(10**4)),           # m
    "speed": (sp.Integer(0), sp.Integer(10**4)),                 # m/s (>= 0: running forward)
}


def _si(value, name: str, option: str, unit: str, allow_zero: bool = False) -> sp.Expr:
    v = exact_number(value, option)
    lo, hi = SI_LIMITS[name]
    ok = (lo <= v < hi) if allow_zero else (lo < v < hi)
    if not ok:
        left = "<=" if allow_zero else "<"
        raise InvalidParameter(option, value, f"a number with {sp.sstr(lo)} {left} {option} < {sp.sstr(hi)} [{unit}]")
    return v


@dataclass(frozen=True)
class SlipUnits:
    """Mass, stiffness, leg length and gravity of a SLIP in SI units, and the scalings they imply.

    Attributes
    ----------
    mass : sympy number   [kg]
    stiffness : sympy number   [N/m]
    leg_length : sympy number   [m]
    gravity : sympy number   [m/s^2]
    """

    mass: sp.Expr
    stiffness: sp.Expr
    leg_length: sp.Expr
    gravity: sp.Expr = STANDARD_GRAVITY

    @classmethod
    def from_user(cls, mass, stiffness, leg_length, gravity=None) -> "SlipUnits":
        """Validated constructor from user values (strings via the whitelist parser, numbers).

        Raises
        ------
        InvalidParameter
            Naming ``--mass``, ``--stiffness``, ``--leg-length`` or ``--gravity`` for a value that
            is not a real constant inside :data:`SI_LIMITS`.
        """
        return cls(_si(mass, "mass", "--mass", "kg"), _si(stiffness, "stiffness", "--stiffness", "N/m"),
                   _si(leg_length, "leg_length", "--leg-length", "m"),
                   STANDARD_GRAVITY if gravity is None else _si(gravity, "gravity", "--gravity", "m/s^2"))

    # ------------------------------------------------------------------ scales
    @property
    def gamma(self) -> sp.Expr:
        """Dimensionless leg stiffness ``k l0 / (m g)``."""
        return self.stiffness * self.leg_length / (self.mass * self.gravity)

    @property
    def time_unit(self) -> sp.Expr:
        """``sqrt(l0 / g)`` [s]: one model time unit."""
        return sp.sqrt(self.leg_length / self.gravity)

    @property
    def speed_unit(self) -> sp.Expr:
        """``sqrt(g l0)`` [m/s]: one model speed unit."""
        return sp.sqrt(self.gravity * self.leg_length)

    @property
    def energy_unit(self) -> sp.Expr:
        """``m g l0`` [J]: one model energy unit."""
        return self.mass * self.gravity * self.leg_length

    # ------------------------------------------------------------------ conversions
    def E0_from_energy(self, energy) -> sp.Expr:
        """``E0 = E / (m g l0)`` from the total energy ``E`` [J] (potential zero at the ground)."""
        return _si(energy, "energy", "--energy", "J") / self.energy_unit

    def E0_from_apex(self, apex_height, speed) -> sp.Expr:
        """``E0 = H / l0 + V^2 / (2 g l0)`` from an apex state: height ``H`` [m], forward speed ``V`` [m/s]."""
        H = _si(apex_height, "apex_height", "--apex-height", "m")
        V = _si(speed, "speed", "--speed", "m/s", allow_zero=True)
        return H / self.leg_length + V**2 / (2 * self.gravity * self.leg_length)

    def length_si(self, z):
        """Model length -> metres (works on SymPy numbers and mpf alike)."""
        return z * self._num(self.leg_length, z)

    def speed_si(self, v):
        """Model speed -> m/s."""
        return v * self._num(self.speed_unit, v)

    def time_si(self, t):
        """Model time -> seconds."""
        return t * self._num(self.time_unit, t)

    def energy_si(self, e):
        """Model energy -> joules."""
        return e * self._num(self.energy_unit, e)

    @staticmethod
    def _num(c: sp.Expr, like):
        if isinstance(like, sp.Basic):
            return c
        import mpmath  # noqa: PLC0415

        return mpmath.mpf(str(sp.N(c, mpmath.mp.dps + 10)))

    def to_dict(self) -> dict:
        """The SI inputs and the scalings (exact SymPy strings)."""
        return {"mass_kg": sp.sstr(self.mass), "stiffness_N_m": sp.sstr(self.stiffness),
                "leg_length_m": sp.sstr(self.leg_length), "gravity_m_s2": sp.sstr(self.gravity),
                "gamma": sp.sstr(self.gamma), "time_unit_s": sp.sstr(self.time_unit),
                "speed_unit_m_s": sp.sstr(self.speed_unit), "energy_unit_J": sp.sstr(self.energy_unit)}


def attack_angle_policy_angle(angle, reference: str) -> sp.Expr:
    """Leg angle ``phi`` of the constant-angle policy (44) for an angle of attack (radians).

    ``phi`` is measured as in (19) (from the downward vertical, ``h2 = z - cos(phi)``), and the
    touchdown section (20) needs the COM behind the toe, ``y = sin(phi) < 0``, with the toe below
    the hip, ``cos(phi) > 0``: ``phi = 2 pi - a`` with ``a`` the angle from the vertical,
    ``0 < a < pi/2``.  From the horizontal (the usual SLIP "angle of attack"), ``a = pi/2 - A``.

    Raises
    ------
    InvalidParameter
        Naming ``--angle-of-attack`` when the leg would not be ahead of and below the hip
        (``a`` outside ``(0, pi/2)``), or ``--from`` not ``vertical``/``horizontal``.
    """
    if reference not in ("vertical", "horizontal"):
        raise InvalidParameter("--from", reference, "vertical or horizontal")
    A = exact_number(angle, "--angle-of-attack")
    a = A if reference == "vertical" else sp.pi / 2 - A
    if not (sp.Integer(0) < a < sp.pi / 2):
        side = "behind the body (COM ahead of the toe at touchdown, off the section (20))" if (
            a <= 0 or a >= sp.pi) else "above the hip (toe never reaches the ground)" if a >= sp.pi / 2 else "vertical"
        raise InvalidParameter(
            "--angle-of-attack", angle,
            f"an angle from the {reference} with the leg ahead of and below the hip: 0 < A < pi/2 radians "
            f"(this A puts the leg {side})")
    return 2 * sp.pi - a
