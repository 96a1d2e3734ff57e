"""Every number printed in the paper, with our value at full precision beside it.

Where a printed number is not reproduced to its digits the check finds out why, by evaluating
the candidate readings (rounded inputs, sign conventions, point of evaluation) and reporting the
one that reproduces the printed digits.
"""

from __future__ import annotations

import mpmath
import numpy as np
import sympy as sp

from .claims_shared import fixed_point, model2, return_map, rhex_policy
from .registry import ClaimResult, claim, compare_printed, nstr
from .verdict import Verdict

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
    ok = a.verdict == b.verdict == Verdict.CONFIRMED
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.DISCREPANCY, "(0.8772, −0.0764)", nstr(fp.x),
                       f"({a.abs_difference}, {b.abs_difference})", "half a unit of the 4th decimal",
                       f"{where}: symmetric fixed point of R for (49), k = 1, ω = 14, α_A = π, E0 = 2.1, γ = 13, by Newton at "
                       f"dps {ctx.dps} (residual {mpmath.nstr(fp.residual, 3)}); rounds to the printed digits: {ok}.")


@claim("num.xbar.appC", "Appendix C2 and Fig. 4 caption (x̄ ≈ (0.8772, −0.0764))",
       "the k = 1 fixed point is x̄ ≈ (0.8772, −0.0764) (printed twice, the same number)", "numeric", expect=Verdict.CONFIRMED)
def _xbar_c(ctx):
    return _xbar_claim(ctx, "Appendix C2 and the Fig. 4 caption")


@claim("num.lambda1", "Appendix C2 (λ1 = −0.6956 + i0.7185)", "the eigenvalue of D_xR(x̄) for k = 1 is λ1 = −0.6956 + i0.7185", "numeric", expect=Verdict.CONFIRMED)
def _lambda(ctx):
    fp = fixed_point(ctx, "1")
    lam = max(fp.eigenvalues, key=lambda e: mpmath.im(e))
    a = compare_printed("-0.6956", mpmath.re(lam))
    b = compare_printed("0.7185", mpmath.im(lam))
    ok = a.verdict == b.verdict == Verdict.CONFIRMED
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.DISCREPANCY, "−0.6956 + 0.7185i", nstr(lam),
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
        verdict, expl = Verdict.CONFIRMED, ""
    else:
        verdict = Verdict.DISCREPANCY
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
       "the liftoff event is transversal: d/dt ζ(f̂1^t(x̄)) at t1 = ȳẏ̄ + z̄ż̄ ≈ 0.6829 ≠ 0", "numeric", expect=Verdict.DISCREPANCY)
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
       "the touchdown event is transversal: d/dt h2(G(x̄), t) at t_TD = −ż̄ + ω sin(ω(−2ż̄) + arccos z̄ + π) ≈ −6.6551 ≠ 0", "numeric", expect=Verdict.DISCREPANCY)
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


def apex_height_range(n=41, levels=60):
    """Apex heights over the Fig. 2 box X at the model's E0 (2.1), on an ``n`` x ``n`` grid.

    A grid point is *reachable* when it lies on the energy surface (ẏ² = 2(E0 − z) − ż² > 0), its
    stance runs forward and the liftoff rises (ż_LO > 0, so an apex follows).  Returned: the apex
    height before touchdown (z + ż²/2) over the feasible points, the resulting apex height
    z_LO + ż_LO²/2 over the reachable ones, the counts, and for ``levels`` equally spaced levels
    of the caption's range the number of reachable points within half a level spacing of each
    (an empty band would be a level of the figure with no inverse image in X).
    """
    from symfactor.numeric.fast import FastReturnMap

    from .figures import X_BOX, ZA_RANGE

    m = model2()
    E0 = float(m.E0)
    zs = np.linspace(*X_BOX[0], n)
    zds = np.linspace(*X_BOX[1], n)
    Z, D = np.meshgrid(zs, zds)
    X = np.column_stack([Z.ravel(), D.ravel()])
    yd2 = 2 * (E0 - X[:, 0]) - X[:, 1] ** 2
    feas = yd2 > 0
    fm = FastReturnMap(m, rhex_policy("1"))  # R1 (the stance) does not depend on the flight policy
    r = fm.R1_batch(X[feas])
    lo = r.x @ fm._G
    rising = lo[:, 1] > 0
    fwd = np.asarray(r.forward, dtype=bool)
    ok = fwd & rising
    za = lo[ok, 0] + 0.5 * lo[ok, 1] ** 2
    prev = X[feas, 0] + 0.5 * X[feas, 1] ** 2
    lv = np.linspace(*ZA_RANGE, levels)
    half = (lv[1] - lv[0]) / 2
    band = [int(np.sum(np.abs(za - v) <= half)) for v in lv]
    in_range = int(np.sum((za >= ZA_RANGE[0]) & (za <= ZA_RANGE[1])))
    return {"prev": (float(prev.min()), float(prev.max())), "next": (float(za.min()), float(za.max())),
            "infeasible": int((~feas).sum()), "total": len(X), "not_forward": int((~fwd).sum()),
            "not_rising": int((fwd & ~rising).sum()), "reachable": int(ok.sum()), "in_range": in_range,
            "levels": lv.tolist(), "band_counts": band}


def min_feasible_energy():
    """The least E0 for which every (z, zd) of the Fig. 2 box X lies on the energy surface:
    ydot^2 = 2 (E0 - z) - zd^2 >= 0 on X  <=>  E0 >= max_X (z + zd^2/2), exact (the maximum of the
    separable, coordinatewise convex function is at a corner of the box)."""
    from .figures import X_BOX

    corners = [(sp.Rational(repr(a)), sp.Rational(repr(b))) for a in X_BOX[0] for b in X_BOX[1]]
    vals = [(a + b**2 / 2, (a, b)) for a, b in corners]
    return max(vals, key=lambda v: v[0])


@claim("num.fig2-region", "Sec. 3.3.1 / Fig. 2 (X = [0.8, 0.99] × [−1.5, −0.1], z_A ∈ [0.92, 1.8])",
       "every apex level of the caption's range z_A ∈ [0.92, 1.8] has an inverse image in the part of X reachable at E0 = 2.1",
       "numeric", expect=Verdict.CONFIRMED)
def _fig2_region(ctx):
    from .figures import ZA_RANGE

    r = apex_height_range()
    m = model2()
    e_min, corner = min_feasible_energy()
    yd2_corner = 2 * (m.E0 - corner[0]) - corner[1] ** 2
    lo, hi = r["next"]
    empty = [v for v, c in zip(r["levels"], r["band_counts"]) if c == 0]
    attained = not empty and lo <= ZA_RANGE[0] and hi >= ZA_RANGE[1]
    feasible_all = m.E0 >= e_min
    cond = ("X lies entirely on the energy surface at this E0" if feasible_all else
            f"X lies entirely on the energy surface only for E0 ≥ max_X(z + ż²/2) = {e_min} = {sp.N(e_min, 6)} "
            f"(attained at the corner {tuple(float(c) for c in corner)}); at E0 = {sp.N(m.E0, 3)} of Sec. 3.3.2 "
            f"ẏ² = {sp.N(yd2_corner, 4)} there and {r['infeasible']} of {r['total']} grid points are infeasible")
    n_lv = len(r["levels"])
    note = (f"Fig. 2 does not state its energy; E0 = {sp.N(m.E0, 3)} of Sec. 3.3.2 is used. {cond}. Reachable part of X "
            f"(on the energy surface, forward stance, rising liftoff so that an apex follows): {r['reachable']} of "
            f"{r['total']} grid points ({r['not_forward']} do not run forward, {r['not_rising']} lift off falling). Over it "
            f"the apex height before touchdown z + ż²/2 ∈ [{r['prev'][0]:.4f}, {r['prev'][1]:.4f}] (feasible points) and the "
            f"resulting apex height z_A ∈ [{lo:.4f}, {hi:.4f}]. Checked level by level, not by the end points: of {n_lv} "
            f"equally spaced levels of [{ZA_RANGE[0]}, {ZA_RANGE[1]}], "
            + (f"every one has reachable grid points within half a level spacing (fewest {min(r['band_counts'])})"
               if not empty else f"{len(empty)} have no reachable grid point (first {empty[0]:.4f})")
            + f"; {r['in_range']} of the {r['reachable']} reachable points have z_A inside the caption's range. The "
            f"reachable range is wider than the caption's, so the caption's end points are the levels chosen for display, "
            f"not a computed bound; only their attainability is a checkable statement.")
    return ClaimResult(Verdict.CONFIRMED if attained else Verdict.DISCREPANCY,
                       "X = [0.8, 0.99] × [−1.5, −0.1]; z_A ∈ [0.92, 1.8]",
                       f"all {n_lv} levels of [0.92, 1.8] reached" if attained else f"{len(empty)} of {n_lv} levels not reached",
                       None, None, note)
