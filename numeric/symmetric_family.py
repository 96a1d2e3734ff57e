"""The family of symmetric stance orbits as branches of a curve, and the symmetric fixed points on it (float64).

A symmetric stance orbit crosses ``Fix G-hat`` at mid-stance.  Its parameters are
``model.symmetric_family``: the height ``z_m`` first, then the *extra* parameters (none in 2DoF,
footnote 12; the pitch rate ``thetad_m`` in 3DoF); energy conservation fixes ``ydot_m``.  Its
touchdown state ``x = G lo`` (``lo`` the reduced liftoff state) is a fixed point of ``R1``.  For
``R = R2 o R1`` to fix ``x`` too, the flight from ``lo`` must be symmetric, and its conditions
split in two:

- the *model-only* (stance) conditions: every position but ``z`` symmetric at the flight apex,
  ``q0 + qd0 zd0 = 0`` for each further (position, velocity) pair of ``model.reduced_pairs`` (the
  pitch ``theta0 + thetad0 zd0 = 0`` in 3DoF; none in 2DoF), one per extra parameter;
- the *policy's* condition: touchdown at the symmetric time, ``h2(G x, 2 zd0) = 0``.

The model-only conditions cut the family down to a curve.  This module owns

- :func:`family`: every branch of that curve, once per model (it does not depend on the policy):
  at each ``z_m`` of a grid, *all* solutions of the model-only conditions for the extra parameters
  (a grid over each extra parameter's energy range, a batched Newton in every cell where each
  condition changes sign; zero conditions in zero unknowns have the single empty solution), linked
  into branches along ``z_m`` (nearest neighbour; a branch ends where its solution disappears),
  optionally graded towards the branch ends and bisected where it is steep, with a cubic spline
  through each branch;
- :func:`roots`: the sign changes of the policy's condition along every branch, refined by the
  secant method kept inside the bracket (on the spline, or on the exact branch), evaluated exactly
  and screened by the flight ``R2(x) = x``.

:meth:`FastReturnMap.symmetric_fixed_points <symfactor.numeric.fast.FastReturnMap.symmetric_fixed_points>`
and the float64 sweep both call :func:`roots`.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import numpy as np

from symfactor.symbolic.errors import InvalidParameter

__all__ = ["FamilyBranch", "SymmetricFamily", "family", "roots", "EXTRA_POINTS"]

#: Grid points over each extra parameter's energy range ``|e| < sqrt(ydot_m^2(e = 0) / m_e)`` at each ``z_m``.
EXTRA_POINTS = 33
#: Newton on the model-only conditions: tolerance, accepted residual, iterations, difference step.
SOLVE_TOL, SOLVE_ACCEPT, SOLVE_ITER, SOLVE_EPS = 1e-13, 1e-11, 20, 1e-7
#: Newton steps of a continuation from a neighbouring branch point (slower convergence: near a fold, taken as its end).
CONTINUE_ITER = 20
#: A branch continues to the next ``z_m`` through the solution nearest its extrapolation within this
#: fraction of the extra parameters' range ``2 sqrt(ydot_m^2(e = 0) / m_e)`` (a steep branch moves by
#: several grid cells per ``z_m`` step); a continuation (grading, bisection) must stay as close.
LINK_RANGE = 0.25
#: Two solutions at one ``z_m`` (or two roots) closer than this (max-norm) are one.
SAME = 1e-9


@dataclass(frozen=True)
class FamilyBranch:
    """One branch of the curve of symmetric stance orbits: points ordered by ``z_m``.

    Attributes
    ----------
    z : ndarray, shape (K,)
        Mid-stance heights.
    extra : ndarray, shape (K, k)
        The extra family parameters solving the model-only conditions there.
    x : ndarray, shape (K, n)
        Touchdown states ``G lo``.
    coef : ndarray, shape (4, K - 1, k + n)
        Cubic-spline coefficients of ``(extra, x)`` in ``z`` (scipy ``CubicSpline``; none for ``K = 1``).
    """

    z: np.ndarray
    extra: np.ndarray
    x: np.ndarray
    coef: np.ndarray


@dataclass(frozen=True)
class SymmetricFamily:
    """Every branch of the curve of symmetric stance orbits of one model (policy-independent).

    Attributes
    ----------
    branches : tuple of FamilyBranch
        Ordered by their first ``z_m``.
    k : int
        Number of extra family parameters (``len(model.symmetric_family) - 1``).
    """

    branches: tuple
    k: int

    @property
    def points(self) -> int:
        """Number of branch points."""
        return sum(b.z.size for b in self.branches)

    @functools.cached_property
    def flat(self) -> tuple:
        """The branches end to end (built once: the family serves many policies): ``(z, v, same, coef)``
        with ``v = (extra, x)`` rows, ``same[i]`` whether points ``i, i + 1`` are neighbours on one
        branch, and ``coef[:, i]`` the spline between them (NaN where they are not)."""
        Z = np.concatenate([b.z for b in self.branches])
        V = np.concatenate([np.column_stack([b.extra, b.x]) for b in self.branches])
        same = np.concatenate([np.r_[np.ones(b.z.size - 1, dtype=bool), False] for b in self.branches])[:-1]
        coef = np.full((4, Z.size - 1, V.shape[1]), np.nan)
        at = 0
        for b in self.branches:
            coef[:, at:at + b.z.size - 1] = b.coef
            at += b.z.size
        return Z, V, same, coef


# ============================================================================ model-only conditions
def _evaluate(fm, Z, E):
    """Reduced liftoff states ``lo`` (NaN where the mid-stance state or the stance fails) and the
    model-only conditions ``C`` (shape ``(B, k)``) at rows ``(Z, E)`` of the family parameters."""
    from .fast import _T_MAX_STANCE, _integrate_stance  # noqa: PLC0415

    Z = np.asarray(Z, dtype=float)
    full, _ = fm._midstance_full(np.column_stack([Z, E]))
    lo = np.full((Z.size, fm.n), np.nan)
    good = np.isfinite(full[:, fm._iyd]) & (Z > 0) & (Z < 1)
    if good.any():  # a row whose stance fails comes back NaN
        lo[good] = _integrate_stance(fm._stance, full[good], False, _T_MAX_STANCE)[1][:, fm._pi]
    izd = fm._izd
    C = np.empty((Z.size, len(fm._pairs) - 1))
    for j, (ip, iv) in enumerate(fm._pairs[1:]):
        C[:, j] = lo[:, ip] + lo[:, iv] * lo[:, izd]
    return lo, C


def _solve(fm, Z, E, box=None, start=None, max_iter=SOLVE_ITER):
    """Newton (difference Jacobian) on the model-only conditions in the extra parameters at fixed
    ``Z``, from ``E`` (clipped into ``box = (lo, hi)`` rows if given; ``start = (lo, C)`` reuses an
    evaluation at ``E``).  Returns ``(E, lo, ok)``; with no extra parameters: one evaluation."""
    Z = np.asarray(Z, dtype=float)
    k = len(fm._family) - 1
    E = np.array(E, dtype=float).reshape(Z.size, k)
    lo, C = _evaluate(fm, Z, E) if start is None else (start[0].copy(), start[1].copy())
    act = np.all(np.isfinite(lo), axis=1) & ~np.all(np.abs(C) <= SOLVE_TOL, axis=1)
    for _ in range(max_iter):
        a = np.flatnonzero(act)
        if a.size == 0:
            break
        J = np.empty((a.size, k, k))
        for j in range(k):
            Ej = E[a].copy()
            Ej[:, j] += SOLVE_EPS
            J[:, :, j] = (_evaluate(fm, Z[a], Ej)[1] - C[a]) / SOLVE_EPS
        with np.errstate(all="ignore"):
            step = np.einsum("bij,bj->bi", np.linalg.pinv(np.where(np.isfinite(J), J, 0.0)), C[a])
        En = E[a] - step
        if box is not None:
            En = np.clip(En, box[0][a], box[1][a])
        E[a] = En
        lo[a], C[a] = _evaluate(fm, Z[a], En)
        act[a] = np.all(np.isfinite(lo[a]), axis=1) & ~np.all(np.abs(C[a]) <= SOLVE_TOL, axis=1)
    ok = np.all(np.isfinite(lo), axis=1) & np.all(np.abs(C) <= SOLVE_ACCEPT, axis=1)
    return E, lo, ok


def _extra_range(fm, Z):
    """Per row of ``Z``: the energy bound ``sqrt(ydot_m^2(e = 0) / m_e)`` of each extra parameter."""
    masses = dict(fm._family_masses)
    k = len(fm._family) - 1
    missing = [j for j in range(1, k + 1) if j not in masses]
    if missing:
        raise InvalidParameter("model.symmetric_family", str(fm.model.symmetric_family),
                               "extra family parameters that are velocities (their energy range bounds the scan)")
    _, yd2 = fm._midstance_full(np.column_stack([Z, np.zeros((Z.size, k))]))
    with np.errstate(invalid="ignore"):
        return np.sqrt(np.where(yd2 > 0, yd2, np.nan))[:, None] / np.sqrt([masses[j] for j in range(1, k + 1)])[None, :]


# ============================================================================ the branches
def _solutions(fm, z, points):
    """All solutions of the model-only conditions at each ``z[i]``: rows ``(i, E, lo)``."""
    k = len(fm._family) - 1
    s = np.linspace(-1.0, 1.0, points)
    S = _rows(itertools.product(s, repeat=k), k, float)  # k = 0: one empty point
    emax = _extra_range(fm, z)
    Eg = S[None, :, :] * emax[:, None, :]  # (nz, P^k, k)
    nz, ng = z.size, S.shape[0]
    lo, C = _evaluate(fm, np.repeat(z, ng), Eg.reshape(nz * ng, k))
    lo, C = lo.reshape(nz, ng, -1), C.reshape(nz, ng, k)
    cells = _rows(itertools.product(range(points - 1), repeat=k), k, int)
    corners = _rows(itertools.product((0, 1), repeat=k), k, int)
    flat = (cells[:, None, :] + corners[None, :, :]) @ (points ** np.arange(k)[::-1]).astype(int)  # (cells, 2^k)
    fin = np.all(np.isfinite(lo), axis=2) & np.all(np.isfinite(C), axis=2)  # (nz, ng)
    Cc = C[:, flat, :]  # (nz, cells, 2^k, k)
    cand = (np.all(fin[:, flat], axis=2) & np.all(Cc.min(axis=2) <= 0, axis=2) & np.all(Cc.max(axis=2) >= 0, axis=2))
    iz, ic = np.nonzero(cand)
    if iz.size == 0:
        return iz, np.empty((0, k)), np.empty((0, fm.n))
    best = flat[ic, np.argmin(np.max(np.abs(Cc[iz, ic]), axis=2, initial=0.0), axis=1)]  # start at the corner nearest a root
    Ec = Eg[iz[:, None], flat[ic]]  # (cand, 2^k, k)
    E, L, ok = _solve(fm, z[iz], Eg[iz, best], box=(Ec.min(axis=1), Ec.max(axis=1)),
                      start=(lo[iz, best], C[iz, best]))
    iz, E, L = iz[ok], E[ok], L[ok]
    keep, here = [], []
    for j in range(iz.size):  # neighbouring cells sharing a root: one solution (iz is sorted)
        if here and iz[here[0]] != iz[j]:
            here = []
        if not any(np.max(np.abs(E[i] - E[j]), initial=0.0) < SAME for i in here):
            keep.append(j)
            here.append(j)
    keep = np.array(keep, dtype=int)
    return iz[keep], E[keep], L[keep]


def _link(fm, z, iz, E, L):
    """Branches ``[(z indices, E, lo)]`` through the solutions: a branch continues to the next
    ``z`` through the solution nearest its linear extrapolation (greedy, nearest pairs first)
    within :data:`LINK_RANGE` of the extra parameters' range there, and ends where none is left."""
    k = E.shape[1]
    reach = (LINK_RANGE * np.max(2.0 * _extra_range(fm, z), axis=1, initial=0.0)).tolist()
    El = [tuple(e) for e in E.tolist()]  # plain floats: a few solutions per height, many heights
    bounds = np.searchsorted(iz, np.arange(z.size + 1)).tolist()  # iz is sorted
    branches, open_ = [], []  # open_: the branches whose last point is at the previous height
    for i in range(z.size):
        rows = range(bounds[i], bounds[i + 1])
        pred = {}
        for b in open_:  # linear extrapolation where the branch has two points
            ii, ee = branches[b][0], branches[b][1]
            pred[b] = (tuple(2 * u - v for u, v in zip(ee[-1], ee[-2])) if len(ii) > 1 and ii[-2] == i - 2
                       else ee[-1])
        pairs = sorted((max((abs(u - v) for u, v in zip(El[r], pred[b])), default=0.0), b, r)
                       for b in open_ for r in rows)
        taken_b, taken_r, nxt = set(), set(), []
        for d, b, r in pairs:
            if b in taken_b or r in taken_r or not d <= reach[i]:
                continue
            taken_b.add(b), taken_r.add(r)
            branches[b][0].append(i), branches[b][1].append(El[r]), branches[b][2].append(r)
            nxt.append(b)
        for r in rows:
            if r not in taken_r:
                branches.append(([i], [El[r]], [r]))
                nxt.append(len(branches) - 1)
        open_ = nxt
    out = []
    for ii, _, rr in branches:
        out.append((np.asarray(ii, dtype=int), E[rr].reshape(len(rr), k), L[rr]))
    out.sort(key=lambda b: b[0][0])
    return out


def _continue(fm, Z, E0, tol):
    """The branch through ``(Z, E0)`` rows at ``Z``: ``(E, lo, ok)``, ``ok`` only within ``tol`` of ``E0``
    (from a nearby start; :data:`CONTINUE_ITER` Newton steps)."""
    E, lo, ok = _solve(fm, Z, E0, max_iter=CONTINUE_ITER)
    return E, lo, ok & (np.max(np.abs(E - E0), axis=1, initial=0.0) <= tol)


def _grade(fm, zg, branches, grade, tol):
    """Bisect each branch end that lies inside the grid to ``grade["tol"]`` (default ``1e-11``; all ends at once) and add
    ``grade["points"]`` heights ``z_end -+ width s^2`` on the branch's side."""
    ends = []  # (branch, good z, bad z, E at good, direction into the branch)
    for b, (ii, ee, ll, zz) in enumerate(branches):
        if ii[0] > 0:
            ends.append((b, zz[0], zg[ii[0] - 1], ee[0], 1.0))
        if ii[-1] < zg.size - 1:
            ends.append((b, zz[-1], zg[ii[-1] + 1], ee[-1], -1.0))
    if not ends:
        return branches
    good = np.array([e[1] for e in ends])
    bad = np.array([e[2] for e in ends])
    Eg = np.array([e[3] for e in ends]).reshape(len(ends), len(fm._family) - 1)
    for _ in range(60):
        if np.all(np.abs(good - bad) <= grade.get("tol", 1e-11)):
            break
        m = 0.5 * (good + bad)
        Em, _, okm = _continue(fm, m, Eg, tol)
        good, bad = np.where(okm, m, good), np.where(okm, bad, m)
        Eg = np.where(okm[:, None], Em, Eg)
    s = np.linspace(0.0, 1.0, grade["points"] + 1) ** 2
    lim = [[zz[0], zz[-1]] for (_, _, _, zz) in branches]
    for j, (b, _, _, _, d) in enumerate(ends):  # a branch's range reaches to its bisected ends
        lim[b][0 if d > 0 else 1] = good[j]
    out = list(branches)
    for b in range(len(branches)):
        mine = [j for j, e in enumerate(ends) if e[0] == b]
        if not mine:
            continue
        ii, ee, ll, zz = branches[b]
        extra = np.concatenate([good[j] + ends[j][4] * grade["width"] * s for j in mine])
        extra = extra[(extra > zg[0]) & (extra < zg[-1]) & (extra >= lim[b][0]) & (extra <= lim[b][1])]
        extra = np.setdiff1d(extra, zz)
        if extra.size == 0:
            continue
        near = np.clip(np.searchsorted(zz, extra), 0, zz.size - 1)
        Ee, le, ok = _continue(fm, extra, ee[near], tol)
        le[~ok] = np.nan
        out[b] = _merge(branches[b], extra, Ee, le)
    return out


def _merge(br, z_new, E_new, lo_new):
    ii, ee, ll, zz = br
    z = np.concatenate([zz, z_new])
    o = np.argsort(z, kind="stable")
    return ii, np.concatenate([ee, E_new])[o], np.concatenate([ll, lo_new])[o], z[o]


def _bisect(fm, branches, dx, tol, rounds=16):
    """Bisect each branch where neighbouring ``(extra, x)`` differ by more than ``dx`` (max-norm)."""
    out = list(branches)
    for _ in range(rounds):
        mids, where = [], []
        for b, (ii, ee, ll, zz) in enumerate(out):
            v = np.column_stack([ee, ll * fm._gsign])
            fin = np.all(np.isfinite(v), axis=1)
            steep = np.flatnonzero(fin[:-1] & fin[1:] & (np.max(np.abs(np.diff(v, axis=0)), axis=1, initial=0.0) > dx))
            if steep.size:
                mids.append((0.5 * (zz[steep] + zz[steep + 1]), 0.5 * (ee[steep] + ee[steep + 1])))
                where.append(b)
        if not mids:
            break
        Zm = np.concatenate([m[0] for m in mids])
        Em, lm, ok = _continue(fm, Zm, np.concatenate([m[1] for m in mids]), tol)
        lm[~ok] = np.nan
        at = 0
        for (zm, _), b in zip(mids, where):
            sl = slice(at, at + zm.size)
            out[b] = _merge(out[b], zm, Em[sl], lm[sl])
            at += zm.size
    return out


def family(fm, z, *, points: int = EXTRA_POINTS, grade: dict | None = None, bisect_dx: float | None = None) -> SymmetricFamily:
    """Every branch of the curve of symmetric stance orbits of ``fm.model`` (policy-independent).

    Parameters
    ----------
    fm : FastReturnMap
        Any map of the model (the policy is not used).
    z : array_like
        Increasing grid of mid-stance heights.
    points : int
        Grid points over each extra parameter's energy range.
    grade : dict, optional
        ``{"width", "points"[, "tol"]}``: each branch end inside the grid is bisected to ``tol`` (``1e-11``) and
        ``points`` heights ``z_end -+ width s^2`` (``s`` uniform in ``[0, 1]``) are added on its side.
    bisect_dx : float, optional
        Bisect each branch until neighbouring ``(extra, x)`` differ by at most this.

    Returns
    -------
    SymmetricFamily
    """
    from scipy.interpolate import CubicSpline  # noqa: PLC0415

    zg = np.asarray(z, dtype=float).ravel()
    k = len(fm._family) - 1
    if len(fm._pairs) - 1 != k:
        raise InvalidParameter("model", fm.model.name, f"{k} model-only symmetry conditions for the {k} extra "
                               f"family parameters, got {len(fm._pairs) - 1}")
    if zg.size < 2 or np.any(np.diff(zg) <= 0):
        raise InvalidParameter("z", f"{zg.size} heights", "an increasing grid of at least 2 mid-stance heights")
    tol = LINK_RANGE * float(np.nanmax(np.max(2.0 * _extra_range(fm, zg), axis=1, initial=0.0), initial=0.0))
    branches = [(ii, ee, ll, zg[ii]) for ii, ee, ll in _link(fm, zg, *_solutions(fm, zg, points))]
    if grade is not None:
        branches = _grade(fm, zg, branches, grade, tol)
    if bisect_dx is not None:
        branches = _bisect(fm, branches, bisect_dx, tol)
    out = []
    for _, ee, ll, zz in branches:  # a point where the continuation failed splits its branch
        fin = np.all(np.isfinite(ll), axis=1)
        idx = np.flatnonzero(fin)
        for run in np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1):
            if run.size == 0:
                continue
            x = ll[run] * fm._gsign
            v = np.column_stack([ee[run], x])
            coef = (CubicSpline(zz[run], v, axis=0).c if run.size >= 2 else np.empty((4, 0, v.shape[1])))
            out.append(FamilyBranch(zz[run], ee[run], x, coef))
    out.sort(key=lambda b: b.z[0])
    return SymmetricFamily(tuple(out), k)


# ============================================================================ the policy's condition
def roots(fm, fam: SymmetricFamily, condition, *, exact: bool = True, ztol: float = 1e-15, max_iter: int = 60,
          screen: float = 1e-9) -> list:
    """Symmetric fixed points: the roots of the policy's ``condition`` along every branch of ``fam``.

    Every sign change of ``condition`` (rows of touchdown states -> values) between neighbouring
    points of a branch is refined by the secant method from the last two iterates, kept inside the
    bracket (regula falsi or bisection where the secant leaves it; all brackets at once) until the
    step is below ``ztol`` in ``z_m``: on the branch's cubic spline, or with ``exact`` on the exact
    branch (the model-only conditions solved at every iterate).  The roots are then evaluated
    exactly; one that the flight ``R2`` moves by more than ``screen`` (it touches down before the
    symmetric time, or fails) is dropped (``R1(x) = x`` holds on the family).

    Returns
    -------
    list of ndarray
        Touchdown states, branch by branch in the order of ``z_m``.
    """
    if not fam.branches:
        return []
    k = fam.k
    Z, V, same, coef = fam.flat
    g = condition(V[:, k:])
    i = np.flatnonzero(same & np.isfinite(g[:-1]) & np.isfinite(g[1:]) & (g[:-1] * g[1:] < 0))
    if i.size == 0:
        return []

    def spline(zz, a=slice(None)):
        d = (zz - Z[i[a]])[:, None]
        c = coef[:, i[a]]
        return ((c[0] * d + c[1]) * d + c[2]) * d + c[3]

    def on_branch(zz, a=slice(None)):
        _, lo, ok = _solve(fm, zz, spline(zz, a)[:, :k])
        x = lo * fm._gsign
        x[~ok] = np.nan
        return x

    lo, hi, flo, fhi = Z[i].copy(), Z[i + 1].copy(), g[i].copy(), g[i + 1].copy()
    p, fp, q, fq = lo.copy(), flo.copy(), hi.copy(), fhi.copy()
    root = np.full(i.size, np.nan)
    active = np.ones(i.size, dtype=bool)
    for _ in range(max_iter):  # secant from the last two iterates, kept inside the bracket [lo, hi]
        with np.errstate(invalid="ignore", divide="ignore"):  # fq == fp: the fallbacks below
            sec = q - fq * (q - p) / (fq - fp)
            rf = lo - flo * (hi - lo) / (fhi - flo)
        done = active & ((np.abs(sec - q) <= ztol) | (fq == 0))
        root[done] = np.where(np.isfinite(sec[done]) & (fq[done] != 0), sec[done], q[done])
        active &= ~done
        if not active.any():
            break
        m = np.where(_inside(sec, lo, hi), sec, np.where(_inside(rf, lo, hi), rf, 0.5 * (lo + hi)))
        m = np.where(active, m, q)
        if exact:  # only the active brackets are integrated
            a = np.flatnonzero(active)
            f = fq.copy()
            f[a] = condition(on_branch(m[a], a))
        else:
            f = condition(spline(m)[:, k:])
        f = np.where(np.isfinite(f), f, 0.0)
        left = f * flo > 0
        lo, flo = np.where(left, m, lo), np.where(left, f, flo)
        hi, fhi = np.where(left, hi, m), np.where(left, fhi, f)
        p, fp = np.where(active, q, p), np.where(active, fq, fp)
        q, fq = m, f
    b = np.where(np.isnan(root), q, root)
    X = on_branch(b)
    ok = np.all(np.isfinite(X), axis=1)
    if not ok.any():
        return []
    X = X[ok]
    r = fm.R2_batch(X)  # R1(x) = x on the family (a symmetric stance), so R(x) - x = R2(x) - x
    res = np.max(np.abs(r.x - X), axis=1)
    keep = np.array([st == "ok" for st in r.status]) & (res <= screen)
    X = X[keep]
    dup = np.max(np.abs(X[:, None, :] - X[None, :, :]), axis=2, initial=0.0) < SAME  # the same root from two brackets
    return [X[j] for j in range(len(X)) if not dup[j, :j].any()]


def _rows(it, k, dtype) -> np.ndarray:
    rows = list(it)
    return np.array(rows, dtype=dtype).reshape(len(rows), k)


def _inside(v, lo, hi) -> np.ndarray:
    return np.isfinite(v) & (v > lo) & (v < hi)
