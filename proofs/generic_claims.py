"""The Section-2 statements checked on any HybridModel and one of its fixed points.

For a user's model the checker's model-generic claims are computed here, each a
:class:`~symfactor.proofs.registry.ClaimResult` keyed by its reference in the paper:

* **Definition 2, eq. (7)**: every declared reversor, decided (proved / refuted);
* **invariants**: every declared invariant of every phase, decided (Lie derivative 0);
* **Theorem 1**: each phase flow preserves volume at fixed time, ``det Phi(t) = 1``, along the
  periodic orbit (confirmed / refuted at ``10^-(dps-6)``);
* **Theorem 2 / Definition 3**: the fixed point's orbit is symmetric (the section's symmetry test);
* **Theorem 4**: ``|det DP| = 1`` at a symmetric fixed point (confirmed / refuted);
* for every leg of the cycle and every verified time reversal ``G`` of its phase, the factor
  ``S = G o F`` (:class:`~symfactor.numeric.reversed_flow.ReversedFlow`; the phase's memory
  variables restarted after ``G``), at the fixed point's start of the leg and at one start per
  section coordinate nearby (the fixed point's coordinates plus ``10^-3 max(1, |x_j|)``):

  - **Lemma 1**: ``t(S(x)) = t(x)`` and ``S(S(x)) = x`` (confirmed / refuted at ``10^-(dps-6)``);
  - **Lemma 2**: the paper's condition (12), ``h(S(x0), t(x0)) = 0`` with ``h(x0, t) =
    g(f^t(x0))``.  Proved symbolically when the phase has no memory variables and ``g o G = g``
    (exact expansion, else simplify and rational points): then eq. (8) gives the stronger form
    ``h(S(x0), t) = h(x0, t(x0) - t)`` for every ``t``, hence (12).  Otherwise decided
    numerically at the starts; the stronger form is reported alongside at ``t = t0/4, t0/2,
    3 t0/4`` (it is not what the paper states and may fail while (12) holds -- the SLIP clock
    policy);
  - **Lemma 3**: ``S' = F o G`` satisfies ``S'(S'(y)) = y`` at the ends ``y = F(x)``;
  - **Theorem 3**: the fixed point's start ``xbar`` is a fixed point of ``S`` (on the phase's
    observed variables, :func:`~symfactor.numeric.reversed_flow.observed_variables`), and
    ``|det DS(xbar)| = 1`` for ``DS`` (variational equations) restricted to its image (the tangent
    space of the starts ``S`` maps onto; rank by SVD); and, as **Theorem 3 (section)**, on the
    tangent space of the section's starts (spanned by the chain Jacobian ``B``; ``A = B^+ DS B``),
    provided ``DS`` maps that space into itself (residual ``|DS B - B A|``; refuted otherwise: then
    ``S`` is no factor of the return map on the section -- the LLS).

Where a statement's hypothesis fails its row says so with the numbers, as a refuted statement of
the hypothesis itself: the phase has no verified time reversal; its memory variables cannot be
restarted; ``xbar`` is not a fixed point of ``S``.
"""

from __future__ import annotations

import mpmath

import sympy as sp

from symfactor.numeric.hybrid_map import HybridMap, _legs, leg_step
from symfactor.numeric.reversed_flow import ReversedFlow, memory_variables, observed_variables, restart_exprs
from symfactor.symbolic.derivation import identity_holds
from symfactor.symbolic.errors import SymfactorError
from symfactor.numeric.taylor import mpfr_context, prec_bits, to_mpf, to_mpfr

from .registry import ClaimResult, nstr
from .verdict import Verdict

__all__ = ["generic_claims", "phase_dets", "factor_claims"]


def phase_dets(model, coords, section=None, dps: int = 30):
    """``[(guard name, det Phi)]``: the state-transition matrix of each leg of the cycle, from the
    section point ``coords`` to each event in turn (variational equations)."""
    P = HybridMap(model, section or None, dps)
    out = []
    with mpfr_context(prec_bits(dps)):
        state = list(P._sigma([to_mpfr(v) for v in coords]))
        for leg in _legs(model):
            step = leg_step(leg, state, dps, True)
            if step.Phi is not None:  # an integrated leg: det of its state-transition matrix (a closed-form leg has none)
                with mpmath.mp.workdps(dps):
                    out.append((leg.name, mpmath.det(mpmath.matrix([[to_mpf(v) for v in row] for row in step.Phi]))))
            state, _ = step.after_reset(leg, None)
    return out


def generic_claims(model, fp) -> list[tuple[str, str, ClaimResult]]:
    """``[(ref, statement, ClaimResult)]`` for ``model`` and its fixed point ``fp``."""
    out = []
    for r in model.verified_reversors():
        out.append(("Definition 2, eq. (7)", f"{r.name} is {'an' if r.kind[:1] in 'aeiou' else 'a'} {r.kind} of phase {r.phase!r}",
                    ClaimResult(Verdict.PROVED if r.holds else Verdict.REFUTED, None, str(r.holds), None, None,
                                "decided by exact expansion, random rational points and simplify")))
    for ph in model.phases:
        for name, ok in ph.check_invariants(model.subs).items():
            out.append(("invariants", f"{name} is conserved in phase {ph.name!r}",
                        ClaimResult(Verdict.PROVED if ok else Verdict.REFUTED, None, str(ok), None, None, "Lie derivative")))
    with mpmath.mp.workdps(fp.dps):
        tol = mpmath.mpf(10) ** (-(fp.dps - 6))
        for name, det in phase_dets(model, fp.x, fp.section, fp.dps):
            ok = abs(det - 1) <= tol
            out.append(("Theorem 1", f"the flow up to {name!r} preserves volume at fixed time (det Phi = 1)",
                        ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "1", nstr(det, 12), nstr(abs(det - 1), 3),
                                    nstr(tol, 3), "variational equations along the periodic orbit")))
        if fp.symmetry_defect is None:  # nothing decided: say so as the hypothesis, not as "not symmetric"
            out.append(("Theorem 2; Definition 3", f"section {fp.section!r} declares a symmetry test (the hypothesis of "
                                                   "the symmetric-orbit check)",
                        ClaimResult(Verdict.REFUTED, None, "no symmetry test", None, None,
                                    "the section declares no `symmetry` expressions, so whether the fixed point lies on a "
                                    "symmetric orbit is not decided here (the Theorem 3 rows test S(xbar) = xbar)")))
        else:
            out.append(("Theorem 2; Definition 3", "the fixed point lies on a symmetric orbit",
                        ClaimResult(Verdict.CONFIRMED if fp.symmetric else Verdict.REFUTED, None, str(fp.symmetric),
                                    nstr(fp.symmetry_defect, 3), nstr(mpmath.mpf(10) ** (-(fp.dps - 5)), 3),
                                    "section symmetry test (its reversor must hold)")))
        if fp.symmetric:
            ok = abs(abs(fp.det) - 1) <= tol
            out.append(("Theorem 4", "|det DP| = 1 at the symmetric fixed point",
                        ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "1", nstr(fp.det, 12),
                                    nstr(abs(abs(fp.det) - 1), 3), nstr(tol, 3), "variational Jacobian of P")))
    for i in range(len(model.cycle)):
        out += factor_claims(model, fp, i)
    return out


_REF_FACTOR = "Lemmas 1-3; Theorem 3"


def _label(model, i) -> str:
    tr = model.cycle[i]
    return f"phase {tr.phase!r} (cycle[{i}], guard {tr.guard.name!r})"


def _guard_invariant(model, i, rev) -> bool:
    """``g o G = g`` for the leg's guard ``g`` (exact expansion, else simplify and rational points)."""
    ph = model.phase(model.cycle[i].phase)
    g = model.bind(model.cycle[i].guard.function)
    gG = g.subs(dict(zip(ph.state, (model.bind(e) for e in rev.map))), simultaneous=True)
    if sp.expand(gG - g) == 0:
        return True
    syms = sorted((gG - g).free_symbols, key=str)
    return bool(syms) and identity_holds(gG, g, syms, [(-0.4, 0.4)] * len(syms))


def _starts(fp):
    """The fixed point's section coordinates and one nearby point per coordinate."""
    with mpmath.mp.workdps(fp.dps):
        out = [tuple(fp.x)]
        for j, v in enumerate(fp.x):
            h = mpmath.mpf("1e-3") * max(1, abs(v))
            out.append(tuple(v + (h if k == j else 0) for k, v in enumerate(fp.x)))
        return out


def _dist(a, b):
    return max(abs(u - v) for u, v in zip(a, b))


def factor_claims(model, fp, i: int) -> list[tuple[str, str, ClaimResult]]:
    """Lemmas 1-3 and Theorem 3 for leg ``i`` of ``model`` at the fixed point ``fp`` (rows as
    :func:`generic_claims`), one block per verified time reversal of the leg's phase."""
    tr = model.cycle[i]
    label = _label(model, i)
    declared = [r for r in model.verified_reversors() if r.phase == tr.phase and r.kind == "reversal"]
    good = [r for r in declared if r.holds]
    if not good:
        return [(_REF_FACTOR, f"{label} has a verified time reversal G (the hypothesis of S = G o F)",
                 ClaimResult(Verdict.REFUTED, None, str({r.name: r.holds for r in declared}), None, None,
                             "no declared reversal of this phase holds for these parameters"
                             if declared else "the model declares no reversal of this phase"))]
    if tr.guard.policy is not None:
        return [(_REF_FACTOR, f"{label} has a guard in its state alone (S = G o F from the integrated flow)",
                 ClaimResult(Verdict.REFUTED, None, f"policy guard {tr.guard.policy}(t, x0)", None, None,
                             "the guard depends on a policy variable; S for a policy guard is not formed here "
                             "(symfactor derive involution decides Lemma 2 for closed-form flights)"))]
    R, why = restart_exprs(model, i)
    if R is None:
        return [(_REF_FACTOR, f"the starts of {label} are restarted after G (S maps starts to starts)",
                 ClaimResult(Verdict.REFUTED, None, "no restart", None, None, why))]
    out = []
    for rev in good:
        try:
            out += _factor_rows(model, fp, i, rev, R, why)
        except SymfactorError as exc:
            out.append((_REF_FACTOR, f"S = G o F of {label} with G = {rev.name!r} can be evaluated near the fixed point",
                        ClaimResult(Verdict.REFUTED, None, type(exc).__name__, None, None, str(exc))))
    return out


def _factor_rows(model, fp, i, rev, R, why):
    dps = fp.dps
    label = _label(model, i)
    G = f"G = {rev.name!r}"
    rf = ReversedFlow(model, i, rev, R, fp.section or None, dps)
    X = list(model.phase(model.cycle[i].phase).state)
    obs = observed_variables(model, i)
    io = [X.index(s) for s in obs]
    ignored = [str(s) for s in X if s not in obs]
    rows = []
    with mpmath.mp.workdps(dps):
        tol = mpmath.mpf(10) ** (-(dps - 6))
        starts = [rf.start(c) for c in _starts(fp)]
        xbar, B = starts[0]
        # Lemma 1 (and the data of Lemmas 2, 3)
        l1_t, l1_x, l1_err, l3, l12, strong = mpmath.mpf(0), mpmath.mpf(0), None, mpmath.mpf(0), mpmath.mpf(0), mpmath.mpf(0)
        sbar = None
        for k, (x0, _B) in enumerate(starts):
            try:
                s = rf.S(x0, jacobian=(k == 0))
                if k == 0:
                    sbar = s
                ss = rf.S(s.end)
            except SymfactorError as exc:
                l1_err = f"at start {k}: {type(exc).__name__}: {exc}"
                break
            l1_t = max(l1_t, abs(ss.time - s.time))
            l1_x = max(l1_x, _dist(ss.end, x0))
            y = rf.flow(x0).end
            sp1 = rf.S_prime(y)
            l3 = max(l3, _dist(rf.S_prime(sp1.end).end, y))
            l12 = max(l12, abs(rf.h(s.end, s.time)))
            if k < 2:
                for j in (1, 2, 3):
                    tj = s.time * j / 4
                    strong = max(strong, abs(rf.h(s.end, tj) - rf.h(x0, s.time - tj)))
        where = f"{len(starts)} starts of the leg (the fixed point's and one per section coordinate nearby)"
        restart_note = f"; {why}" if R != tuple(X) else ""
        if l1_err is not None:
            rows.append(("Lemma 1", f"S = G o F with {G} is an involution on the starts of {label}",
                         ClaimResult(Verdict.REFUTED, None, "S(x) is not a start of the phase", None, nstr(tol, 3),
                                     f"{l1_err}{restart_note}")))
            return rows
        ok1 = l1_t <= tol and l1_x <= tol
        rows.append(("Lemma 1", f"S = G o F with {G} is an involution on the starts of {label}: t(S(x)) = t(x), "
                                "S(S(x)) = x",
                     ClaimResult(Verdict.CONFIRMED if ok1 else Verdict.REFUTED, None,
                                 f"max |t(S x) - t(x)| = {nstr(l1_t, 3)}, max |S(S x) - x| = {nstr(l1_x, 3)}",
                                 nstr(max(l1_t, l1_x), 3), nstr(tol, 3), f"{where}{restart_note}")))
        # Lemma 2
        mem = memory_variables(model, i)
        strong_txt = (f"the stronger form h(S x0, t) = h(x0, t0 - t) at t = t0/4, t0/2, 3t0/4 (first two starts): "
                      f"max defect {nstr(strong, 3)} ({'holds' if strong <= tol else 'fails'})")
        on_guard = max(abs(rf.guard(x0)) for x0, _B in starts)
        if not mem and on_guard <= tol and _guard_invariant(model, i, rev):
            rows.append(("Lemma 2", f"h(S(x0), t(x0)) = 0 (eq. (12)) for {label} with {G}",
                         ClaimResult(Verdict.PROVED, None, "g o G = g", None, None,
                                     "the guard g has no memory variables and g o G = g (decided symbolically); with eq. (8) "
                                     "h(S x0, t) = g(f^t(G F x0)) = g(G f^(t0-t) x0) = h(x0, t0 - t) for all t, so (12) "
                                     "h(S x0, t0) = g(x0) = 0 for starts on the guard surface (the section's starts are: "
                                     f"max |g(x0)| = {nstr(on_guard, 3)}). "
                                     f"Numerically: max |h(S x0, t0)| = {nstr(l12, 3)}; {strong_txt}.")))
        else:
            ok2 = l12 <= tol
            reason = (f"memory variables {[str(s) for s in mem]} in the guard" if mem else
                      f"the starts are off the guard surface, max |g(x0)| = {nstr(on_guard, 3)}" if on_guard > tol
                      else "g o G != g")
            rows.append(("Lemma 2", f"h(S(x0), t(x0)) = 0 (eq. (12)) for {label} with {G}",
                         ClaimResult(Verdict.CONFIRMED if ok2 else Verdict.REFUTED, "0", f"max |h(S x0, t0)| = {nstr(l12, 3)}",
                                     nstr(l12, 3), nstr(tol, 3),
                                     f"numeric ({reason}: no symbolic route), h(x0, t) = g(f^t(x0)) integrated to the fixed "
                                     f"time at {where}; {strong_txt}.")))
        # Lemma 3
        ok3 = l3 <= tol
        rows.append(("Lemma 3", f"S' = F o G with {G} is an involution on the ends of {label}: S'(S'(y)) = y",
                     ClaimResult(Verdict.CONFIRMED if ok3 else Verdict.REFUTED, None, f"max |S'(S'(y)) - y| = {nstr(l3, 3)}",
                                 nstr(l3, 3), nstr(tol, 3),
                                 f"y = F(x) at {where}; " + (
                                     ("S is an involution there (Lemma 1) and so is S', as Lemma 3 states" if ok3 else
                                      "S is an involution there (Lemma 1) but S' is not: contradicts Lemma 3") if ok1 else
                                     "S is not an involution there either (Lemma 1): the hypothesis of Lemma 3 fails"))))
        # Theorem 3
        rest = [j for j in range(len(X)) if j not in io]
        if rest and max(abs(sbar.jacobian[a, b]) for a in io for b in rest) > tol:
            io, obs, ignored = list(range(len(X))), tuple(X), []  # G or R mixes them in: keep every variable
        fix = max(abs(sbar.end[j] - xbar[j]) for j in io)
        ign = f"; ignored (influence neither the event nor the exit): {ignored}" if ignored else ""
        if fix > tol:
            rows.append(("Theorem 3", f"the fixed point's start of {label} is a fixed point of S with {G} "
                                      "(the hypothesis of Theorem 3)",
                         ClaimResult(Verdict.REFUTED, None, f"|S(xbar) - xbar| = {nstr(fix, 12)}", nstr(fix, 12), nstr(tol, 3),
                                     f"on the observed variables {[str(s) for s in obs]}{ign}: S(xbar) = "
                                     f"{nstr([sbar.end[j] for j in io], 10)}, xbar = {nstr([xbar[j] for j in io], 10)}")))
            return rows
        D = mpmath.matrix([[sbar.jacobian[a, b] for b in io] for a in io])
        # the start set's tangent space at xbar is the image of DS(xbar) (S maps onto it, an involution)
        U, sv, _V = mpmath.svd_r(D)
        r = sum(1 for v in sv if v > mpmath.mpf(10) ** (-(dps - 8)) * sv[0])
        Q = mpmath.matrix([[U[a, c] for c in range(r)] for a in range(U.rows)])
        A = Q.T * D * Q
        res = mpmath.mnorm(D * Q - Q * A, 1)
        det = mpmath.det(A)
        inv = mpmath.mnorm(A * A - mpmath.eye(r), 1)
        ok = abs(abs(det) - 1) <= tol and res <= tol
        rows.append(("Theorem 3", f"|det DS| = 1 at the fixed point of S = G o F with {G} on the starts of {label}",
                     ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "+-1", nstr(det, 12),
                                 nstr(abs(abs(det) - 1), 3), nstr(tol, 3),
                                 f"DS by variational equations, restricted to its image (rank {r}: the tangent space of the "
                                 f"starts S maps onto; residual |DS Q - Q A| = {nstr(res, 3)}); |A^2 - 1| = {nstr(inv, 3)}; "
                                 f"|S(xbar) - xbar| = {nstr(fix, 3)} on {[str(s) for s in obs]}{ign}")))
        # on the section's starts: what the factorisation P = S2 o S1 needs
        Bo = mpmath.matrix([[B[a, c] for c in range(B.cols)] for a in io])
        As = mpmath.inverse(Bo.T * Bo) * (Bo.T * D * Bo)
        res_s = mpmath.mnorm(D * Bo - Bo * As, 1)
        det_s = mpmath.det(As)
        if res_s > tol:
            rows.append(("Theorem 3 (section)", f"DS with {G} maps the tangent space of the section's starts of {label} "
                                                "into itself (S restricts to the section)",
                         ClaimResult(Verdict.REFUTED, None, f"|DS B - B A| = {nstr(res_s, 6)}", nstr(res_s, 6), nstr(tol, 3),
                                     f"B: the {Bo.cols} columns of the chain Jacobian from the section coordinates to the "
                                     "leg's starts; S maps the section's starts off them, so S is no factor of the return "
                                     "map on this section and Theorem 3 says nothing about det DP there")))
        else:
            ok_s = abs(abs(det_s) - 1) <= tol
            rows.append(("Theorem 3 (section)", f"|det DS| = 1 on the section's starts of {label} with {G}",
                         ClaimResult(Verdict.CONFIRMED if ok_s else Verdict.REFUTED, "+-1", nstr(det_s, 12),
                                     nstr(abs(abs(det_s) - 1), 3), nstr(tol, 3),
                                     f"A = B^+ DS B on the {Bo.cols}-dim tangent space of the section's starts (residual "
                                     f"|DS B - B A| = {nstr(res_s, 3)})")))
    return rows
