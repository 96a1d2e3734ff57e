"""Claims of Sections 3.1.2-3.1.3 and 3.3.2 (flight factor): eqs. (29)-(35), (50), the
eigenvalues of R2 at a fixed point, and the stability criterion at the five k of Sec. 3.3.2.

Symbolic forms come from :mod:`symfactor.symbolic.flight_map` (derivations with findings);
every one is also confronted with the numeric flight map (implicit-function Jacobian of
:mod:`symfactor.numeric.flight`) at liftoff states off the fixed point.
"""

from __future__ import annotations

import mpmath
import sympy as sp

from symfactor.numeric.precision import CONVERSION_GUARD_DIGITS
from symfactor.symbolic.models import t
from symfactor.symbolic.policy import Policy, rhex_family

from .claims_shared import (K_PRINTED, K_VALUES, OMEGA, fixed_point, from_derivation, model2, model3,
                            points_near, return_map, rhex_policy, tol)
from .interval_claims import interval_proof, nonreal_pair, upgrade
from .registry import ClaimResult, claim, nstr
from .verdict import Verdict

__all__ = ["flight_det_cross_check", "policy53_3d"]


def policy53_3d(k="1/2"):
    """Family (53) in 3DoF with the concrete clock alpha(t) = 14 t + pi (a RHex-like profile)."""
    return rhex_family(sp.Rational(k), profile=14 * t + sp.pi)


#: Sample regions (centre, radius) of reduced liftoff states, by the model's section size.
_LIFTOFF = {2: ((0.877, 0.0764), (0.02, 0.03)), 4: ((0.877, 0.01, 0.08, -0.05), (0.01, 0.005, 0.02, 0.05))}


def _liftoffs(model, n, seed):
    c, r = _LIFTOFF[model.section_dim]
    return points_near(c, r, n, seed=seed)


def flight_det_cross_check(model, policy, dps, n=3, seed=21):
    """Numeric ``det D F2`` (implicit function theorem) vs the corrected (30) with the numeric
    gradient of ``t_TD``, vs the printed (30), and vs S2's symbolic (31)/(33) at ``t_TD``."""
    from symfactor.numeric.flight import touchdown
    from symfactor.symbolic.flight_map import det_flight_map

    dsym = det_flight_map(model, policy)
    fsym = sp.lambdify((t, *model.liftoff), dsym, "mpmath")
    izd = model.reduced_pairs[0][1]
    w_corr = w_sym = mpmath.mpf(0)
    w_printed = mpmath.mpf("inf")
    rows = []
    for x0 in _liftoffs(model, n, seed):
        fl = touchdown(model, policy, x0, dps=dps, jacobian=True)
        d_num = mpmath.det(fl.jacobian)
        g = fl.grad_t
        # (30): 1 - d_{zd0} t + sum over positions q of qd0 d_{q0} t; printed with d_{z0} t first
        corr, printed = 1 - g[izd], 1 - g[0]
        for ip, iv in model.reduced_pairs:
            corr, printed = corr + x0[iv] * g[ip], printed + x0[iv] * g[ip]
        d_sym = fsym(fl.t, *x0)
        w_corr = max(w_corr, abs(corr - d_num))
        w_sym = max(w_sym, abs(d_sym - d_num))
        w_printed = min(w_printed, abs(printed - d_num))
        rows.append((x0, fl.t, d_num))
    return w_corr, w_sym, w_printed, rows


@claim("eq29.flight-time-invariance", "eq. (29), Sec. 3.1.2",
       "only the touchdown time matters: a state-dependent constant angle φ(x0) = φ(t2(x0), x0) gives the same flight", "numeric", expect=Verdict.CONFIRMED)
def _eq29(ctx):
    from symfactor.numeric.flight import touchdown

    pol = rhex_policy("1")
    worst = mpmath.mpf(0)
    for x0 in _liftoffs(model2(), 3, 29):
        fl = touchdown(model2(), pol, x0, dps=ctx.dps)
        g = ctx.dps + CONVERSION_GUARD_DIGITS
        const = Policy(sp.Float(mpmath.nstr(fl.phi, g), g), {}, "apex", "phi(x0) constant")
        fl2 = touchdown(model2(), const, x0, dps=ctx.dps)
        worst = max(worst, abs(fl2.t - fl.t))
    t_ = tol(ctx, 8)
    note = (f"policy (49) k = 1 vs the constant angle φ' = φ(t_TD(x0), x0) held from apex (the toe clear before): "
            f"max |t_TD − t'_TD| = {mpmath.nstr(worst, 3)} over 3 liftoff states.")
    return ClaimResult(Verdict.CONFIRMED if worst < t_ else Verdict.REFUTED, "t_TD unchanged", f"max |Δt| = {mpmath.nstr(worst, 3)}",
                       mpmath.nstr(worst, 3), nstr(t_), note)


@claim("eq30.det-tTD", "eq. (30)",
       "det D_xF2 = 1 − ∂_{ż0}t_TD + ż0∂_{z0}t_TD + θ̇0∂_{θ0}t_TD (printed first term ∂_{z0}: lost overdot)", "symbolic", expect=Verdict.PROVED)
def _eq30(ctx):
    r = from_derivation("flight_det", refs=("(30)",))
    lines = []
    worst_c, worst_p = mpmath.mpf(0), mpmath.mpf("inf")
    for m, pol, name in ((model2(), rhex_policy("1/6"), "2DoF, (49) k = 1/6"), (model3(), policy53_3d(), "3DoF, (53) k = 1/2")):
        wc, ws, wp, rows = flight_det_cross_check(m, pol, ctx.dps)
        worst_c, worst_p = max(worst_c, wc), min(worst_p, wp)
        lines.append(f"{name}: corrected (30) with the numeric ∇t_TD matches det DF2 to {mpmath.nstr(wc, 3)}; "
                     f"the printed (30) is off by ≥ {mpmath.nstr(wp, 3)}")
    note = r.note + " Numeric cross-check (implicit-function Jacobian of the flight map): " + "; ".join(lines) + "."
    # the printed first term lost its overdot (a transcription slip, reported by the derivation's
    # finding and in the note above); the claim is judged on the derived (30) against the numerics
    verdict = r.verdict if worst_c < tol(ctx) else Verdict.REFUTED
    return ClaimResult(verdict, r.paper_value or "1 − ∂_{z0}t + ż0∂_{z0}t + θ̇0∂_{θ0}t",
                       r.computed_value, mpmath.nstr(worst_c, 3), nstr(tol(ctx)), note)


@claim("eq31-33.det-formula", "eqs. (31), (33)",
       "det D_xF2 = 1 + Δnum/Δden at t = t_TD in terms of the partials of φ (3DoF (31), 2DoF (33))", "symbolic", expect=Verdict.PROVED)
def _eq31(ctx):
    r2 = from_derivation("flight_det_2d", refs=("(33)",))
    r3 = from_derivation("flight_det", refs=("(31)",))
    lines, worst = [], mpmath.mpf(0)
    for m, pol, name in ((model2(), rhex_policy("1/6"), "2DoF (33), policy (49) k = 1/6"),
                         (model2(), rhex_policy("33/10"), "2DoF (33), policy (49) k = 3.3"),
                         (model3(), policy53_3d(), "3DoF (31), policy (53) k = 1/2, α = 14t + π")):
        _, ws, _, rows = flight_det_cross_check(m, pol, ctx.dps, n=2, seed=31)
        worst = max(worst, ws)
        lines.append(f"{name}: symbolic det at t_TD vs numeric det DF2: max diff {mpmath.nstr(ws, 3)} "
                     f"(e.g. det = {nstr(rows[0][2], 15)} at x0 = {nstr(rows[0][0], 6)})")
    bad = [r for r in (r2, r3) if r.verdict != Verdict.PROVED]
    verdict = Verdict.REFUTED if worst > tol(ctx) else (Verdict.DISCREPANCY if bad else Verdict.PROVED)
    note = r3.note + " " + r2.note + " Numeric cross-check: " + "; ".join(lines) + "."
    return ClaimResult(verdict, "; ".join(filter(None, (r3.paper_value, r2.paper_value))),
                       "; ".join(filter(None, (r3.computed_value, r2.computed_value))), mpmath.nstr(worst, 3),
                       nstr(tol(ctx)), note)


@claim("eq32-34.det-R2-F2", "eqs. (32), (34)",
       "det D_xR2(x) = det D_xF2(Gx) (3DoF, det G = 1) and = −det D_xF2(Gx) (2DoF, det G = −1)", "symbolic", expect=Verdict.PROVED)
def _eq32(ctx):
    from symfactor.numeric.return_map import ReturnMap

    r = from_derivation("flight_det_relations", refs=("(32)", "(34)"))
    worst = mpmath.mpf(0)
    for m, pol, sign in ((model2(), rhex_policy("1/6"), -1), (model3(), policy53_3d(), 1)):
        rm = ReturnMap(m, pol, dps=ctx.dps)
        for x0 in _liftoffs(m, 2, 41):
            x = rm.G(x0)  # a touchdown-coordinate point whose G-image is the liftoff x0
            r2 = rm.R2(x, jacobian=True)
            worst = max(worst, abs(mpmath.det(r2.jacobian) - sign * mpmath.det(r2.flight.jacobian)))
    note = r.note + f" Numerically: max |det DR2(x) ∓ det DF2(Gx)| = {mpmath.nstr(worst, 3)} (2DoF sign −, 3DoF sign +)."
    verdict = r.verdict if worst < tol(ctx) else Verdict.REFUTED
    return ClaimResult(verdict, r.paper_value, r.computed_value, mpmath.nstr(worst, 3), nstr(tol(ctx)), note)


@claim("sec3.1.2.R2-eigenvalues", "Sec. 3.1.2 (text after (31) and (33))",
       "at a fixed point of F2∘G the eigenvalues of D R2 are {1, −det D_xF2(Gx̄)} (2DoF) / {1, 1, −1, −det} (3DoF)", "numeric", expect=Verdict.CONFIRMED)
def _r2_eig(ctx):
    r = from_derivation("flight_det_relations", refs=("eigenvalues",))
    lines, worst = [], mpmath.mpf(0)
    for k in ("1/6", "1", "33/10"):
        fp = fixed_point(ctx, k)
        r2 = return_map(ctx, k).R2(fp.x, jacobian=True)
        ev = sorted(mpmath.eig(r2.jacobian)[0], key=lambda e: -mpmath.re(e))
        dF = mpmath.det(r2.flight.jacobian)
        worst = max(worst, abs(ev[0] - 1), abs(ev[1] + dF))
        lines.append(f"k = {K_PRINTED[k]}: eig D R2(x̄) = {nstr(ev[0], 12)}, {nstr(ev[1], 12)}; −det DF2(Gx̄) = {nstr(-dF, 12)}")
    note = r.note + " Numerically (2DoF, policy (49)): " + "; ".join(lines) + "."
    verdict = (Verdict.CONFIRMED if r.verdict == Verdict.PROVED else r.verdict) if worst < tol(ctx) else Verdict.REFUTED
    return ClaimResult(verdict, "{1, −det D_x(F2∘G(x̄))}", "{1, −det D_xF2(Gx̄)} = {1, det D_xR2(x̄)}",
                       mpmath.nstr(worst, 3), nstr(tol(ctx)), note)


@claim("sec3.1.2.symmetric-flight", "Sec. 3.1.2 (text after (31))",
       "at a symmetric fixed point t_TD = 2ż0 and sin φ(t_TD) = −√(1 − z̄0²) (and θ(t_TD) = −θ̄0 in 3DoF)", "numeric", expect=Verdict.CONFIRMED)
def _sym_flight(ctx):
    lines, worst = [], mpmath.mpf(0)
    for k in K_VALUES:
        fp = fixed_point(ctx, k)
        fl = return_map(ctx, k).R2(fp.x).flight
        z_, zd_ = fl.x0
        d1, d2 = abs(fl.t - 2 * zd_), abs(mpmath.sin(fl.phi) + mpmath.sqrt(1 - z_**2))
        worst = max(worst, d1, d2)
        lines.append(f"k = {K_PRINTED[k]}: t_TD − 2ż0 = {mpmath.nstr(fl.t - 2 * zd_, 3)}, sin φ + √(1−z0²) = {mpmath.nstr(d2, 3)}")
    note = "; ".join(lines) + ". (3DoF: see the Fig. 5 claim, where θ(t_TD) = −θ0 is checked at its fixed point.)"
    return ClaimResult(Verdict.CONFIRMED if worst < tol(ctx) else Verdict.REFUTED, "t_TD = 2ż0, sin φ = −√(1−z0²)",
                       f"max defect {mpmath.nstr(worst, 3)}", mpmath.nstr(worst, 3), nstr(tol(ctx)), note)


@claim("eq35.det-factorisation", "eq. (35)",
       "|det D_xR(x̄)| = |det D_xR2(x̄)|·|det D_xR1(x̄)| with |det D_xR1(x̄)| = 1 at a symmetric fixed point", "numeric", expect=Verdict.CONFIRMED)
def _eq35(ctx):
    r = from_derivation("det_factorisation")
    lines, worst = [], mpmath.mpf(0)
    for k in K_VALUES:
        fp = fixed_point(ctx, k)
        d1 = mpmath.det(fp.R1_jacobian)
        d2 = mpmath.det(fp.R2_jacobian)
        worst = max(worst, abs(abs(fp.det) - abs(d2)), abs(abs(d1) - 1))
        lines.append(f"k = {K_PRINTED[k]}: |det DR| = {nstr(abs(fp.det), 20)}, |det DR2| = {nstr(abs(d2), 20)}, det DR1 = {nstr(d1, 8)}")
    note = r.note + " Numerically: " + "; ".join(lines) + "."
    verdict = (Verdict.CONFIRMED if r.verdict == Verdict.PROVED else r.verdict) if worst < tol(ctx) else Verdict.REFUTED
    return ClaimResult(verdict, "|det DR| = |det DR2|, |det DR1| = 1", f"max defect {mpmath.nstr(worst, 3)}",
                       mpmath.nstr(worst, 3), nstr(tol(ctx)), note)


@claim("eq50.closed-form", "eq. (50)",
       "for policy (49): |det D_xR(x̄)| = |1 + (−ż̄(k−1))/(−ż̄ + ω√(1−z̄²))|", "symbolic", expect=Verdict.PROVED)
def _eq50(ctx):
    return from_derivation("rhex_det", refs=("eq. (50)",), exact=True)


def _five_k_readings(ctx) -> str:
    """Classify the five k of Fig. 3 by the printed and by the derived k-sets, each at its own fixed point."""

    from symfactor.symbolic.flight_map import eq50

    def printed_set(k, lb):  # the printed case distinction; it says nothing for k <= lb
        return "= 1" if k == 1 else ("< 1" if lb < k < 1 else ("> 1" if k > 1 else "unspecified"))

    def derived_set(k, k_star):
        return "= 1" if k in (1, k_star) else ("< 1" if k_star < k < 1 else "> 1")

    rows, agree = [], True
    for k in K_VALUES:
        zb, zdb = fixed_point(ctx, k).x
        kk = mpmath.mpf(sp.Rational(k).p) / sp.Rational(k).q
        with mpmath.mp.workdps(ctx.dps):
            s = mpmath.sqrt(1 - zb**2)
            printed = printed_set(kk, OMEGA * s / zdb)
            derived = derived_set(kk, 2 * OMEGA * s / zdb - 1)
        det = abs(eq50(zb, zdb, kk, OMEGA, dps=ctx.dps))  # the derived closed form at this fixed point
        actual = "= 1" if abs(det - 1) < tol(ctx) else ("< 1" if det < 1 else "> 1")
        agree &= printed == derived == actual
        rows.append(f"k = {k}: printed set {printed}, derived set {derived}, |det| = {nstr(det, 10)}")
    return (("On the five k of Fig. 3 both readings agree with the computed |det| (all k above both bounds): "
             if agree else "On the five k of Fig. 3 the readings DIFFER: ") + "; ".join(rows) + ".")


@claim("eq50.k-intervals", "eq. (50), case distinction",
       "|det| < 1 for ω√(1−z̄²)/ż̄ < k < 1, = 1 for k = 1, > 1 for k > 1", "symbolic", expect=Verdict.DISCREPANCY)
def _eq50_k(ctx):
    from symfactor.symbolic.flight_map import k_intervals

    r = from_derivation("rhex_det", refs=("eq. (50), k-intervals",), exact=True)
    ki = k_intervals()
    fp = fixed_point(ctx, "1")
    zb, zdb = fp.x
    with mpmath.mp.workdps(ctx.dps):
        printed_lb = OMEGA * mpmath.sqrt(1 - zb**2) / zdb
        derived_lb = 2 * OMEGA * mpmath.sqrt(1 - zb**2) / zdb - 1
    note = (r.note + f" Derived quadratic N² − D² = {sp.sstr(ki['quadratic'])}, roots {sp.sstr(ki['roots'])}. "
            f"At the k = 1 fixed point x̄ = ({nstr(zb, 12)}, {nstr(zdb, 12)}), ω = 14: printed lower bound "
            f"ω√(1−z̄²)/ż̄ = {nstr(printed_lb, 12)}, derived k* = 2ω√(1−z̄²)/ż̄ − 1 = {nstr(derived_lb, 12)}; "
            "|det| > 1 also for k < k* (not only k > 1). " + _five_k_readings(ctx))
    # the verdict is the derivation's: its k-interval finding compares the printed and derived sets
    return ClaimResult(r.verdict, "ω√(1−z̄²)/ż̄ < k < 1", f"k* < k < 1 with k* = {sp.sstr(ki['k_star'])}",
                       nstr(abs(printed_lb - derived_lb), 12), None, note)


@claim("sec3.3.2.stability-classes", "Sec. 3.3.2; Sec. 3.1.3",
       "complex-conjugate eigenvalues at the five k, so |det| decides: k = 1/6, 0.5 stable, k = 1 neutral, k = 2, 3.3 unstable", "numeric", expect=Verdict.PROVED)
def _classes(ctx):
    expected = {"1/6": "asymptotically stable", "1/2": "asymptotically stable", "1": "neutral", "2": "unstable",
                "33/10": "unstable"}
    lines, ok, computed = [], True, []
    for k in K_VALUES:
        fp = fixed_point(ctx, k)
        ev = fp.eigenvalues
        cc = abs(mpmath.im(ev[0])) > 0 and abs(ev[0] - mpmath.conj(ev[1])) < tol(ctx)
        by_det = ("asymptotically stable" if abs(fp.det) < 1 - tol(ctx) else
                  "unstable" if abs(fp.det) > 1 + tol(ctx) else "neutral")
        ok &= cc and by_det == expected[k] and fp.stability == expected[k]
        computed.append(f"{K_PRINTED[k]}: {fp.stability}")  # the eigenvalue class, not the printed one
        lines.append(f"k = {K_PRINTED[k]}: λ = {nstr(ev[0], 10)}, {nstr(ev[1], 10)}; |det| = {nstr(abs(fp.det), 12)} → "
                     f"{by_det}; eigenvalue class {fp.stability}")
    res = ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "; ".join(f"{K_PRINTED[k]}: {expected[k]}" for k in K_VALUES),
                      "; ".join(computed), None, None, "; ".join(lines) + ".")
    proofs = [interval_proof(ctx, f"fig3a.k={k}", fixed_point(ctx, k).x) for k in K_VALUES]
    return upgrade(res, proofs, "at each of the five k, R has exactly one fixed point in the box and DR there has a "
                   "non-real eigenvalue pair (so |λ|² = det DR and |det| decides): k = 1/6, 0.5 asymptotically stable, "
                   "k = 1 linearly neutral (elliptic), k = 2, 3.3 unstable", require=nonreal_pair)


@claim("fn7.eigenvalues-do-not-factor", "Footnote 7; Sec. 3.1.3",
       "eigenvalues of R = R2∘R1 do not factor into those of R1 and R2, so |det| alone is only necessary (2DoF complex pair: sufficient)", "numeric", expect=Verdict.CONFIRMED)
def _fn7(ctx):
    lines, ok = [], True
    for k in ("1/6", "33/10"):
        fp = fixed_point(ctx, k)
        e = fp.eigenvalues
        e1 = fp.R1_eigenvalues
        e2 = mpmath.eig(fp.R2_jacobian)[0]
        prods = sorted({mpmath.nstr(mpmath.re(a * b), 8) for a in e1 for b in e2})
        ok &= all(abs(mpmath.im(v)) > mpmath.mpf("0.1") for v in e)  # complex pair; all products are real
        ok &= abs(abs(e[0]) ** 2 - abs(fp.det)) < tol(ctx)  # for a complex pair |lambda|^2 = |det|
        lines.append(f"k = {K_PRINTED[k]}: eig DR = {nstr(e[0], 10)}, {nstr(e[1], 10)}; eig DR1 = ±1, eig DR2 = "
                     f"{', '.join(nstr(v, 10) for v in e2)}; products λ1λ2 ∈ {{{', '.join(prods)}}} (real) ≠ eig DR; "
                     f"|λ|² = {nstr(abs(e[0]) ** 2, 15)} = |det DR| = {nstr(abs(fp.det), 15)}")
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "eigenvalues do not factorize", "complex pair, |λ|² = |det|", None, None,
                       "; ".join(lines) + ". Hence in 2DoF with complex eigenvalues |det| decides stability (Sec. 3.3.2).")
