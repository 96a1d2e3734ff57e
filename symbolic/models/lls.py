"""The Lateral Leg Spring (LLS) of Schmitt & Holmes (2000), built through the public model API.

Body: a rigid body in the plane, COM ``c = (x, y)``, orientation ``theta`` measured clockwise
from ``+y``, body axis ``e = (sin theta, cos theta)``, ``e' = (cos theta, -sin theta)`` (to the
body's right); mass ``m``, moment of inertia ``I``.  One massless linear leg spring at a time is
attached at the hip ``h = c + d e`` (``d < 0``: behind the COM); the foot ``f`` is fixed during
stance.  Coordinates are foot-fixed (``f = 0``; the model is invariant under translations and
rotations, so nothing is lost), and the stance equations are derived from the Lagrangian

.. math:: L = \\tfrac m2 (\\dot x^2 + \\dot y^2) + \\tfrac I2 \\dot\\theta^2 - \\tfrac k2 (\\eta - \\eta_0)^2,
          \\qquad \\eta = |h - f|.

Touchdown places the foot at ``f = h + eta0 (sin(theta - s beta), cos(theta - s beta))``
(``s = +1`` left stance); liftoff is ``eta = eta0`` with ``eta' > 0`` (guard ``eta^2 - eta0^2``
crossed upwards; the root at ``t = 0`` is skipped).  The section is touchdown in body-centric
coordinates ``(v, delta, omega)``: speed, heading of the velocity relative to the body axis
``atan2(c'.e', c'.e)``, and ``theta'``; the lift puts the body at ``theta = 0``.  The step map
is ``P = M o (left stance -> next touchdown)`` with the mirror ``M: (v, delta, omega) ->
(v, -delta, -omega)``; at fixed energy ``E = m v^2/2 + I omega^2/2`` it is a map of
``(delta, omega)`` (section ``"energy"``), and the 3-D map of section ``"full"`` has the extra
eigenvalue 1 of the conserved energy.

SI units; defaults m = 0.0025 kg, I = 2.04e-7 kg m^2, eta0 = 0.01 m, k = 3.5 N/m, beta = 1 rad,
d = -0.0025 m, E = m 0.25^2 / 2 J.

References
----------
J. Schmitt, P. Holmes, "Mechanical models for insect locomotion: dynamics and stability in the
horizontal plane I. Theory", Biol. Cybern. 83 (2000) 501-515.
"""

from __future__ import annotations

import functools

import sympy as sp

from .hybrid import Guard, HybridModel, Parameter, Phase, Reversor, Section, Transition, real_symbols

__all__ = ["lls", "LLS_STATE", "noether_charge", "lls_lagrangian"]

x, y, theta, xd, yd, thetad = LLS_STATE = real_symbols(["x", "y", "theta", "xd", "yd", "thetad"])
v, delta, omega = real_symbols(["v", "delta", "omega"])
m, I, eta0, k, d, beta, E = real_symbols(["m", "I", "eta0", "k", "d", "beta", "E"])

_R = sp.Rational


def _atan2(a, b):
    """``atan2(a, b) = 2 atan(a / (sqrt(a^2 + b^2) + b))`` (exact off the negative b-axis; Taylor-compilable)."""
    return 2 * sp.atan(a / (sp.sqrt(a**2 + b**2) + b))


def lls_lagrangian() -> tuple[sp.Expr, sp.Expr]:
    """``(L, eta)`` of the stance phase in foot-fixed coordinates (foot at the origin)."""
    hx, hy = x + d * sp.sin(theta), y + d * sp.cos(theta)
    eta = sp.sqrt(hx**2 + hy**2)
    L = m * (xd**2 + yd**2) / 2 + I * thetad**2 / 2 - k * (eta - eta0) ** 2 / 2
    return L, eta


def noether_charge(L, q, qd, generator) -> tuple[sp.Expr, sp.Expr]:
    """Noether charge ``sum p_i xi_i`` of a point symmetry ``q -> q + eps xi(q)`` of ``L``,
    with the variation ``delta L = sum dL/dq_i xi_i + dL/dqd_i (d xi_i/dt)`` (zero for a symmetry)."""
    xi = list(generator)
    dxi = [sum(sp.diff(g, qj) * vj for qj, vj in zip(q, qd)) for g in xi]
    var = sum(sp.diff(L, qi) * g for qi, g in zip(q, xi)) + sum(sp.diff(L, vi) * dg for vi, dg in zip(qd, dxi))
    return sum(sp.diff(L, vi) * g for vi, g in zip(qd, xi)), var


def lls(**values) -> HybridModel:
    """The LLS step map as a :class:`HybridModel` (parameters by keyword, validated)."""
    base = _lls()
    return base.with_params(**values) if values else base


@functools.lru_cache(maxsize=None)
def _lls() -> HybridModel:
    """The LLS at its default parameter values, built once (the stance field is derived from the
    Lagrangian); :meth:`HybridModel.with_params` gives the others (immutable, shared)."""
    L, eta = lls_lagrangian()
    q, qd = (x, y, theta), (xd, yd, thetad)
    # rotation about the foot, counter-clockwise: (x, y) -> (x - eps y, y + eps x), theta -> theta - eps
    J, _ = noether_charge(L, q, qd, (-y, x, sp.Integer(-1)))
    stance = Phase.from_lagrangian("left stance", L, q, qd, invariants={"angular momentum about the foot": J})
    liftoff = Guard("liftoff eta = eta0", eta**2 - eta0**2, +1)
    # touchdown lift, body at theta = 0: hip h = -eta0 (sin(-beta), cos(-beta)), c = h - d e(0)
    v_of = sp.sqrt((2 * E - I * omega**2) / m)

    def sigma(speed):
        return (eta0 * sp.sin(beta), -eta0 * sp.cos(beta) - d, sp.Integer(0),
                speed * sp.sin(delta), speed * sp.cos(delta), omega)

    a = xd * sp.cos(theta) - yd * sp.sin(theta)   # c'.e'
    b = xd * sp.sin(theta) + yd * sp.cos(theta)   # c'.e
    heading = _atan2(a, b)
    # the fore-aft reversal G maps the touchdown (leg at -beta to the body axis) to a state with the
    # leg at pi + beta, heading -delta and the same omega: a G-symmetric stance ends there
    hx, hy = x + d * sp.sin(theta), y + d * sp.cos(theta)
    leg_right = -(hx * sp.cos(theta) - hy * sp.sin(theta))   # (f - h).e'
    leg_fore = -(hx * sp.sin(theta) + hy * sp.cos(theta))    # (f - h).e
    symmetric = (leg_right + eta0 * sp.sin(beta), leg_fore + eta0 * sp.cos(beta), heading + delta, thetad - omega)
    w_max = sp.Rational(7, 10) * sp.sqrt(2 * E / I)
    sections = (
        Section("energy", (delta, omega), sigma(v_of), (heading, thetad), post=(-delta, -omega),
                doc="touchdown at fixed energy E: (delta, omega); P = M o F",
                box=((-sp.Rational(6, 5), sp.Rational(6, 5)), (-w_max, w_max)),
                symmetry=symmetric, symmetry_reversor="fore-aft reversal"),
        Section("full", (v, delta, omega), sigma(v), (sp.sqrt(xd**2 + yd**2), heading, thetad),
                post=(v, -delta, -omega), doc="touchdown (v, delta, omega); energy gives an eigenvalue 1",
                symmetry=symmetric, symmetry_reversor="fore-aft reversal"),
    )
    reversors = (
        Reversor("velocity reversal", "left stance", (x, y, theta, -xd, -yd, -thetad), "reversal",
                 doc="T: every natural mechanical system"),
        Reversor("mirror reversal", "left stance", (-x, y, -theta, xd, -yd, thetad), "reversal",
                 doc="reflection in the line x = 0 through the foot, with time reversal"),
        Reversor("fore-aft reversal", "left stance", (x, -y, -theta, -xd, yd, thetad), "reversal",
                 doc="reflection in the line y = 0 through the foot (keeps the heading), with time reversal"),
        Reversor("left-right mirror", "left stance", (-x, y, -theta, -xd, yd, -thetad), "equivariance",
                 doc="reflection x -> -x maps stance orbits to stance orbits"),
    )
    params = (
        Parameter("m", _R(25, 10000), lo=0, unit="kg", doc="body mass", positive=True),
        Parameter("I", _R(204, 10**9), lo=0, unit="kg m^2", doc="moment of inertia about the COM", positive=True),
        Parameter("eta0", _R(1, 100), lo=0, unit="m", doc="leg rest length", positive=True),
        Parameter("k", _R(35, 10), lo=0, unit="N/m", doc="leg stiffness", positive=True),
        Parameter("beta", sp.Integer(1), lo=0, hi=sp.pi / 2, unit="rad", doc="leg angle to the body axis at touchdown",
                  positive=True),
        Parameter("d", _R(-25, 10000), lo=_R(-1, 100), hi=_R(1, 100), unit="m",
                  doc="hip (centre of pressure) offset along the body axis; < 0 behind the COM"),
        Parameter("E", _R(25, 10000) * _R(1, 16) / 2, lo=0, unit="J", doc="total energy m v^2/2 + I omega^2/2",
                  positive=True),
    )
    return HybridModel(
        name="lls", parameters=params, phases=(stance,),
        cycle=(Transition("left stance", liftoff, t_max=20 * sp.pi * sp.sqrt(m / k)),),
        sections=sections, reversors=reversors,
        doc="Lateral Leg Spring (Schmitt & Holmes 2000): step map P = M o F at touchdown",
    )
