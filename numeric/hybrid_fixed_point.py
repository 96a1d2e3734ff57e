"""Fixed points of the return map of any HybridModel: scan, Newton with rising precision, stability.

1. **Scan.**  The residual ``|P(x) - x|`` is evaluated on a grid over the section's ``box``
   (at ``SCAN_DPS``); every grid point whose residual is a local minimum of its neighbours
   starts a Newton iteration at low precision; converged points are merged when they agree to
   ``1e-8`` (relative to the box).
2. **Polish.**  Newton on ``P(x) - x`` with the variational Jacobian, the precision rising
   with the digits gained (``min(dps, 2 digits + 8)``), the last steps at the full ``dps``: the one
   Newton of :mod:`symfactor.numeric.newton`.
3. **Quality.**  Residual, eigenvalues (:func:`mpmath.eig`), ``det DP``, stability class from
   :func:`symfactor.numeric.fixed_point.classify`, and ``symmetric`` from the section's
   symmetry test (the orbit is invariant under a reversor that holds); ``None`` (JSON ``null``:
   not tested) when the section declares no symmetry test.

Results are :class:`HybridFixedPoint` objects whose :meth:`~HybridFixedPoint.to_dict` is the
contract of ``symfactor fixed-point``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import mpmath
import sympy as sp
from mpmath import mp

from symfactor.symbolic.errors import InvalidParameter, NoConvergence, SymfactorError
from symfactor.symbolic.models.hybrid import HybridModel

from ._util import check_dps
from .precision import Precision
from .fixed_point import classify
from .hybrid_map import HybridMap
from .newton import newton as ladder_newton
from .taylor import cached_tape, compile_tape, mpfr_context, prec_bits, to_mpf, to_mpfr

__all__ = ["HybridFixedPoint", "NoFixedPointFound", "newton", "scan", "fixed_points", "fixed_point_at", "symmetry_defect", "SCAN_DPS"]

SCAN_DPS = 15


@dataclass(frozen=True)
class HybridFixedPoint:
    """A fixed point of a HybridModel's return map with its quality and linear stability.

    Attributes
    ----------
    x : tuple of mpf
        Section coordinates (``coordinates`` order).
    residual : mpf
        ``|P(x) - x|_inf`` at ``dps``.
    iterations : int
    jacobian : mpmath.matrix
        ``DP(x)`` from the variational equations.
    eigenvalues : tuple of mpc
    det : mpf
    stability : str
        :func:`~symfactor.numeric.fixed_point.classify` of the eigenvalues.
    singular : bool
        ``|det DP| <= 10^-(dps-5)``.
    symmetric : bool or None
        The section's symmetry test vanishes and its reversor holds; ``None`` (not tested, JSON
        ``null``) when the section declares no symmetry test -- never ``False`` for "not tested".
    symmetry_defect : mpf or None
        Max-norm of the symmetry test's expressions; ``None`` when not tested.
    times : tuple of mpf
        Phase durations of the periodic orbit.
    history : tuple of mpf
        Residual before each Newton step.
    dps : int
    coordinates : list of str
    model : str
    section : str
    precision : Precision or None
        The precisions it was computed at (the map's integrator at ``dps`` digits, Newton at
        ``dps + MAP_GUARD_DIGITS``); ``to_dict()["precision"]``.
    """

    x: tuple
    residual: object
    iterations: int
    jacobian: object
    eigenvalues: tuple
    det: object
    stability: str
    singular: bool
    symmetric: bool | None
    symmetry_defect: object
    times: tuple
    history: tuple
    dps: int
    coordinates: list
    model: str = ""
    section: str = ""
    precision: Precision | None = None

    @property
    def spectral_radius(self):
        return max(abs(v) for v in self.eigenvalues)

    def to_dict(self) -> dict:
        """The ``fixed-point`` JSON contract (decimal strings at ``dps`` digits) plus extras."""
        d = self.dps
        s = lambda v: mpmath.nstr(v, d)  # noqa: E731
        with mp.workdps(d):
            return self._dict(s, d)

    def _dict(self, s, d) -> dict:
        return {
            "x": [s(v) for v in self.x], "coordinates": list(self.coordinates), "residual": mpmath.nstr(self.residual, 5),
            "iterations": int(self.iterations),
            "eigenvalues": [[s(mpmath.re(v)), s(mpmath.im(v))] for v in self.eigenvalues],
            "det": s(self.det), "stability": self.stability,
            "symmetric": None if self.symmetric is None else bool(self.symmetric), "dps": d,
            "singular": bool(self.singular), "moduli": [s(abs(v)) for v in self.eigenvalues],
            "times": [s(v) for v in self.times], "model": self.model, "section": self.section,
            "precision": None if self.precision is None else self.precision.to_dict(),
        }


class NoFixedPointFound(NoConvergence):
    """A scan of the section's box found no fixed point: not a failed iteration, so there is no
    residual; the message and :attr:`report` state what was scanned."""

    def __init__(self, what: str, report: dict):
        self.what, self.report = what, dict(report)
        self.residual = self.tol = self.iterations = None
        errs = report.get("errors", 0)
        raised = f", {errs} of them raised, first: {report.get('first_error')}" if errs else ""
        Exception.__init__(self, f"{what}: no fixed point found ({report.get('evaluated', 0)} of "
                                 f"{report.get('grid', 0)} grid points evaluated, {report.get('starts', 0)} Newton "
                                 f"starts{raised}); give a starting point with --guess or widen the section's box")


def _eval(hmap: HybridMap, x, jacobian=True):
    r = hmap(x, jacobian=jacobian)
    with mp.workdps(hmap.precision.newton_dps):
        F = [r.x[i] - mpmath.mpf(x[i]) for i in range(hmap.n)]
        return r, F, max(abs(v) for v in F)


def newton(hmap: HybridMap, x, *, tol=None, max_iter: int = 40):
    """Damped Newton on ``P(x) - x`` with the precision ladder of :func:`symfactor.numeric.newton.newton`;
    returns ``(x, residual, iterations, history, eval)``.

    Raises
    ------
    NoConvergence
        The residual did not reach ``tol`` (default ``10^-dps``) or ``DP - I`` is singular.
    """
    full = hmap.dps
    tol = mpmath.mpf(10) ** (-full) if tol is None else mpmath.mpf(tol)
    maps = {full: hmap}
    eye = mpmath.eye(hmap.n)

    def evaluate(p, xx):
        if p not in maps:
            maps[p] = hmap.at(p)
        r, F, _ = _eval(maps[p], xx)
        return F, r.jacobian - eye, r

    nr = ladder_newton(evaluate, x, dps=full, tol=tol, max_iter=max_iter,
                       singular="DP - I is singular (an eigenvalue 1: use a section that removes the conserved quantity)")
    if not nr.converged:
        raise NoConvergence("fixed-point Newton on P(x) - x", mpmath.nstr(nr.residual, 5), mpmath.nstr(tol, 5),
                            nr.iterations, "try another --guess or a higher --dps")
    return nr.x, nr.residual, nr.iterations, nr.history, nr.evaluation


def _box(hmap: HybridMap):
    box = hmap.section.box
    if box is None:
        raise InvalidParameter("--guess", None, f"a starting point: section {hmap.section.name!r} of model "
                               f"{hmap.model.name!r} declares no scan box")
    out = []
    for lo, hi in box:
        a, b = (float(sp.N(hmap.model.bind(e), 20)) for e in (lo, hi))
        if not a < b:
            raise InvalidParameter("box", (a, b), "lo < hi")
        out.append((a, b))
    return out


def scan(hmap: HybridMap, *, points: int = 9, report: dict | None = None) -> list:
    """Fixed points found from a ``points^n`` grid over the section's box (low precision).

    ``report`` (if given) receives ``grid``, ``evaluated``, ``starts``, ``found`` and ``errors``
    (Newton starts that raised, as opposed to not converging) with ``first_error``.

    Returns
    -------
    list of tuple of mpf
        Distinct converged points at ``SCAN_DPS`` (sorted by the first coordinate).
    """
    low = hmap.at(min(SCAN_DPS, hmap.dps))
    box = _box(hmap)
    axes = [[a + (b - a) * (i + 0.5) / points for i in range(points)] for a, b in box]
    res = {}
    for idx in itertools.product(range(points), repeat=hmap.n):
        x = [axes[k][i] for k, i in enumerate(idx)]
        try:
            _, _, r = _eval(low, [mpmath.mpf(v) for v in x], jacobian=False)
            res[idx] = float(r)
        except SymfactorError:
            continue
    starts = []
    for idx, r in res.items():
        nb = [tuple(i + d for i, d in zip(idx, dd)) for dd in itertools.product((-1, 0, 1), repeat=hmap.n)]
        if all(res.get(j, float("inf")) >= r for j in nb):
            starts.append((r, [axes[k][i] for k, i in enumerate(idx)]))
    starts.sort(key=lambda t: t[0])
    found: list = []
    scale = [b - a for a, b in box]
    errors: list = []  # Newton starts that raised (not merely did not converge)
    for _, x in starts:
        try:
            xf, *_ = newton(low, x, tol=mpmath.mpf(10) ** (-(low.dps - 3)), max_iter=25)
        except NoConvergence:
            continue
        except SymfactorError as exc:
            errors.append(f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}")
            continue
        if not all(a - 0.5 * s <= float(v) <= b + 0.5 * s for v, (a, b), s in zip(xf, box, scale)):
            continue
        if any(max(abs(float(a - b)) / s for a, b, s in zip(xf, y, scale)) < 1e-8 for y in found):
            continue
        found.append(xf)
    if report is not None:
        report.update(grid=points**hmap.n, evaluated=len(res), starts=len(starts), found=len(found),
                      errors=len(errors), first_error=errors[0] if errors else None)
    return sorted(found, key=lambda v: [float(c) for c in v])


def symmetry_defect(hmap: HybridMap, x, ev, *, tol=None):
    """``(holds, defect)``: the section's symmetry test at ``x`` with the state after the first
    transition of the evaluation ``ev``; ``holds`` is False when the named reversor does not hold.
    With ``tol``, a defect above it leaves the reversor undecided (``holds`` None): the orbit is
    not symmetric whether it holds or not."""
    sec = hmap.section
    if sec.symmetry is None:
        return None, None
    model = hmap.model
    names = sorted(r.name for r in model.reversors)
    if sec.symmetry_reversor not in names:
        raise InvalidParameter("symmetry_reversor", sec.symmetry_reversor, f"one of {names}")
    ph = model.phase(model.cycle[0].phase)
    inputs = list(sec.coordinates) + list(ph.state)
    exprs = [model.bind(e) for e in sec.symmetry]
    tape = cached_tape((model.key, "symmetry", sec.name), lambda: compile_tape(exprs, inputs, mode="map"))
    with mpfr_context(prec_bits(hmap.dps)):
        vals = tape([to_mpfr(v) for v in list(x) + list(ev.states[0])])
    with mp.workdps(hmap.dps):
        defect = max(abs(to_mpf(v)) for v in vals)
        if tol is not None and defect > tol:
            return None, defect
    return bool(model.verified_reversor(sec.symmetry_reversor).holds), defect


def fixed_point_at(hmap: HybridMap, guess, *, tol=None, max_iter: int = 40) -> HybridFixedPoint:
    """Polish ``guess`` to a fixed point of ``hmap`` and classify it."""
    dps = hmap.dps
    x, res, it, hist, r = newton(hmap, guess, tol=tol, max_iter=max_iter)
    with mp.workdps(hmap.precision.newton_dps):
        J = r.jacobian
        E, _ = mpmath.eig(J)
        det = mpmath.det(J)
        tol_c = mpmath.mpf(10) ** (-max(dps - 5, 5))
        stability, _ = classify(E, det, tol_c)
        sym_tol = mpmath.mpf(10) ** (-(dps - 5))
        holds, defect = symmetry_defect(hmap, x, r, tol=sym_tol)
        # no symmetry test declared: not tested (None), which is not "not symmetric" (False)
        symmetric = None if defect is None else bool(holds and defect <= sym_tol)
    with mp.workdps(dps):
        return HybridFixedPoint(x=tuple(+v for v in x), residual=+res, iterations=it, jacobian=J * 1,
                                eigenvalues=tuple(+v for v in E), det=+det, stability=stability,
                                singular=bool(abs(det) <= tol_c), symmetric=symmetric,
                                symmetry_defect=None if defect is None else +defect,
                                times=r.times, history=hist, dps=dps, coordinates=list(hmap.coordinates),
                                model=hmap.model.name, section=hmap.section.name, precision=hmap.precision)


def fixed_points(model: HybridModel, *, section: str | None = None, dps: int = 30, guess=None, points: int = 9,
                 report: dict | None = None, policy=None) -> list:
    """Every fixed point the scan finds (or the one from ``guess``), polished at ``dps``.

    ``policy`` binds the model's policy variables (see :class:`HybridMap`).

    Raises
    ------
    NoFixedPointFound
        The scan found none.
    """
    check_dps(dps)
    hmap = HybridMap(model, section, dps, policy=policy)
    if guess is not None:
        return [fixed_point_at(hmap, guess)]
    info: dict = {} if report is None else report
    cands = scan(hmap, points=points, report=info)
    if not cands:
        raise NoFixedPointFound(f"fixed-point scan of {model.name} on section {hmap.section.name!r}", info)
    return [fixed_point_at(hmap, c) for c in cands]


