"""Derivation of the SLIP model itself (Section 2.4): fields, flow, energy, section maps.

Registers the derivation ``slip_model``: the stance field (13) as Hamilton's equations of the
energy with the paper's potential (P1), the flight field (16) as its ``V = 0`` limit (P3, massless
leg), the closed-form flight flow (17) as the solution of (16), conservation of the energy in both
phases, and the lift Sigma of (23) as the energy solved for ``ydot`` on the touchdown circle (20)
with ``Pi o Sigma = id``.  Every identity is established with
:func:`~symfactor.symbolic.derivation.identity_holds` (simplify and random rational points).
"""

from __future__ import annotations

import sympy as sp

from .derivation import Derivation, Equation, identity_holds, register
from .models import slip2d, slip3d, t, theta, thetad, y, yd, z, zd

__all__ = ["hamiltonian_field", "slip_model_derivation"]


def hamiltonian_field(model) -> sp.Matrix:
    """Hamilton's equations of ``E = (yd^2 + zd^2 + I thetad^2)/2 + z + V`` (P1), in ``model.state``.

    With momenta ``p = M qdot``, ``M = diag(1, 1, I)``, the field is ``qdot' = M^{-1} (-dE/dq)``;
    this is eq. (13) derived rather than typed (Theorem 1, eq. (5), in velocity coordinates).
    """
    E = model.energy()
    q, v, m = model.configuration, model.velocities, model.masses
    rows = list(v) + [-sp.diff(E, qi) / mi for qi, mi in zip(q, m)]
    return sp.Matrix(rows)


@register("slip_model")
def slip_model_derivation() -> Derivation:
    """Section 2.4: eqs. (13), (16), (17), the energy and (20), (23) for the 2DoF and 3DoF models."""
    steps: list = []
    ok = True
    ranges6 = dict(zip((y, z, theta, yd, zd, thetad),
                       [(-0.6, 0.6), (0.6, 1.1), (-0.4, 0.4), (0.5, 1.5), (-1.0, 1.0), (-1.0, 1.0)]))
    for model, label in ((slip2d(), "2DoF"), (slip3d(), "3DoF")):
        state = model.state
        rng = [ranges6[c] for c in state]
        f1 = model.stance_field()
        H = hamiltonian_field(model)
        same = identity_holds(f1, H, state, rng, points=4)
        ok &= same
        steps.append(f"{label}: the stance field of (13) equals Hamilton's equations of the energy "
                     f"$E$ with $V = {sp.latex(model.V_symbolic)}$: {same}.")
        steps.append(Equation(r"\hat f_1(\hat x)", f1.T, "(13)"))
        # energy is a first integral of stance and flight
        E = model.energy()
        dE1 = (sp.Matrix([E]).jacobian(state) * f1)[0]
        f2 = model.flight_field()
        E_flight = E - model.V  # V = 0 in flight (P3, massless leg)
        dE2 = (sp.Matrix([E_flight]).jacobian(state) * f2)[0]
        c1 = identity_holds(dE1, 0, state, rng, points=4)
        c2 = identity_holds(dE2, 0, state, rng, points=4)
        ok &= c1 and c2
        steps.append(f"{label}: $dE/dt = 0$ along (13): {c1}; along (16) with $V = 0$: {c2}.")
        # (17) solves (16)
        flow = model.flight_flow(t)
        solves = identity_holds(sp.diff(flow, t), f2.subs(dict(zip(state, flow)), simultaneous=True),
                                [t, *state], [(0, 1)] + rng, points=4)
        starts = identity_holds(flow.subs(t, 0), sp.Matrix(state), state, rng, points=2)
        ok &= solves and starts
        steps.append(Equation(r"\hat f_2(\hat x)", f2.T, "(16)"))
        steps.append(Equation(r"\hat f_2^t(\hat x_0)", flow.T, "(17)",
                              note=f"solves (16): {solves}; equals the identity at t = 0: {starts}"))
    # Sigma (23): solve E = E0 for ydot on the touchdown circle (20), positive root
    model = slip2d()
    E0 = sp.Symbol("E_0", positive=True)
    on_circle = sp.simplify(model.energy().subs(y, -sp.sqrt(1 - z**2)))
    ydot_roots = sp.solve(sp.Eq(on_circle, E0), yd)
    ydot = [r for r in ydot_roots if sp.N(r.subs({z: sp.Rational(9, 10), zd: sp.Rational(-1, 10), E0: 2})) > 0][0]
    sigma_ok = identity_holds(model.Sigma()[2], ydot.subs(E0, model.E0), [z, zd],
                              [(0.7, 0.95), (-0.5, 0.5)], points=4)
    pi_sigma = identity_holds(model.Pi(model.Sigma()), sp.Matrix(model.reduced), list(model.reduced),
                              [(0.7, 0.95), (-0.5, 0.5)], points=3)
    ok &= sigma_ok and pi_sigma
    steps.append("On the touchdown circle $y^2 + z^2 = 1$, $y < 0$ (20) the potential vanishes (P3), and "
                 "the energy $E = E_0$ solved for the positive $\\dot y$ gives the lift of (23):")
    steps.append(Equation(r"\dot y = E_x^{-1}(E_0)", ydot, "(23)",
                          note=f"equals the model's Sigma: {sigma_ok}; Pi o Sigma = id: {pi_sigma}"))
    return Derivation("slip_model", "The SLIP model: fields, flow, energy and the section maps",
                      ("(13)", "(16)", "(17)", "(20)", "(23)", "P1-P3"), tuple(steps), None, ok)
