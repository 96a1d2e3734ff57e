"""Claims of Section 2.4 and 3.1.1 (SLIP dynamics): P1-P3, eqs. (13)-(28), the stance factor
R1 as an involution (Theorem 4 on the SLIP stance), with a second P2 potential and a
P2-violating negative control.
"""

from __future__ import annotations

import functools

import mpmath
import sympy as sp

from symfactor.numeric.precision import CONVERSION_GUARD_DIGITS, REFERENCE_GUARD_DIGITS
from symfactor.symbolic.errors import InvalidModel
from symfactor.symbolic.models import SlipModel, slip2d, slip3d, t, theta, thetad, y, yd, z, zd, zeta

from .claims_shared import fixed_point, from_derivation, maxabs, model2, model3, points_near, rhex_policy, tol
from .registry import ClaimResult, claim, nstr
from .verdict import Verdict

__all__ = ["check_R1_involution", "r1_fixed_point_from_midstance", "stance_symmetry_check",
           "other_p2_model", "p2_broken_model"]


# ------------------------------------------------------------------------------ models used
@functools.cache
def other_p2_model():
    """A second P2/P3 potential (not the radial spring): ``V = gamma/2 (zeta-1)^2 (1 + 3 psi^2)``."""
    return slip2d(potential="gamma/2*(zeta-1)**2*(1 + 3*psi**2)", name="slip2d-psi2")


def p2_broken_model():
    """Negative control: ``V = gamma/2 (zeta-1)^2 (1 + psi/2)`` violates P2 (odd in y); built
    unchecked (``check=False``) since the model constructor refuses it."""
    g = sp.Symbol("gamma", real=True)
    psi_s = sp.Symbol("psi", real=True)
    return SlipModel(2, V_r=g / 2 * (zeta - 1) ** 2, V_p=1 + psi_s / 2, params={"E0": sp.Rational(21, 10), "gamma": 13},
                     name="slip2d-P2-broken", check=False)


# ------------------------------------------------------------------------------ check functions
def stance_symmetry_check(model):
    """Eq. (7) with G_hat of (14) for the model's stance field (13)."""
    from symfactor.symbolic.symmetry import check_time_reversal

    return check_time_reversal(model.stance_field(), model.state, model.G_hat,
                               ranges=[_STANCE_RANGES[c] for c in model.state])


#: Sample ranges of the stance-state coordinates (COM behind/ahead of the toe, leg compressed).
_STANCE_RANGES = {y: (-0.6, 0.6), z: (0.6, 1.0), theta: (-0.4, 0.4), yd: (0.5, 1.5), zd: (-1, 1), thetad: (-1, 1)}


def r1_fixed_point_from_midstance(model, z_mid, dps):
    """A fixed point of R1 from the structure (footnote 12): start at mid-stance on Fix G_hat
    (y = 0, zdot = 0), integrate to liftoff, reflect with G_hat: the touchdown state."""
    from symfactor.numeric.stance import integrate_stance

    ref = dps + REFERENCE_GUARD_DIGITS
    with mpmath.mp.workdps(ref):
        zm = mpmath.mpf(z_mid)
        V = sp.lambdify((y, z), model.V, "mpmath")
        yd2 = 2 * (mpmath.mpf(sp.N(model.E0, ref + CONVERSION_GUARD_DIGITS)) - zm - V(0, zm))
        xm = (mpmath.mpf(0), zm, mpmath.sqrt(yd2), mpmath.mpf(0))
        lo = integrate_stance(model, xm, dps=ref).x
        td = (-lo[0], lo[1], lo[2], -lo[3])
        return (td[1], td[3])


def check_R1_involution(model, dps, *, points=4, z_mid="0.82", label="") -> ClaimResult:
    """Section 3.1.1: R1 is an involution (R1∘R1 = id near the symmetric family) and
    |det D R1(x̄)| = 1 with eigenvalues ±1 at its fixed point (Theorem 4 on the stance)."""
    from symfactor.numeric.return_map import ReturnMap
    from symfactor.symbolic.policy import rhex

    rm = ReturnMap(model, rhex(14, 1, sp.pi), dps=dps)
    xbar = r1_fixed_point_from_midstance(model, z_mid, dps)
    worst = mpmath.mpf(0)
    for x in points_near(xbar, (0.02, 0.1), points, seed=5):
        x2 = rm.R1(rm.R1(x).x).x
        worst = max(worst, maxabs(x2, x))
    r = rm.R1(xbar, jacobian=True)
    fix_res = maxabs(r.x, xbar)
    d = mpmath.det(r.jacobian)
    ev = mpmath.eig(r.jacobian)[0]
    t_ = mpmath.mpf(10) ** (-(dps - 6))
    note = (f"{label or model.name}: max |R1(R1(x)) − x| = {mpmath.nstr(worst, 3)} over {points} points around the R1 fixed point "
            f"x̄ = {nstr(xbar, 12)} (from mid-stance z = {z_mid} on Fix Ĝ; |R1(x̄) − x̄| = {mpmath.nstr(fix_res, 3)}); "
            f"det DR1(x̄) = {nstr(d, 20)}, eigenvalues {', '.join(nstr(e, 12) for e in ev)}.")
    ok = worst < t_ and fix_res < t_ and abs(abs(d) - 1) < t_
    if ok:
        return ClaimResult(Verdict.CONFIRMED, "R1∘R1 = id; |det D_xR1(x̄)| = 1", f"|det| = {nstr(abs(d))}",
                           mpmath.nstr(abs(abs(d) - 1), 3), nstr(t_), note)
    return ClaimResult(Verdict.REFUTED, "R1∘R1 = id; |det D_xR1(x̄)| = 1",
                       f"|R1∘R1 − id| = {mpmath.nstr(worst, 6)}; |det| = {nstr(abs(d), 15)}",
                       mpmath.nstr(max(worst, abs(abs(d) - 1)), 6), nstr(t_), note)


# ------------------------------------------------------------------------------ claims
@claim("p1-p3.models", "Sec. 2.4.1, P1–P3",
       "the example potentials satisfy P1–P3; a potential violating P2 or P3 is refused", "symbolic", expect=Verdict.PROVED)
def _p123(ctx):
    ok_models = [slip2d(), slip3d(), other_p2_model()]
    refused = {}
    for cond, pot, build in (("P2", "gamma/2*(zeta-1)**2 + y*z*(zeta-1)", slip2d),
                             ("P3", "gamma/2*(zeta-1)**2 + 1/10", slip2d),
                             ("P2", "gamma/2*(zeta-1)**2*(1 + theta*z)", slip3d)):
        try:
            build(potential=pot)
            refused[pot] = None
        except InvalidModel as exc:
            refused[pot] = exc.condition if exc.condition == cond else f"{exc.condition} (expected {cond})"
    bad = {k: v for k, v in refused.items() if v is None or "expected" in str(v)}
    note = ("Built and validated: " + "; ".join(repr(m) for m in ok_models) + ". Refused: " +
            "; ".join(f"V = {k} → violates {v}" for k, v in refused.items()) + ".")
    return ClaimResult(Verdict.REFUTED if bad else Verdict.PROVED, "P1–P3", f"{len(ok_models)} valid models, {len(refused) - len(bad)} refused",
                       None, None, note)


@claim("eq13.hamiltonian", "eq. (13); Theorem 1",
       "the stance field is Hamiltonian (energy form), so its fixed-time flow preserves volume", "symbolic", expect=Verdict.PROVED)
def _eq13(ctx):
    from symfactor.numeric.stance import integrate_stance

    out = []
    for m in (model2(), model3()):
        E = m.energy()
        # Hamilton's equations in (q, qdot): qdot = dE/dp, M qddot = -dE/dq, with p = M qdot
        ham = sp.Matrix([sp.diff(E, v) / mass for v, mass in zip(m.velocities, m.masses)]
                        + [-sp.diff(E, q) / mass for q, mass in zip(m.configuration, m.masses)])
        f1 = m.stance_field()
        diff = sp.simplify(ham - f1)
        div = sp.simplify(sum(sp.diff(f1[i], m.state[i]) for i in range(len(m.state))))
        out.append((m.dof, diff == sp.zeros(*diff.shape), div))
    fp = fixed_point(ctx, "1")
    zb, zdb = fp.x
    with mpmath.mp.workdps(ctx.dps + REFERENCE_GUARD_DIGITS):
        x0 = (-mpmath.sqrt(1 - zb**2), zb, mpmath.sqrt(2 * (mpmath.mpf(21) / 10 - zb) - zdb**2), zdb)
        st = integrate_stance(model2(), x0, dps=ctx.dps + REFERENCE_GUARD_DIGITS, jacobian=True)
        det_stm = mpmath.det(st.stm)
        det_F = mpmath.det(st.jacobian)
        Ef = sp.lambdify(model2().state, model2().energy(), "mpmath")(*st.x)
    dev = abs(det_stm - 1)
    ok = all(a and b == 0 for _, a, b in out) and dev < tol(ctx)
    note = ("(13) equals the Hamiltonian field of E = (ẏ² + ż² + Iθ̇²)/2 + z + V (2DoF and 3DoF, divergence "
            f"{', '.join(sp.sstr(d) for _, _, d in out)}). Numerically along the k = 1 fixed-point stance: "
            f"det Φ(t1) = {nstr(det_stm)} (fixed-time flow, Liouville), while det D F̂1 = det(Φ + f ∇t) = {nstr(det_F, 15)} "
            f"(= 0: F̂1 maps onto the 3-dimensional liftoff surface ζ = 1, so its 4×4 Jacobian is singular — the reduced R1 is what Sec. 3.1.1 is about); energy at liftoff − E0 = {mpmath.nstr(Ef - mpmath.mpf(21) / 10, 3)}.")
    return ClaimResult(Verdict.PROVED if ok else Verdict.REFUTED, "f̂1 = J ∇E; det Φ = 1", f"det Φ(t1) = {nstr(det_stm)}",
                       mpmath.nstr(dev, 3), nstr(tol(ctx)), note)


@claim("eq14.stance-symmetry", "eq. (14); Definition 2, eq. (7)",
       "Ĝ1 = diag(−1,1,−1,1,−1,1) is a time-reversal symmetry of the stance field for every P2 potential", "symbolic", expect=Verdict.DISCREPANCY)
def _eq14(ctx):
    r = from_derivation("time_reversal_stance", refs=("(14)",))
    extra = []
    for m in (model2(), model3(), other_p2_model()):
        c = stance_symmetry_check(m)
        extra.append(f"{m.name}: (7) {'holds' if c.holds else 'FAILS'}")
    note = r.note + " Concrete models: " + "; ".join(extra) + "."
    verdict = r.verdict if all("holds" in e for e in extra) else Verdict.REFUTED
    return ClaimResult(verdict, r.paper_value, r.computed_value, None, None, note)


@claim("eq14.stance-symmetry.P2-broken", "eq. (14) — negative control (P2 broken)",
       "for V = γ/2(ζ−1)²(1 + ψ/2), which violates P2, Ĝ1 is not a time-reversal symmetry", "counterexample",
       expect=Verdict.REFUTED)
def _eq14_bad(ctx):
    c = stance_symmetry_check(p2_broken_model())
    note = (f"residual of (7): {sp.sstr([sp.simplify(e) for e in c.residual])[:300]}; counterexample "
            f"{c.counterexample}.")
    return ClaimResult(Verdict.PROVED if c.holds else Verdict.REFUTED, "D_xĜ f̂1 = −f̂1∘Ĝ", "fails" if not c.holds else "holds",
                       None, None, note)


@claim("eq8.stance-flow", "eq. (8) for the stance flow; eq. (14)",
       "Ĝ∘f̂1^t = f̂1^−t∘Ĝ for the integrated stance flow (2DoF and 3DoF, random states and times)", "numeric", expect=Verdict.CONFIRMED)
def _eq8_stance(ctx):
    from symfactor.numeric.stance import stance_flow

    worst = mpmath.mpf(0)
    cases = 0
    for m, base in ((model2(), (-0.3, 0.9, 1.4, -0.2)), (model3(), (-0.3, 0.9, 0.02, 1.4, -0.2, 0.1))):
        G = [int(v) for v in m.G_hat.diagonal()]
        for x in points_near(base, 0.05, 2, seed=3):
            for tt in (mpmath.mpf("0.07"), mpmath.mpf("0.21")):
                a = [g * v for g, v in zip(G, stance_flow(m, x, tt, dps=ctx.dps))]
                b = stance_flow(m, [g * v for g, v in zip(G, x)], -tt, dps=ctx.dps)
                worst = max(worst, maxabs(a, b))
                cases += 1
    t_ = tol(ctx)
    note = f"max |Ĝ f̂1^t(x) − f̂1^−t(Ĝx)| = {mpmath.nstr(worst, 3)} over {cases} (state, time) pairs, Taylor integrator at dps {ctx.dps}."
    return ClaimResult(Verdict.CONFIRMED if worst < t_ else Verdict.REFUTED, "Ĝ∘f^t = f^−t∘Ĝ", f"max defect {mpmath.nstr(worst, 3)}",
                       mpmath.nstr(worst, 3), nstr(t_), note)


@claim("eq15.zeta-invariant", "eq. (15)", "ζ∘Ĝ1 = ζ, so h1(x̂0, t) = ζ(f̂1^t x̂0) − ζ(x̂0) is Ĝ-compatible", "symbolic", expect=Verdict.PROVED)
def _eq15(ctx):
    ok = True
    for m in (model2(), model3()):
        zeta_x = sp.sqrt(y**2 + z**2)
        Gx = m.G_hat * sp.Matrix(m.state)
        ok &= sp.simplify(zeta_x.subs(dict(zip(m.state, Gx)), simultaneous=True) - zeta_x) == 0
    return ClaimResult(Verdict.PROVED if ok else Verdict.REFUTED, "ζ∘Ĝ = ζ", "ζ(Ĝx̂) − ζ(x̂) = 0", None, None,
                       "ζ = √(y² + z²) and Ĝ flips the sign of y only among (y, z) (2DoF and 3DoF).")


@claim("eq16-17.flight-flow", "eqs. (16)–(17)", "the closed-form flight flow (17) solves the flight field (16)", "symbolic", expect=Verdict.PROVED)
def _eq17(ctx):
    ok = True
    for m in (model2(), model3()):
        flow = m.flight_flow(t)
        d = sp.simplify(flow.diff(t) - m.flight_field().subs(dict(zip(m.state, flow)), simultaneous=True))
        ok &= d == sp.zeros(*d.shape) and sp.simplify(flow.subs(t, 0) - sp.Matrix(m.state)) == sp.zeros(*d.shape)
    return ClaimResult(Verdict.PROVED if ok else Verdict.REFUTED, "(17) solves (16)", "d/dt f^t = f(f^t), f^0 = id", None, None,
                       "Checked symbolically for the 2DoF and 3DoF flight fields.")


@claim("sec2.4.model-derivation", "Sec. 2.4.1–2.4.3; eqs. (13), (16), (17), (23)",
       "the dimensionless SLIP fields follow from the energy (P1) and the section lift Σ from E = E0", "symbolic", expect=Verdict.PROVED)
def _model_derivation(ctx):
    return from_derivation("slip_model")


@claim("eq18.flight-symmetries", "eq. (18); eq. (7)",
       "the diagonal involutive time reversals of the flight field are Ĝ2∓ = diag(∓1, 1, ∓1, ±1, −1, ±1)", "symbolic", expect=Verdict.DISCREPANCY)
def _eq18(ctx):
    return from_derivation("time_reversal_flight")


@claim("eq8.flight-flow", "eq. (8) for the flight flow (17)", "Ĝ∘f̂2^t = f̂2^−t∘Ĝ in closed form", "symbolic", expect=Verdict.PROVED)
def _eq8_flight(ctx):
    return from_derivation("flight_flow_symmetry")


@claim("eq20-24.sigma-pi", "eqs. (20)–(24), Sec. 2.4.3",
       "Σ∘Π = id on the range of Ĝ∘F̂1∘Σ: the reflected liftoff has y1 = −√(1 − z1²) and ẏ1 from energy", "numeric", expect=Verdict.CONFIRMED)
def _sigma_pi(ctx):
    from symfactor.numeric.return_map import ReturnMap
    from symfactor.numeric.stance import integrate_stance

    fp = fixed_point(ctx, "1")
    rm = ReturnMap(model2(), rhex_policy("1"), dps=ctx.dps)
    worst = mpmath.mpf(0)
    for x in points_near(fp.x, (0.01, 0.05), 3, seed=9):
        with mpmath.mp.workdps(ctx.dps + REFERENCE_GUARD_DIGITS):
            st = integrate_stance(model2(), rm.Sigma(x), dps=ctx.dps + REFERENCE_GUARD_DIGITS)
            lo_hat = rm.G_hat(st.x)
            lifted = rm.Sigma(rm.Pi(lo_hat))
            worst = max(worst, maxabs(lifted, lo_hat))
    t_ = tol(ctx)
    note = f"max |Σ(Π(Ĝ F̂1 Σ(x))) − Ĝ F̂1 Σ(x)| = {mpmath.nstr(worst, 3)} over 3 touchdown states near the k = 1 fixed point."
    return ClaimResult(Verdict.CONFIRMED if worst < t_ else Verdict.REFUTED, "Σ∘Π = id on range", f"max defect {mpmath.nstr(worst, 3)}",
                       mpmath.nstr(worst, 3), nstr(t_), note)


@claim("eq21-24.factorisation", "eqs. (21)–(24)",
       "R = Π∘F̂2∘Ĝ∘Ĝ∘F̂1∘Σ factors as R2∘R1 with R2 = F2∘G, R1 = Π∘Ĝ∘F̂1∘Σ", "numeric", expect=Verdict.CONFIRMED)
def _factor(ctx):
    from .claims_shared import return_map

    rm = return_map(ctx, "1")
    fp = fixed_point(ctx, "1")
    worst = mpmath.mpf(0)
    for x in points_near(fp.x, (0.01, 0.05), 3, seed=13):
        worst = max(worst, maxabs(rm.stride(x).x, rm.R(x).x))
    t_ = tol(ctx)
    note = (f"full stride Ŝ (21) with the unreflected stance and flight flows vs R2(R1(x)): max difference "
            f"{mpmath.nstr(worst, 3)} over 3 states near the k = 1 fixed point (policy (49)).")
    return ClaimResult(Verdict.CONFIRMED if worst < t_ else Verdict.REFUTED, "Π Ŝ Σ = R2∘R1", f"max difference {mpmath.nstr(worst, 3)}",
                       mpmath.nstr(worst, 3), nstr(t_), note)


@claim("eq28.stance-lemma2", "eq. (28); Lemma 2; eq. (15)",
       "the stance threshold satisfies Lemma 2: h1(Ĝ f̂1^t1 x̂0, t1) = −h1(x̂0, t1)", "symbolic", expect=Verdict.PROVED)
def _eq28(ctx):
    return from_derivation("lemma2_stance")


@claim("sec3.1.1.R1-involution", "Sec. 3.1.1; Theorem 4 (stance)",
       "R1 is an involution and |det D_xR1(x̄)| = 1 at its fixed point (radial spring of Sec. 3.3.2)", "numeric", expect=Verdict.CONFIRMED)
def _r1(ctx):
    return check_R1_involution(model2(), ctx.dps)


@claim("sec3.1.1.R1-involution.other-potential", "Sec. 3.1.1; Theorem 4 (stance), another P2 potential",
       "R1 is an involution with |det D_xR1(x̄)| = 1 for V = γ/2(ζ−1)²(1 + 3ψ²) too (P1–P3 only)", "numeric", expect=Verdict.CONFIRMED)
def _r1_other(ctx):
    return check_R1_involution(other_p2_model(), ctx.dps, z_mid="0.84")


@claim("sec3.1.1.R1-involution.P2-broken", "Sec. 3.1.1 — negative control (P2 broken)",
       "for V = γ/2(ζ−1)²(1 + ψ/2), violating P2, R1 is not an involution", "counterexample", expect=Verdict.REFUTED)
def _r1_bad(ctx):
    return check_R1_involution(p2_broken_model(), ctx.dps, points=2)


@claim("thm2.symmetric-orbit.slip", "Theorem 2; Definition 3 (SLIP stance); footnote 12",
       "the stance orbit through the k = 1 fixed point is symmetric: Ĝ f̂1^s(x̂) = f̂1^(t1−s)(x̂), through Fix Ĝ at t1/2", "numeric", expect=Verdict.CONFIRMED)
def _thm2_slip(ctx):
    from symfactor.numeric.stance import integrate_stance, stance_flow

    fp = fixed_point(ctx, "1")
    m = model2()
    with mpmath.mp.workdps(ctx.dps + REFERENCE_GUARD_DIGITS):
        zb, zdb = fp.x
        xh = (-mpmath.sqrt(1 - zb**2), zb, mpmath.sqrt(2 * (mpmath.mpf(21) / 10 - zb) - zdb**2), zdb)
        t1 = integrate_stance(m, xh, dps=ctx.dps + REFERENCE_GUARD_DIGITS).t
        G = [int(v) for v in m.G_hat.diagonal()]
        worst = mpmath.mpf(0)
        for i in (1, 3, 5):
            s = t1 * i / 6
            a = [g * v for g, v in zip(G, stance_flow(m, xh, s, dps=ctx.dps + REFERENCE_GUARD_DIGITS))]
            b = stance_flow(m, xh, t1 - s, dps=ctx.dps + REFERENCE_GUARD_DIGITS)
            worst = max(worst, maxabs(a, b))
        mid = stance_flow(m, xh, t1 / 2, dps=ctx.dps + REFERENCE_GUARD_DIGITS)
    t_ = tol(ctx)
    note = (f"touchdown state Σ(x̄) = {nstr(xh, 10)}, stance time t1 = {nstr(t1, 15)}; max |Ĝ f^s(x̂) − f^(t1−s)(x̂)| at "
            f"s = t1/6, t1/2, 5t1/6: {mpmath.nstr(worst, 3)}; at mid-stance y = {mpmath.nstr(mid[0], 3)}, ż = {mpmath.nstr(mid[3], 3)} "
            "(a point of Fix Ĝ = {y = 0, ż = 0}).")
    ok = worst < t_ and abs(mid[0]) < t_ and abs(mid[3]) < t_
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "symmetric orbit", f"max defect {mpmath.nstr(worst, 3)}",
                       mpmath.nstr(worst, 3), nstr(t_), note)


@claim("lemma1.slip-stance", "Lemma 1, eq. (11) (SLIP stance); Sec. 3.1.1",
       "the stance time is Ŝ1-invariant, t1∘Ŝ1 = t1, hence Ŝ1∘Ŝ1 = id (random touchdown states)", "numeric", expect=Verdict.CONFIRMED)
def _lemma1_slip(ctx):
    from symfactor.numeric.stance import integrate_stance

    m = model2()
    fp = fixed_point(ctx, "1")
    dt = dss = mpmath.mpf(0)
    with mpmath.mp.workdps(ctx.dps + REFERENCE_GUARD_DIGITS):
        for x in points_near(fp.x, (0.02, 0.1), 3, seed=77):
            z_, zd_ = x
            xh = (-mpmath.sqrt(1 - z_**2), z_, mpmath.sqrt(2 * (mpmath.mpf(21) / 10 - z_) - zd_**2), zd_)
            s1 = integrate_stance(m, xh, dps=ctx.dps + REFERENCE_GUARD_DIGITS)
            G = [int(v) for v in m.G_hat.diagonal()]
            y1 = [g * v for g, v in zip(G, s1.x)]
            s2 = integrate_stance(m, y1, dps=ctx.dps + REFERENCE_GUARD_DIGITS)
            back = [g * v for g, v in zip(G, s2.x)]
            dt = max(dt, abs(s2.t - s1.t))
            dss = max(dss, maxabs(back, xh))
    t_ = tol(ctx)
    note = (f"Ŝ1 = Ĝ∘F̂1 on the full state: max |t1(Ŝ1(x̂)) − t1(x̂)| = {mpmath.nstr(dt, 3)}, max |Ŝ1(Ŝ1(x̂)) − x̂| = "
            f"{mpmath.nstr(dss, 3)} over 3 touchdown states near the k = 1 fixed point.")
    ok = dt < t_ and dss < t_
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "t1∘Ŝ1 = t1 ⇒ Ŝ1∘Ŝ1 = id", f"|Δt| ≤ {mpmath.nstr(dt, 3)}",
                       mpmath.nstr(dss, 3), nstr(t_), note)
