"""SLIP models as data (Section 2.4 of the paper).

A :class:`SlipModel` holds the potential ``V(y, z, theta)`` (without gravity), the total energy
``E0`` and, for the 3DoF model, the moment of inertia ``I``.  From these it builds the stance
vector field (13), the flight vector field (16) and its flow (17), the energy, the time-reversal
symmetries (14), (18), the reduced Poincare coordinates and the maps Sigma, Pi of (22)-(24).

The assumptions P1-P3 are checked when a model is built; a potential that violates P2 or P3 is
refused with :class:`~symfactor.symbolic.errors.InvalidModel` naming the condition.

Coordinates (dimensionless, Section 2.4.1):

* full state ``xhat = (y, z, theta, yd, zd, thetad)`` (3DoF) or ``(y, z, yd, zd)`` (2DoF);
* reduced state ``x = (z, theta, zd, thetad)`` or ``(z, zd)`` on the touchdown section (20).
"""

from __future__ import annotations

import functools
import random
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import sympy as sp

from ..errors import InvalidModel, InvalidParameter
from ..expressions import exact_number, parse_expression, safe_sympify
from ..zero import is_zero

__all__ = [
    "t", "y", "z", "theta", "yd", "zd", "thetad",
    "z0", "zd0", "theta0", "thetad0", "zeta", "psi",
    "SlipModel", "slip2d", "slip3d", "model_from_cli", "p2_configuration", "generic_slip", "slip_of_dof",
    "DEFAULT_2D", "DEFAULT_3D", "BUILTIN_DEFAULTS", "MODEL_BOUNDS", "MODEL_CONSTANT_BOUND",
]

# Time and state symbols.  All real; the leg length zeta is positive.
t = sp.Symbol("t", real=True)
y, z, theta = sp.symbols("y z theta", real=True)
yd, zd, thetad = sp.symbols("yd zd thetad", real=True)
# Liftoff state (arguments of a policy phi(t, x0)).
z0, zd0, theta0, thetad0 = sp.symbols("z0 zd0 theta0 thetad0", real=True)
# Polar coordinates of the COM about the toe (Fig. 1): y = zeta sin(psi), z = zeta cos(psi).
zeta = sp.Symbol("zeta", positive=True)
psi = sp.Symbol("psi", real=True)

#: Defaults of the paper's examples (Section 3.3.2 and the Fig. 5 caption), exact.
DEFAULT_2D = MappingProxyType({"E0": sp.Rational(21, 10), "gamma": sp.Integer(13)})
DEFAULT_3D = MappingProxyType(
    {
        "E0": sp.Rational(21, 10),
        "gamma": sp.Rational(53, 4),
        "I": sp.Rational(489, 1000),
        "c_tt": sp.Integer(400),
        "c_tp": sp.Integer(-12),
        "c_pp": sp.Integer(0),
    }
)

#: The built-in models by command-line name, with their default constants.
BUILTIN_DEFAULTS = MappingProxyType({"slip2d": DEFAULT_2D, "slip3d": DEFAULT_3D})

_ZETA = sp.sqrt(y**2 + z**2)
_PSI = sp.atan(y / z)


def _random_rational(rng: random.Random, lo: float, hi: float) -> sp.Rational:
    return sp.Rational(rng.randint(int(lo * 997), int(hi * 997)), 997)


def _vanishes_at_rest_length(V: sp.Expr) -> bool:
    """True when ``V`` is *exactly* ``0`` once the leg length is set to its rest value 1.

    On the circle ``zeta = 1`` the leg length ``zeta`` (a symbol of ``V``, or ``sqrt(y^2 + z^2)``
    and its powers written out) equals 1, so substituting 1 for it is exact there; a result that
    is literally ``0`` proves P3 without sampling or simplification (``(zeta - 1) W`` for every
    finite ``W``).  ``False`` means undecided: :meth:`SlipModel.from_potential` then decides on
    the angle-parametrised circle as before.
    """
    return sp.sympify(V).subs(zeta, 1).subs(_ZETA, 1) == 0


def _is_zero(expr: sp.Expr, symbols, ranges, *, seed: int = 2004, points: int = 6) -> bool:
    """True when ``expr`` simplifies to zero *and* vanishes at random rational points."""
    expr = sp.sympify(expr)
    if expr == 0:
        return True
    rng = random.Random(seed)
    for _ in range(points):
        subs = {s: _random_rational(rng, *r) for s, r in zip(symbols, ranges)}
        val = sp.N(expr.subs(subs), 30)
        if not val.is_number or abs(complex(val)) > 1e-20:
            return False
    return is_zero(expr)


#: Sanity bounds of the dimensionless model constants (inclusive), chosen so that every numeric
#: command answers within seconds to a minute at the corners (measured with ``symfactor orbit``/
#: ``fixed-point --dps 15``): ``E0 = E/(m g l0)`` is about 2-6 for running animals, 1e4 means an
#: apex 10^4 leg lengths high (flight time ~280); ``gamma = k l0/(m g)`` is 7-30 for animals and a
#: few hundred for stiff robots, 1e4 gives a stance of ~0.03 time units; ``I = I/(m l0^2)`` below
#: 1e-2 (radius of gyration under a tenth of the leg) makes the pitch dynamics so stiff that a
#: single stride takes tens of seconds (slip2d is the model for a point mass).  Every other model
#: constant (the pitch potential's ``c_tt, c_tp, c_pp``, a user potential's parameters) has
#: modulus at most 1e4.  Outside these, a dimensionless model is almost surely a units mistake.
MODEL_BOUNDS = MappingProxyType({"E0": (0, 10**4), "gamma": (0, 10**4), "I": (sp.Rational(1, 100), 10**4)})
#: Bound of the modulus of any other model constant.
MODEL_CONSTANT_BOUND = 10**4


def _check_bounds(params) -> None:
    for name, value in params.items():
        if name in MODEL_BOUNDS:
            lo, hi = MODEL_BOUNDS[name]
            ok = (value > lo if lo == 0 else value >= lo) and value <= hi
            expected = (f"{'0 <' if lo == 0 else f'{lo} <='} {name} <= {hi} (sanity bound of the dimensionless "
                        "model; a value outside it is almost surely a units mistake)")
        else:
            ok = abs(value) <= MODEL_CONSTANT_BOUND
            expected = (f"|{name}| <= {MODEL_CONSTANT_BOUND} (sanity bound of a dimensionless model constant)")
        if not ok:
            raise InvalidParameter(name, sp.sstr(value) if len(sp.sstr(value)) < 40 else f"about {sp.N(value, 4)}",
                                   expected)


@dataclass(frozen=True)
class SlipModel:
    """A 2DoF or 3DoF SLIP model satisfying P1-P3.

    Parameters
    ----------
    dof : {2, 3}
        2: point mass (no pitch); 3: rigid body with pitch ``theta`` (Fig. 1).
    V_r : sympy.Expr
        Radial factor of the potential as a function of :data:`zeta`, with ``V_r(1) = 0`` (P3).
    V_p : sympy.Expr
        Second factor, a function of ``y, z, theta`` and/or :data:`psi` (P3); ``1`` for the
        plain radial spring.
    params : mapping
        Exact values of the named parameters (``E0``, ``gamma``, ``I``, potential constants).
    name : str
        Label used in reports.

    Notes
    -----
    The potential is ``V = V_r(zeta) V_p`` (P3); total potential energy ``z + V`` (P1).
    Construction checks P2, ``V(y, z, theta) = V(-y, z, -theta)``, symbolically, and P3,
    ``V_r(1) = 0``.  Use :meth:`from_potential` for a potential given as one expression.
    """

    dof: int
    V_r: sp.Expr
    V_p: sp.Expr = sp.Integer(1)
    params: Mapping[str, sp.Expr] = field(default_factory=dict)
    name: str = ""
    check: bool = True

    def __post_init__(self):
        if self.dof not in (2, 3):
            raise InvalidParameter("dof", self.dof, "2 (slip2d) or 3 (slip3d)")
        object.__setattr__(self, "params", MappingProxyType({k: exact_number(v, k) for k, v in self.params.items()}))
        if "E0" not in self.params:
            raise InvalidParameter("E0", None, "the total energy E0 among the model parameters")
        if self.dof == 3 and "I" not in self.params:
            raise InvalidParameter("I", None, "the moment of inertia I for the 3DoF model")
        if self.dof == 3 and not self.params["I"] > 0:
            raise InvalidParameter("I", self.params["I"], "a positive moment of inertia")
        if not self.params["E0"] > 0:
            raise InvalidParameter("E0", self.params["E0"], "a positive total energy (gravity potential z > 0 at touchdown)")
        if "gamma" in self.params and not self.params["gamma"] > 0:
            raise InvalidParameter("gamma", self.params["gamma"], "a positive leg stiffness")
        _check_bounds(self.params)
        object.__setattr__(self, "_derived", {})  # V and the stance field, built once (not fields)
        if self.check:
            self.validate()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_potential(cls, dof: int, V: sp.Expr, params: Mapping[str, sp.Expr], name: str = ""):
        """Build a model from one potential expression ``V(y, z, theta)``.

        P3 is then checked as ``V = 0`` on the unit circle ``zeta = 1`` (for analytic ``V``
        this is equivalent to a factorisation ``V = (zeta - 1) W``); ``V_r`` is recorded as
        ``zeta - 1`` and ``V_p`` as ``V / (zeta - 1)``.
        """
        Vc = sp.sympify(V).subs({zeta: _ZETA, psi: _PSI})
        if not _vanishes_at_rest_length(V):
            # P3 on zeta = 1, parametrised by the angle.
            a = sp.Symbol("a", real=True)
            on_circle = Vc.subs({y: sp.sin(a), z: sp.cos(a)}, simultaneous=True)
            on_circle = on_circle.subs({sp.Symbol(k, real=True): v for k, v in params.items()})
            if not _is_zero(on_circle, [a, theta], [(-1.2, 1.2), (-1, 1)]):
                raise InvalidModel("P3", f"V = {V} does not vanish on the rest-length circle zeta = 1")
        return cls(dof=dof, V_r=zeta - 1, V_p=sp.simplify(Vc / (_ZETA - 1)), params=params, name=name)

    # ------------------------------------------------------------------ potential
    @property
    def symbols(self) -> dict[str, sp.Symbol]:
        """Parameter symbols by name (as they appear in ``V_r`` and ``V_p``)."""
        return {k: sp.Symbol(k, real=True) for k in self.params}

    def _bind(self, expr: sp.Expr) -> sp.Expr:
        subs = {}
        for s in sp.sympify(expr).free_symbols:
            if s.name in self.params and s not in (y, z, theta, zeta, psi):
                subs[s] = self.params[s.name]
        return sp.sympify(expr).subs(subs)

    @property
    def V(self) -> sp.Expr:
        """The potential ``V(y, z, theta)`` with parameter values substituted (P3 product)."""
        if "V" not in self._derived:
            self._derived["V"] = self._bind(self.V_r * self.V_p).subs({zeta: _ZETA, psi: _PSI})
        return self._derived["V"]

    @property
    def V_symbolic(self) -> sp.Expr:
        """The potential with parameters kept as symbols, in ``zeta, psi`` where given so."""
        return self.V_r * self.V_p

    @property
    def E0(self) -> sp.Expr:
        return sp.sympify(self.params["E0"])

    @property
    def I(self) -> sp.Expr:  # noqa: E743 - the paper's name
        """Moment of inertia of the pitch; ``0`` for the 2DoF model, which has no pitch."""
        return sp.sympify(self.params.get("I", 0)) if self.dof == 3 else sp.Integer(0)

    def validate(self) -> None:
        """Check P1-P3 (Section 2.4.1); raise :class:`InvalidModel` naming the failed one."""
        Vr1 = self._bind(self.V_r).subs(zeta, 1)
        if not is_zero(Vr1):
            raise InvalidModel("P3", f"V_r(1) = {sp.simplify(Vr1)} != 0 for V_r = {self.V_r}")
        V = self.V
        if self.dof == 2 and theta in V.free_symbols:
            raise InvalidModel("P1", "the 2DoF model has no pitch: V must not depend on theta")
        free = V.free_symbols - {y, z, theta}
        if free:
            raise InvalidModel("P1", f"V has unbound parameters {sorted(map(str, free))}; give their values")
        mirrored = V.subs({y: -y, theta: -theta}, simultaneous=True)
        if not _is_zero(V - mirrored, [y, z, theta], [(-0.7, 0.7), (0.5, 1.2), (-0.5, 0.5)]):
            raise InvalidModel("P2", f"V(y, z, theta) != V(-y, z, -theta) for V = {V}")

    # ------------------------------------------------------------------ coordinates
    @property
    def state(self) -> tuple[sp.Symbol, ...]:
        """Full state ``xhat`` in the paper's order."""
        return (y, z, theta, yd, zd, thetad) if self.dof == 3 else (y, z, yd, zd)

    @property
    def reduced(self) -> tuple[sp.Symbol, ...]:
        """Reduced Poincare coordinates ``x = Pi(xhat)``."""
        return (z, theta, zd, thetad) if self.dof == 3 else (z, zd)

    @property
    def coordinate_names(self) -> list[str]:
        return ["z", "theta", "zd", "thetad"] if self.dof == 3 else ["z", "zd"]

    @property
    def liftoff(self) -> tuple[sp.Symbol, ...]:
        """Liftoff-state symbols, arguments of a policy ``phi(t, x0)``."""
        return (z0, theta0, zd0, thetad0) if self.dof == 3 else (z0, zd0)

    # ------------------------------------------------------------------ shape (data for the numeric layer)
    @property
    def state_dim(self) -> int:
        """Length of the full state ``xhat``."""
        return len(self.state)

    @property
    def section_dim(self) -> int:
        """Length of the reduced state ``x`` on the touchdown section (20)."""
        return len(self.reduced)

    @property
    def configuration(self) -> tuple[sp.Symbol, ...]:
        """Configuration coordinates ``(y, z[, theta])``, the arguments of ``V``."""
        return self.state[: self.state_dim // 2]

    @property
    def velocities(self) -> tuple[sp.Symbol, ...]:
        """Velocities ``(yd, zd[, thetad])``, in the order of :attr:`configuration`."""
        return self.state[self.state_dim // 2:]

    @property
    def masses(self) -> tuple[sp.Expr, ...]:
        """Kinetic weights of :attr:`velocities`: kinetic energy ``sum(m v^2) / 2`` (``1, 1[, I]``)."""
        return (sp.Integer(1), sp.Integer(1), self.I)[: len(self.velocities)]

    @property
    def reduced_index(self) -> tuple[int, ...]:
        """Index map of :meth:`Pi`: position in ``xhat`` of each reduced coordinate."""
        return tuple(self.state.index(v) for v in self.reduced)

    @property
    def reduced_pairs(self) -> tuple[tuple[int, int], ...]:
        """``(position, velocity)`` index pairs in the reduced state (``z`` first)."""
        pos = [c for c in self.configuration if c in self.reduced]
        return tuple((self.reduced.index(c), self.reduced.index(self.velocities[self.configuration.index(c)]))
                     for c in pos)

    @property
    def reduced_masses(self) -> tuple[tuple[int, sp.Expr], ...]:
        """``(index, mass)`` of each velocity in the reduced state (``ydot^2`` follows from them, P3)."""
        return tuple((self.reduced.index(v), m) for v, m in zip(self.velocities, self.masses) if v in self.reduced)

    @property
    def G_signs(self) -> tuple[int, ...]:
        """Diagonal of :attr:`G` (reduced time reversal)."""
        return tuple(int(self.G[i, i]) for i in range(self.section_dim))

    @property
    def G_hat_signs(self) -> tuple[int, ...]:
        """Diagonal of :attr:`G_hat` (full time reversal)."""
        return tuple(int(self.G_hat[i, i]) for i in range(self.state_dim))

    @property
    def symmetric_family(self) -> tuple[sp.Symbol, ...]:
        """Parameters of the symmetric stance orbits: the coordinates of ``Fix G-hat`` (mid-stance)
        other than ``ydot``, which energy conservation fixes: ``(z,)`` or ``(z, thetad)``.

        A symmetric stance orbit crosses ``Fix G-hat`` at mid-stance; this family has one
        parameter (2DoF, footnote 12) or two (3DoF).
        """
        return tuple(c for c, s in zip(self.state, self.G_hat_signs) if s == 1 and c != yd)

    @property
    def portrait(self) -> Mapping:
        """Layout of a phase portrait around a fixed point: the offset ``step`` of the ``k``-th of
        ``K`` starts (``x + step k / K``), the projected ``pairs`` of reduced coordinates, their
        TeX ``names`` and the ``figsize`` (the 3DoF portrait shows ``(zd0, theta0)`` and
        ``(zd0, thetad0)``)."""
        if self.dof == 3:
            return MappingProxyType({"step": (0.0, 0.002, 0.003, 0.01), "pairs": ((2, 1), (2, 3)),
                                     "names": (r"$z_0$", r"$\theta_0$", r"$\dot z_0$", r"$\dot\theta_0$"),
                                     "figsize": (10, 4.8)})
        return MappingProxyType({"step": (0.01, 0.0), "pairs": ((0, 1),), "names": (r"$z_0$", r"$\dot z_0$"),
                                 "figsize": (6.4, 5.4)})

    @property
    def label(self) -> str:
        """Display name: the given name, or ``slip2d``/``slip3d``."""
        return self.name or f"slip{self.dof}d"

    # ------------------------------------------------------------------ vector fields
    def stance_field(self) -> sp.Matrix:
        """Stance vector field :math:`\\hat f_1` of eq. (13) (a fresh copy of the field built once)."""
        if "stance" not in self._derived:
            V = self.V
            rows = [yd, zd, -sp.diff(V, y), -1 - sp.diff(V, z)]
            if self.dof == 3:
                rows = [yd, zd, thetad, -sp.diff(V, y), -1 - sp.diff(V, z), -sp.diff(V, theta) / self.I]
            self._derived["stance"] = sp.ImmutableMatrix(rows)
        return sp.Matrix(self._derived["stance"])

    def flight_field(self) -> sp.Matrix:
        """Flight vector field :math:`\\hat f_2` of eq. (16)."""
        rows = [yd, zd, thetad, 0, -1, 0] if self.dof == 3 else [yd, zd, 0, -1]
        return sp.Matrix(rows)

    def flight_flow(self, time: sp.Expr = t, start=None) -> sp.Matrix:
        """Closed-form flight flow :math:`\\hat f_2^t(\\hat x_0)` of eq. (17) on the full state."""
        s = dict(zip(self.state, start)) if start is not None else {v: v for v in self.state}
        Y, Z, YD, ZD = s[y], s[z], s[yd], s[zd]
        rows = [Y + YD * time, Z + ZD * time - time**2 / 2]
        if self.dof == 3:
            rows += [s[theta] + s[thetad] * time, YD, ZD - time, s[thetad]]
        else:
            rows += [YD, ZD - time]
        return sp.Matrix(rows)

    def energy(self) -> sp.Expr:
        """Total energy (kinetic + gravity + V), conserved in stance and flight."""
        kin = (yd**2 + zd**2) / 2 + (self.I * thetad**2 / 2 if self.dof == 3 else 0)
        return kin + z + self.V

    # ------------------------------------------------------------------ symmetries
    @property
    def G_hat(self) -> sp.Matrix:
        """Common time-reversal symmetry :math:`\\hat G` of (14) and (18) (the ``-`` choice)."""
        d = [-1, 1, -1, 1, -1, 1] if self.dof == 3 else [-1, 1, 1, -1]
        return sp.diag(*d)

    @property
    def G(self) -> sp.Matrix:
        """Restriction of :math:`\\hat G` to the reduced coordinates: ``diag(1, -1, -1, 1)``."""
        return sp.diag(1, -1, -1, 1) if self.dof == 3 else sp.diag(1, -1)

    # ------------------------------------------------------------------ section maps
    def ydot_squared(self, x=None, *, E0=None, I=None) -> sp.Expr:  # noqa: E741
        """``ydot^2`` from energy conservation on the touchdown section (V = 0 there, P3).

        ``E0``/``I`` replace the model's constants (e.g. by symbols, for a model-free derivation).
        """
        x = dict(zip(self.reduced, x)) if x is not None else {v: v for v in self.reduced}
        val = 2 * ((self.E0 if E0 is None else E0) - x[z]) - x[zd] ** 2
        if self.dof == 3:
            val -= (self.I if I is None else I) * x[thetad] ** 2
        return val

    def Sigma(self, x=None) -> sp.Matrix:
        """Lift of a reduced touchdown state to the full state, eq. (23).

        ``y = -sqrt(1 - z^2)`` (COM behind the toe, eq. (20)), ``ydot = +sqrt(ydot^2)``.
        """
        x = list(x) if x is not None else list(self.reduced)
        xs = dict(zip(self.reduced, x))
        Y = -sp.sqrt(1 - xs[z] ** 2)
        YD = sp.sqrt(self.ydot_squared(x))
        if self.dof == 3:
            return sp.Matrix([Y, xs[z], xs[theta], YD, xs[zd], xs[thetad]])
        return sp.Matrix([Y, xs[z], YD, xs[zd]])

    def Pi(self, xhat=None) -> sp.Matrix:
        """Projection :math:`\\Pi` of the full state onto the reduced coordinates."""
        xhat = dict(zip(self.state, xhat)) if xhat is not None else {v: v for v in self.state}
        return sp.Matrix([xhat[v] for v in self.reduced])

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v}" for k, v in self.params.items())
        label = self.name or f"slip{self.dof}d"
        return f"SlipModel({label}: V={sp.sstr(self.V_symbolic)}; {params})"


@functools.cache
def _paper_model(dof: int) -> SlipModel:
    """The paper's model of ``dof`` with every default: built and validated once per process
    (a :class:`SlipModel` is immutable, so every caller may share it and its derived fields)."""
    return slip3d(name="slip3d", _shared=False) if dof == 3 else slip2d(name="slip2d", _shared=False)


def slip2d(E0=None, gamma=None, potential: sp.Expr | str | None = None, params=None, name="slip2d", *,
           _shared: bool = True) -> SlipModel:
    """The 2DoF SLIP; defaults ``E0 = 2.1``, ``V = gamma/2 (zeta - 1)^2`` with ``gamma = 13``."""
    if _shared and E0 is None and gamma is None and potential is None and not params and name == "slip2d":
        return _paper_model(2)
    p = dict(DEFAULT_2D)
    p.update(params or {})
    if E0 is not None:
        p["E0"] = exact_number(E0, "E0")
    if gamma is not None:
        p["gamma"] = exact_number(gamma, "gamma")
    if potential is None:
        g = sp.Symbol("gamma", real=True)
        return SlipModel(2, V_r=g / 2 * (zeta - 1) ** 2, V_p=sp.Integer(1), params=p, name=name)
    V = _potential_expr(potential, p)
    return SlipModel.from_potential(2, V, p, name=name)


def slip3d(E0=None, gamma=None, I=None, potential: sp.Expr | str | None = None, params=None, name="slip3d", *,
           _shared: bool = True) -> SlipModel:
    """The 3DoF SLIP of Fig. 5: ``V_r = gamma/2 (zeta-1)^2``, ``V_p = 1 + c_tt theta^2 + c_tp theta psi + c_pp psi^2``."""
    if (_shared and E0 is None and gamma is None and I is None and potential is None and not params
            and name == "slip3d"):
        return _paper_model(3)
    p = dict(DEFAULT_3D)
    p.update(params or {})
    for key, val in (("E0", E0), ("gamma", gamma), ("I", I)):
        if val is not None:
            p[key] = exact_number(val, key)
    if potential is None:
        g, ctt, ctp, cpp = (sp.Symbol(n, real=True) for n in ("gamma", "c_tt", "c_tp", "c_pp"))
        V_p = 1 + ctt * theta**2 + ctp * theta * psi + cpp * psi**2
        return SlipModel(3, V_r=g / 2 * (zeta - 1) ** 2, V_p=V_p, params=p, name=name)
    V = _potential_expr(potential, p)
    return SlipModel.from_potential(3, V, p, name=name)


def _potential_expr(potential, params) -> sp.Expr:
    if isinstance(potential, str):
        names = {"y": y, "z": z, "theta": theta, "zeta": zeta, "psi": psi}
        base = dict(names)
        names.update({k: sp.Symbol(k, real=True) for k in params})
        expr = parse_expression(potential, names, what="potential")
        if params:
            # parsed once more with the parameter values in place, so the size limits of the
            # parser also hold after substitution (a tower c**c**c is harmless as symbols and
            # enormous with c = 9)
            values = {k: exact_number(v, k) for k, v in params.items()}
            parse_expression(potential, base, values, what="potential (with its parameter values)")
        return expr
    return safe_sympify(potential, "potential")


def slip_of_dof(dof: int) -> SlipModel:
    """The paper's model with ``dof`` degrees of freedom (its layout serves model-free derivations)."""
    if dof not in (2, 3):
        raise InvalidParameter("dof", dof, "2 (slip2d) or 3 (slip3d)")
    return slip3d() if dof == 3 else slip2d()


def p2_configuration(dof: int) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Expr, ...]]:
    """The configuration ``(y, z[, theta])`` of the ``dof`` model and its P2 mirror image ``(-y, z[, -theta])``."""
    q = (y, z, theta) if dof == 3 else (y, z)
    return q, tuple(c.subs({y: -y, theta: -theta}, simultaneous=True) for c in q)


def generic_slip(dof: int, V: sp.Expr, name: str | None = None) -> SlipModel:
    """A ``dof`` SLIP with a symbolic (possibly undefined-function) potential ``V``, unchecked.

    P1-P3 validation is skipped (``check=False``) because it needs a concrete potential; the
    constants are the paper's ``E0 = 2.1`` (and ``I = 0.489`` with pitch).
    """
    params = {"E0": sp.Rational(21, 10)}
    if dof == 3:
        params["I"] = sp.Rational(489, 1000)
    return SlipModel(dof, V_r=sp.Integer(1), V_p=V, params=params, name=name or f"generic{dof}d", check=False)


def model_from_cli(model: str, E0=None, gamma=None, I=None, potential=None, params=None) -> SlipModel:
    """Build a model from CLI strings (``--model``, ``--E0``, ``--gamma``, ``--I``, ``--potential``)."""
    conv = {k: (None if v is None else exact_number(v, f"--{k}")) for k, v in (("E0", E0), ("gamma", gamma), ("I", I))}
    if model == "slip2d":
        if I is not None:
            raise InvalidParameter("--I", I, "no moment of inertia for slip2d (it has no pitch)")
        return slip2d(conv["E0"], conv["gamma"], potential, params)
    if model == "slip3d":
        return slip3d(conv["E0"], conv["gamma"], conv["I"], potential, params)
    raise InvalidParameter("--model", model, "slip2d or slip3d")
