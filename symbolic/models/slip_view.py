"""A :class:`~symfactor.symbolic.models.hybrid.HybridModel` view of a :class:`SlipModel`.

slip2d and slip3d have their own engine (:mod:`symfactor.numeric.return_map`); this view lists
them next to the other models (``symfactor models``) and runs them through the general engine
(``HybridMap(slip_hybrid_view(m), policy=...)``, :mod:`symfactor.numeric.hybrid_map`): stance (13)
and flight (16) phases, liftoff ``zeta = 1`` upwards and touchdown ``z - cos(phi) = 0`` downwards
with the leg angle ``phi = phi(t, x_LO)`` a policy variable of the guard (bound by the map's
``policy``, an expression in ``t`` and ``z0, zd0[, theta0, thetad0]``), the ballistic flight flow
(17) in closed form (verified by :class:`Phase`; the general engine evaluates it instead of
integrating), the touchdown section (20)-(24) and the reversor ``G_hat`` of (14), (18) on both
phases.  ``tests/test_hybrid_slip.py`` compares the two engines.
"""

from __future__ import annotations

import sympy as sp

from .hybrid import Guard, HybridModel, Parameter, Phase, Reversor, Section, Transition
from .slip import SlipModel, t, y, z

__all__ = ["slip_hybrid_view"]

_UNITS = {"E0": "m g l0", "gamma": "m g / l0", "I": "m l0^2"}
_DOCS = {"E0": "total energy", "gamma": "leg stiffness", "I": "moment of inertia"}


def slip_hybrid_view(model: SlipModel) -> HybridModel:
    """The SLIP as a HybridModel description (parameters, phases, guards, section, reversors)."""
    phi = sp.Symbol("phi", real=True)
    X = tuple(model.state)
    # the COM stays above the ground (z > 0) in both phases: the SLIP engine refuses a stance whose z
    # reaches 0 and a touchdown after the COM would hit the ground (flight.py's t_fall)
    stance = Phase("stance", X, tuple(model.stance_field()), energy=model.energy(), domain=(z,))
    flight = Phase("flight", X, tuple(model.flight_field()), flow=tuple(model.flight_flow(t)), domain=(z,))
    G = tuple(model.G_hat * sp.Matrix(X))
    params = tuple(Parameter(k, v, lo=0 if k in ("E0", "gamma", "I") else None, unit=_UNITS.get(k, ""),
                             doc=_DOCS.get(k, "pitch potential constant"), positive=k in ("E0", "gamma", "I"))
                   for k, v in model.params.items())
    section = Section("touchdown", tuple(model.reduced), tuple(model.Sigma()), tuple(model.Pi()),
                      doc="touchdown (20), Sigma (23), Pi (24); leg angle phi from the policy")
    return HybridModel(
        name=model.name or f"slip{model.dof}d", parameters=params, phases=(stance, flight),
        cycle=(Transition("stance", Guard("liftoff zeta = 1", y**2 + z**2 - 1, +1), target="flight"),
               Transition("flight", Guard("touchdown z = cos(phi)", z - sp.cos(phi), -1, policy="phi"))),
        sections=(section,),
        reversors=(Reversor("G_hat (14)", "stance", G), Reversor("G_hat (18)", "flight", G)),
        policy=("phi",), doc=f"{model.dof}DoF SLIP (Section 2.4); its own engine, or HybridMap(..., policy=...)",
    )
