"""Claims of the figures: Fig. 2(a)-(d), 3(a)-(d), 4 and 5.

High-precision checks use :mod:`symfactor.numeric`; the orbit figures use the double-precision
data functions of :mod:`symfactor.proofs.figures` (the figures' own data), judged here.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import sympy as sp

from symfactor.numeric.precision import CONVERSION_GUARD_DIGITS
from symfactor.symbolic.errors import SymfactorError
from symfactor.symbolic.policy import body_constant

from .claims_shared import K_PRINTED, K_VALUES, fixed_point, model2, model3, return_map, rhex_policy, tol
from .interval_claims import interval_proof, nonreal_pair, upgrade
from .registry import ClaimResult, claim, nstr
from .verdict import Verdict

__all__ = ["rank_on_region", "fig5_fixed_point", "FIG5_BETA", "orbit_summary"]

FIG5_BETA = sp.Rational(10562, 10000)
_X_SAMPLES = [("0.83", "-0.3"), ("0.9", "-0.8"), ("0.96", "-0.4"), ("0.88", "-0.5"), ("0.93", "-0.25"), ("0.86", "-1.1")]


def rank_on_region(policy, dps, samples=_X_SAMPLES):
    """Singular values of ``D_xR`` at points of X at working precision (points where the runner
    does not complete the stride are skipped and counted)."""
    from symfactor.numeric.return_map import ReturnMap

    rm = ReturnMap(model2(), policy, dps=dps)
    out, skipped = [], 0
    for a, b in samples:
        try:
            J = rm.R((mpmath.mpf(a), mpmath.mpf(b)), jacobian=True).jacobian
        except SymfactorError:
            skipped += 1
            continue
        sv = mpmath.svd_r(J, compute_uv=False)
        out.append(((a, b), max(sv), min(sv)))
    return out, skipped


def _fig2(panel, ctx):
    from symfactor.proofs.figures import FIG2_PANELS, _fig2_policy

    policy, params = _fig2_policy(panel, model2())
    sv, skipped = rank_on_region(policy, ctx.dps) if panel != "d" else ([], 0)
    lines = [f"x = ({a}, {b}): σ1 = {mpmath.nstr(s1, 6)}, σ2 = {mpmath.nstr(s2, 3)}" for (a, b), s1, s2 in sv]
    worst = max((s2 / s1 for _, s1, s2 in sv), default=mpmath.mpf(0))
    t_ = tol(ctx, 8)
    note = (f"Fig. 2({panel}) {FIG2_PANELS[panel]}, parameters (our choice; the paper prints none): "
            f"{ {k: v for k, v in params.items() if k != 'alpha_nodes'} }. ")
    if panel != "d":
        note += (f"Singular values of D_xR at dps {ctx.dps}: " + "; ".join(lines) +
                 (f" ({skipped} sample point(s) skipped: the runner does not complete the stride)" if skipped else "") + ".")
        ok = len(sv) >= 2 and worst < t_
        return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "image one-dimensional (rank D_xR = 1)",
                           f"max σ2/σ1 = {mpmath.nstr(worst, 3)}", mpmath.nstr(worst, 3), nstr(t_), note)
    from symfactor.proofs.figures import fig2_data

    d = fig2_data("d", grid=9, levels=4)
    ratios = [s[1] / s[0] for s in d["singular_values"] if s and s[0]]
    two = d.get("two_step") or {}
    spread = two.get("spread_after_two")
    ok = bool(ratios) and max(ratios) < 1e-10 and spread is not None and spread < 1e-5
    note += (f"Double-precision path (the spline α of footnote 13 has no SymPy form): max σ2/σ1 of D_xR over the sample "
             f"points = {max(ratios):.2e}; after two strides {len(two.get('after_two', []))} points of X land within "
             f"{spread:.2e} of one target point (two-step deadbeat); after one stride they lie on the one-dimensional image "
             f"(spread of the image along the level sets {max(d['image_spread']):.1e}).") if ratios and spread is not None else \
        " no data."
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "rank 1; R∘R(X) = {x̄} (two-step deadbeat)",
                       f"max σ2/σ1 = {max(ratios):.2e}; spread after two strides {spread:.2e}" if ratios and spread is not None
                       else None, f"{spread:.2e}" if spread is not None else None, "1e-5 (double precision)", note)


@claim("fig2a.rank", "Fig. 2(a); eq. (44)", "constant touchdown angle: D_xR has rank 1 on X, the image is a vertical line", "numeric", expect=Verdict.CONFIRMED)
def _fig2a(ctx):
    r = _fig2("a", ctx)
    from symfactor.proofs.figures import _fig2_policy
    from symfactor.numeric.return_map import ReturnMap

    pol, _ = _fig2_policy("a", model2())
    rm = ReturnMap(model2(), pol, dps=ctx.dps)
    zs = []
    for a, b in _X_SAMPLES:
        try:
            zs.append(rm.R((mpmath.mpf(a), mpmath.mpf(b))).x[0])
        except SymfactorError:
            pass
    beta = pol.params["beta"]   # the touchdown angle (44) of the panel, from the vertical: z = cos β
    zt = mpmath.mpf(sp.N(sp.cos(beta), ctx.dps + CONVERSION_GUARD_DIGITS))
    spread = max(abs(v - zt) for v in zs) if zs else mpmath.mpf("inf")
    note = r.note + (f" Image heights z = {', '.join(nstr(v, 12) for v in zs)}; cos β for the panel's β = {beta}: "
                     f"{nstr(zt, 12)}; max |z − cos β| = {mpmath.nstr(spread, 3)} "
                     f"({'a vertical line z = cos β' if spread < tol(ctx) else 'NOT a vertical line at z = cos β'}).")
    verdict = r.verdict if spread < tol(ctx) else Verdict.REFUTED
    return ClaimResult(verdict, r.paper_value, r.computed_value, r.abs_difference, r.tolerance, note)


@claim("fig2b.rank", "Fig. 2(b); eq. (45)", "Raibert controller: D_xR has rank 1 on X (one-dimensional image)", "numeric", expect=Verdict.CONFIRMED)
def _fig2b(ctx):
    return _fig2("b", ctx)


@claim("fig2c.rank", "Fig. 2(c); eq. (46)", "leg retraction: D_xR has rank 1 on X (one-dimensional image)", "numeric", expect=Verdict.CONFIRMED)
def _fig2c(ctx):
    return _fig2("c", ctx)


@claim("fig2d.two-step-deadbeat", "Fig. 2(d); eq. (47); footnote 13",
       "optimized self-stabilization: rank 1 and two-step deadbeat — R(X) is a curve, R∘R(X) one point", "numeric", expect=Verdict.CONFIRMED)
def _fig2d(ctx):
    return _fig2("d", ctx)


@claim("fig2.fixed-point-curve", "Fig. 2 caption; footnote 12; Definition 6",
       "the symmetric fixed points of R lie on the curve of R1 fixed points (mid-stance on Fix Ĝ)", "numeric", expect=Verdict.CONFIRMED)
def _fig2_curve(ctx):
    from .claims_slip import r1_fixed_point_from_midstance

    lines, worst = [], mpmath.mpf(0)
    for k in K_VALUES:
        fp = fixed_point(ctx, k)
        rm = return_map(ctx, k)
        r1 = rm.R1(fp.x).x
        r2 = rm.R2(fp.x).x
        d1 = max(abs(a - b) for a, b in zip(r1, fp.x))
        d2 = max(abs(a - b) for a, b in zip(r2, fp.x))
        worst = max(worst, d1, d2)
        lines.append(f"k = {K_PRINTED[k]}: |R1(x̄) − x̄| = {mpmath.nstr(d1, 3)}, |R2(x̄) − x̄| = {mpmath.nstr(d2, 3)}")
        if k == "1" and fp.midstance:
            xm = r1_fixed_point_from_midstance(model2(), fp.midstance[0] if isinstance(fp.midstance, tuple) else fp.midstance,
                                               ctx.dps)
            lines.append(f"k = 1 from its mid-stance height: curve point {nstr(xm, 10)}")
    note = "Every fixed point found is a fixed point of both factors (symmetric, Definition 6): " + "; ".join(lines) + "."
    return ClaimResult(Verdict.CONFIRMED if worst < tol(ctx) else Verdict.REFUTED, "x̄ ∈ Fix R1 ∩ Fix R2", f"max defect {mpmath.nstr(worst, 3)}",
                       mpmath.nstr(worst, 3), nstr(tol(ctx)), note)


@claim("fig3a.det-vs-eq50", "Fig. 3(a); eq. (50); Sec. 3.3.2 (agreement < 1e−7)",
       "numerical |det D_xR(x̄)| equals the closed form (50) at the numerical x̄ for k ∈ {1/6, 0.5, 1, 2, 3.3}", "numeric", expect=Verdict.CONFIRMED)
def _fig3a(ctx):
    from symfactor.symbolic.flight_map import eq50

    lines, worst, digits = [], mpmath.mpf(0), []
    for k in K_VALUES:
        fp = fixed_point(ctx, k)
        num = abs(fp.det)
        closed = abs(eq50(fp.x[0], fp.x[1], sp.Rational(k), 14, dps=ctx.dps))
        d = abs(num - closed)
        worst = max(worst, d)
        dig = -mpmath.log10(d / num) if d > 0 else mpmath.mpf(ctx.dps)
        digits.append(dig)
        lines.append(f"k = {K_PRINTED[k]}: x̄ = {nstr(fp.x, 12)}, |det D_xR| = {nstr(num)}, (50) = {nstr(closed)}, "
                     f"|diff| = {mpmath.nstr(d, 3)}")
    need = mpmath.mpf(10) ** (-(ctx.dps - 5))  # >= dps - 5 digits: 25 at dps 30
    ok = worst < need
    note = (f"At dps {ctx.dps}: " + "; ".join(lines) + f". Agreement ≥ {mpmath.nstr(min(digits), 4)} significant digits for every k "
            "(required ≥ 25 at dps 30); the paper reports < 1e−7, which is merely its integration accuracy.")
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "< 1e-7",
                       "; ".join(f"{K_PRINTED[k]}: {nstr(abs(fixed_point(ctx, k).det), 16)}" for k in K_VALUES),
                       mpmath.nstr(worst, 3), f"1e-{ctx.dps - 5} (≥ {ctx.dps - 5} digits)", note)


def orbit_summary(d, window: int = 30):
    """Per orbit: distance to x̄ at the start, its envelope (max over consecutive windows of
    ``window`` strides, which removes the phase along the elliptic curves), and the mean rotation
    per stride around x̄ (angle in the (z/0.01, zd/0.1) plane, unwrapped)."""
    xb = np.array(d["x_bar"])
    out = []
    for pts in d["orbits"]:
        p = np.array(pts) - xb
        ang = np.unwrap(np.arctan2(p[:, 1] / 0.1, p[:, 0] / 0.01))
        rot = (ang[-1] - ang[0]) / (2 * math.pi * (len(p) - 1))
        r = np.hypot(p[:, 0] / 0.01, p[:, 1] / 0.1)
        env = [float(r[i:i + window].max()) for i in range(0, len(r) - window + 1, window)]
        out.append({"n": len(p) - 1, "r0": float(r[0]), "env_first": env[0], "env_last": env[-1],
                    "env_min": min(env), "env_max": max(env), "rotation_per_stride": float(rot)})
    return out


def _orbit(ctx, k, strides, starts=None):
    from symfactor.proofs.figures import fig3_orbit_data

    return ctx.cached("fig3-orbit", lambda kk, n, s: fig3_orbit_data(sp.Rational(kk), strides=n, starts=s), k, strides, starts)


def _spiral(ctx, k: str, label: str, strides: int, outward: bool):
    """Fig. 3(b)/(c): the double-precision orbit's envelope grows (``outward``) or decays by more
    than 2x while it rotates, upgraded by the ball proof of the fixed point's non-real pair."""
    d = _orbit(ctx, k, strides)
    s = orbit_summary(d)[0]
    lam = complex(*d["eigenvalues"][0])
    ratio = s["env_last"] / s["env_first"]
    offset = ", ".join(f"{a - b:.4g}" for a, b in zip(d["orbits"][0][0], d["x_bar"]))
    ok = (ratio > 2 if outward else ratio < 0.5) and abs(s["rotation_per_stride"]) > 0.05
    note = (f"double-precision orbit from x̄ + ({offset}): {s['n']} strides (status {d['status'][0]}); envelope of the "
            f"scaled distance to x̄ (max over 30-stride windows) {s['env_first']:.3e} → {s['env_last']:.3e}; mean rotation "
            f"{abs(s['rotation_per_stride']):.4f} turns/stride (arg λ/2π = {abs(math.atan2(lam.imag, lam.real)) / (2 * math.pi):.4f}); "
            f"|λ| = {abs(lam):.6f} (predicted factor over the orbit |λ|^n = {abs(lam) ** s['n']:.2e}).")
    res = ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "spirals out" if outward else "spirals in", f"envelope ×{ratio:.2f}",
                      None, None, note)
    where, how = ("outside", "spiral away") if outward else ("inside", "spiral in")
    return upgrade(res, [interval_proof(ctx, f"fig3a.k={k}", fixed_point(ctx, k).x)],
                   f"k = {label}: R has exactly one fixed point in the box and DR there a non-real pair {where} the "
                   f"unit circle, so iterates near it {how} (locally; the {strides}-stride orbit below is confirmed only)",
                   require=nonreal_pair)


@claim("fig3b.spiral-out", "Fig. 3(b); Sec. 3.3.2", "k = 3.3: iterates spiral away from the fixed point (unstable)", "numeric", expect=Verdict.PROVED)
def _fig3b(ctx):
    return _spiral(ctx, "33/10", "3.3", 200, outward=True)


@claim("fig3c.spiral-in", "Fig. 3(c); Sec. 3.3.2", "k = 1/6: iterates spiral towards the fixed point (asymptotically stable)", "numeric", expect=Verdict.PROVED)
def _fig3c(ctx):
    return _spiral(ctx, "1/6", "1/6", 300, outward=False)


def _small_denominators(rots, summaries, q_max=12):
    """How far each rotation number is from the nearest fraction ``p/q`` with ``q <= q_max``,
    against the resolution ``1/n`` of a rotation number averaged over ``n`` strides."""
    from fractions import Fraction

    parts, far = [], True
    for r, s in zip(rots, summaries):
        fr = min((Fraction(round(r * q), q) for q in range(1, q_max + 1)), key=lambda f: abs(r - f))
        dist, res = abs(r - float(fr)), 1.0 / s["n"]
        far &= dist > 2 * res
        parts.append(f"{r:.6f}: nearest p/q with q ≤ {q_max} is {fr} at distance {dist:.2e} (resolution {res:.1e})")
    verdict = ("not rational with small denominators" if far else
               "not distinguishable from a rational with a small denominator at this resolution")
    return "Rotation numbers vs small-denominator fractions: " + "; ".join(parts) + f" — {verdict}."


@claim("fig3d.invariant-curves", "Fig. 3(d); Sec. 3.3.2; Theorem 5(a)",
       "k = 1: iterates stay on closed invariant curves around x̄ (neutral stability), rotating quasi-periodically", "numeric", expect=Verdict.CONFIRMED)
def _fig3d(ctx):
    d = _orbit(ctx, "1", 600, ((0.01, 0.0), (0.025, 0.0)))
    ss = orbit_summary(d)
    lam = complex(*d["eigenvalues"][0])
    ok = all(s["env_max"] < 1.05 * s["env_min"] for s in ss) and all(o == "ok" for o in d["status"])
    rots = [abs(s["rotation_per_stride"]) for s in ss]
    # Theorem 5(a): the curves are invariant under R1 too (R1 conjugates R to R^-1)
    inv_txt, inv_ok = "", True
    try:
        from symfactor.numeric.fast import FastReturnMap

        fm = FastReturnMap(model2(), rhex_policy("1"))
        scale = np.array([0.01, 0.1])
        for pts in d["orbits"]:
            P = np.array(pts)
            img = fm.R1_batch(P).x
            dist_img = np.min(np.linalg.norm((img[:, None, :] - P[None, :, :]) / scale, axis=2), axis=1)
            nn = np.linalg.norm((P[:, None, :] - P[None, :, :]) / scale, axis=2)
            np.fill_diagonal(nn, np.inf)
            spacing = np.max(np.min(nn, axis=1))
            inv_ok &= bool(np.max(dist_img) < 3 * spacing)
            inv_txt += (f" R1 maps the orbit onto its own curve: max (scaled) distance of R1(points) to the orbit "
                        f"{np.max(dist_img):.2e} vs the orbit's own point spacing {spacing:.2e}.")
    except Exception as exc:  # report, do not hide
        inv_ok, inv_txt = False, f" R1-invariance not checked: {type(exc).__name__}: {exc}"
    ok = ok and inv_ok
    p1 = interval_proof(ctx, "fig3a.k=1", fixed_point(ctx, "1").x)
    lin_txt = (f" Linear part proved in ball arithmetic ([{p1['id']}] {p1['statement']}; {p1['reason']}); the invariant "
               "curves themselves are a KAM statement (Theorem 5 also needs the non-degeneracy R ∈ Ψ_l*, a twist condition, which is not proved), so the verdict "
               "stays confirmed." if p1["verdict"] == "proved" else
               f" Interval proof of the linear part not obtained: {p1['reason']}.")
    note = ("double-precision orbits from x̄ + (0.01, 0) and x̄ + (0.025, 0): " +
            "; ".join(f"{s['n']} strides, envelope of the scaled distance to x̄ (max per 30-stride window) within "
                      f"[{s['env_min']:.5f}, {s['env_max']:.5f}]" for s in ss) +
            f". Rotation numbers {', '.join(f'{r:.6f}' for r in rots)} turns/stride (linear prediction arg λ/2π = "
            f"{abs(math.atan2(lam.imag, lam.real)) / (2 * math.pi):.6f}); they differ between the two curves by "
            f"{abs(rots[0] - rots[1]):.2e} (amplitude dependence, as for KAM curves). " + _small_denominators(rots, ss) +
            inv_txt + lin_txt)
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "closed invariant curves", f"rotation numbers {', '.join(f'{r:.5f}' for r in rots)}",
                       None, None, note)


@claim("fig4.det-contour", "Fig. 4 caption; Sec. 3.3.2",
       "k = 1: |det D_xR| = 1 at x̄ but ≠ 1 away from it (area not preserved)", "numeric", expect=Verdict.CONFIRMED)
def _fig4(ctx):
    fp = fixed_point(ctx, "1")
    rm = return_map(ctx, "1")
    devs = []
    for off in ((0.01, 0.0), (-0.01, 0.0), (0.0, 0.03), (0.0, -0.03)):
        x = (fp.x[0] + mpmath.mpf(off[0]), fp.x[1] + mpmath.mpf(off[1]))
        devs.append((off, abs(mpmath.det(rm.R(x, jacobian=True).jacobian)) - 1))
    at = abs(abs(fp.det) - 1)
    ok = at < tol(ctx) and min(abs(v) for _, v in devs) > mpmath.mpf("1e-6")
    # opposite offsets (devs[0], devs[1]) along z and (devs[2], devs[3]) along ż
    flips = [axis for axis, (a, b) in (("z", (devs[0][1], devs[1][1])), ("ż", (devs[2][1], devs[3][1]))) if a * b < 0]
    cross = (f"|det| − 1 changes sign across x̄ along {' and '.join(flips)}: the |det| = 1 contour passes through x̄" if flips
             else "|det| − 1 has the same sign on both sides of x̄ along z and along ż: x̄ is not crossed by the contour "
                  "along these axes")
    note = (f"At x̄ = {nstr(fp.x, 12)}: ||det D_xR| − 1| = {mpmath.nstr(at, 3)}. Away from x̄: " +
            "; ".join(f"x̄ + {o}: |det| − 1 = {mpmath.nstr(v, 6)}" for o, v in devs) + f" ({cross}).")
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "|det| = 1 only on a contour through x̄",
                       f"||det|−1| at x̄ {mpmath.nstr(at, 3)}; off x̄ up to {mpmath.nstr(max(abs(v) for _, v in devs), 4)}",
                       mpmath.nstr(at, 3), nstr(tol(ctx)), note)


def fig5_fixed_point(ctx, reading):
    from symfactor.numeric.fixed_point import find_fixed_point

    beta = sp.pi / 2 - FIG5_BETA if reading == "horizontal" else FIG5_BETA

    def run(rd):
        try:
            # the scan locates on the float64 core, which the Fig. 5 trajectory (fig5_orbit) loads anyway;
            # the fixed point is solved and polished at ctx.dps as with an MPFR scan
            return find_fixed_point(model3(), body_constant(beta), dps=ctx.dps, locate="float64")
        except SymfactorError as exc:
            return exc

    return ctx.cached("fig5-fixed-point", run, reading)


def fig5_trajectory(ctx, hor):
    """The Fig. 5 double-precision trajectory (40 strides, :func:`~symfactor.proofs.figures.fig5_orbit`)
    from the horizontal reading's fixed point ``hor`` (computed at ``ctx.dps``), once per run."""
    from symfactor.proofs.figures import fig5_orbit

    return ctx.cached("fig5-orbit", lambda: fig5_orbit(hor.x, 40))


@claim("fig5.stable-3dof", "Fig. 5 caption (β = 1.0562); eq. (52); Sec. 3.4",
       "3DoF SLIP with c_θθ = 400, c_θψ = −12, c_ψψ = 0, E0 = 2.1, γ = 13.25, I = 0.489, β = 1.0562: asymptotically stable fixed point", "numeric", expect=Verdict.PROVED)
def _fig5(ctx):
    hor = fig5_fixed_point(ctx, "horizontal")
    ver = fig5_fixed_point(ctx, "vertical")
    if isinstance(hor, Exception):
        return ClaimResult(Verdict.REFUTED, "asymptotically stable", f"no fixed point: {hor}", None, None, "horizontal reading failed")
    rho = max(abs(e) for e in hor.eigenvalues)
    fl = None
    try:
        from symfactor.numeric.return_map import ReturnMap

        rm = ReturnMap(model3(), body_constant(sp.pi / 2 - FIG5_BETA), dps=ctx.dps)
        fl = rm.R2(hor.x).flight
    except SymfactorError:
        pass
    sym_txt = ""
    if fl is not None:
        z_, th_, zd_, thd_ = fl.x0
        sym_txt = (f" Symmetric flight (Sec. 3.1.2): t_TD − 2ż0 = {mpmath.nstr(fl.t - 2 * zd_, 3)}, θ(t_TD) + θ0 = "
                   f"{mpmath.nstr(th_ + thd_ * fl.t + th_, 3)}.")
    data_txt = ""
    try:
        _, pts, dist = fig5_trajectory(ctx, hor)
        data_txt = (f" Double-precision trajectory (Fig. 5 data, {len(pts) - 1} strides): distance to x̄ "
                    f"{dist[0]:.2e} → {dist[-1]:.2e}.")
    except Exception as exc:
        data_txt = f" (trajectory data unavailable: {type(exc).__name__})"
    ver_txt = (f"no symmetric fixed point ({str(ver)[:160]})" if isinstance(ver, Exception) else
               f"fixed point {nstr(ver.x, 8)}, {ver.stability}")
    ok = hor.eigen_stability in ("asymptotically stable",) or hor.stability == "asymptotically stable"
    note = (f"β read from the horizontal (as the caption's z0 = cos(θ0 + π/2 − β) implies; policy (52) with 2π − (π/2 − β) − θ(t)): "
            f"x̄ = (z, θ, ż, θ̇) = {nstr(hor.x, 12)}, residual {mpmath.nstr(hor.residual, 3)}, eigenvalues "
            f"{', '.join(nstr(e, 8) for e in hor.eigenvalues)} (spectral radius {nstr(rho, 10)}), det = {nstr(hor.det, 3)} "
            f"(singular: {hor.singular}, det D_xR ≡ 0 since (52) is globally singular, Sec. 3.4; eigenvalue class "
            f"'{hor.stability}')." + sym_txt + data_txt + f" β read from the vertical as (19) measures φ: {ver_txt}. "
            "So only the horizontal reading reproduces the caption.")
    res = ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "asymptotically stable fixed point",
                      f"spectral radius {nstr(rho, 12)} (horizontal reading of β)", None, None, note)
    return upgrade(res, [interval_proof(ctx, "fig5.3dof", hor.x)],
                   "β read from the horizontal: R has exactly one fixed point in the box and every eigenvalue of DR "
                   "there lies inside the unit disc (DR singular, as (52) makes it); the vertical reading and the "
                   "trajectory below are confirmed only")


@claim("fig5.z0-function", "Fig. 5 caption",
       "because of the rank-deficient leg placement, z0 = cos(θ0 + π/2 − β) on the section", "symbolic", expect=Verdict.PROVED)
def _fig5_z0(ctx):
    th, b = sp.symbols("theta_TD beta", real=True)
    phi_td = 2 * sp.pi - (sp.pi / 2 - b) - th  # (52), beta from the horizontal, at touchdown
    ok = sp.simplify(sp.cos(phi_td) - sp.cos(th + sp.pi / 2 - b)) == 0
    phi_v = 2 * sp.pi - b - th  # (52) with (19), beta from the vertical
    alt = sp.simplify(sp.cos(phi_v))
    beta = float(FIG5_BETA)
    hor = fig5_fixed_point(ctx, "horizontal")
    at_fp = None
    if not isinstance(hor, Exception):
        z_, th_ = hor.x[0], hor.x[1]
        at_fp = abs(z_ - mpmath.cos(th_ + mpmath.pi / 2 - mpmath.mpf(FIG5_BETA.p) / FIG5_BETA.q))
    # every image point R(x) lies on the curve, whatever x: the double-precision Fig. 5 orbit starts off it
    if isinstance(hor, Exception):
        raise hor
    _, pts, _ = fig5_trajectory(ctx, hor)
    pts = np.asarray(pts, dtype=float)
    dev = np.abs(pts[:, 0] - np.cos(pts[:, 1] + np.pi / 2 - beta))
    start_dev, image_dev = float(dev[0]), float(dev[1:].max())
    fp_ok = at_fp is not None and at_fp <= tol(ctx)
    orbit_ok = image_dev <= 1e-10 and start_dev > 1e-4
    note = ("Touchdown (19): z = cos φ(t_TD) with φ = 2π − (π/2 − β) − θ(t_TD) gives z = cos(θ + π/2 − β), the caption's "
            f"formula (θ the touchdown pitch = θ0 of the section): {ok}. With β from the vertical, (52) gives z = {sp.sstr(alt)} "
            "instead. At the Fig. 5 fixed point (dps " + str(ctx.dps) + "): |z̄ − cos(θ̄ + π/2 − β)| = "
            + (mpmath.nstr(at_fp, 3) if at_fp is not None else "— (no fixed point)") + f" (tolerance {nstr(tol(ctx), 3)}). "
            f"Double-precision Fig. 5 orbit ({len(pts) - 1} strides): the start, off the curve, has |z − cos(θ + π/2 − β)| = "
            f"{start_dev:.3e}; every image R^n(x0), n ≥ 1, lies on it to {image_dev:.2e} (required ≤ 1e-10): the image of R "
            f"is the curve, i.e. the rank deficiency. Identity {ok}, fixed point {fp_ok}, orbit {orbit_ok}.")
    good = ok and fp_ok and orbit_ok
    return ClaimResult(Verdict.PROVED if good else Verdict.REFUTED, "z0 = cos(θ0 + π/2 − β)",
                       f"identity holds; on R(X) to {image_dev:.1e} (β from the horizontal)" if good else
                       "does not hold (see note)", None, None, note)