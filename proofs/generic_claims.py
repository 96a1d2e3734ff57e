"""The Section-2 statements checked on any HybridModel and one of its fixed points.

For a user's model the checker's model-generic claims are computed here, each a
:class:`~symfactor.proofs.registry.ClaimResult` keyed by its reference in the paper:

* **Definition 2, eq. (7)**: every declared reversor, decided (proved / refuted);
* **invariants**: every declared invariant of every phase, decided (Lie derivative 0);
* **Theorem 1**: each phase flow preserves volume at fixed time, ``det Phi(t) = 1``, along the
  periodic orbit (confirmed / refuted at ``10^-(dps-6)``);
* **Theorem 2 / Definition 3**: the fixed point's orbit is symmetric (the section's symmetry test);
* **Theorem 4**: ``|det DP| = 1`` at a symmetric fixed point (confirmed / refuted).
"""

from __future__ import annotations

import gmpy2
import mpmath

from symfactor.numeric.events import flow_to_guard
from symfactor.numeric.hybrid_map import HybridMap, _legs
from symfactor.numeric.taylor import mpfr_context, prec_bits, to_mpf, to_mpfr

from .registry import ClaimResult, nstr
from .verdict import Verdict

__all__ = ["generic_claims"]


def _phase_dets(model, fp):
    """``det Phi`` of each leg of the cycle along the orbit of the fixed point ``fp``."""
    dps = fp.dps
    P = HybridMap(model, fp.section or None, dps)
    out = []
    with mpfr_context(prec_bits(dps)):
        state = list(P._sigma([to_mpfr(v) for v in fp.x]))
        for leg in _legs(model):
            n = leg.n
            start = state + [gmpy2.mpfr(1 if i == j else 0) for i in range(n) for j in range(n)]
            _t, st, _ = flow_to_guard(leg.tape_var, n, start, leg.direction, dps, t_max=leg.t_max, what=leg.name)
            with mpmath.mp.workdps(dps):
                out.append((leg.name, mpmath.det(mpmath.matrix([[to_mpf(st[n + n * i + j]) for j in range(n)]
                                                                 for i in range(n)]))))
            state = st[:n]
            if leg.reset is not None:
                state = list(leg.reset(state))
    return out


def generic_claims(model, fp) -> list[tuple[str, str, ClaimResult]]:
    """``[(ref, statement, ClaimResult)]`` for ``model`` and its fixed point ``fp``."""
    out = []
    for r in model.verified_reversors():
        out.append(("Definition 2, eq. (7)", f"{r.name} is a {r.kind} of phase {r.phase!r}",
                    ClaimResult(Verdict.PROVED if r.holds else Verdict.REFUTED, None, str(r.holds), None, None,
                                "decided by exact expansion, random rational points and simplify")))
    for ph in model.phases:
        for name, ok in ph.check_invariants(model.subs).items():
            out.append(("invariants", f"{name} is conserved in phase {ph.name!r}",
                        ClaimResult(Verdict.PROVED if ok else Verdict.REFUTED, None, str(ok), None, None, "Lie derivative")))
    with mpmath.mp.workdps(fp.dps):
        tol = mpmath.mpf(10) ** (-(fp.dps - 6))
        for name, det in _phase_dets(model, fp):
            ok = abs(det - 1) <= tol
            out.append(("Theorem 1", f"the flow up to {name!r} preserves volume at fixed time (det Phi = 1)",
                        ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "1", nstr(det, 12), nstr(abs(det - 1), 3),
                                    nstr(tol, 3), "variational equations along the periodic orbit")))
        out.append(("Theorem 2; Definition 3", "the fixed point lies on a symmetric orbit",
                    ClaimResult(Verdict.CONFIRMED if fp.symmetric else Verdict.REFUTED, None, str(fp.symmetric), None, None,
                                "section symmetry test (its reversor must hold)" if fp.symmetry_defect is not None
                                else "the model declares no symmetry test")))
        if fp.symmetric:
            ok = abs(abs(fp.det) - 1) <= tol
            out.append(("Theorem 4", "|det DP| = 1 at the symmetric fixed point",
                        ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "1", nstr(fp.det, 12),
                                    nstr(abs(abs(fp.det) - 1), 3), nstr(tol, 3), "variational Jacobian of P")))
    return out
