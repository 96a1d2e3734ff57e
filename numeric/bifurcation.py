"""Bifurcations of a stability atlas: detection along grid lines, refinement in MPFR (issue 11).

Detection (:func:`detect`) walks every grid line of ``DIR/atlas.zarr`` (one line in memory at a
time), matches the fixed points of neighbouring grid points by distance (mutual nearest, within
``match_tol``, default 0.2 in the max-norm) and looks for sign changes of

============================  ============================================  =================
type                          indicator :math:`c(J)` of :math:`J = D_xR`     crossing
============================  ============================================  =================
``fold``                      :math:`\\det(J - I) = \\prod(1 - \\lambda_i)`    eigenvalue +1
``period-doubling``           :math:`\\det(J + I) = \\prod(1 + \\lambda_i)`    eigenvalue -1
``neimark-sacker``            :math:`|\\lambda_c|^2 - 1` (non-real pair)      pair on unit circle
``abs-det-one``               :math:`\\det J - \\operatorname{sign}\\det J`     ``|det| = 1``
============================  ============================================  =================

An indicator counts as crossing only when it changes sign between values larger in modulus than
the atlas's ``stability_tolerance`` (at least ``1e-12``, the float64 storage): a symmetric
fixed point of a reversible map has ``|det| = 1`` and, when neutral, its eigenvalues on the unit
circle identically, and the rounding noise of those indicators is not a bifurcation (a crossing
that falls on a grid point to that tolerance is therefore not reported).

Two branches at one grid point without partners at the next (two fixed points that meet and
vanish in between) with opposite signs of :math:`\\det(J - I)` are a fold too (closest such pair
first); its refinement starts from their midpoint.

A :class:`~symfactor.numeric.sweep.HybridSweepSpec` atlas (any HybridModel) is refined the same
way on :class:`~symfactor.numeric.hybrid_map.HybridMap` at ``dps + FD_GUARD_DIGITS`` (10; its variational
Jacobian for the ``x``-block).

Refinement (:func:`refine`) solves the extended system

.. math:: R(x; p) - x = 0, \\qquad c(D_xR(x; p)) = 0

for ``(x, p)`` (``p`` the line's parameter) by Newton's method in MPFR
(:class:`~symfactor.numeric.return_map.ReturnMap` at ``dps + FD_GUARD_DIGITS`` = ``dps + 10`` digits, see
:mod:`symfactor.numeric.precision`; the exact ``D_xR``
for the ``x``-block, forward differences with step ``10**-((dps + 10) // 2)`` for the ``p``
column and the indicator's row), until the residual is below ``10**-dps`` (the damped Newton of
:mod:`symfactor.numeric.newton` at the one precision ``dps + 10``).  The
refined point is checked to lie in its grid bracket.  Each refinement is one dask task.

For every ``abs-det-one`` crossing the record says whether the spectral radius crosses 1 in the
same grid interval (``eigenvalue_boundary``): where it does not, ``|det| < 1`` does not imply
stability (policy (49) at ``k < 1``, where one real eigenvalue stays outside the unit circle).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import mpmath
import numpy as np
import sympy as sp
from mpmath import mp

from symfactor.symbolic.errors import InvalidParameter, SymfactorError

from .newton import Ladder, newton
from .precision import CONVERSION_GUARD_DIGITS, FD_GUARD_DIGITS, MAP_GUARD_DIGITS, Precision
from .sweep import ATLAS, SweepSpec, _write_atomic, open_atlas

__all__ = ["Crossing", "Bifurcation", "detect", "refine", "bifurcations", "write_bifurcations", "TYPES",
           "indicator_float"]

TYPES = ("fold", "period-doubling", "neimark-sacker", "abs-det-one")
BIFURCATIONS = "bifurcations.json"


# ============================================================================ indicators
def indicator_float(kind: str, ev) -> float:
    """The indicator ``c`` of ``kind`` from float eigenvalues (NaN where it does not apply)."""
    ev = np.asarray(ev, dtype=complex)
    if not np.all(np.isfinite(ev)):
        return np.nan
    if kind == "fold":
        return float(np.real(np.prod(1 - ev)))
    if kind == "period-doubling":
        return float(np.real(np.prod(1 + ev)))
    if kind == "abs-det-one":
        return float(abs(np.real(np.prod(ev))) - 1)
    if kind == "neimark-sacker":
        cpx = ev[np.abs(ev.imag) > 1e-9 * np.maximum(1.0, np.abs(ev))]
        if cpx.size == 0:
            return np.nan
        return float(np.max(np.abs(cpx)) - 1)
    raise InvalidParameter("type", kind, f"one of {TYPES}")


def _indicator_mp(kind: str, J, sign=1):
    n = J.rows
    if kind == "fold":
        return mpmath.det(J - mpmath.eye(n))
    if kind == "period-doubling":
        return mpmath.det(J + mpmath.eye(n))
    if kind == "abs-det-one":
        return mpmath.det(J) - sign
    if kind == "neimark-sacker":  # |lambda|^2 - 1 = lambda conj(lambda) - 1 of the widest non-real pair
        E, _ = mpmath.eig(J)
        cpx = [v for v in E if abs(mpmath.im(v)) > mpmath.mpf(10) ** (-(mp.dps // 2))]
        if not cpx:
            raise InvalidParameter("neimark-sacker refinement", "real spectrum", "a non-real eigenvalue pair")
        return max(abs(v) for v in cpx) ** 2 - 1
    raise InvalidParameter("type", kind, f"one of {TYPES}")


# ============================================================================ detection
@dataclass(frozen=True)
class Crossing:
    """A detected (unrefined) crossing between grid points ``i`` and ``i + 1`` along ``axis``.

    Attributes
    ----------
    type : str
    axis : str
        The grid parameter varied along the line.
    index : tuple of int
        Grid index of the left point (``i`` on ``axis``).
    branch : int
        Branch index at the left point.
    x : tuple of float
        Starting state for the refinement.
    p0 : float
        Starting parameter (linear interpolation of the indicator, or the left point for a fold
        of vanishing branches).
    bracket : tuple of float
        ``(p_i, p_{i+1})``.
    sign : int
        Sign of ``det J`` (``abs-det-one``).
    eigenvalue_boundary : bool or None
        ``abs-det-one`` only: whether the spectral radius crosses 1 in the same interval.
    vanishing : bool
        Fold of two branches that meet and vanish between the grid points.
    """

    type: str
    axis: str
    index: tuple
    branch: int
    x: tuple
    p0: float
    bracket: tuple
    sign: int = 1
    eigenvalue_boundary: bool | None = None
    vanishing: bool = False

    def to_dict(self) -> dict:
        return {"type": self.type, "axis": self.axis, "index": list(self.index), "branch": self.branch,
                "x": list(self.x), "p0": self.p0, "bracket": list(self.bracket), "sign": self.sign,
                "eigenvalue_boundary": self.eigenvalue_boundary, "vanishing": self.vanishing}


def _match(Xa, ca, Xb, cb, tol):
    """Mutual-nearest matching of converged fixed points (rows) within ``tol`` (max-norm)."""
    ia = [i for i in range(len(ca)) if ca[i]]
    ib = [j for j in range(len(cb)) if cb[j]]
    if not ia or not ib:
        return []
    D = np.array([[np.max(np.abs(Xa[i] - Xb[j])) for j in ib] for i in ia])
    pairs = []
    for r, i in enumerate(ia):
        c = int(np.argmin(D[r]))
        if D[r, c] <= tol and int(np.argmin(D[:, c])) == r:
            pairs.append((i, ib[c]))
    return pairs


def _line_crossings(axis, pvals, X, EV, conv, base_index, ax_pos, match_tol, zero_tol=0.0):
    out = []
    N = X.shape[0]
    for i in range(N - 1):
        pairs = _match(X[i], conv[i], X[i + 1], conv[i + 1], match_tol)
        idx = list(base_index)
        idx[ax_pos] = i
        idx = tuple(idx)
        pa, pb = float(pvals[i]), float(pvals[i + 1])
        for b, c in pairs:
            for kind in TYPES:
                fa, fb = indicator_float(kind, EV[i, b]), indicator_float(kind, EV[i + 1, c])
                # a sign change of values above the atlas's classification tolerance only: where an
                # indicator vanishes identically (|det| = 1 and eigenvalues on the unit circle of a
                # symmetric, neutral fixed point), its rounding noise is no crossing
                if not (np.isfinite(fa) and np.isfinite(fb)) or fa * fb > 0 or min(abs(fa), abs(fb)) <= zero_tol:
                    continue
                s = fa / (fa - fb) if fa != fb else 0.5
                eb = None
                sign = 1
                if kind == "abs-det-one":
                    ra, rb = np.max(np.abs(EV[i, b])), np.max(np.abs(EV[i + 1, c]))
                    eb = bool((ra - 1) * (rb - 1) <= 0)
                    sign = 1 if np.real(np.prod(EV[i, b])) > 0 else -1
                out.append(Crossing(kind, axis, idx, int(b), tuple(float(v) for v in X[i, b] + s * (X[i + 1, c] - X[i, b])),
                                    pa + s * (pb - pa), (pa, pb), sign, eb))
        # folds of vanishing / appearing pairs
        left = [b for b in range(X.shape[1]) if conv[i][b] and b not in {p[0] for p in pairs}]
        right = [c for c in range(X.shape[1]) if conv[i + 1][c] and c not in {p[1] for p in pairs}]
        for free, k in ((left, i), (right, i + 1)):
            # closest pairs with opposite signs of det(J - I): two fixed points that meet and vanish
            cand = sorted((float(np.max(np.abs(X[k, u] - X[k, v]))), u, v) for u in free for v in free if u < v
                          and indicator_float("fold", EV[k, u]) * indicator_float("fold", EV[k, v]) < 0)
            used = set()
            for _, u, v in cand:
                if u in used or v in used:
                    continue
                used |= {u, v}
                out.append(Crossing("fold", axis, idx, int(min(u, v)), tuple(float(w) for w in 0.5 * (X[k, u] + X[k, v])),
                                    float(pvals[k]), (pa, pb), 1, None, True))
    return out


def detect(out, *, match_tol: float = 0.2) -> list[Crossing]:
    """All crossings along all grid lines of the atlas in ``out`` (float data, unrefined)."""
    ds = open_atlas(out)
    zero_tol = max(float(ds.attrs.get("stability_tolerance", 0.0)), 1e-12)
    axes = [d for d in ds["n_fixed_points"].dims]
    found = []
    for ax_pos, axis in enumerate(axes):
        others = [a for a in axes if a != axis]
        shape = [ds.sizes[a] for a in others]
        pvals = ds[axis].values
        for oidx in np.ndindex(*shape):
            sel = dict(zip(others, oidx))
            line = ds[["x", "eigenvalues", "converged"]].isel(sel).transpose(axis, "branch", ...).load()
            base = [0] * len(axes)
            for a, v in zip(others, oidx):
                base[axes.index(a)] = v
            found.extend(_line_crossings(axis, pvals, line["x"].values, line["eigenvalues"].values,
                                         line["converged"].values, base, ax_pos, match_tol, zero_tol))
    return found


# ============================================================================ refinement
@dataclass(frozen=True)
class Bifurcation:
    """A refined crossing: parameters, fixed point and eigenvalues at ``dps`` digits.

    Attributes
    ----------
    crossing : Crossing
    params : dict of str
        All grid parameters at the bifurcation (decimal strings; the refined one at ``dps``).
    x, eigenvalues : tuple of str / (str, str)
    residual : str
        ``max(|R(x) - x|, |c|)`` at the refined point.
    refined : bool
        Newton converged to ``10**-dps`` and the parameter lies in the grid bracket.
    iterations : int
    dps : int
    message : str
    precision : Precision or None
        The precisions of the refinement: its maps asked for ``dps + FD_GUARD_DIGITS`` (and
        working at that plus their own guard), Newton at ``dps + FD_GUARD_DIGITS + MAP_GUARD_DIGITS``;
        None when no map was built.
    """

    crossing: Crossing
    params: dict
    x: tuple
    eigenvalues: tuple
    residual: str
    refined: bool
    iterations: int
    dps: int
    message: str = ""
    extra: dict = field(default_factory=dict)
    precision: Precision | None = None

    def to_dict(self) -> dict:
        c = self.crossing
        d = {"type": c.type, "params": dict(self.params), "eigenvalues": [list(e) for e in self.eigenvalues],
             "branch": c.branch, "axis": c.axis, "x": list(self.x), "residual": self.residual,
             "refined": self.refined, "iterations": self.iterations, "dps": self.dps,
             "bracket": [repr(v) for v in c.bracket], "grid_index": list(c.index)}
        if c.type == "abs-det-one":
            d["eigenvalue_boundary"] = c.eigenvalue_boundary
        if c.vanishing:
            d["vanishing_branches"] = True
        if self.message:
            d["message"] = self.message
        d["precision"] = None if self.precision is None else self.precision.to_dict()
        return d


def _exact(v) -> sp.Expr:
    """An mpf as an exact SymPy rational (``man_exp`` is unsigned: the sign is put back)."""
    v = mpmath.mpf(v)
    m, e = v.man_exp
    return (-1 if v < 0 else 1) * sp.Integer(int(m)) * sp.Integer(2) ** int(e)


def refine(spec: SweepSpec, crossing: Crossing, *, dps: int | None = None, max_iter: int = 30) -> Bifurcation:
    """Refine ``crossing`` by Newton on the extended system in MPFR to ``dps`` digits.

    The map at each parameter value is the spec's own (:meth:`SweepSpec.exact_map`,
    :meth:`HybridSweepSpec.exact_map`): any kind of sweep refines here without a branch on it.
    """
    dps = spec.dps if dps is None else dps
    wp = dps + FD_GUARD_DIGITS  # the maps are asked for wp digits: the forward differences lose half of them
    n = spec.n
    fixed = {}
    for a, i in zip(spec.axes, crossing.index):
        if a.name != crossing.axis:
            fixed[a.name] = a.exact(i)
    maps: dict = {}

    def rmap(p):
        key = mpmath.nstr(p, wp + 5)
        if key not in maps:
            if len(maps) > 8:
                maps.clear()
            vals = dict(fixed)
            vals[crossing.axis] = _exact(p)
            maps[key] = spec.exact_map(vals, wp)
        return maps[key]

    def F(u):
        x, p = u[:n], u[n]
        r = rmap(p).R(x, jacobian=True)
        J = r.jacobian
        res = [r.x[i] - x[i] for i in range(n)] + [_indicator_mp(crossing.type, J, crossing.sign)]
        return res, J

    h = mpmath.mpf(10) ** (-(wp // 2))

    def evaluate(_p, u):
        """``F`` and the bordered Jacobian: ``D_xR - I`` exact, the p column and the indicator row by forward differences."""
        Fu, J = F(u)
        A = mpmath.matrix(n + 1, n + 1)
        for i in range(n):
            for j in range(n):
                A[i, j] = J[i, j] - (1 if i == j else 0)
        for j in range(n + 1):
            up = list(u)
            up[j] += h
            Fp, _ = F(up)
            A[n, j] = (Fp[n] - Fu[n]) / h
            if j == n:
                for i in range(n):
                    A[i, n] = (Fp[i] - Fu[i]) / h
        return Fu, A, J

    msg = ""
    it = 0
    with mp.workdps(wp):
        u = [mpmath.mpf(v) for v in crossing.x] + [mpmath.mpf(crossing.p0)]
        tol = mpmath.mpf(10) ** (-dps)
        res = None
        ok = False
        try:  # one precision (the forward differences are sized for wp): the ladder starts at wp
            nr = newton(evaluate, u, dps=wp, tol=tol, max_iter=max_iter, ladder=Ladder(start=wp), steps=10,
                        singular="the extended system's Jacobian is singular")
            u, res, it, J, ok = list(nr.x), nr.residual, nr.iterations, nr.evaluation, nr.converged
            if not ok:
                msg = f"refinement failed: residual {mpmath.nstr(res, 5)} above {mpmath.nstr(tol, 5)} after {it} iterations"
        except (SymfactorError, ZeroDivisionError) as exc:
            msg = f"refinement failed: {exc}"
        lo, hi = sorted(crossing.bracket)
        span = hi - lo
        inside = lo - 1e-9 * span <= float(u[n]) <= hi + 1e-9 * span
        if ok and not inside:
            msg = f"refined parameter {mpmath.nstr(u[n], 12)} outside the grid bracket [{lo!r}, {hi!r}]"
        E = ()
        if res is not None:
            with mp.workdps(wp):
                E, _ = mpmath.eig(J)
                E = sorted(E, key=lambda v: (-abs(v), float(mpmath.im(v))))
        params = {a.name: (mpmath.nstr(u[n], dps, strip_zeros=False) if a.name == crossing.axis else _decimal(a.exact(i), dps))
                  for a, i in zip(spec.axes, crossing.index)}
        used = next(iter(maps.values()), None)  # the record states what the maps actually worked at
        record = None if used is None else Precision(dps, map_guard=used.precision.working_dps - dps,
                                                     newton_guard=wp + MAP_GUARD_DIGITS - dps,
                                                     integrator_guard_bits=used.precision.integrator_guard_bits)
        return Bifurcation(crossing, params, tuple(mpmath.nstr(v, dps) for v in u[:n]),
                           tuple((mpmath.nstr(mpmath.re(v), dps), mpmath.nstr(mpmath.im(v), dps)) for v in E),
                           mpmath.nstr(res, 5) if res is not None else "nan", bool(ok and inside), it, dps, msg,
                           precision=record)


def _decimal(value: sp.Expr, dps: int) -> str:
    """An exact grid value as a decimal string with ``dps`` significant digits."""
    g = dps + CONVERSION_GUARD_DIGITS
    with mp.workdps(g):
        return mpmath.nstr(mpmath.mpf(sp.Float(value, g)), dps, strip_zeros=False)


def _refine_task(spec, crossing, dps):
    return refine(spec, crossing, dps=dps).to_dict()


def bifurcations(spec: SweepSpec, *, client=None, refine_all: bool = True, refine_axes=None, dps: int | None = None,
                 match_tol: float = 0.2, types=TYPES) -> dict:
    """Detect the crossings of the atlas in ``spec.out`` and refine them (one dask task each).

    Parameters
    ----------
    refine_all : bool
        ``False``: detect only (every record ``"refined": false``, parameters from the grid).
    refine_axes : iterable of str, optional
        Refine only the crossings found along these grid parameters (default: all); the others
        are recorded unrefined.
    client : dask.distributed.Client, optional
        Run the refinements on this cluster (otherwise in this process).

    Returns
    -------
    dict
        The ``bifurcations.json`` object: ``{"bifurcations": [...], "summary": {...}, "dps"}``.
    """
    names = [a.name for a in spec.axes]
    if refine_axes is not None:
        refine_axes = list(refine_axes)
        for a in refine_axes:
            if a not in names:
                raise InvalidParameter("refine axis", a, f"a grid parameter {names}")
    crossings = [c for c in detect(spec.out, match_tol=match_tol) if c.type in types]
    dps = spec.dps if dps is None else dps
    todo = [c for c in crossings if refine_all and (refine_axes is None or c.axis in refine_axes)]
    if todo and client is not None:
        futs = client.map(_refine_task, [spec] * len(todo), todo, [dps] * len(todo), pure=False)
        done = dict(zip(map(id, todo), client.gather(futs)))
    else:
        done = {id(c): _refine_task(spec, c, dps) for c in todo}
    records = []
    for c in crossings:
        if id(c) in done:
            records.append(done[id(c)])
            continue
        records.append({"type": c.type, "params": _grid_params(spec, c), "eigenvalues": [], "branch": c.branch,
                        "axis": c.axis, "refined": False, "bracket": [repr(v) for v in c.bracket],
                        "grid_index": list(c.index), "message": "not refined (detected on the grid only)",
                        **({"eigenvalue_boundary": c.eigenvalue_boundary} if c.type == "abs-det-one" else {})})
    det = [r for r in records if r["type"] == "abs-det-one"]
    summary = {
        "counts": {t: sum(1 for r in records if r["type"] == t) for t in TYPES},
        "refined": sum(1 for r in records if r.get("refined")),
        "abs_det_one_with_eigenvalue_boundary": sum(1 for r in det if r.get("eigenvalue_boundary")),
        "abs_det_one_without_eigenvalue_boundary": sum(1 for r in det if r.get("eigenvalue_boundary") is False),
        "note": ("an abs-det-one crossing with eigenvalue_boundary false is where the |det| = 1 curve and the "
                 "eigenvalue (stability) boundary differ: the spectral radius does not cross 1 in that grid "
                 "interval, so |det| < 1 on one side does not make the fixed point stable"),
    }
    return {"bifurcations": records, "summary": summary, "dps": dps, "atlas": ATLAS}


def _grid_params(spec, c):
    out = {}
    for a, i in zip(spec.axes, c.index):
        out[a.name] = repr(c.p0) if a.name == c.axis else repr(float(a.exact(i)))
    return out


def write_bifurcations(out, obj: dict) -> Path:
    """Write ``DIR/bifurcations.json`` atomically."""
    path = Path(out) / BIFURCATIONS
    _write_atomic(path, (json.dumps(obj, indent=2) + "\n").encode())
    return path
