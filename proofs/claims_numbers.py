"""Every number printed in the paper, with our value at full precision beside it.

Where a printed number is not reproduced to its digits the check finds out why, by evaluating
the candidate readings (rounded inputs, sign conventions, point of evaluation) and reporting the
one that reproduces the printed digits.
"""

from __future__ import annotations

import mpmath
import numpy as np
import sympy as sp

from .claims_shared import K_PRINTED, K_VALUES, fixed_point, model2, model3, return_map, rhex_policy
from .registry import ClaimResult, claim, compare_printed, nstr

__all__ = ["dzeta_readings", "dh2_readings", "apex_height_range"]

_XBAR_PRINTED = ("0.8772", "-0.0764")
_EXACT, _ROUNDED = "exact x̄", f"rounded x̄ = ({_XBAR_PRINTED[0]}, {_XBAR_PRINTED[1]})"
_LO, _TD, _MIX = ("dζ/dt at liftoff (y = +√(1−z²), ż = −ż̄)", "dζ/dt at touchdown (y = −√(1−z²), ż = ż̄)",
                  "mixed: |ȳ|ẏ̄ + z̄ż̄ with the touchdown ż̄")
_PRINTED_F, _TRUE_F = "printed formula (first term −ż̄)", "true derivative at t_TD (first term +ż̄ = −ż0)"


def _xbar_claim(ctx, where):
    fp = fixed_point(ctx, "1")
    a = compare_printed(_XBAR_PRINTED[0], fp.x[0])
    b = compare_printed(_XBAR_PRINTED[1], fp.x[1])
    ok = a.verdict == b.verdict == "confirmed"
    return ClaimResult("confirmed" if ok else "discrepancy", "(0.8772, −0.0764)", nstr(fp.x),
                       f"({a.abs_difference}, {b.abs_difference})", "half a unit of the 4th decimal",
                       f"{where}: symmetric fixed point of R for (49), k = 1, ω = 14, α_A = π, E0 = 2.1, γ = 13, by Newton at "
                       f"dps {ctx.dps} (residual {mpmath.nstr(fp.residual, 3)}); rounds to the printed digits: {ok}.")


@claim("num.xbar.appC", "Appendix C2 (x̄ ≈ (0.8772, −0.0764))", "the k = 1 fixed point is x̄ ≈ (0.8772, −0.0764)", "numeric", expect="confirmed")
def _xbar_c(ctx):
    return _xbar_claim(ctx, "Appendix C2")


@claim("num.xbar.fig4", "Fig. 4 caption (x̄ ≈ (0.8772, −0.0764))", "the fixed point of Fig. 4 is x̄ ≈ (0.8772, −0.0764)", "numeric", expect="confirmed")
def _xbar_4(ctx):
    return _xbar_claim(ctx, "Fig. 4 caption")


@claim("num.lambda1", "Appendix C2 (λ1 = −0.6956 + i0.7185)", "the eigenvalue of D_xR(x̄) for k = 1 is λ1 = −0.6956 + i0.7185", "numeric", expect="confirmed")
def _lambda(ctx):
    fp = fixed_point(ctx, "1")
    lam = max(fp.eigenvalues, key=lambda e: mpmath.im(e))
    a = compare_printed("-0.6956", mpmath.re(lam))
    b = compare_printed("0.7185", mpmath.im(lam))
    ok = a.verdict == b.verdict == "confirmed"
    return ClaimResult("confirmed" if ok else "discrepancy", "−0.6956 + 0.7185i", nstr(lam),
                       f"({a.abs_difference}, {b.abs_difference})", "half a unit of the 4th decimal",
                       f"eigenvalues of D_xR(x̄) = D_xR2(x̄)·D_xR1(x̄) at dps {ctx.dps}: {', '.join(nstr(e) for e in fp.eigenvalues)}; "
                       f"|λ1| = {nstr(abs(lam))}.")


def dzeta_readings(z, zd, E0=mpmath.mpf("2.1")):
    """Candidate readings of 'ȳẏ̄ + z̄ż̄ ≈ 0.6829' at a touchdown point (z, zd) of the section."""
    y_abs = mpmath.sqrt(1 - z * z)
    yd = mpmath.sqrt(2 * (E0 - z) - zd * zd)
    return {
        _LO: y_abs * yd - z * zd,
        _TD: -y_abs * yd + z * zd,
        _MIX: y_abs * yd + z * zd,
    }


def dh2_readings(z, zd, omega=14):
    """Candidate readings of 'd/dt h2(G(x̄), t) = −ż̄ + sin(ω(−2ż̄) + arccos z̄ + π)ω ≈ −6.6551'."""
    w = mpmath.mpf(omega)
    s = mpmath.sin(w * (-2 * zd) + mpmath.acos(z) + mpmath.pi)
    return {
        _PRINTED_F: -zd + w * s,
        _TRUE_F: zd + w * s,
    }


def _readings_claim(ctx, printed, readings_fn, what, fp_note):
    fp = fixed_point(ctx, "1")
    rounded = tuple(mpmath.mpf(v) for v in _XBAR_PRINTED)
    rows = []
    for label, pt in ((_EXACT, fp.x), (_ROUNDED, rounded)):
        for name, val in readings_fn(*pt).items():
            rows.append((f"{name} at {label}", val))
    p = mpmath.mpf(printed)
    half = mpmath.mpf("0.00005")
    hits = [name for name, v in rows if abs(v - p) <= half]
    true_name, true_val = rows[0] if what == "dzeta" else rows[1]
    listing = "; ".join(f"{n} = {nstr(v, 12)}" for n, v in rows)
    if hits and hits[0] == true_name:
        verdict, expl = "confirmed", ""
    else:
        verdict = "discrepancy"
        expl = (" The printed digits are reproduced only by: " + (", ".join(hits) if hits else "none of the readings") + ". ")
    note = (fp_note(dict(rows)) if callable(fp_note) else fp_note) + " Readings: " + listing + "." + expl
    return ClaimResult(verdict, printed, nstr(true_val), mpmath.nstr(abs(true_val - p), 6),
                       "half a unit of the 4th decimal", note)


def _dec(v, d=4):
    """``v`` with ``d`` decimals (trailing zeros kept), e.g. ``0.68304 -> "0.6830"``."""
    v = mpmath.mpf(v)
    if v == 0:
        return "0." + "0" * d
    n = max(1, d + int(mpmath.floor(mpmath.log10(abs(v)))) + 1)
    return mpmath.nstr(v, n, strip_zeros=False)


def _at(rows, name, label):
    return rows[f"{name} at {label}"]


@claim("num.dzeta-0.6829", "Appendix C2 (dζ/dt = ȳẏ̄ + z̄ż̄ ≈ 0.6829)",
       "the liftoff event is transversal: d/dt ζ(f̂1^t(x̄)) at t1 = ȳẏ̄ + z̄ż̄ ≈ 0.6829 ≠ 0", "numeric", expect="discrepancy")
def _dzeta(ctx):
    def note(rows):
        lo, td = _at(rows, _LO, _EXACT), _at(rows, _TD, _EXACT)
        mix_r, mix_e = _at(rows, _MIX, _ROUNDED), _at(rows, _MIX, _EXACT)
        nonzero = all(v != 0 for v in rows.values())
        return (f"dζ/dt = (yẏ + zż)/ζ with ζ = 1. The true value at liftoff is {_dec(lo)} (at touchdown "
                f"{_dec(td)}); the mixture of the liftoff |ȳ|ẏ̄ with the touchdown ż̄ < 0 is {_dec(mix_r)} "
                f"at the rounded fixed point and {_dec(mix_e, 5)} at the exact x̄ (to 4 decimals {_dec(mix_e)}). The conclusion (≠ 0) holds in every reading: {nonzero}.")
    return _readings_claim(ctx, "0.6829", dzeta_readings, "dzeta", note)


@claim("num.dh2-6.6551", "Appendix C2 (d/dt h2(G(x̄), t) ≈ −6.6551)",
       "the touchdown event is transversal: d/dt h2(G(x̄), t) at t_TD = −ż̄ + ω sin(ω(−2ż̄) + arccos z̄ + π) ≈ −6.6551 ≠ 0", "numeric", expect="discrepancy")
def _dh2(ctx):
    rm = return_map(ctx, "1")
    fl = rm.R2(fixed_point(ctx, "1").x).flight

    def note(rows):
        true_e = _at(rows, _TRUE_F, _EXACT)
        pr_e, pr_r = _at(rows, _PRINTED_F, _EXACT), _at(rows, _PRINTED_F, _ROUNDED)
        agree = abs(true_e - fl.dh2_dt)
        nonzero = all(v != 0 for v in rows.values()) and fl.dh2_dt != 0
        return (f"From the flight map at the exact x̄: dh2/dt at touchdown = {nstr(fl.dh2_dt, 15)} (= ż0 − t_TD + ω sin φ with "
                f"liftoff ż0 = −ż̄, t_TD = 2ż0, i.e. first term +ż̄ for the touchdown ż̄ < 0; the closed-form reading gives "
                f"{nstr(true_e, 15)}, |Δ| = {mpmath.nstr(agree, 3)}). The printed expression has −ż̄ (a sign slip); "
                f"evaluated at the ROUNDED x̄ ({_XBAR_PRINTED[0]}, {_XBAR_PRINTED[1]}) it is {_dec(pr_r)}, at the exact x̄ "
                f"{_dec(pr_e)}. The conclusion (≠ 0, t_TD analytic) holds in every reading: {nonzero}.")
    return _readings_claim(ctx, "-6.6551", dh2_readings, "dh2", note)


@claim("num.fig3a-1e-7", "Sec. 3.3.2 (|det D_xR(x̄)| − |det D_xF2(G(x̄))| < 1e−7)",
       "the numerically computed and the closed-form determinants agree to better than 1e−7", "numeric", expect="confirmed")
def _tol7(ctx):
    from symfactor.symbolic.flight_map import eq50

    diffs = []
    for k in K_VALUES:
        fp = fixed_point(ctx, k)
        diffs.append(abs(abs(fp.det) - abs(eq50(fp.x[0], fp.x[1], sp.Rational(k), 14, dps=ctx.dps))))
    worst = max(diffs)
    return ClaimResult("confirmed" if worst < mpmath.mpf("1e-7") else "discrepancy", "< 1e-7", mpmath.nstr(worst, 5),
                       mpmath.nstr(worst, 5), "1e-7",
                       f"max over the five k at dps {ctx.dps} (Newton fixed point + exact Jacobian vs (50) at the same x̄): "
                       f"{mpmath.nstr(worst, 5)}; our agreement is limited only by the working precision.")


@claim("num.sec3.3.2-inputs", "Sec. 3.3.2 (E0 = 2.1, γ = 13, ω = 14, α_A = π, k ∈ {1/6, 0.5, 1, 2, 3.3})",
       "the 2DoF example's inputs give a symmetric fixed point for each of the five k", "numeric", expect="confirmed")
def _inputs(ctx):
    m = model2()
    ok = m.E0 == sp.Rational(21, 10) and m.params["gamma"] == 13
    lines = []
    for k in K_VALUES:
        fp = fixed_point(ctx, k)
        ok &= fp.symmetric
        lines.append(f"k = {K_PRINTED[k]} (exact {k}): x̄ = {nstr(fp.x, 10)}")
    pol = rhex_policy("1")
    return ClaimResult("confirmed" if ok else "refuted", "E0 = 2.1, γ = 13, ω = 14, α_A = π, five k",
                       f"E0 = {m.E0}, γ = {m.params['gamma']}, φ = {sp.sstr(pol.bound(m))}", None, None,
                       "Inputs used exactly (2.1 = 21/10, 0.5 = 1/2, 3.3 = 33/10). " + "; ".join(lines) + ".")


@claim("num.fig5-parameters", "Fig. 5 caption (c_θθ = 400, c_θψ = −12, c_ψψ = 0, E0 = 2.1, γ = 13.25, I = 0.489, β = 1.0562)",
       "the caption's parameters define the 3DoF model and policy (52) whose fixed point is asymptotically stable", "numeric", expect="confirmed")
def _fig5_params(ctx):
    from .claims_figures import fig5_fixed_point

    m = model3()
    want = {"c_tt": 400, "c_tp": -12, "c_pp": 0, "E0": sp.Rational(21, 10), "gamma": sp.Rational(53, 4), "I": sp.Rational(489, 1000)}
    ok = all(m.params[k] == v for k, v in want.items())
    hor = fig5_fixed_point(ctx, "horizontal")
    ver = fig5_fixed_point(ctx, "vertical")
    rho = max(abs(e) for e in hor.eigenvalues) if not isinstance(hor, Exception) else None
    note = (f"model parameters {dict(m.params)} equal the caption's: {ok}. β = 1.0562 enters as an input; read from the horizontal "
            f"(touchdown height sin β = {mpmath.nstr(mpmath.sin(mpmath.mpf('1.0562')), 8)} at zero pitch) the fixed point is "
            f"{'asymptotically stable with spectral radius ' + nstr(rho, 12) if rho is not None else 'missing'}; read from the "
            f"vertical (height cos β = {mpmath.nstr(mpmath.cos(mpmath.mpf('1.0562')), 8)}): "
            f"{'no symmetric fixed point' if isinstance(ver, Exception) else ver.stability}.")
    good = ok and rho is not None and rho < 1
    return ClaimResult("confirmed" if good else "refuted", "c_θθ=400, c_θψ=−12, c_ψψ=0, E0=2.1, γ=13.25, I=0.489, β=1.0562",
                       f"spectral radius {nstr(rho, 12) if rho is not None else '—'} (β from the horizontal)", None, None, note)


def apex_height_range(n=41):
    """Apex heights over the Fig. 2 box X at the model's E0 (2.1): before touchdown (z + zd^2/2)
    and after the stance (z_LO + zd_LO^2/2, double-precision stance), and the energy-infeasible part."""
    from symfactor.numeric.fast import FastReturnMap

    from .figures import X_BOX

    m = model2()
    E0 = float(m.E0)
    zs = np.linspace(*X_BOX[0], n)
    zds = np.linspace(*X_BOX[1], n)
    Z, D = np.meshgrid(zs, zds)
    X = np.column_stack([Z.ravel(), D.ravel()])
    yd2 = 2 * (E0 - X[:, 0]) - X[:, 1] ** 2
    feas = yd2 > 0
    fm = FastReturnMap(m, rhex_policy("1"))
    r = fm.R1_batch(X[feas])
    lo = r.x @ fm._G
    za = lo[:, 0] + 0.5 * lo[:, 1] ** 2
    fwd = np.asarray(r.forward, dtype=bool)
    prev = X[feas, 0] + 0.5 * X[feas, 1] ** 2
    return {"prev": (float(prev.min()), float(prev.max())), "next": (float(za[fwd].min()), float(za[fwd].max())),
            "infeasible": int((~feas).sum()), "total": len(X), "not_forward": int((~fwd).sum())}


def min_feasible_energy():
    """The least E0 for which every (z, zd) of the Fig. 2 box X lies on the energy surface:
    ydot^2 = 2 (E0 - z) - zd^2 >= 0 on X  <=>  E0 >= max_X (z + zd^2/2), exact (the maximum of the
    separable, coordinatewise convex function is at a corner of the box)."""
    from .figures import X_BOX

    corners = [(sp.Rational(repr(a)), sp.Rational(repr(b))) for a in X_BOX[0] for b in X_BOX[1]]
    vals = [(a + b**2 / 2, (a, b)) for a, b in corners]
    return max(vals, key=lambda v: v[0])


@claim("num.fig2-region", "Sec. 3.3.1 / Fig. 2 (X = [0.8, 0.99] × [−1.5, −0.1], z_A ∈ [0.92, 1.8])",
       "the region X and the apex-height range z_A ∈ [0.92, 1.8] of Fig. 2", "numeric", expect="confirmed")
def _fig2_region(ctx):
    from .figures import ZA_RANGE

    r = apex_height_range()
    m = model2()
    e_min, corner = min_feasible_energy()
    yd2_corner = 2 * (m.E0 - corner[0]) - corner[1] ** 2
    lo, hi = r["next"]
    contained = lo <= ZA_RANGE[0] and hi >= ZA_RANGE[1]
    feasible_all = m.E0 >= e_min
    cond = ("X lies entirely on the energy surface at this E0" if feasible_all else
            f"X lies entirely on the energy surface only for E0 ≥ max_X(z + ż²/2) = {e_min} = {sp.N(e_min, 6)} "
            f"(attained at the corner {tuple(float(c) for c in corner)}); at E0 = {sp.N(m.E0, 3)} of Sec. 3.3.2 "
            f"ẏ² = {sp.N(yd2_corner, 4)} there and {r['infeasible']} of {r['total']} grid points are infeasible")
    note = (f"Fig. 2 does not state its energy. Condition found: {cond}. Over the feasible part of X, at E0 = {sp.N(m.E0, 3)}, the "
            f"apex height before touchdown z + ż²/2 ranges over [{r['prev'][0]:.4f}, {r['prev'][1]:.4f}] and the resulting "
            f"apex height after the stance over [{lo:.4f}, {hi:.4f}] ({r['not_forward']} points do not run forward). The "
            f"caption's range of resulting apex heights [{ZA_RANGE[0]}, {ZA_RANGE[1]}] "
            f"{'lies inside' if contained else 'is NOT contained in'} the computed range (it is the set of levels shown).")
    return ClaimResult("confirmed" if contained else "discrepancy",
                       "X = [0.8, 0.99] × [−1.5, −0.1]; z_A ∈ [0.92, 1.8]",
                       f"resulting apex z_A ∈ [{lo:.4f}, {hi:.4f}] over the feasible part of X; X fully feasible for E0 ≥ {sp.N(e_min, 6)}",
                       None, None, note)
