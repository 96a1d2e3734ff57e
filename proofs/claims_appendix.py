"""Claims of the appendices: A (family (53), eqs. (54)-(55), R2 an involution for k = 1),
B (apex/touchdown sections, T_A, eq. (56)) and C (Definitions 4-6, Lemma 4, Theorem 5 at the
k = 1 fixed point of (49)), with negative controls (k != 1).
"""

from __future__ import annotations

import mpmath
import sympy as sp

from symfactor.symbolic.models import t
from symfactor.symbolic.policy import rhex_family

from . import printed
from .claims_shared import fixed_point, from_derivation, maxabs, model2, model3, points_near, return_map, rhex_policy, tol
from .interval_claims import interval_proof, symmetric, upgrade
from .registry import ClaimResult, claim, nstr
from .verdict import Verdict

__all__ = ["check_R2_involution", "check_reversible", "composition_of_involutions"]


def check_R2_involution(model, policy, dps, center, radius, n=3, label="") -> ClaimResult:
    """R2∘R2 = id at touchdown states near ``center`` (numeric flight map), plus |det DR2| there."""
    from symfactor.numeric.return_map import ReturnMap

    rm = ReturnMap(model, policy, dps=dps)
    worst = mpmath.mpf(0)
    for x in points_near(center, radius, n, seed=17):
        worst = max(worst, maxabs(rm.R2(rm.R2(x).x).x, x))
    t_ = mpmath.mpf(10) ** (-(dps - 6))
    note = f"{label}: max |R2(R2(x)) − x| = {mpmath.nstr(worst, 3)} over {n} touchdown states near {nstr(center, 6)}."
    return ClaimResult(Verdict.CONFIRMED if worst < t_ else Verdict.REFUTED, "R2∘R2 = id", f"max defect {mpmath.nstr(worst, 3)}",
                       mpmath.nstr(worst, 3), nstr(t_), note)


def check_reversible(rm, center, dps, n=3) -> tuple:
    """Lemma 4 / Definition 5: R1∘R∘R1∘R = id = R2∘R∘R2∘R near ``center``."""
    w1 = w2 = mpmath.mpf(0)
    for x in points_near(center, (0.003, 0.01), n, seed=23):
        Rx = rm.R(x).x
        w1 = max(w1, maxabs(rm.R(rm.R1(Rx).x).x, rm.R1(x).x))  # R1 R R1 R = id  <=>  R(R1(Rx)) = R1(x)
        w2 = max(w2, maxabs(rm.R(rm.R2(Rx).x).x, rm.R2(x).x))
    return w1, w2


def composition_of_involutions():
    """Lemma 4 symbolically: two nonlinear involutions and their composition."""
    x, y = sp.symbols("x y", real=True)
    R1 = sp.Matrix([y, x])                      # reflection in the diagonal
    R2 = sp.Matrix([x, x**2 - y])               # nonlinear involution
    comp = lambda A, B: A.subs({x: B[0], y: B[1]}, simultaneous=True)  # noqa: E731  A∘B
    ok_inv = (sp.simplify(comp(R1, R1) - sp.Matrix([x, y])) == sp.zeros(2, 1) and
              sp.simplify(comp(R2, R2) - sp.Matrix([x, y])) == sp.zeros(2, 1))
    R = comp(R2, R1)
    ok1 = sp.simplify(comp(R1, comp(R, comp(R1, R))) - sp.Matrix([x, y])) == sp.zeros(2, 1)
    ok2 = sp.simplify(comp(R2, comp(R, comp(R2, R))) - sp.Matrix([x, y])) == sp.zeros(2, 1)
    return ok_inv and ok1 and ok2, R


# ------------------------------------------------------------------------------ Appendix A
@claim("appA.family53-lemma2", "Appendix A; eqs. (53)–(55); Lemma 2",
       "for (53) with k = 1 and α(t) arbitrary, t_TD(x0) solves the threshold equation at S2(x0) (R2 an involution)", "symbolic", expect=Verdict.PROVED)
def _appA(ctx):
    return from_derivation("lemma2_flight_family53")


@claim("appA.rhex49-involution", "Appendix A; Sec. 3.1.2; policy (49)",
       "R2 is an involution for (49) with k = 1 (Lemma 2 symbolically, R2∘R2 = id numerically)", "symbolic", expect=Verdict.PROVED)
def _appA_49(ctx):
    from symfactor.symbolic.involution import check_flight_involution

    r = check_flight_involution(model2(), rhex_policy("1"))
    fp = fixed_point(ctx, "1")
    num = check_R2_involution(model2(), rhex_policy("1"), ctx.dps, fp.x, (0.01, 0.03), label="2DoF (49) k = 1")
    ok = r.involution and num.verdict == Verdict.CONFIRMED
    note = f"check_flight_involution: involution = {r.involution}, condition {sp.sstr(r.condition)}; {r.proof[:300]} " + num.note
    return ClaimResult(Verdict.PROVED if ok and r.proved else (Verdict.CONFIRMED if ok else Verdict.REFUTED), "R2 involution for k = 1",
                       num.computed_value, num.abs_difference, num.tolerance, note)


@claim("appA.family53-3dof-numeric", "Appendix A; Lemma 3 (R2 = F2∘G)",
       "3DoF, (53) with k = 1 and α(t) = 14t + π: R2∘R2 = id at random touchdown states", "numeric", expect=Verdict.CONFIRMED)
def _appA_3d(ctx):
    pol = rhex_family(1, profile=14 * t + sp.pi)
    return check_R2_involution(model3(), pol, ctx.dps, (0.877, -0.01, -0.08, -0.05), (0.005, 0.005, 0.02, 0.05),
                               label="3DoF (53) k = 1, α = 14t + π")


@claim("appA.k-ne-1", "Appendix A — negative control (k ≠ 1)",
       "for k = 2 the Lemma-2 condition fails (counterexample) and R2∘R2 ≠ id; |det D_xR2(x̄)| ≠ 1", "counterexample",
       expect=Verdict.REFUTED)
def _appA_bad(ctx):
    from symfactor.symbolic.involution import check_flight_involution

    r = check_flight_involution(model2(), rhex_policy("2"))
    fp = fixed_point(ctx, "2")
    num = check_R2_involution(model2(), rhex_policy("2"), ctx.dps, fp.x, (0.01, 0.03), label="2DoF (49) k = 2")
    d2 = abs(mpmath.det(fp.R2_jacobian))
    note = (f"check_flight_involution: involution = {r.involution}, counterexample {r.counterexample}. " + num.note +
            f" At the symmetric fixed point (still a fixed point of R2): |det D_xR2(x̄)| = {nstr(d2, 20)} ≠ 1, so the conclusion of "
            "Theorem 4 fails once Lemma 2's hypothesis does.")
    bad = (not r.involution) and num.verdict == Verdict.REFUTED
    return ClaimResult(Verdict.REFUTED if bad else Verdict.CONFIRMED, "R2 involution (Theorem 4 for R2)", f"|det D_xR2(x̄)| = {nstr(d2, 15)}",
                       mpmath.nstr(abs(d2 - 1), 6), num.tolerance, note)


@claim("appA.touchdown-angle", "Appendix A (inversion of the cosine)",
       "the leg recirculates once: φ(t_TD, x0) ∈ (3π/2, 2π) at the fixed points", "numeric", expect=Verdict.CONFIRMED)
def _appA_angle(ctx):
    lines, ok = [], True
    for k in ("1/6", "1", "33/10"):
        fl = return_map(ctx, k).R2(fixed_point(ctx, k).x).flight
        ph = mpmath.fmod(fl.phi, 2 * mpmath.pi)
        ok &= 3 * mpmath.pi / 2 < ph < 2 * mpmath.pi
        lines.append(f"k = {k}: φ(t_TD) mod 2π = {nstr(ph, 12)}")
    r = from_derivation("lemma2_flight_family53", refs=("inversion",))
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "(3π/2, 2π)", "; ".join(lines), None, None,
                       "; ".join(lines) + ". " + r.note)


# ------------------------------------------------------------------------------ Appendix B
@claim("appB.T_A", "Appendix B, definition of T_A",
       "y_A = √(1 − z_LO²) + √(2(E0 − z) − ż²)·ż_LO (printed with the touchdown ẏ)", "symbolic", expect=Verdict.DISCREPANCY)
def _appB(ctx):
    r = from_derivation("apex_sections", refs=("T_A",))
    rm = return_map(ctx, "1")
    x = (mpmath.mpf("0.9"), mpmath.mpf("-0.5"))  # a non-symmetric stance
    a = rm.apex(x, flight=False)
    fp = fixed_point(ctx, "1")
    b = rm.apex(fp.x, flight=False)
    with mpmath.workdps(rm.precision.working_dps):  # the map's own working digits, as y_A
        a_printed, b_printed = (printed.y_a_appendix_b_speed(r_.yd_touchdown, r_.liftoff[0], r_.t_apex, mpmath.sqrt)
                                for r_ in (a, b))
    note = (r.note + f" Numerically at the non-symmetric touchdown state x = (0.9, −0.5): ẏ_LO = {nstr(a.yd_liftoff, 12)}, "
            f"touchdown ẏ = {nstr(a.yd_touchdown, 12)}; y_A (liftoff ẏ, correct) = {nstr(a.y_A, 12)} vs printed formula "
            f"{nstr(a_printed, 12)}; at the symmetric fixed point they coincide: |Δ| = {mpmath.nstr(abs(b.y_A - b_printed), 3)}.")
    verdict = r.verdict if abs(a.y_A - a_printed) > mpmath.mpf("1e-6") else Verdict.REFUTED
    return ClaimResult(verdict, r.paper_value, r.computed_value, nstr(abs(a.y_A - a_printed), 12), None, note)


@claim("appB.eq56", "eq. (56), Appendix B", "u_A = u − ż_LO: apex-to-touchdown time = flight time − liftoff vertical speed", "symbolic", expect=Verdict.PROVED)
def _eq56(ctx):
    r = from_derivation("apex_sections", refs=("(56)",))
    rm = return_map(ctx, "1")
    x = (mpmath.mpf("0.88"), mpmath.mpf("-0.1"))
    a = rm.apex(x)
    fl = rm.R2(rm.R1(x).x).flight
    zd_lo = a.liftoff[1]
    dev = abs(a.u_A - (fl.t - zd_lo))
    # and the apex is where zdot vanishes: zd(t_A) = zd_LO - t_A = 0
    note = r.note + f" Numerically at x = (0.88, −0.1): u = {nstr(fl.t, 15)}, ż_LO = {nstr(zd_lo, 15)}, u_A = {nstr(a.u_A, 15)}."
    verdict = r.verdict if dev < tol(ctx) else Verdict.REFUTED
    return ClaimResult(verdict, "u_A = u − ż_LO", f"|u_A − (u − ż_LO)| = {mpmath.nstr(dev, 3)}", mpmath.nstr(dev, 3),
                       nstr(tol(ctx)), note)


@claim("appB.decoupling", "Appendix B (A_z, A_y)", "z_A(k+1) does not depend on y_A(k): the apex map decouples", "numeric", expect=Verdict.CONFIRMED)
def _appB_dec(ctx):
    from symfactor.symbolic.apex import apex_decoupling

    m = model2()
    dec = apex_decoupling()
    yA = [v for v in dec["touchdown_y"].free_symbols if v.name == "y_A"][0]
    x_td = dec["touchdown"]
    dx_dy = [sp.simplify(sp.diff(e, yA)) for e in (*x_td, dec["A_z"], dec["A_y"])]
    sym_ok = bool(dec["independent"]) and all(e == 0 for e in dx_dy)
    y_dep = sp.simplify(sp.diff(dec["touchdown_y"], yA)) != 0
    # numerically: two apex states differing only in y_A, the same control u_A, the same z_A
    rm = return_map(ctx, "1")
    z_a, u_a = mpmath.mpf("0.88"), mpmath.mpf("0.08")
    yd_a = mpmath.sqrt(2 * (mpmath.mpf(m.E0.p) / m.E0.q - z_a))
    nxt, tds = [], []
    y_as = (mpmath.mpf("0.1"), mpmath.mpf("0.37"))
    for y_a in y_as:
        full_td = (y_a + yd_a * u_a, z_a - u_a**2 / 2, yd_a, -u_a)   # flight flow (17), evaluated numerically
        x = rm.Pi(full_td)                                         # reset Σ at touchdown: y is forgotten
        tds.append((full_td[0], x))
        a = rm.apex(x, flight=False)
        nxt.append((a.z_A, a.y_A))
    dev = max(abs(nxt[0][0] - nxt[1][0]), abs(nxt[0][1] - nxt[1][1]))
    y_gap = abs(tds[0][0] - tds[1][0])
    t_ = tol(ctx)
    ok = sym_ok and y_dep and dev < t_ and y_gap > t_
    note = (f"symbolic (symbolic.apex.apex_decoupling): flight flow (17) from the apex (y_A, z_A, √(2(E0 − z_A)), 0) for the "
            f"time u_A gives the touchdown state (z, ż) = {sp.sstr(list(x_td))}; with the stance map G∘R1 as undefined "
            f"functions ρ_z, ρ_ż, A_z = {sp.sstr(dec['A_z'])}, A_y = {sp.sstr(dec['A_y'])}; ∂/∂y_A of (z, ż, A_z, A_y) = "
            f"{sp.sstr(dx_dy)} (all zero: {sym_ok}); the y at touchdown relative to the old toe, "
            f"{sp.sstr(dec['touchdown_y'])}, does depend on y_A ({y_dep}) and is removed by the reset Σ of (23). Numerically at "
            f"z_A = {nstr(z_a, 6)}, u_A = {nstr(u_a, 6)} with y_A = {nstr(y_as[0], 6)} and {nstr(y_as[1], 6)}: touchdown y differs by {mpmath.nstr(y_gap, 6)}, "
            f"touchdown x = {nstr(tds[0][1], 12)} for both; next apex (z_A, y_A) = {nstr(nxt[0], 15)} vs {nstr(nxt[1], 15)}, "
            f"max |Δ| = {mpmath.nstr(dev, 3)}. So A_z and A_y depend on (z_A(k), u_A(k)) only; y_A(k) can enter only "
            "through the feedback u_A(k).")
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "A_z, A_y independent of y_A(k)",
                       f"∂(z, ż, A_z, A_y)/∂y_A = {sp.sstr(dx_dy)}; numeric max |Δ(z_A, y_A)(k+1)| = {mpmath.nstr(dev, 3)}",
                       mpmath.nstr(dev, 3), nstr(t_), note)


# ------------------------------------------------------------------------------ Appendix C
@claim("appC.def4-type11", "Definition 4; Theorem 5(c); Appendix C2",
       "R1 is an involution of type (1, 1) at x̄: eigenvalues of D_xR1(x̄) are +1 and −1 (printed ≈ 1, −1)", "numeric", expect=Verdict.CONFIRMED)
def _def4(ctx):
    fp = fixed_point(ctx, "1")
    ev = sorted((mpmath.re(e) for e in fp.R1_eigenvalues), reverse=True)
    J = fp.R1_jacobian
    cp = [1, -(J[0, 0] + J[1, 1]), mpmath.det(J)]  # lambda^2 - tr lambda + det = (lambda - 1)(lambda + 1)
    dev = max(abs(ev[0] - 1), abs(ev[1] + 1), abs(cp[1]), abs(cp[2] + 1))
    note = (f"D_xR1(x̄) at the k = 1 fixed point: eigenvalues {nstr(ev[0])}, {nstr(ev[1])}; characteristic polynomial "
            f"λ² + ({nstr(cp[1], 5)})λ + ({nstr(cp[2], 8)}) = (λ − 1)(λ + 1) = (−1)²(λ + 1)¹(λ − 1)¹: type (1, 1).")
    return ClaimResult(Verdict.CONFIRMED if dev < tol(ctx) else Verdict.REFUTED, "≈ 1, −1", f"{nstr(ev[0])}, {nstr(ev[1])}",
                       mpmath.nstr(dev, 3), nstr(tol(ctx)), note)


@claim("appC.lemma4-symbolic", "Lemma 4; Definition 5",
       "the composition R = R2∘R1 of two involutions is reversible w.r.t. each: R1∘R∘R1∘R = id = R2∘R∘R2∘R", "symbolic", expect=Verdict.PROVED)
def _lemma4_sym(ctx):
    ok, R = composition_of_involutions()
    return ClaimResult(Verdict.PROVED if ok else Verdict.REFUTED, "R1 R R1 R = id = R2 R R2 R", f"R = {sp.sstr(list(R))}", None, None,
                       "R1(x, y) = (y, x), R2(x, y) = (x, x² − y): both involutions, and both reversibility identities "
                       "simplify to the identity map.")


@claim("appC.lemma4-slip", "Lemma 4; Definitions 5–6; Appendix C2",
       "for (49) with k = 1 the SLIP return map is reversible w.r.t. R1 and R2 near x̄", "numeric", expect=Verdict.CONFIRMED)
def _lemma4(ctx):
    fp = fixed_point(ctx, "1")
    w1, w2 = check_reversible(return_map(ctx, "1"), fp.x, ctx.dps)
    t_ = tol(ctx, 6)
    ok = w1 < t_ and w2 < t_
    note = (f"max |R(R1(R(x))) − R1(x)| = {mpmath.nstr(w1, 3)} and max |R(R2(R(x))) − R2(x)| = {mpmath.nstr(w2, 3)} at 3 points "
            "near x̄ (equivalent to R1∘R∘R1∘R = id and R2∘R∘R2∘R = id since R1, R2 are involutions).")
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "R1 R R1 R = id = R2 R R2 R", f"max defects {mpmath.nstr(w1, 3)}, {mpmath.nstr(w2, 3)}",
                       mpmath.nstr(max(w1, w2), 3), nstr(t_), note)


@claim("appC.lemma4-slip.k2", "Lemma 4 — negative control (k = 2: R2 no involution)",
       "for k = 2, R is not reversible w.r.t. R2", "counterexample", expect=Verdict.REFUTED)
def _lemma4_bad(ctx):
    fp = fixed_point(ctx, "2")
    w1, w2 = check_reversible(return_map(ctx, "2"), fp.x, ctx.dps)
    t_ = tol(ctx, 6)
    note = (f"k = 2: max |R(R1(R(x))) − R1(x)| = {mpmath.nstr(w1, 3)} (R1 still an involution, so reversibility w.r.t. R1 persists "
            f"only if R2 is one too) and max |R(R2(R(x))) − R2(x)| = {mpmath.nstr(w2, 3)}.")
    return ClaimResult(Verdict.CONFIRMED if w2 < t_ else Verdict.REFUTED, "R2 R R2 R = id", f"max defect {mpmath.nstr(w2, 3)}",
                       mpmath.nstr(w2, 3), nstr(t_), note)


@claim("appC.def6-symmetric", "Definition 6; Sec. 2.3", "x̄ is a symmetric fixed point: fixed by R, R1 and R2", "numeric", expect=Verdict.PROVED)
def _def6(ctx):
    fp = fixed_point(ctx, "1")
    res = ClaimResult(Verdict.CONFIRMED if fp.symmetric else Verdict.REFUTED, "R(x̄) = R1(x̄) = R2(x̄) = x̄",
                       f"symmetry residual {mpmath.nstr(fp.symmetry_residual, 3)}, R residual {mpmath.nstr(fp.residual, 3)}",
                       mpmath.nstr(fp.symmetry_residual, 3), nstr(tol(ctx)),
                       f"k = 1 fixed point {nstr(fp.x, 15)}: Newton residual {mpmath.nstr(fp.residual, 3)} after "
                       f"{fp.iterations} iterations; max(|R1(x̄) − x̄|, |R2(x̄) − x̄|) = {mpmath.nstr(fp.symmetry_residual, 3)}.")
    return upgrade(res, [interval_proof(ctx, "fig3a.k=1", fp.x)],
                   "k = 1: R has exactly one fixed point x* in the box, and R1(x*) = R2(x*) = x*: R1(x*) is a fixed "
                   "point of R (R1 R R1 = R^-1, both factors involutions) inside a larger box X' ⊃ R1(X) where the "
                   "fixed point is unique too", require=symmetric)


@claim("thm5.eigenvalues", "Theorem 5 hypotheses; Appendix C2",
       "at the k = 1 fixed point λ1, λ̄1 ∈ S¹ \\ {−1, 1} (distinct), R, R1 analytic there (transversal events)", "numeric", expect=Verdict.PROVED)
def _thm5(ctx):
    fp = fixed_point(ctx, "1")
    lam = fp.eigenvalues[0]
    mod = abs(lam)
    rm = return_map(ctx, "1")
    r1 = rm.R1(fp.x)
    st = r1.stance
    # transversality of the liftoff event: d zeta/dt = (y ydot + z zdot)/zeta at liftoff
    Y, Z, YD, ZD = st.x
    dzeta = (Y * YD + Z * ZD) / mpmath.sqrt(Y**2 + Z**2)
    dh2 = r1.x and rm.R2(fp.x).flight.dh2_dt
    ok = abs(mod - 1) < tol(ctx) and abs(mpmath.im(lam)) > mpmath.mpf("0.1") and abs(dzeta) > 0 and abs(dh2) > 0
    note = (f"λ1 = {nstr(lam)}, |λ1| − 1 = {mpmath.nstr(mod - 1, 3)}, arg λ1/2π = {nstr(mpmath.arg(lam) / (2 * mpmath.pi), 12)} "
            f"(not 0, 1/2: λ ≠ ±1; λ1 ≠ λ̄1). Analyticity: dζ/dt at liftoff = {nstr(dzeta, 12)} ≠ 0; dh2/dt at touchdown = "
            f"{nstr(dh2, 12)} ≠ 0 (implicit-function theorem). The non-degeneracy (R ∈ Ψ_l*) is, as the paper says, assumed.")
    res = ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "λ1 ∈ S¹ \\ {±1}", f"|λ1| = {nstr(mod)}", mpmath.nstr(abs(mod - 1), 3),
                      nstr(tol(ctx)), note)
    return upgrade(res, [interval_proof(ctx, "fig3a.k=1", fp.x)],
                   "k = 1: R has exactly one fixed point in the box; det DR = 1 exactly (involution factorisation) and "
                   "tr² − 4 < 0, so λ1, λ̄1 lie on S¹, are non-real, hence distinct and ≠ ±1; the liftoff (∇g·f > 0) and "
                   "touchdown (∂h2/∂t ≠ 0) events are proved transversal over the box, so R1 and R are analytic there "
                   "(the non-degeneracy R ∈ Ψ_l* stays assumed, as in the paper)")
