"""The paper's figures, recomputed: data functions and plots for Figs 2(a)-(d), 3(a)-(d), 4, 5.

Every figure has a *data function* returning plain data (lists, floats, strings) -- what the
figure plots, the parameters used and a caption -- so that the checker (``symfactor check``) and
the tests can examine the numbers behind the picture, not its pixels:

* :func:`fig2_data` ``(panel)`` -- one-dimensional return-map images and their colour-coded
  inverse images for the four globally singular policies (44), (45), (46), (47), with the curve
  of all possible symmetric fixed points (footnote 12);
* :func:`fig3a_data` -- numerical ``|det D_xR(x_bar)|`` (high precision, Newton fixed point)
  against the closed form (50) for the five ``k`` of Section 3.3.2;
* :func:`fig3_orbit_data` ``(k)`` -- return-map iterates near the fixed point for ``k = 3.3,
  1/6, 1`` (Figs 3(b)-(d));
* :func:`fig4_data` -- ``|det D_xR(x)|`` on a grid around the ``k = 1`` fixed point;
* :func:`fig5_data` -- a 3DoF trajectory with policy (52) converging to its fixed point.

The double-precision path :class:`symfactor.numeric.fast.FastReturnMap` computes the sweeps;
Fig. 3(a) uses the high-precision :func:`symfactor.numeric.fixed_point.find_fixed_point` and the
derived eq. (50) of :func:`symfactor.symbolic.flight_map.eq50`.

Angle convention.  With the threshold (19) the toe touches down where ``z = cos(phi)``: the leg
angle ``phi`` is measured from the downward vertical, and ``phi = 2 pi - beta`` touches down at
``z = cos(beta)``.  The text of Section 3.3.1 writes the touchdown height of (44) as
``sin(beta)`` (``beta`` from the horizontal) and the Fig. 5 caption writes
``z0 = cos(theta0 + pi/2 - beta)`` (again ``beta`` from the horizontal).  Each data function says
which reading it uses.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import sympy as sp

from symfactor.numeric.fast import FastReturnMap, NumericPolicy
from symfactor.symbolic.errors import InvalidParameter, NoConvergence, SymfactorError
from symfactor.symbolic.expressions import parse_constant
from symfactor.symbolic.models import slip2d, slip3d
from symfactor.symbolic.policy import body_constant, constant_angle, leg_retraction, raibert, rhex

__all__ = [
    "FIG2_PANELS",
    "FIG3_K",
    "fig2_data",
    "fig3a_data",
    "fig3_orbit_data",
    "fig4_data",
    "fig5_data",
    "fig5_orbit",
    "deadbeat_profile",
    "FIGURES",
]

#: Fig. 2 panels: policy, parameters (our choice: the paper does not print them).
FIG2_PANELS = {
    "a": "(44) constant touchdown angle",
    "b": "(45) Raibert",
    "c": "(46) leg retraction",
    "d": "(47) two-step deadbeat",
}
#: Section 3.3.2: the five gains k of Fig. 3(a) (exact).
FIG3_K = (sp.Rational(1, 6), sp.Rational(1, 2), sp.Integer(1), sp.Integer(2), sp.Rational(33, 10))
#: Fig. 3(b)-(d) panels and their k.
FIG3_PANELS = {"b": sp.Rational(33, 10), "c": sp.Rational(1, 6), "d": sp.Integer(1)}

X_BOX = ((0.8, 0.99), (-1.5, -0.1))  # the set X of Section 3.3.1
ZA_RANGE = (0.92, 1.8)  # apex heights of the Fig. 2 caption
OMEGA, ALPHA_A = sp.Integer(14), sp.pi  # Section 3.3.2
FIG2_TARGET_APEX = 1.3  # our choice for (47)


def _f(v) -> float:
    return float(v)


def _clean(a):
    """numpy -> nested lists with None for NaN (JSON-safe)."""
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0:
        v = float(arr)
        return v if math.isfinite(v) else None
    return [_clean(v) for v in arr]


# ============================================================================ Fig. 2
def _fig2_policy(panel: str, model):
    """Policy and parameter record for a Fig. 2 panel (all parameters are our choice)."""
    if panel == "a":
        beta = sp.Rational(1, 2)
        return constant_angle(beta), {"beta": "1/2", "beta_from": "vertical (phi = 2 pi - beta touches down at z = cos(beta))",
                                      "touchdown_height": _f(sp.cos(beta))}
    if panel == "b":
        t_s, k_y, yd_star = sp.Rational(3, 4), sp.Rational(1, 20), sp.Rational(5, 4)
        return raibert(t_s, k_y, yd_star), {"t_s": "3/4", "k_y": "1/20", "yd_star": "5/4",
                                             "ydot0": "sqrt(2 (E0 - z_A))"}
    if panel == "c":
        beta_s, delta_s = _target_touchdown(model, FIG2_TARGET_APEX)
        omega = sp.Rational(3, 10)
        aA = 2 * math.pi - beta_s - float(omega) * delta_s
        alpha_A = sp.Rational(repr(aA))
        return leg_retraction(alpha_A, omega), {
            "alpha_A": repr(aA), "omega": "3/10",
            "alpha_A_from": (f"2 pi - beta* - omega Delta* with the touchdown angle beta* = {beta_s!r} (from vertical) and "
                             f"time from apex Delta* = {delta_s!r} that reach apex height {FIG2_TARGET_APEX} again, so that "
                             "(c) and (d) share their fixed point, as the text says ('both return maps converge to the "
                             "same point')")}
    if panel == "d":
        prof = _deadbeat_cached(repr(model), model, FIG2_TARGET_APEX)
        return prof["policy"], {"target_apex_height": FIG2_TARGET_APEX,
                                "alpha": "cubic spline through the numerically inverted apex-to-apex map (footnote 13)",
                                "alpha_nodes": prof["nodes"]}
    raise InvalidParameter("panel", panel, "one of 'a', 'b', 'c', 'd' (Fig. 2)")


def _apex_after_touchdown(fm: FastReturnMap, zA, beta):
    """Next apex height after touching down at angle ``beta`` (from vertical) from apex ``zA``."""
    zt = np.cos(beta)
    with np.errstate(invalid="ignore"):
        X = np.column_stack([zt, -np.sqrt(2.0 * (zA - zt))])
    r = fm.R1_batch(X)
    lo = r.x @ fm._G
    za = lo[:, 0] + 0.5 * lo[:, 1] ** 2
    return np.where(r.forward, za, np.nan)


_TARGET: dict = {}


def _target_touchdown(model, target):
    """Touchdown angle beta* (from vertical, rising branch) and time from apex Delta* of the
    symmetric gait with apex height ``target``: bisection on the apex-to-apex map (cached)."""
    key = (repr(model), float(target))
    if key not in _TARGET:
        _TARGET[key] = _target_touchdown_uncached(model, target)
    return _TARGET[key]


def _target_touchdown_uncached(model, target):
    fm = FastReturnMap(model, constant_angle(sp.Rational(1, 2)))  # only its stance is used
    za = np.array([float(target)])
    betas = np.linspace(0.02, 1.3, 129)
    vals = np.array([_apex_after_touchdown(fm, za, np.array([b]))[0] for b in betas]) - target
    for i in range(len(betas) - 1):
        if np.isfinite(vals[i]) and np.isfinite(vals[i + 1]) and vals[i] < 0 <= vals[i + 1]:
            lo, hi = betas[i], betas[i + 1]
            break
    else:
        raise NoConvergence("touchdown angle for the target apex height", "no bracket", 0,
                            hint=f"apex height {target} not reachable at E0 = {model.E0}")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _apex_after_touchdown(fm, za, np.array([mid]))[0] - target >= 0:
            hi = mid
        else:
            lo = mid
    beta = 0.5 * (lo + hi)
    return float(beta), float(math.sqrt(2.0 * (target - math.cos(beta))))


_DEADBEAT: dict = {}


def _deadbeat_cached(key, model, target):
    if (key, target) not in _DEADBEAT:
        _DEADBEAT[(key, target)] = deadbeat_profile(model, target)
    return _DEADBEAT[(key, target)]


def deadbeat_profile(model=None, target=FIG2_TARGET_APEX, *, zA_range=(0.75, 2.05), nodes=60):
    """The leg-angle profile alpha of (47) by numerical inversion of the apex-to-apex map.

    For each apex height ``z_A`` the touchdown angle ``beta*(z_A)`` (from vertical) is found for
    which the next apex height equals ``target`` (the rising branch of the apex-to-apex map, by
    vectorised bisection to double precision).  The touchdown happens ``Delta(z_A) =
    sqrt(2 (z_A - cos beta*))`` after apex, so ``alpha(Delta(z_A)) = 2 pi - beta*(z_A)``; a cubic
    spline through these nodes gives ``alpha`` and its derivative (footnote 13).

    Returns
    -------
    dict
        ``policy`` (a :class:`~symfactor.numeric.fast.NumericPolicy`, active after apex),
        ``nodes`` (lists ``z_A``, ``beta``, ``Delta``), ``spline``.
    """
    from scipy.interpolate import CubicSpline

    model = model or slip2d()
    fm = FastReturnMap(model, constant_angle(sp.Rational(1, 2)))  # only its stance is used
    zA = np.linspace(zA_range[0], zA_range[1], nodes)
    # bracket on a grid of beta: first upward crossing of the target on the forward branch
    betas = np.linspace(0.02, 1.3, 65)
    vals = np.array([_apex_after_touchdown(fm, zA, np.full_like(zA, b)) for b in betas]) - target
    lo = np.full(zA.size, np.nan)
    hi = np.full(zA.size, np.nan)
    for j in range(zA.size):
        col = vals[:, j]
        for i in range(len(betas) - 1):
            if np.isfinite(col[i]) and np.isfinite(col[i + 1]) and col[i] < 0 <= col[i + 1]:
                lo[j], hi[j] = betas[i], betas[i + 1]
                break
    keep = np.isfinite(lo)
    zA, lo, hi = zA[keep], lo[keep], hi[keep]
    if zA.size < 8:
        raise NoConvergence("apex-to-apex inversion for the deadbeat profile (47)", "too few nodes", 8,
                            hint=f"target apex height {target} not reachable at E0 = {model.E0}")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        v = _apex_after_touchdown(fm, zA, mid) - target
        up = v >= 0
        hi = np.where(up, mid, hi)
        lo = np.where(up, lo, mid)
    beta = 0.5 * (lo + hi)
    delta = np.sqrt(2.0 * (zA - np.cos(beta)))
    order = np.argsort(delta)
    if np.any(np.diff(delta[order]) <= 0) or not np.all(np.diff(zA[order]) > 0):
        raise NoConvergence("deadbeat profile (47)", "Delta(z_A) not monotone", 0,
                            hint="the inversion does not give a function of the time since apex")
    spl = CubicSpline(delta[order], 2 * np.pi - beta[order], extrapolate=True)
    d_lo = float(delta[order][0])
    a_lo = float(spl(d_lo))

    def alpha(s):
        s = np.asarray(s, dtype=float)
        return np.where(s < d_lo, a_lo, spl(np.maximum(s, d_lo)))

    def dalpha(s):
        s = np.asarray(s, dtype=float)
        return np.where(s < d_lo, 0.0, spl(np.maximum(s, d_lo), 1))

    n = 2

    def phi(tt, x0):
        return alpha(np.asarray(tt, dtype=float) - x0[1])

    def dphi_dt(tt, x0):
        return dalpha(np.asarray(tt, dtype=float) - x0[1])

    def dphi_dx0(tt, x0):
        return np.array([0.0, -float(dalpha(float(tt) - x0[1]))])

    pol = NumericPolicy(phi, dphi_dt, dphi_dx0, "apex", f"(47) two-step deadbeat, target z_A = {target}")
    return {"policy": pol, "spline": spl, "nodes": {"z_A": zA.tolist(), "beta": beta.tolist(), "Delta": delta.tolist()},
            "dim": n}


def _fixed_point_curve(fm: FastReturnMap, npts=200):
    zm = np.linspace(0.5, 0.9999, npts)
    c = fm.mid_stance_curve(zm)
    return zm, c.x


def _project_to_level(fm: FastReturnMap, X, level, iters=4):
    """Newton-project points onto the level set ``z_A(x) = level`` along grad z_A."""
    X = np.array(X, dtype=float)
    for _ in range(iters):
        r = fm.R1_batch(X, jacobian=True)
        lo = r.x @ fm._G
        za = lo[:, 0] + 0.5 * lo[:, 1] ** 2
        GJ = np.einsum("ij,bjk->bik", fm._G, r.jacobian)
        grad = GJ[:, 0, :] + lo[:, 1:2] * GJ[:, 1, :]
        g2 = np.sum(grad**2, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            X = X - ((za - level) / g2)[:, None] * grad
    return X


def fig2_data(panel: str, *, grid: int = 61, levels: int = 12, model=None) -> dict:
    """Data of Fig. 2(panel): return-map image and colour-coded inverse images.

    Over ``X = [0.8, 0.99] x [-1.5, -0.1]`` the apex height ``z_A(x)`` of the flight after the
    stance from ``x`` is computed on a grid; its level sets for ``levels`` values in
    ``z_A in [0.92, 1.8]`` are the inverse images ``R^{-1}(X'(z_Ai))`` (each level-set vertex is
    projected onto the exact level by Newton).  Each is mapped by ``R`` to one point of the image
    ``X' = R(X)`` (the policies are functions of ``t - t_A`` and ``z_A`` only, eq. (41)).  Also
    returned: the footnote-12 curve of all possible symmetric fixed points (mid-stance
    parametrisation ``y = 0, zd = 0``, energy ``E0``), the policy's symmetric fixed points, and
    singular values of ``D_xR`` at sample points (rank 1).

    Parameters
    ----------
    panel : {"a", "b", "c", "d"}
    grid : int
        Grid points per axis over ``X`` (tests use small grids).
    levels : int
        Number of apex-height levels.

    Returns
    -------
    dict of plain data (see keys ``z``, ``zd``, ``z_A``, ``levels``, ``inverse_images``,
    ``image_points``, ``image_spread``, ``image_curve``, ``fixed_point_curve``, ``fixed_points``,
    ``singular_values``, ``params``, ``caption``).
    """
    import contourpy

    if panel not in FIG2_PANELS:
        raise InvalidParameter("panel", panel, "one of 'a', 'b', 'c', 'd' (Fig. 2)")
    if not (isinstance(grid, int) and grid >= 5):
        raise InvalidParameter("grid", grid, "an integer >= 5")
    model = model or slip2d()
    policy, params = _fig2_policy(panel, model)
    fm = FastReturnMap(model, policy)
    zs = np.linspace(*X_BOX[0], grid)
    zds = np.linspace(*X_BOX[1], grid)
    ZZ, DD = np.meshgrid(zs, zds)
    Xg = np.column_stack([ZZ.ravel(), DD.ravel()])
    r1 = fm.R1_batch(Xg)
    lo = r1.x @ fm._G
    za = lo[:, 0] + 0.5 * lo[:, 1] ** 2
    za = np.where(r1.forward, za, np.nan).reshape(ZZ.shape)
    lv = np.linspace(*ZA_RANGE, levels)
    gen = contourpy.contour_generator(zs, zds, np.ma.masked_invalid(za))
    dense = np.linspace(*ZA_RANGE, 60)
    # all contour vertices of all levels (and one vertex per dense level), projected in one batch
    chunks, owner = [], []
    for i, level in enumerate(np.concatenate([lv, dense])):
        lines = gen.lines(level)
        pts = np.concatenate(lines, axis=0) if lines else np.zeros((0, 2))
        if i >= levels:
            pts = pts[:1]
        elif len(pts) > 40:
            pts = pts[np.linspace(0, len(pts) - 1, 40).astype(int)]
        chunks.append(pts)
        owner += [i] * len(pts)
    owner = np.array(owner, dtype=int)
    allpts = np.concatenate(chunks, axis=0) if owner.size else np.zeros((0, 2))
    targets = np.concatenate([lv, dense])[owner] if owner.size else np.zeros(0)
    if len(allpts):
        allpts = _project_to_level(fm, allpts, targets)
        inside = (np.all(np.isfinite(allpts), axis=1) & (allpts[:, 0] >= X_BOX[0][0]) & (allpts[:, 0] <= X_BOX[0][1])
                  & (allpts[:, 1] >= X_BOX[1][0]) & (allpts[:, 1] <= X_BOX[1][1]))
        rall = fm.R_batch(np.where(inside[:, None], allpts, np.nan))
        good_all = rall.ok & inside
    inv, img, spread, img_ok = [], [], [], []
    for i in range(levels):
        sel = owner == i
        pts = allpts[sel & inside] if len(allpts) else np.zeros((0, 2))
        inv.append(pts.tolist())
        g = sel & good_all if len(allpts) else np.zeros(0, bool)
        if g.any():
            ims = rall.x[g]
            c = np.median(ims, axis=0)
            img.append(c.tolist())
            spread.append(float(np.max(np.abs(ims - c))))
            img_ok.append(int(g.sum()))
        else:
            img.append(None)
            spread.append(None)
            img_ok.append(0)
    curve = []
    for j, level in enumerate(dense):
        g = (owner == levels + j) & good_all if len(allpts) else np.zeros(0, bool)
        if g.any():
            curve.append([float(level), *rall.x[np.nonzero(g)[0][0]].tolist()])
    zm, fpc = _fixed_point_curve(fm)
    fps = []
    try:
        for x in fm.symmetric_fixed_points(np.linspace(0.5, 0.9999, 120)):
            try:
                fp = fm.fixed_point(x)
                fps.append({"x": fp.x.tolist(), "eigenvalues": [[float(v.real), float(v.imag)] for v in fp.eigenvalues],
                            "det": fp.det, "stability": fp.stability})
            except SymfactorError as exc:
                fps.append({"x": x.tolist(), "error": str(exc)})
    except SymfactorError:
        pass
    # rank of DR at sample points of X
    samp = Xg[r1.forward.reshape(-1)][:: max(1, grid * grid // 25)]
    sv = []
    if len(samp):
        rj = fm.R_batch(samp, jacobian=True)
        for k in np.nonzero(rj.ok)[0]:
            sv.append(np.linalg.svd(rj.jacobian[k], compute_uv=False).tolist())
    two_step = None
    if panel == "d":
        za_flat = za.reshape(-1)
        inrange = r1.forward.reshape(-1) & (za_flat >= ZA_RANGE[0]) & (za_flat <= ZA_RANGE[1])
        pts = Xg[inrange][:: max(1, int(inrange.sum()) // 40)]
        r = fm.R_batch(pts)
        rr = fm.R_batch(r.x[r.ok])
        ok2 = rr.ok
        if ok2.any():
            fin = rr.x[ok2]
            c = np.median(fin, axis=0)
            two_step = {"start": pts[r.ok][ok2].tolist(), "after_one": r.x[r.ok][ok2].tolist(),
                        "after_two": fin.tolist(), "target_point": c.tolist(),
                        "spread_after_two": float(np.max(np.abs(fin - c)))}
    caption = (
        f"Fig. 2({panel}) {FIG2_PANELS[panel]}: return-map image X' = R(X) (solid points joined by a black line) and the "
        f"colour-coded inverse images R^-1(X'(z_Ai)) (level sets of the apex height z_A in X = [0.8, 0.99] x [-1.5, -0.1]) "
        f"for z_A in [{ZA_RANGE[0]}, {ZA_RANGE[1]}]; black curve: all possible symmetric fixed points (footnote 12, "
        f"mid-stance y = 0, zd = 0 at energy E0). E0 = {_f(model.E0)}, gamma = {_f(model.params['gamma'])}. Policy parameters "
        f"(our choice; the paper does not print them): {params if panel != 'd' else {k: v for k, v in params.items() if k != 'alpha_nodes'}}. "
        "Angles from the vertical as in (19): phi = 2 pi - beta touches down at z = cos(beta) (the paper's text of "
        "Section 3.3.1 writes sin(beta), beta from the horizontal). Points of X whose stance does not end forward "
        "(y > 0, ydot > 0 at liftoff) are left blank."
    )
    if panel == "d":
        caption += " The deadbeat profile alpha is obtained by numerical inversion of the apex-to-apex map (footnote 13)."
    parts = []
    for f in fps:
        if "x" in f and "eigenvalues" in f:
            lam = max(f["eigenvalues"], key=lambda e: math.hypot(*e))
            parts.append(f"({f['x'][0]:.4f}, {f['x'][1]:.4f}) with non-zero eigenvalue {lam[0]:.4g}")
    if parts:
        caption += " Symmetric fixed points (stars; det D_xR = 0): " + "; ".join(parts) + "."
    return {
        "figure": f"fig2{panel}",
        "panel": panel,
        "policy": FIG2_PANELS[panel],
        "params": {k: (v if not isinstance(v, float) else v) for k, v in params.items()},
        "model": {"E0": _f(model.E0), "gamma": _f(model.params["gamma"])},
        "axes": ["z0", "zd0"],
        "z": zs.tolist(),
        "zd": zds.tolist(),
        "z_A": _clean(za),
        "levels": lv.tolist(),
        "inverse_images": inv,
        "image_points": img,
        "image_spread": spread,
        "image_counts": img_ok,
        "image_curve": curve,
        "fixed_point_curve": {"z_mid": zm.tolist(), "x": _clean(fpc)},
        "fixed_points": fps,
        "singular_values": sv,
        "two_step": two_step,
        "caption": caption,
    }


# ============================================================================ Fig. 3
def fig3a_data(dps: int = 30) -> dict:
    """Fig. 3(a): ``|det D_xR(x_bar)|`` by Newton at ``dps`` digits vs eq. (50) at the same ``x_bar``.

    Uses :func:`symfactor.numeric.fixed_point.find_fixed_point` (the symmetric fixed point with
    the highest mid-stance, candidate 0) and the derived
    :func:`symfactor.symbolic.flight_map.eq50`.  Numbers are decimal strings at ``dps`` digits.
    """
    import mpmath

    from symfactor.numeric.fixed_point import find_fixed_point
    from symfactor.symbolic.flight_map import eq50

    model = slip2d()
    rows = []
    for k in FIG3_K:
        fp = find_fixed_point(model, rhex(OMEGA, k, ALPHA_A), dps=dps)
        with mpmath.mp.workdps(dps):
            num = abs(fp.det)
            closed = abs(eq50(fp.x[0], fp.x[1], mpmath.mpf(k.p) / k.q, 14, dps=dps))
            diff = abs(num - closed)
            rows.append({
                "k": str(k), "k_float": _f(k),
                "x_bar": [mpmath.nstr(v, dps) for v in fp.x],
                "det_numeric": mpmath.nstr(num, dps), "det_eq50": mpmath.nstr(closed, dps),
                "abs_difference": mpmath.nstr(diff, 5),
                "eigenvalues": [[mpmath.nstr(mpmath.re(v), 12), mpmath.nstr(mpmath.im(v), 12)] for v in fp.eigenvalues],
                "stability": fp.stability, "residual": mpmath.nstr(fp.residual, 5),
            })
    return {
        "figure": "fig3a", "dps": dps, "rows": rows, "axes": ["k", "|det D_xR(x_bar)|"],
        "params": {"E0": 2.1, "gamma": 13, "omega": 14, "alpha_A": "pi"},
        "caption": (f"Fig. 3(a): |det D_xR(x_bar)| from the Jacobian at the Newton fixed point (+) and eq. (50) evaluated "
                    f"at the same x_bar (o), policy (49) with omega = 14, alpha_A = pi, E0 = 2.1, gamma = 13, at {dps} digits. "
                    "The paper reports agreement to 1e-7; here the two agree to the working precision."),
    }


#: Fig. 3 orbit settings: start offset from x_bar (dz, dzd), strides, thinning (caption).
FIG3_ORBITS = {
    "b": {"starts": [(0.0005, 0.0)], "strides": 405, "every": 9},
    "c": {"starts": [(0.03, 0.0)], "strides": 500, "every": 5},
    "d": {"starts": [(0.01, 0.0), (0.025, 0.0)], "strides": 1000, "every": 1},
}


def _k_panel(k) -> str:
    # strings through the whitelist parser; a float such as 1/6 is recognised by nsimplify
    k = parse_constant(k, "k") if isinstance(k, str) else sp.nsimplify(k)
    for p, kk in FIG3_PANELS.items():
        if kk == k:
            return p
    raise InvalidParameter("k", k, "3.3 (Fig. 3(b)), 1/6 (Fig. 3(c)) or 1 (Fig. 3(d))")


def fig3_orbit_data(k, *, strides: int | None = None, starts=None) -> dict:
    """Figs 3(b)-(d): iterates of ``R`` for policy (49) near the symmetric fixed point.

    Parameters
    ----------
    k : 3.3, 1/6 or 1
        Selects panel (b), (c) or (d).
    strides : int, optional
        Override the number of strides (default per panel, :data:`FIG3_ORBITS`).
    starts : list of (dz, dzd), optional
        Offsets of the starting points from ``x_bar``.

    Returns
    -------
    dict
        ``x_bar``, ``eigenvalues``, ``det`` (double precision), ``orbits`` (full lists of
        iterates), ``shown`` (thinned as in the caption: every 9th in (b), every 5th in (c)),
        ``distance`` (distance of each iterate to ``x_bar``), ``status``.
    """
    panel = _k_panel(k)
    kk = FIG3_PANELS[panel]
    cfg = dict(FIG3_ORBITS[panel])
    if strides is not None:
        if not isinstance(strides, int) or strides < 1:
            raise InvalidParameter("strides", strides, "a positive integer")
        cfg["strides"] = strides
    if starts is not None:
        cfg["starts"] = [tuple(map(float, s)) for s in starts]
    fm = FastReturnMap(slip2d(), rhex(OMEGA, kk, ALPHA_A))
    fp = fm.fixed_point((0.8772, -0.0764)) if panel == "d" else fm.fixed_point(_near_paper_guess(fm))
    X0 = np.array([fp.x + np.array(s) for s in cfg["starts"]])
    orbs = fm.orbits(X0, cfg["strides"])
    every = cfg["every"]
    dist = [np.linalg.norm(o.points - fp.x, axis=1).tolist() for o in orbs]
    caption = {
        "b": "Fig. 3(b): k = 3.3, unstable: iterates spiral away from x_bar (every 9th iterate shown, as in the caption).",
        "c": "Fig. 3(c): k = 1/6, asymptotically stable: iterates spiral towards x_bar (every 5th iterate shown).",
        "d": "Fig. 3(d): k = 1, neutral: iterates stay on closed invariant curves around x_bar (two orbits).",
    }[panel] + " Policy (49), omega = 14, alpha_A = pi, E0 = 2.1, gamma = 13; double-precision path. Axes (z0, zd0)."
    if panel == "b" and any(o.status != "ok" for o in orbs):
        caption += " The orbit ends where the runner falls."
    return {
        "figure": f"fig3{panel}", "k": str(kk), "axes": ["z0", "zd0"],
        "x_bar": fp.x.tolist(), "det": fp.det,
        "eigenvalues": [[float(v.real), float(v.imag)] for v in fp.eigenvalues],
        "stability": fp.stability, "strides": cfg["strides"], "every": every,
        "orbits": [o.points.tolist() for o in orbs],
        "shown": [o.points[::every].tolist() for o in orbs],
        "distance": dist,
        "status": [o.status for o in orbs], "messages": [o.message for o in orbs],
        "caption": caption,
    }


def _near_paper_guess(fm: FastReturnMap):
    """The symmetric fixed point with the smallest |zd| (the branch of Appendix C's x_bar)."""
    roots = fm.symmetric_fixed_points(np.linspace(0.5, 0.9999, 120))
    if not roots:
        raise SymfactorError("no symmetric fixed point found: none of 120 symmetric stance orbits (mid-stance "
                             "z_m in [0.5, 0.9999], footnote 12) has a symmetric first touchdown; check the policy")
    return min(roots, key=lambda x: abs(x[1]))


# ============================================================================ Fig. 4
def fig4_data(*, grid: int = 41, half_width=(0.03, 0.08)) -> dict:
    """Fig. 4: ``|det D_xR(x)|`` on a grid around the ``k = 1`` fixed point of (49).

    Returns the grid, the determinant values, ``x_bar`` and ``|det D_xR(x_bar)|`` (which is 1 by
    eq. (50)); the ``|det| = 1`` contour passes through ``x_bar``.
    """
    if not (isinstance(grid, int) and grid >= 5):
        raise InvalidParameter("grid", grid, "an integer >= 5")
    fm = FastReturnMap(slip2d(), rhex(OMEGA, 1, ALPHA_A))
    fp = fm.fixed_point((0.8772, -0.0764))
    zs = np.linspace(fp.x[0] - half_width[0], fp.x[0] + half_width[0], grid)
    zds = np.linspace(fp.x[1] - half_width[1], fp.x[1] + half_width[1], grid)
    ZZ, DD = np.meshgrid(zs, zds)
    det = np.abs(fm.det_batch(np.column_stack([ZZ.ravel(), DD.ravel()]))).reshape(ZZ.shape)
    return {
        "figure": "fig4", "axes": ["z0", "zd0"], "z": zs.tolist(), "zd": zds.tolist(), "abs_det": _clean(det),
        "x_bar": fp.x.tolist(), "abs_det_at_x_bar": abs(fp.det),
        "eigenvalues": [[float(v.real), float(v.imag)] for v in fp.eigenvalues],
        "caption": ("Fig. 4: contour plot of |det D_xR(x)| for policy (49) with k = 1 (omega = 14, alpha_A = pi, E0 = 2.1, "
                    f"gamma = 13). The fixed point x_bar = ({fp.x[0]:.4f}, {fp.x[1]:.4f}) lies on the |det D_xR| = 1 contour "
                    "(bold), while area is not preserved away from it. Double-precision path with variational equations."),
    }


# ============================================================================ Fig. 5
FIG5_BETA = sp.Rational(10562, 10000)


def _fig5_policy(reading: str):
    """Policy (52) for the caption's beta = 1.0562 in one of the two readings.

    ``"horizontal"``: beta measured from the horizontal, as the caption's
    ``z0 = cos(theta0 + pi/2 - beta)`` implies: ``phi = 2 pi - (pi/2 - beta) - theta(t)``.
    ``"vertical"``: beta from the vertical as in (19): ``phi = 2 pi - beta - theta(t)``.
    """
    if reading == "horizontal":
        return body_constant(sp.pi / 2 - FIG5_BETA)
    if reading == "vertical":
        return body_constant(FIG5_BETA)
    raise InvalidParameter("reading", reading, "'horizontal' or 'vertical'")


def fig5_data(*, strides: int = 60, reading: str = "horizontal", start=None) -> dict:
    """Fig. 5: 3DoF trajectory with policy (52) on the ``(zd0, theta0, thetad0)`` section.

    Model: ``V_r = gamma/2 (zeta - 1)^2``, ``V_p = 1 + 400 theta^2 - 12 theta psi``, ``E0 = 2.1``,
    ``gamma = 13.25``, ``I = 0.489`` (caption).  Both readings of ``beta = 1.0562`` are tried
    (``reading_check``); the figure uses ``reading``.
    """
    model = slip3d()
    checks = {}
    for rd in ("horizontal", "vertical"):
        checks[rd] = _fig5_fixed_point(model, rd)
    chk = checks[reading]
    if "x" not in chk:
        raise NoConvergence(f"Fig. 5 fixed point ({reading} reading)", chk.get("error"), 0)
    xbar = np.array(chk["x"])
    orb, pts, dist = fig5_orbit(xbar, strides, reading=reading, start=start)
    beta = float(FIG5_BETA)
    return {
        "figure": "fig5", "axes": ["zd0", "theta0", "thetad0"], "reading": reading,
        "reading_check": checks,
        "model": {"E0": 2.1, "gamma": 13.25, "I": 0.489, "c_tt": 400, "c_tp": -12, "c_pp": 0},
        "beta": beta,
        "x_bar": xbar.tolist(), "eigenvalues": chk["eigenvalues"], "stability": chk["stability"],
        "eigen_stability": chk["eigen_stability"], "spectral_radius": chk["spectral_radius"],
        "points": pts.tolist(), "distance": dist.tolist(), "status": orb.status, "message": orb.message,
        "z0_from_theta0": {"caption_formula": "z0 = cos(theta0 + pi/2 - beta)",
                           "max_abs_deviation": float(np.max(np.abs(pts[1:, 0] - np.cos(pts[1:, 1] + np.pi / 2 - beta))))
                           if len(pts) > 1 else None},
        "caption": ("Fig. 5: a discrete trajectory of the 3DoF SLIP with policy (52) on the Poincare section (zd0, theta0, "
                    "thetad0), converging to an asymptotically stable fixed point; z0 is a function of theta0. "
                    "c_tt = 400, c_tp = -12, c_pp = 0, E0 = 2.1, gamma = 13.25, I = 0.489, beta = 1.0562. "
                    f"beta read from the {reading} "
                    + ("(as the caption's z0 = cos(theta0 + pi/2 - beta) implies; phi = 2 pi - (pi/2 - beta) - theta(t))"
                       if reading == "horizontal" else "(as (19) measures phi; phi = 2 pi - beta - theta(t))")
                    + f". The other reading gives: {_reading_summary(checks['vertical' if reading == 'horizontal' else 'horizontal'])}."
                    + f" Start x_bar + {np.round(pts[0] - xbar, 6).tolist()} (z, theta, zd, thetad); with (52) active from liftoff the "
                    "basin is small: perturbations of a few hundredths in zd0 or thetad0 already make the runner fall "
                    "(toe below ground at liftoff, or touchdown off the section)."),
    }


def fig5_orbit(xbar, strides: int, *, reading: str = "horizontal", start=None):
    """The Fig. 5 trajectory: ``strides`` strides of the 3DoF return map with policy (52) from
    ``start`` (default ``xbar + (0, 0.003, 0, 0)``), on the float64 core.

    Returns ``(orbit, points, distance)``: the :class:`~symfactor.numeric.fast.FastOrbit`, its
    points and their Euclidean distances to ``xbar`` (any fixed point of the reading, e.g. the
    MPFR one, rounded to double).  :func:`fig5_data` calls it after its own scan for ``xbar``.
    """
    fm = FastReturnMap(slip3d(), _fig5_policy(reading))
    xbar = np.asarray([float(v) for v in xbar], dtype=float)
    x0 = xbar + np.array([0.0, 0.003, 0.0, 0.0]) if start is None else np.asarray(start, dtype=float)
    # start on the touchdown manifold of (52): z0 = cos(phi) at touchdown, via one stride
    orb = fm.orbit(x0, strides)
    pts = orb.points
    return orb, pts, np.linalg.norm(pts - xbar, axis=1)


def _reading_summary(chk) -> str:
    if "x" not in chk:
        return f"no symmetric fixed point found ({chk.get('error')})"
    return (f"{len(chk['all'])} symmetric fixed point(s), the least unstable x = {[round(v, 4) for v in chk['x']]} "
            f"with spectral radius {chk['spectral_radius']:.4f} ({chk['eigen_stability']})")


def _fig5_fixed_point(model, reading):
    """Symmetric fixed points of (52) in one reading of beta; the asymptotically stable one first."""
    fm = FastReturnMap(model, _fig5_policy(reading))
    try:
        roots = fm.symmetric_fixed_points_3d()
    except SymfactorError as exc:
        return {"error": str(exc), "all": []}
    allfp = []
    for x in roots:
        try:
            fp = fm.fixed_point(x)
        except SymfactorError:
            continue
        allfp.append({"x": fp.x.tolist(), "eigenvalues": [[float(v.real), float(v.imag)] for v in fp.eigenvalues],
                      "det": fp.det, "stability": fp.stability, "eigen_stability": fp.eigen_stability,
                      "spectral_radius": float(np.max(np.abs(fp.eigenvalues))), "residual": fp.residual,
                      "symmetric": fp.symmetric})
    if not allfp:
        return {"error": "no symmetric fixed point on the family of symmetric stance orbits "
                         "(mid-stance z_m in [0.3, 0.995], thetad_m in [-2, 2])", "all": []}
    allfp.sort(key=lambda d: d["spectral_radius"])
    best = dict(allfp[0])
    best["all"] = allfp
    return best


#: Figure name -> data function (defaults are the real figures).
FIGURES: dict[str, Callable] = {
    "fig2a": lambda **kw: fig2_data("a", **kw),
    "fig2b": lambda **kw: fig2_data("b", **kw),
    "fig2c": lambda **kw: fig2_data("c", **kw),
    "fig2d": lambda **kw: fig2_data("d", **kw),
    "fig3a": fig3a_data,
    "fig3b": lambda **kw: fig3_orbit_data(sp.Rational(33, 10), **kw),
    "fig3c": lambda **kw: fig3_orbit_data(sp.Rational(1, 6), **kw),
    "fig3d": lambda **kw: fig3_orbit_data(1, **kw),
    "fig4": fig4_data,
    "fig5": fig5_data,
}


# ============================================================================ plotting
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _arr(v):
    return np.array([[np.nan if e is None else e for e in row] for row in v], dtype=float)


def _caption_box(fig, text):
    import textwrap

    fig.text(0.01, 0.01, "\n".join(textwrap.wrap(text, 130)), fontsize=6.5, va="bottom", ha="left")


def _finish_z_plane(fig, ax, title, caption):
    """Axes labels ``(z_0, zd_0)``, title, legend and caption box of a touchdown-section plot."""
    ax.set_xlabel(r"$z_0$")
    ax.set_ylabel(r"$\dot z_0$")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    _caption_box(fig, caption)
    return fig


def plot_fig2(d, ax=None):
    plt = _plt()
    import matplotlib as mpl

    fig = None
    if ax is None:
        fig, ax = plt.subplots(figsize=(7.2, 7.2))
        fig.subplots_adjust(bottom=0.31, top=0.95)
    cmap = mpl.colormaps["jet"]
    norm = mpl.colors.Normalize(*ZA_RANGE)
    za = _arr(d["z_A"])
    ax.contour(d["z"], d["zd"], za, levels=d["levels"], cmap=cmap, norm=norm, linewidths=1.4)
    ax.contourf(d["z"], d["zd"], np.where((za >= ZA_RANGE[0]) & (za <= ZA_RANGE[1]), 1.0, np.nan),
                levels=[0.5, 1.5], colors=["0.93"])
    fpc = _arr(d["fixed_point_curve"]["x"])
    ax.plot(fpc[:, 0], fpc[:, 1], "k-", lw=1.6, label="possible symmetric fixed points (fn. 12)")
    curve = np.array(d["image_curve"]) if d["image_curve"] else np.zeros((0, 3))
    if len(curve):
        ax.plot(curve[:, 1], curve[:, 2], "k-", lw=0.9)
    for level, p in zip(d["levels"], d["image_points"]):
        if p is not None:
            ax.plot(p[0], p[1], "o", ms=7, color=cmap(norm(level)), mec="k", mew=0.6)
    for f in d["fixed_points"]:
        if "x" in f and "error" not in f:
            ax.plot(f["x"][0], f["x"][1], "*", ms=13, color="w", mec="k", mew=1.0)
    ax.add_patch(mpl.patches.Rectangle((X_BOX[0][0], X_BOX[1][0]), X_BOX[0][1] - X_BOX[0][0], X_BOX[1][1] - X_BOX[1][0],
                                       fill=False, ls="--", lw=0.8, ec="0.4"))
    ax.set_xlabel(r"$z_0$")
    ax.set_ylabel(r"$\dot z_0$")
    ax.set_xlim(0.78, 1.0)
    ax.set_ylim(-1.6, 0.2)
    ax.set_title(f"Fig. 2({d['panel']}) {d['policy']}", fontsize=10)
    sm = mpl.cm.ScalarMappable(norm=norm, cmap=cmap)
    cb = (fig or ax.figure).colorbar(sm, ax=ax, fraction=0.046, pad=0.03)
    cb.set_label(r"apex height $z_A$")
    ax.legend(loc="upper left", fontsize=7)
    if fig is not None:
        _caption_box(fig, d["caption"])
    return fig


def plot_fig3a(d):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    fig.subplots_adjust(bottom=0.25)
    ks = [r["k_float"] for r in d["rows"]]
    ax.plot(ks, [float(r["det_numeric"]) for r in d["rows"]], "k+", ms=12, mew=1.5, label=r"$|\det D_xR(\bar x)|$ (Jacobian)")
    ax.plot(ks, [float(r["det_eq50"]) for r in d["rows"]], "o", ms=9, mfc="none", mec="C3", mew=1.2,
            label=r"$|\det D_xF_2(G\bar x)|$, eq. (50)")
    ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel(r"$k$")
    ax.set_ylabel(r"$|\det|$")
    ax.set_title("Fig. 3(a)", fontsize=10)
    ax.legend(fontsize=8)
    _caption_box(fig, d["caption"] + " Max |difference| = " + max((r["abs_difference"] for r in d["rows"]), key=float) + ".")
    return fig


def plot_fig3_orbit(d):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    fig.subplots_adjust(bottom=0.22)
    for i, pts in enumerate(d["shown"]):
        p = np.array(pts)
        ax.plot(p[:, 0], p[:, 1], ".", ms=2.5, color=f"C{i}")
    ax.plot(*d["x_bar"], "k+", ms=10, mew=1.5, label=r"$\bar x$")
    return _finish_z_plane(fig, ax, f"Fig. {d['figure'][3:4]}({d['figure'][4:]}) k = {d['k']}", d["caption"])


def plot_fig4(d):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.6, 5.6))
    fig.subplots_adjust(bottom=0.2)
    det = _arr(d["abs_det"])
    cs = ax.contour(d["z"], d["zd"], det, levels=15, cmap="viridis", linewidths=0.9)
    ax.clabel(cs, fontsize=6, fmt="%.3f")
    ax.contour(d["z"], d["zd"], det, levels=[1.0], colors="k", linewidths=2.2)
    ax.plot(*d["x_bar"], "r*", ms=12, label=r"$\bar x$")
    return _finish_z_plane(fig, ax, r"Fig. 4: $|\det D_xR(x)|$, k = 1 (bold: $|\det| = 1$)", d["caption"])


def plot_fig5(d):
    plt = _plt()
    fig = plt.figure(figsize=(6.8, 6.2))
    ax = fig.add_subplot(111, projection="3d")
    p = np.array(d["points"])
    ax.plot(p[:, 2], p[:, 1], p[:, 3], "-", color="0.6", lw=0.6)
    ax.scatter(p[:, 2], p[:, 1], p[:, 3], c=np.arange(len(p)), cmap="viridis", s=10)
    xb = d["x_bar"]
    ax.scatter([xb[2]], [xb[1]], [xb[3]], marker="*", s=120, color="r")
    ax.set_xlabel(r"$\dot z_0$", labelpad=12)
    ax.set_ylabel(r"$\theta_0$", labelpad=12)
    ax.set_zlabel(r"$\dot\theta_0$", labelpad=12)
    ax.tick_params(labelsize=7)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(plt.MaxNLocator(4))
    ax.set_title("Fig. 5: 3DoF SLIP, policy (52)", fontsize=10)
    fig.subplots_adjust(bottom=0.2)
    _caption_box(fig, d["caption"])
    return fig


_PLOTTERS = {"fig2a": plot_fig2, "fig2b": plot_fig2, "fig2c": plot_fig2, "fig2d": plot_fig2, "fig3a": plot_fig3a,
             "fig3b": plot_fig3_orbit, "fig3c": plot_fig3_orbit, "fig3d": plot_fig3_orbit, "fig4": plot_fig4,
             "fig5": plot_fig5}


def write_figures(out_dir, only=None, *, dps: int = 30, progress: bool = True) -> list[dict]:
    """Compute and write the figures: ``<name>.png``, ``<name>.pdf``, ``<name>.json`` (data and
    caption) and ``<name>.txt`` (caption) for each name in ``only`` (default all).  ``out_dir``
    is an entered :class:`~symfactor.proofs.output.OutputDir` or a path (committed here); the
    files appear together when the figures are done, or not at all.

    Returns a list of ``{"figure", "files", "seconds"}`` records.
    """
    import json
    import time

    from .output import OutputDir

    if only is not None and not list(only):
        raise InvalidParameter("--only", "(empty)", f"names among {', '.join(FIGURES)}")
    names = list(FIGURES) if only is None else list(only)
    bad = [n for n in names if n not in FIGURES]
    if bad:
        raise InvalidParameter("--only", ",".join(bad), f"names among {', '.join(FIGURES)}")
    if not isinstance(out_dir, OutputDir):  # a path: write and commit here, atomically
        with OutputDir(out_dir, command="figures", prune=False) as od:
            return write_figures(od, names, dps=dps, progress=progress)
    out = out_dir
    plt = _plt()
    records = []

    def run(name):
        t0 = time.perf_counter()
        data = FIGURES[name](dps=dps) if name == "fig3a" else FIGURES[name]()
        fig = _PLOTTERS[name](data)
        files = []
        for ext in ("png", "pdf"):
            fig.savefig(out.path_for(f"{name}.{ext}"), dpi=150)
            files.append(str(out.final(f"{name}.{ext}")))
        plt.close(fig)
        files.append(str(out.write_text(f"{name}.json", json.dumps(data, indent=1, default=str))))
        files.append(str(out.write_text(f"{name}.txt", data["caption"] + "\n")))
        records.append({"figure": name, "files": files, "seconds": round(time.perf_counter() - t0, 2)})

    if progress:
        from rich.progress import Progress

        with Progress(transient=False) as bar:
            task = bar.add_task("figures", total=len(names))
            for name in names:
                bar.update(task, description=f"figures: {name}")
                run(name)
                bar.advance(task)
    else:
        for name in names:
            run(name)
    return records
