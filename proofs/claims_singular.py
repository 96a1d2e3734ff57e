"""Claims of Sections 3.2-3.3.1 (globally singular policies): eqs. (40)-(48), Sec. 3.2.2
(deadbeat needs det = 0), the classification of the paper's policies (44)-(47), (49), (52),
(53), the velocity-sensing claim of Sec. 3.3.1, and the touchdown-height convention of (44).
"""

from __future__ import annotations

import mpmath
import sympy as sp

from symfactor.symbolic.zero import is_zero
from symfactor.symbolic.models import t, z0, zd0
from symfactor.symbolic.policy import (apex_clock, body_constant, constant_angle, leg_retraction, raibert, rhex,
                                       rhex_family)

from .claims_shared import from_derivation, model2, model3, tol
from .registry import ClaimResult, claim, nstr
from .verdict import Verdict

__all__ = ["classify", "deadbeat_policies", "check_det_identically_zero", "zd0_free_only_if_constant"]


def _derivation_with(label: str) -> str:
    from symfactor.symbolic.derivation import all_derivations

    for d in all_derivations():
        if any(label == r or label in r for r in d.refs):
            return d.key
    raise KeyError(f"no registered derivation covers {label}")


def classify(model, policy):
    from symfactor.symbolic.characteristics import classify_singular

    return classify_singular(model, policy)


def deadbeat_policies():
    """The singular policies of Sec. 3.3.1 with concrete parameters (our choice; the paper prints none).

    (44) beta = 4/5 (touchdown at z = cos(4/5) = 0.697 by (19)); (45) t_s = 1, k_y = 1/20,
    ydot* = 5/4; (46) alpha_A = 2 pi - 4/5, omega = 3/10; (47) a concrete clock
    alpha(s) = 2 pi - 4/5 + s/4 (any alpha: det = 0 does not depend on it)."""
    s = sp.Symbol("t", real=True)
    return (("(44)", constant_angle(sp.Rational(4, 5))),
            ("(45)", raibert(sp.Integer(1), sp.Rational(1, 20), sp.Rational(5, 4))),
            ("(46)", leg_retraction(2 * sp.pi - sp.Rational(4, 5), sp.Rational(3, 10))),
            ("(47)", apex_clock(2 * sp.pi - sp.Rational(4, 5) + s / 4)))


def check_det_identically_zero(model, policy, dps, points, label=""):
    """Numeric ``det D_xR`` at touchdown states of X (the Fig. 2 box) for a policy."""
    from symfactor.numeric.return_map import ReturnMap

    rm = ReturnMap(model, policy, dps=dps)
    dets, norms = [], []
    for x in points:
        r = rm.R(x, jacobian=True)
        dets.append(mpmath.det(r.jacobian))
        norms.append(mpmath.mnorm(r.jacobian, 1))
    worst = max(abs(d) for d in dets)
    return worst, max(norms), dets


_X_POINTS = [(mpmath.mpf(a), mpmath.mpf(b)) for a, b in (("0.9", "-0.3"), ("0.95", "-0.5"), ("0.97", "-0.2"))]


@claim("eq40.pde", "eq. (40), Sec. 3.2.3",
       "det D_xF2 ≡ 0 ⟺ ∂_tφ + ∂_{ż0}φ − ż0∂_{z0}φ − θ̇0∂_{θ0}φ = 0 (printed ∂_{z0}: lost overdot)", "symbolic", expect=Verdict.DISCREPANCY)
def _eq40(ctx):
    return from_derivation("singular_pde")


@claim("eq41-42.invariants", "eqs. (41)–(42)",
       "the characteristics give the apex coordinates t − t_A, z_A = z0 + ż0²/2, θ_A = θ0 + θ̇0ż0, θ̇_A (t_A = ż0)", "symbolic", expect=Verdict.PROVED)
def _eq41(ctx):
    return from_derivation("characteristics")


@claim("eq43.touchdown-time", "eq. (43)", "a globally singular policy has t_TD = t_A + τ(z_A, θ_A, θ̇_A)", "symbolic", expect=Verdict.PROVED)
def _eq43(ctx):
    return from_derivation("singular_touchdown")


_EXPECTED = {"(44)": True, "(45)": True, "(46)": True, "(47)": True, "(49) k=1/6": False, "(49) k=1": False,
             "(49) k=33/10": False, "(52)": True, "(53) k=1/2": False}


def _catalogue():
    m2, m3 = model2(), model3()
    items = [(lab, m2, pol) for lab, pol in deadbeat_policies()]
    items[3] = ("(47)", m2, apex_clock())  # undefined alpha: the claim is for every profile
    for k in ("1/6", "1", "33/10"):
        items.append((f"(49) k={k}", m2, rhex(14, sp.Rational(k), sp.pi)))
    items.append(("(52)", m3, body_constant(sp.Rational(10562, 10000))))
    items.append(("(53) k=1/2", m3, rhex_family(sp.Rational(1, 2))))
    return items


def _classified(ctx, label: str):
    """:func:`classify` of the catalogue policy ``label`` (:func:`_catalogue`), once per run: the
    classification, velocity-sensing and no-deadbeat claims share it."""
    def run(lab):
        m, pol = next((m, pol) for ll, m, pol in _catalogue() if ll == lab)
        return classify(m, pol)

    return ctx.cached("classify-singular", run, label)


@claim("sec3.3.1.classification", "Sec. 3.3.1–3.4; eqs. (44)–(47), (49), (52), (53)",
       "(44)–(47) and (52) are globally singular (det D_xF2 ≡ 0); (49) and (53) are not", "symbolic", expect=Verdict.PROVED)
def _classification(ctx):
    lines, ok = [], True
    for lab, _m, _pol in _catalogue():
        r = _classified(ctx, lab)
        good = r.globally_singular == _EXPECTED[lab]
        ok &= good
        detail = "residual Lφ ≡ 0" if r.globally_singular else f"Lφ = {sp.sstr(r.residual)[:80]}; counterexample {r.counterexample}"
        lines.append(f"{lab}: {'singular' if r.globally_singular else 'not singular'} ({detail})")
    return ClaimResult(Verdict.PROVED if ok else Verdict.REFUTED, "(44)–(47), (52) singular; (49), (53) not",
                       "as stated" if ok else "differs (see note)", None, None,
                       "classify_singular (PDE (40) applied to φ, simplified; counterexample point when non-zero): "
                       + "; ".join(lines) + ".")


def zd0_free_only_if_constant():
    """Sec. 3.3.1, proved for a generic Φ: ``φ = Φ(t − ż0, z0 + ż0²/2)`` (form (41), 2DoF) has
    ``∂φ/∂ż0 ≡ 0`` only if ``∇Φ ≡ 0``.

    ``sympy`` differentiates the undefined ``Φ``; its two partial derivatives, evaluated at
    ``(u, v) = (t − ż0, z0 + ż0²/2)``, are replaced by symbols ``Φ_u, Φ_v``.  The change of variables
    ``(t, z0, ż0) ↦ (u, v, w = ż0)`` is a bijection (Jacobian determinant 1, inverse solved), so
    along each fibre ``(u, v)`` fixed the symbols are constants and ``w`` runs freely: every
    coefficient of the polynomial in ``w`` must vanish.  Returns a dict with the derivative, the
    coefficients, the (unique) solution for ``(Φ_u, Φ_v)``, the Jacobian and the inverse map.
    """
    Phi = sp.Function("Phi")
    u, v, w = sp.symbols("u v w", real=True)
    Pu, Pv = sp.symbols("Phi_u Phi_v")
    args = (t - zd0, z0 + zd0**2 / 2)
    dphi = sp.diff(Phi(*args), zd0)
    def _partial(sub):  # Subs(Derivative(Phi(.., xi, ..), xi), xi, point) -> Phi_u / Phi_v
        der, (var,), _ = sub.args
        return (Pu, Pv)[list(der.expr.args).index(var)]
    # free_of_phi below confirms that no derivative of Phi is left (each one was such a Subs)
    linear = dphi.xreplace({sb: _partial(sb) for sb in dphi.atoms(sp.Subs)})
    inverse = sp.solve([sp.Eq(args[0], u), sp.Eq(args[1], v)], [t, z0], dict=True)
    jac = sp.Matrix([args[0], args[1], zd0]).jacobian([t, z0, zd0]).det()
    in_uvw = sp.expand(linear.subs(zd0, w))
    coeffs = sp.Poly(in_uvw, w).all_coeffs()
    sol = sp.solve(coeffs, [Pu, Pv], dict=True)
    return {"dphi": dphi, "linear": linear, "coeffs": coeffs, "solution": sol, "jacobian": jac, "inverse": inverse,
            "free_of_phi": not linear.has(Phi)}


@claim("sec3.3.1.velocity-sensing", "Sec. 3.3.1; Sec. 1.3 contribution 2(a)",
       "every globally singular 2DoF policy needs vertical-velocity sensing (through t_A = ż0 or z_A), unless φ is constant", "symbolic", expect=Verdict.PROVED)
def _velocity(ctx):
    g = zd0_free_only_if_constant()
    Pu, Pv = sp.symbols("Phi_u Phi_v")
    unique_zero = g["solution"] == [{Pu: 0, Pv: 0}]
    bijective = g["jacobian"] == 1 and len(g["inverse"]) == 1
    general = g["free_of_phi"] and unique_zero and bijective
    lines, examples_ok = [], True
    for lab, _m, _pol in _catalogue()[:4]:
        r = _classified(ctx, lab)
        sens = r.sensing
        examples_ok &= bool(sens.get("velocity_sensing"))
        lines.append(f"{lab}: uses {sens.get('uses')}, explicit velocity {sens.get('explicit_velocity')}, apex detection "
                     f"{sens.get('apex_detection')}")
    inv = g["inverse"][0] if g["inverse"] else {}
    note = ("Proof for a generic Φ (the form (41) of every globally singular 2DoF policy, claim eq41-42.invariants): "
            f"sympy gives ∂/∂ż0 Φ(t − ż0, z0 + ż0²/2) = {sp.sstr(g['dphi'])}, i.e. {sp.sstr(g['linear'])} with "
            "Φ_u, Φ_v the partial derivatives at (u, v) = (t − ż0, z0 + ż0²/2). The map (t, z0, ż0) ↦ (u, v, w = ż0) has "
            f"Jacobian determinant {g['jacobian']} and the inverse t = {sp.sstr(inv.get(t))}, z0 = {sp.sstr(inv.get(z0))} "
            "(unique), so on each fibre (u, v) fixed w is free and the coefficients "
            f"{[sp.sstr(c) for c in g['coeffs']]} of the polynomial in w must vanish: the solution set for (Φ_u, Φ_v) is "
            f"{[{sp.sstr(k): sp.sstr(v) for k, v in sl.items()} for sl in g['solution']]}. Hence ∂φ/∂ż0 ≡ 0 forces ∇Φ ≡ 0 "
            "(Φ constant on the connected domain); every non-constant globally singular policy reads ż0 (through "
            f"t_A = ż0 or z_A = z0 + ż0²/2). Proof holds: {general}. Examples (sensing flags of classify_singular, consistent: "
            f"{examples_ok}): " + "; ".join(lines) + ". (44) is constant but active only after apex: its enforcement needs "
            "t_A = ż0 (S1(ii)), as the paper says.")
    verdict = Verdict.PROVED if general and examples_ok else Verdict.REFUTED
    return ClaimResult(verdict, "velocity sensing needed unless φ is constant",
                       "∂φ/∂ż0 ≡ 0 ⟹ (Φ_u, Φ_v) = (0, 0): Φ constant" if general else "general proof failed (see note)",
                       None, None, note)


@claim("sec3.2.2.deadbeat-det0", "Sec. 3.2.2, eq. (39)",
       "deadbeat (and the singular policies of Sec. 3.3.1) have det D_xR ≡ 0 on the section, not only at x̄", "numeric", expect=Verdict.CONFIRMED)
def _deadbeat(ctx):
    lines, worst = [], mpmath.mpf(0)
    for lab, pol in deadbeat_policies():
        w, nrm, dets = check_det_identically_zero(model2(), pol, ctx.dps, _X_POINTS)
        worst = max(worst, w / nrm)
        lines.append(f"{lab}: max |det D_xR| = {mpmath.nstr(w, 3)} at 3 points of X (‖D_xR‖₁ up to {mpmath.nstr(nrm, 4)})")
    extra = " (The two-step deadbeat profile of Fig. 2(d) is checked in the Fig. 2(d) claim.)"
    t_ = tol(ctx, 8)
    note = "Relative |det D_xR|/‖D_xR‖ at dps " + str(ctx.dps) + ": " + "; ".join(lines) + "." + extra
    return ClaimResult(Verdict.CONFIRMED if worst < t_ else Verdict.REFUTED, "det D_xR ≡ 0", f"max relative |det| {mpmath.nstr(worst, 3)}",
                       mpmath.nstr(worst, 3), nstr(t_), note)


def _identically_zero(e, witness) -> bool:
    """Is ``e`` identically zero?  ``False`` at once when it is nonzero at the point ``witness``
    (``evalf`` to 20 digits with its error control, ``|e| > 1e-10``: a value that disproves the
    identity, and spares the ``simplify`` that would fail to reach 0); otherwise the exact
    :func:`~symfactor.symbolic.zero.is_zero`, which alone can answer ``True``."""
    v = sp.N(e.subs(witness), 20)
    if v.is_number and abs(v) > sp.Float("1e-10"):
        return False
    return is_zero(e)


@claim("eq44.touchdown-height", "eq. (44) with (19); Sec. 3.3.1 interval; Fig. 5 caption",
       "with φ = 2π − β the COM is above the touchdown height sin β on (ż0 ∓ √(ż0² + 2(z0 − sin β)))", "symbolic", expect=Verdict.DISCREPANCY)
def _eq44(ctx):
    beta, c, tt = sp.symbols("beta c tt", real=True)
    flow_z = z0 + zd0 * tt - tt**2 / 2
    roots = sp.solve(sp.Eq(flow_z, c), tt)  # touchdown z(t) = c, with c = cos(phi) by (19)
    c_touch = sp.simplify(sp.cos(2 * sp.pi - beta))
    derived = [sp.simplify(r.subs(c, c_touch)) for r in roots]
    printed = [zd0 - sp.sqrt(zd0**2 + 2 * (z0 - sp.sin(beta))), zd0 + sp.sqrt(zd0**2 + 2 * (z0 - sp.sin(beta)))]
    witness = {z0: sp.Rational(99, 100), zd0: sp.Rational(1, 5), beta: sp.Rational(1, 3)}  # both heights: real roots
    same = all(any(_identically_zero(p - d, witness) for d in derived) for p in printed)
    # the horizontal reading: phi = 2 pi - (pi/2 - beta) gives touchdown height sin(beta)
    c_h = sp.simplify(sp.cos(2 * sp.pi - (sp.pi / 2 - beta)))
    hor = [sp.simplify(r.subs(c, c_h)) for r in roots]
    same_h = all(any(_identically_zero(p - d, witness) for d in hor) for p in printed)
    b = mpmath.mpf("1.0562")
    note = ("Solving z0 + ż0 t − t²/2 = cos φ with (44) φ = 2π − β (β from the vertical, as (19) measures φ) gives the "
            f"touchdown height cos β and the interval {sp.sstr(derived)}; the printed interval uses sin β "
            f"(equal to the derived one: {same}). Reading β from the horizontal (φ = 2π − (π/2 − β) = 3π/2 + β) gives touchdown "
            f"height {sp.sstr(c_h)} and reproduces the printed interval ({same_h}). The Fig. 5 caption z0 = cos(θ0 + π/2 − β) "
            "also measures β from the horizontal, and with the caption's β = 1.0562 only that reading is a plausible runner: "
            f"touchdown height sin β = {mpmath.nstr(mpmath.sin(b), 6)} vs cos β = {mpmath.nstr(mpmath.cos(b), 6)} (see the Fig. 5 "
            "claim). So the paper means β from the horizontal in the text and the caption, while (44)/(52) written with (19) "
            "are from the vertical: an internal inconsistency of conventions.")
    verdict = Verdict.DISCREPANCY if (not same and same_h) else (Verdict.PROVED if same else Verdict.REFUTED)
    return ClaimResult(verdict, "(ż0 ∓ √(ż0² + 2(z0 − sin β))) [height sin β]",
                       "(ż0 ∓ √(ż0² + 2(z0 − cos β))) [height cos β, by (19)]", None, None, note)


@claim("eq45.raibert-ydot", "eq. (45), Sec. 3.3.1",
       "ẏ0 = √(2(E − z_A)) on the liftoff section, so Raibert's policy (45) is of the form (41)", "symbolic", expect=Verdict.PROVED)
def _eq45(ctx):
    m = model2()
    yd2 = m.ydot_squared([z0, zd0])  # 2 (E0 - z0) - zd0^2 on zeta = 1 (V = 0, P3)
    zA = z0 + zd0**2 / 2
    ok = sp.simplify(yd2 - 2 * (m.E0 - zA)) == 0
    r = classify(m, raibert(sp.Rational(3, 4), sp.Rational(1, 20), sp.Rational(5, 4)))
    note = (f"On ζ = 1 (V = 0 by P3) energy gives ẏ0² = {sp.sstr(yd2)} = 2(E0 − z_A) with z_A = z0 + ż0²/2: {ok}. "
            f"Hence (45) depends on x0 only through z_A and is globally singular: {r.globally_singular}.")
    return ClaimResult(Verdict.PROVED if ok and r.globally_singular else Verdict.REFUTED, "ẏ0 = √(2(E − z_A))", "identity holds",
                       None, None, note)


@claim("eq48.apex-threshold", "eq. (48)", "h2 = z(t) − cos Φ(t − t_A, z_A) = z_A − (t − t_A)²/2 − cos Φ(t − t_A, z_A)", "symbolic", expect=Verdict.PROVED)
def _eq48(ctx):
    lhs = z0 + zd0 * t - t**2 / 2
    rhs = (z0 + zd0**2 / 2) - (t - zd0) ** 2 / 2
    ok = sp.expand(lhs - rhs) == 0
    return ClaimResult(Verdict.PROVED if ok else Verdict.REFUTED, "z(t) = z_A − (t − t_A)²/2", "identity holds" if ok else "fails",
                       None, None, "Flight flow (17): z0 + ż0 t − t²/2 − (z_A − (t − ż0)²/2) expands to 0 with t_A = ż0.")


@claim("eq51.body-frame", "eqs. (37), (51), Sec. 3.4",
       "in body coordinates (t, φ_B0, φ̇_B0) the PDE (40) has the coefficient (z0² − 1 + ż0²z0)/(1 − z0)^{3/2}; singular ⇒ φ_CB const", "symbolic", expect=Verdict.PROVED)
def _eq51(ctx):
    # (37)'s second component has its own claim (eq37.body-frame-output)
    return from_derivation("body_frame", refs=("eq. (51)", "Section 3.4"))


@claim("eq37.body-frame-output", "eqs. (36)–(38), Sec. 3.2.1",
       "the body-frame output map C_B(x0) = (arccos z0 + θ0, −ż0/√(1 − z0²) + θ̇0): leg angle and angular rate at liftoff", "symbolic", expect=Verdict.DISCREPANCY)
def _eq37(ctx):
    return from_derivation("body_frame", refs=("(37)",))


def reparametrised_apex_clock(model, policy):
    """Sec. 3.3.1, 'Sensory requirements of globally singular control': for a singular policy
    phi = Phi(z_A) (Raibert (45): no explicit time dependence), the touchdown condition (48)
    z_A - Delta^2/2 = cos Phi(z_A) defines Delta t_A(z_A); the apex clock
    Phi_hat(s) = Phi(Delta t_A^{-1}(s)) enforces the same flight for every liftoff state while
    sensing only t_A.  Returns a CallablePolicy (exact derivatives by the chain rule)."""
    from symfactor.numeric.flight import CallablePolicy

    zA = sp.Symbol("z_A", real=True)
    Phi = policy.bound(model).subs({zd0: 0, z0: zA})  # (45) depends on x0 only through z_A
    g = 2 * (zA - sp.cos(Phi))  # Delta^2
    f_Phi = sp.lambdify(zA, Phi, "mpmath")
    f_dPhi = sp.lambdify(zA, sp.diff(Phi, zA), "mpmath")
    f_g = sp.lambdify(zA, g, "mpmath")
    f_dg = sp.lambdify(zA, sp.diff(g, zA), "mpmath")
    E0 = mpmath.mpf(sp.N(model.E0, 50))

    z_lo = mpmath.mpf("0.5")  # Delta^2 = g is increasing on [z_lo, E0); below Delta(z_lo) no touchdown occurs

    roots: dict = {}  # z(s) by (s, precision): phi_hat and dphi_hat ask at the same s

    def z_of(s):
        s = mpmath.mpf(s)
        key = (s, mpmath.mp.prec)
        if key not in roots:
            roots[key] = None if s * s <= f_g(z_lo) else mpmath.findroot(
                lambda zz: f_g(zz) - s * s, (z_lo, E0 - mpmath.mpf("1e-12")), solver="illinois")
        return roots[key]

    def phi_hat(s):
        zz = z_of(s)
        return f_Phi(z_lo if zz is None else zz)  # before Delta(z_lo) the toe is held at Phi(z_lo), clear of the ground

    def dphi_hat(s):  # d Phi(z(s))/ds with z'(s) = 2 s / g'(z)
        zz = z_of(s)
        return mpmath.mpf(0) if zz is None else f_dPhi(zz) * 2 * mpmath.mpf(s) / f_dg(zz)

    return CallablePolicy(phi=lambda tt, x0: phi_hat(mpmath.mpf(tt) - mpmath.mpf(x0[1])),
                          dphi_dt=lambda tt, x0: dphi_hat(mpmath.mpf(tt) - mpmath.mpf(x0[1])),
                          dphi_dx0=lambda tt, x0: (mpmath.mpf(0), -dphi_hat(mpmath.mpf(tt) - mpmath.mpf(x0[1]))),
                          active_after="apex", max_rate=5.0, name="apex clock Phi_hat(t - t_A) from (45)")


@claim("sec3.3.1.apex-clock", "Sec. 3.3.1 (sensory requirements of globally singular control; eqs. (29), (48))",
       "a singular policy Φ(t − t_A, z_A) can be replaced by an apex clock Φ̂(t − t_A) giving the same flights (sensing t_A only)", "numeric", expect=Verdict.CONFIRMED)
def _apex_clock(ctx):
    from symfactor.numeric.flight import touchdown

    m = model2()
    pol = raibert(sp.Integer(1), sp.Rational(1, 20), sp.Rational(5, 4))
    clock = reparametrised_apex_clock(m, pol)
    worst, lines = mpmath.mpf(0), []
    for x0 in ((mpmath.mpf("0.9"), mpmath.mpf("0.3")), (mpmath.mpf("0.85"), mpmath.mpf("0.6")),
               (mpmath.mpf("0.95"), mpmath.mpf("0.15"))):
        a = touchdown(m, pol, x0, dps=ctx.dps)
        b = touchdown(m, clock, x0, dps=ctx.dps)
        d = max(abs(a.t - b.t), max(abs(u - v) for u, v in zip(a.x, b.x)))
        worst = max(worst, d)
        lines.append(f"x0 = ({nstr(x0[0], 3)}, {nstr(x0[1], 3)}): t_TD = {nstr(a.t, 15)} (45) vs {nstr(b.t, 15)} (apex clock)")
    t_ = tol(ctx, 8)
    note = ("Raibert (45) with t_s = 1, k_y = 1/20, ẏ* = 5/4 (our choice) needs z_A (position and velocity at liftoff); "
            "Δt_A(z_A) from (48) and the clock Φ̂(s) = Φ(Δt_A⁻¹(s)) (inverse by root finding, exact chain-rule derivatives) "
            "need only t_A and a clock: " + "; ".join(lines) + f"; max difference of flight time and touchdown state {mpmath.nstr(worst, 3)}.")
    return ClaimResult(Verdict.CONFIRMED if worst < t_ else Verdict.REFUTED, "same flight time, sensing t_A only",
                       f"max difference {mpmath.nstr(worst, 3)}", mpmath.nstr(worst, 3), nstr(t_), note)


@claim("sec3.4.no-deadbeat", "Sec. 3.4 (eq. (52); contribution 2(b))",
       "with body-frame sensing the only singular policy (52) has one design parameter β, fewer than the free coordinates of R's image: no deadbeat to a chosen target", "symbolic", expect=Verdict.CONFIRMED)
def _no_deadbeat(ctx):
    from symfactor.symbolic.policy import POLICY_VARIABLES

    from .claims_figures import fig5_fixed_point

    pol = body_constant()
    params = sorted(s.name for s in pol.expr.free_symbols if s not in set(POLICY_VARIABLES.values()))
    r = _classified(ctx, "(52)")  # (52) with the Fig. 5 beta = 1.0562, as in the classification claim
    section_dim = len(model3().reduced)
    fp = fig5_fixed_point(ctx, "horizontal")
    if isinstance(fp, Exception):
        raise fp
    J = fp.jacobian
    sv = sorted((abs(v) for v in mpmath.svd_r(J, compute_uv=False)), reverse=True)
    rank_tol = sv[0] * mpmath.mpf(10) ** (-(ctx.dps // 2))
    rank = sum(1 for v in sv if v > rank_tol)
    image_coords = rank   # the image of R near x̄ is a manifold of dimension rank D_xR(x̄)
    ok = r.globally_singular and len(params) == 1 and rank < section_dim and len(params) < image_coords
    note = (f"(52) φ = {sp.sstr(pol.expr)}: design parameters {params}; globally singular: {r.globally_singular} "
            "(φ_CB constant, the only body-frame singular choice by (51)). The touchdown section has "
            f"{section_dim} reduced coordinates {[v.name for v in model3().reduced]}; at the Fig. 5 fixed point "
            f"x̄ = {nstr(fp.x, 10)} the singular values of D_xR(x̄) are {', '.join(nstr(v, 6) for v in sv)} "
            f"(rank threshold {mpmath.nstr(rank_tol, 3)}), so rank D_xR(x̄) = {rank}: the image of R is "
            f"{image_coords}-dimensional (z0 tied to θ0 by the touchdown condition). A target fixed point has "
            f"{image_coords} coordinates on it, which {len(params)} parameter(s) cannot place: the fixed points form a "
            f"{len(params)}-parameter family, so deadbeat control to a prescribed target is excluded, as the paper argues by counting.")
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "1 parameter < 3 target coordinates",
                       f"{len(params)} parameter(s) {params}; rank D_xR(x̄) = {rank} of {section_dim}", None,
                       nstr(rank_tol, 6), note)
