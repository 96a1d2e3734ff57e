"""The threshold oscillator of the Section-2 checks as a HybridModel.

``q' = p + a q``, ``p' = -q - a p - c p`` (``a``: shear, ``c``: damping), with the threshold
``h_k(x0, t) = q(t) + k q0 - (c0 + c1 t)`` of :mod:`symfactor.proofs.claims_framework`.  The
threshold depends on the start ``q0`` and on time, so the state is augmented by ``q0`` (constant)
and a clock ``s`` (``s' = 1``): the guard is ``q + k q0 - c0 - c1 s`` crossed downwards (it is
positive at the start for the default seed).  The section is ``(q, p)`` with ``Sigma = (q, p, q, 0)``
and the map ``S = G o F`` (``post``-free: ``Pi`` applies ``G = diag(1, -1)``).  The reversor
``(q, -p, q0, -s)`` holds exactly when ``a = c = 0`` (decided, not declared).
"""

from __future__ import annotations

import sympy as sp

from .hybrid import Guard, HybridModel, Parameter, Phase, Reversor, Section, Transition, real_symbols

__all__ = ["threshold_oscillator"]

q, p, q0, s = real_symbols(["q", "p", "q0", "s"])
qs, ps = real_symbols(["qs", "ps"])


def threshold_oscillator(**values) -> HybridModel:
    """The toy hybrid system of Section 2 (defaults ``k = 1, c = a = 0, c0 = 0.6, c1 = 0.5``)."""
    k, c, a, c0, c1 = real_symbols(["k", "damping", "shear", "c0", "c1"])
    flow = Phase("oscillator", (q, p, q0, s), (p + a * q, -q - a * p - c * p, sp.Integer(0), sp.Integer(1)))
    guard = Guard("threshold h_k = 0", q + k * q0 - c0 - c1 * s, -1)
    params = (
        Parameter("k", 1, doc="threshold gain (k = 1 satisfies Lemma 2)"),
        Parameter("damping", 0, doc="c in pdot = -q - a p - c p"),
        Parameter("shear", 0, doc="a in qdot = p + a q"),
        Parameter("c0", sp.Rational(3, 5), doc="clock offset"),
        Parameter("c1", sp.Rational(1, 2), doc="clock rate"),
    )
    section = Section("start", (qs, ps), (qs, ps, qs, sp.Integer(0)), (q, -p), doc="S = G o F on (q, p)")
    return HybridModel(
        name="oscillator", parameters=params, phases=(flow,), cycle=(Transition("oscillator", guard, t_max=12),),
        sections=(section,), reversors=(Reversor("G = diag(1, -1)", "oscillator", (q, -p, q0, -s)),),
        values=values, doc="threshold oscillator of the Section-2 claims (not a SLIP)",
    )
