"""Symmetric fixed points of the factored return map R = R2 o R1 (Sections 2.3, 3.1.3, 3.3.2).

Strategy
--------
1. **Structure (footnote 12).**  A fixed point of the stance factor lies on a symmetric stance
   orbit, which passes through ``Fix G_hat = {y = 0, zd = 0 (, theta = 0)}`` at mid-stance.  With
   ``E0`` fixed these orbits form a family parametrised by the mid-stance height ``z_m`` (2DoF) or
   by ``(z_m, thetad_m)`` (3DoF).  Integrating from mid-stance to liftoff gives the liftoff state
   ``x0 = (z0[, theta0], zd0[, thetad0])``; the touchdown state is ``G x0``.  The flight is
   symmetric too when the toe lands exactly at ``t = 2 zd0`` (``h2(x0, 2 zd0) = 0``) and, for
   3DoF, when the apex pitch vanishes, ``theta0 + thetad0 zd0 = 0``.  These 1 (2DoF) or 2 (3DoF)
   scalar conditions are scanned along the family, bracketed and solved at low precision; each
   candidate is checked against the first-root touchdown rule.  The scan is ADAPTIVE: a uniform
   grid of ``points`` mid-stance heights, then every cell whose end values have the same sign
   but could hide a pair of roots -- ``|g_a| + |g_b| <= L h`` with ``L`` twice the largest
   secant slope of the cell and its neighbours (a Lipschitz estimate) -- is bisected, up to
   ``refine`` levels and a budget of evaluations; so is every cell at the edge of the family's
   domain (one end without a liftoff or a flight).
2. **Polish.**  Full Newton on ``R(x) - x`` with the exact Jacobian ``D R = D R2 D R1`` at the
   working precision (quadratic convergence; the residual history is returned).
3. **Quality.**  Residual ``|R(x) - x|_inf`` refused if above ``tol``; eigenvalues and determinant
   of ``D R``; ``stability`` is the eigenvalue class and ``singular`` (``det D R = 0``) a separate
   flag; ``symmetric`` is computed from ``|R1(x) - x|`` and ``|R2(x) - x|`` and never aborts the
   solve (an ``R2(x)`` that cannot be evaluated, e.g. the toe below ground, makes it ``False``
   with the reason); eigenvalues of ``D R1`` (Appendix C: ``+-1``); the gait's apex.

Limits (API and CLI): ``points`` in ``[POINTS_MIN, POINTS_MAX]``, ``refine`` in
``[0, REFINE_MAX]``, ``max_iter`` in ``[1, MAX_ITER_MAX]``, ``tol`` a real number in ``(0, 1)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mpmath
import sympy as sp
from mpmath import mp

from symfactor.symbolic.errors import InvalidParameter, NoConvergence, SymfactorError
from symfactor.symbolic.models import SlipModel, theta as TH_SYM, y as Y_SYM, z as Z_SYM
from symfactor.symbolic.policy import Policy

from ._util import check_dps, exact_constant, fmt_vector, mp_const
from .precision import Precision
from .flight import compile_policy, h2, to_mpf_vector, touchdown
from .newton import newton
from .roots import illinois
from .return_map import ReturnMap

__all__ = ["FixedPoint", "NoSymmetricFixedPoint", "find_fixed_point", "find_fixed_points", "symmetric_candidates",
           "continuation", "classify", "SCAN_DPS", "POINTS_MIN", "POINTS_MAX", "REFINE_MAX", "MAX_ITER_MAX",
           "CONTINUATION_MAX"]

SCAN_DPS = 20
"""Default precision of the scan of :func:`symmetric_candidates` (the polish uses the full ``dps``)."""
#: The scan solves its conditions to ``10^-(dps - SCAN_TOL_GUARD)`` at its ``dps`` digits (one
#: place for the scan and the Newton ladder's hint; 3 saves the 3DoF polish one evaluation but
#: costs the 2DoF scans as much in secant steps, measured).
SCAN_TOL_GUARD = 6
#: Quasi-Newton steps of the solve of the parameters besides ``z_m`` (thetad_m in 3DoF) at a full
#: solve; the scan grid takes 2 and accepts the iterate unconverged.
_EXTRA_STEPS = 30
#: A float64-located root (``locate="float64"``): solved on the float64 core to ``_FLOAT_TOL`` (its
#: values agree with MPFR's to about 1e-12), its difference Jacobian taken with step
#: ``_FLOAT_STEP``, then at most ``_FINISH_STEPS`` quasi-Newton steps in MPFR.
_FLOAT_TOL = mpmath.mpf("1e-10")
_FLOAT_STEP = mpmath.mpf("1e-6")
_FINISH_STEPS = 6
#: ... and solved to ``10^-(dps - _FINISH_GUARD)``: a quasi-Newton step from the float64 root gains
#: these digits for about one more stance orbit, and a candidate with a residual near ``1e-17``
#: (dps 20) needs one Newton step fewer at dps 30 (2 evaluations of ``R`` and ``D R``, not 3).
_FINISH_GUARD = 3
_CLASSES = ("asymptotically stable", "neutral", "unstable")

#: Scan grid sizes accepted (each grid point is one stance integration; 2000 take ~25 s in 2DoF).
POINTS_MIN, POINTS_MAX = 3, 2000
#: Deepest adaptive bisection of a scan cell (a cell is split into at most ``2**REFINE_MAX``).
REFINE_MAX = 12
#: Newton iteration limit accepted (quadratic convergence needs < 10 from a scan candidate).
MAX_ITER_MAX = 200
#: Parameter values accepted by one :func:`continuation` call.
CONTINUATION_MAX = 10_000


@dataclass(frozen=True)
class FixedPoint:
    """A fixed point of the return map with its quality and linear stability.

    Attributes
    ----------
    x : tuple of mpf
        Reduced touchdown state ``x_bar`` (``coordinates`` order).
    residual : mpf
        ``|R(x_bar) - x_bar|_inf`` at the working precision.
    iterations : int
        Newton iterations used in the polish.
    jacobian : mpmath.matrix
        ``D R(x_bar) = D R2(R1(x_bar)) D R1(x_bar)``.
    eigenvalues : tuple of mpc
    det : mpf
    stability : {"asymptotically stable", "neutral", "unstable"}
        Eigenvalue class: spectral radius below, at or above 1 (to ``10**-(dps-5)``).
    symmetric : bool
        ``R1(x_bar) = x_bar`` and ``R2(x_bar) = x_bar`` to ``tol_symmetric`` (False when ``R2(x_bar)``
        cannot be evaluated; :attr:`symmetry_note` says why).
    dps : int
    coordinates : list of str
    R1_eigenvalues : tuple of mpc
        Eigenvalues of ``D R1(x_bar)`` (an involution's: ``+-1`` at a symmetric fixed point).
    R1_jacobian, R2_jacobian : mpmath.matrix (``R2_jacobian`` None when ``R2(x_bar)`` is undefined)
    singular : bool
        ``|det D R| <= 10**-(dps-5)`` (e.g. every globally singular policy, Sec. 3.2.1).
    symmetry_residual : mpf
        ``max(|R1(x) - x|, |R2(x) - x|)`` (only ``|R1(x) - x|`` when ``R2(x)`` is undefined).
    R1_residual, R2_residual : mpf or None
    symmetry_note : str
        Empty, or why ``R2(x_bar)`` could not be evaluated.
    history : tuple of mpf
        Residual before each Newton step (shows the quadratic convergence).
    tol : mpf
    midstance : tuple or None
        Mid-stance parameters of the symmetric orbit used for the initial guess.
    apex : tuple of mpf or None
        ``(height, forward_speed)`` at the apex of the flight after liftoff,
        ``z_LO + zd_LO^2 / 2`` and ``ydot_LO`` (model units); None when ``zd_LO <= 0`` (no apex).
    precision : Precision or None
        The precisions it was computed at (the return map's, :mod:`symfactor.numeric.precision`);
        ``to_dict()["precision"]``.
    """

    x: tuple
    residual: mpmath.mpf
    iterations: int
    jacobian: object
    eigenvalues: tuple
    det: mpmath.mpf
    stability: str
    symmetric: bool
    dps: int
    coordinates: list = field(default_factory=list)
    R1_eigenvalues: tuple = ()
    R1_jacobian: object = None
    R2_jacobian: object = None
    singular: bool = False
    symmetry_residual: mpmath.mpf | None = None
    R1_residual: mpmath.mpf | None = None
    R2_residual: mpmath.mpf | None = None
    symmetry_note: str = ""
    history: tuple = ()
    tol: mpmath.mpf | None = None
    midstance: tuple | None = None
    apex: tuple | None = None
    precision: Precision | None = None

    def __post_init__(self):
        if self.stability not in _CLASSES:
            raise InvalidParameter("stability", self.stability, f"one of {_CLASSES}")
        if len(self.x) != len(self.eigenvalues):
            raise InvalidParameter("eigenvalues", self.eigenvalues, f"{len(self.x)} eigenvalues for a {len(self.x)}-dim x")

    @property
    def spectral_radius(self):
        return max(abs(v) for v in self.eigenvalues)

    @property
    def eigen_stability(self) -> str:
        """The eigenvalue class (same as :attr:`stability`; kept for callers of the earlier API)."""
        return self.stability

    def to_dict(self) -> dict:
        """JSON-ready dict of the ``fixed-point`` contract; numbers as decimal strings at ``dps``.

        Keys: ``x``, ``coordinates``, ``residual``, ``iterations``, ``eigenvalues`` (``[re, im]``
        pairs), ``det``, ``stability`` (eigenvalue class), ``singular``, ``symmetric``,
        ``symmetry_residual``, ``dps``, ``apex`` (``{"height", "forward_speed"}`` or None),
        ``precision`` (:meth:`Precision.to_dict`: requested and working digits, guards; or None).
        """
        d = self.dps

        def num(v):
            return mpmath.nstr(v, d)

        return {
            "x": [num(v) for v in self.x],
            "coordinates": list(self.coordinates),
            "residual": num(self.residual),
            "iterations": int(self.iterations),
            "eigenvalues": [[num(mpmath.re(v)), num(mpmath.im(v))] for v in self.eigenvalues],
            "det": num(self.det),
            "stability": self.stability,
            "singular": bool(self.singular),
            "symmetric": bool(self.symmetric),
            "symmetry_residual": None if self.symmetry_residual is None else mpmath.nstr(self.symmetry_residual, 5),
            "dps": d,
            "apex": None if self.apex is None else {"height": num(self.apex[0]), "forward_speed": num(self.apex[1])},
            "precision": None if self.precision is None else self.precision.to_dict(),
        }


class NoSymmetricFixedPoint(NoConvergence):
    """The scan of the symmetric stance orbits (footnote 12) found no (or too few) candidates.

    Not a failed iteration: there is no residual to report, so the message states what was
    scanned instead.

    Attributes
    ----------
    scanned : int
        Mid-stance heights evaluated (uniform grid plus adaptive refinement).
    refined : int
        Of these, the points added by the adaptive refinement.
    evaluated : int
        Orbits on the grid whose liftoff state and symmetric-flight condition could be evaluated.
    sign_changes : int
        Sign changes of ``h2(x0, 2 zd0)`` between neighbouring grid orbits.
    found : int
        Valid candidates (first touchdown at ``t = 2 zd0``, on the section).
    earlier_touchdown, off_section : int
        Roots rejected because the toe lands before ``t = 2 zd0``, or with the COM ahead of the
        toe (the leg on the wrong side of the body).
    candidate : int
        The requested candidate index.
    min_abs_h2 : mpf or None
        Smallest ``|h2(x0, 2 zd0)|`` on the grid.
    """

    def __init__(self, policy, report: dict, found: int, candidate: int = 0):
        self.what = "symmetric fixed-point search along the symmetric stance orbits (footnote 12)"
        self.residual = None
        self.tol = None
        self.iterations = None
        self.scanned = report.get("scanned", 0)
        self.refined = report.get("refined", 0)
        self.evaluated = report.get("evaluated", 0)
        self.sign_changes = report.get("brackets", 0)
        self.found = found
        self.candidate = candidate
        self.min_abs_h2 = report.get("min_abs_h2")
        self.off_section = report.get("off_section", 0)
        self.earlier_touchdown = report.get("earlier_touchdown", 0)
        name = policy.name if getattr(policy, "name", None) else policy
        low = "n/a" if self.min_abs_h2 is None else mpmath.nstr(self.min_abs_h2, 6)
        why = "".join(
            [f", {self.earlier_touchdown} rejected for an earlier touchdown" if self.earlier_touchdown else "",
             f", {self.off_section} rejected as off the section: the toe lands behind the body (COM ahead of the "
             "toe, y = sin(phi) > 0), the leg is on the wrong side" if self.off_section else ""])
        head = ("no symmetric fixed point found" if found == 0 else
                f"only {found} symmetric fixed-point candidate{'s' if found != 1 else ''} found, candidate index "
                f"{candidate} requested")
        msg = (f"{head} for policy {name} ({_count(self.scanned, 'mid-stance orbit')} scanned ({self.refined} added "
               f"by the adaptive refinement), {self.evaluated} with "
               f"a liftoff and a flight, {_count(self.sign_changes, 'sign change')} of h2(x0, 2 zd0), {found} with the "
               f"first touchdown at t = 2 zd0 on the section{why}; min |h2(x0, 2 zd0)| on the grid = {low}); give a guess "
               "for a non-symmetric fixed point or change the parameters")
        SymfactorError.__init__(self, msg)


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


# ----------------------------------------------------------------------------- classification
def classify(eigenvalues, det, tol) -> tuple[str, bool]:
    """Eigenvalue class and singularity of a fixed point.

    Returns ``(stability, singular)``: ``stability`` is ``"asymptotically stable"`` (all
    ``|lambda| < 1 - tol``), ``"unstable"`` (some ``|lambda| > 1 + tol``) or ``"neutral"``
    (max ``|lambda| = 1`` within ``tol``); ``singular`` is ``|det| <= tol``, a property of its own
    (a singular fixed point has an eigenvalue 0 and can be of any class).
    """
    rho = max(abs(v) for v in eigenvalues)
    if rho > 1 + tol:
        eig = "unstable"
    elif rho < 1 - tol:
        eig = "asymptotically stable"
    else:
        eig = "neutral"
    return eig, bool(abs(det) <= tol)


# ----------------------------------------------------------------------------- family of symmetric orbits
class _Family:
    """Symmetric stance orbits through Fix G_hat, parametrised by mid-stance values."""

    def __init__(self, model: SlipModel, policy, dps: int):
        self.model = model
        self.cp = compile_policy(model, policy)
        self.dps = dps
        self.n = len(model.reduced)
        #: the family's parameters (z_m[, thetad_m]) and their places in the full state
        self.family = model.symmetric_family
        self._family_index = [model.state.index(c) for c in self.family]
        self._family_masses = tuple((k, m) for k, c in enumerate(self.family)
                                    for v, m in zip(model.velocities, model.masses) if v == c)
        #: zeros for the parameters besides z_m (the default of :meth:`midstance_state`)
        self.zeros = (mpmath.mpf(0),) * (len(self.family) - 1)
        self._iyd = model.state.index(model.velocities[0])
        self.izd = model.reduced_pairs[0][1]
        V = model.V
        self._V = sp.lambdify((Y_SYM, Z_SYM, TH_SYM), V, modules="mpmath")
        from . import stance  # noqa: PLC0415

        self._stance = stance
        self._t_max = stance.default_t_max(model)
        self._memo: dict = {}
        self._float_memo: dict = {}

    def liftoff_float(self, zm, *extra):
        """Reduced liftoff state of the symmetric orbit by the float64 compiled core
        (:func:`symfactor.numeric.fast.stance_float64`, the same stance tapes), as mpf, or None
        if there is none (memoised).  Used only to locate brackets and roots."""
        from .fast import stance_float64  # noqa: PLC0415  (numba: loaded only by a float scan)

        key = (float(zm), *(float(v) for v in extra))
        if key not in self._float_memo:
            xh, lo = self.midstance_state(zm, *extra), None
            if xh is not None:
                try:
                    _t, X, _ = stance_float64(self.model, [float(v) for v in xh], t_max=float(self._t_max))
                    lo = tuple(mpmath.mpf(float(X[i])) for i in self.model.reduced_index)
                except SymfactorError:
                    pass
            self._float_memo[key] = lo
        return self._float_memo[key]

    def midstance_state(self, zm, *extra):
        """Full mid-stance state of the family member ``(z_m, *extra)`` (the parameters besides
        ``z_m`` default to 0), or None when ``ydot^2 <= 0``."""
        E0 = mp_const(self.model.E0)
        zero = mpmath.mpf(0)
        prm = (zm, *extra, *self.zeros[len(extra):])
        yd2 = 2 * (E0 - zm - self._V(zero, zm, zero))
        for k, m in self._family_masses:
            yd2 -= mp_const(m) * prm[k] ** 2
        if not yd2 > 0:
            return None
        full = [zero] * self.model.state_dim
        for i, p in zip(self._family_index, prm):
            full[i] = p
        full[self._iyd] = mpmath.sqrt(yd2)
        return tuple(full)

    def liftoff(self, zm, *extra):
        """Reduced liftoff state of the symmetric orbit, or None if there is none (memoised)."""
        key = (*(mpmath.nstr(v, self.dps + 5) for v in (zm, *extra)), mp.prec)
        if key not in self._memo:
            self._memo[key] = self._liftoff(zm, extra)
        return self._memo[key]

    def _liftoff(self, zm, extra):
        xh = self.midstance_state(zm, *extra)
        if xh is None:
            return None
        try:
            st = self._stance.integrate_stance(self.model, xh, dps=self.dps, t_max=self._t_max)
        except SymfactorError:
            return None
        X = st.x
        return tuple(X[i] for i in self.model.reduced_index)

    def conditions(self, lo):
        """Symmetric-flight conditions at a liftoff state: h2(lo, 2 zd0) [, theta0 + thetad0 zd0]."""
        zd0 = lo[self.izd]
        if not zd0 > 0:
            return None
        try:
            g1 = h2(self.cp, lo, 2 * zd0)
        except SymfactorError:
            return None
        return (g1, *(lo[ip] + lo[iv] * zd0 for ip, iv in self.model.reduced_pairs[1:]))

    def z_range(self):
        """Interval of mid-stance heights with ydot^2 > 0 (the other parameters 0; scanned on a grid)."""
        lowest = next((zm for zm in self._z_grid() if self.midstance_state(zm) is not None), None)
        if lowest is None:
            return None
        return lowest, mpmath.mpf(399) / 400

    @staticmethod
    def _z_grid():
        return [mpmath.mpf(i) / 400 for i in range(1, 400)]

    def min_midstance_energy(self):
        """``min z_m + V(0, z_m, 0)`` over ``0 < z_m < 1``: ``E0`` must exceed it.

        Grid minimum of :meth:`z_range`, refined by golden-section search on the neighbouring
        grid cells (the potential is smooth in ``z_m``; a minimum at the grid's end stays there).
        """
        zero = mpmath.mpf(0)

        def e(zm):
            return zm + self._V(zero, zm, zero)

        grid = self._z_grid()
        i = min(range(len(grid)), key=lambda j: e(grid[j]))
        a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
        r = (mpmath.sqrt(5) - 1) / 2
        c, d = b - r * (b - a), a + r * (b - a)
        for _ in range(100):
            if b - a <= mpmath.mpf(10) ** (-(mp.dps // 2)):
                break
            if e(c) < e(d):
                b, d = d, c
                c = b - r * (b - a)
            else:
                a, c = c, d
                d = a + r * (b - a)
        return min(e(grid[i]), e((a + b) / 2))


def _fd_jacobian(F, x, Fx, h):
    """Difference Jacobian of ``F`` at ``x``: columns ``(F(x) - F(x - h e_j)) / h`` (an ``mpmath.matrix``,
    ``len(Fx)`` rows), or None when ``F`` is undefined at a shifted point."""
    B = mpmath.matrix(len(Fx), len(x))
    for j in range(len(x)):
        Fj = F(tuple(v - h if i == j else v for i, v in enumerate(x)))
        if Fj is None:
            return None
        for i in range(len(Fx)):
            B[i, j] = (Fx[i] - Fj[i]) / h
    return B


def _broyden(F, x, Fx, B, tol, steps: int):
    """Quasi-Newton on ``F(x) = 0`` with Broyden's (good) rank-one update of the Jacobian estimate ``B``.

    Starts at ``x`` with ``Fx = F(x)``; ``F`` returns a sequence or None (undefined there).  Stops
    when every ``|F_i| <= tol``, after ``steps`` steps, where ``F`` is undefined or ``B`` is
    singular.  With one unknown this is the secant method; with none, ``F`` is the empty
    sequence and meets ``tol`` at once.  Returns ``(x, F(x), converged)`` of the last iterate
    (``F(x)`` None when undefined there).
    """
    x = tuple(x)
    for _ in range(steps):
        if Fx is None or all(abs(v) <= tol for v in Fx):
            break
        try:
            s = mpmath.lu_solve(B, mpmath.matrix(list(Fx)))
        except ZeroDivisionError:
            break
        xn = tuple(x[i] - s[i] for i in range(len(x)))
        Fn = F(xn)
        if Fn is not None:
            dF = [Fn[i] - Fx[i] for i in range(len(Fx))]
            ss = sum(v * v for v in s)
            if not ss > 0:
                break
            for i in range(len(Fx)):  # B += (dF - B dx) dx^T / |dx|^2, dx = -s
                r = dF[i] + sum(B[i, j] * s[j] for j in range(len(x)))
                for j in range(len(x)):
                    B[i, j] -= r * s[j] / ss
        x, Fx = xn, Fn
    ok = Fx is not None and all(abs(v) <= tol for v in Fx)
    return x, Fx, ok


def _secant_bisect(f, a, b, fa, fb, tol, max_iter=80):
    """Illinois (regula falsi) on a sign-change bracket to ``tol`` in ``x`` and ``f``; f may return None."""
    br = illinois(f, a, b, fa, fb, xtol=tol, ftol=tol, max_iter=max_iter)
    return None if br is None else br.root


def check_points(points, name: str = "points") -> int:
    """Refuse a scan grid size outside ``[POINTS_MIN, POINTS_MAX]``."""
    if isinstance(points, bool) or not isinstance(points, int) or not POINTS_MIN <= points <= POINTS_MAX:
        raise InvalidParameter(name, points, f"an integer number of scan points between {POINTS_MIN} and {POINTS_MAX}")
    return points


def check_refine(refine, name: str = "refine") -> int:
    """Refuse an adaptive refinement depth outside ``[0, REFINE_MAX]``."""
    if isinstance(refine, bool) or not isinstance(refine, int) or not 0 <= refine <= REFINE_MAX:
        raise InvalidParameter(name, refine, f"an integer refinement depth between 0 and {REFINE_MAX}")
    return refine


def _adaptive_brackets(g, grid, value, depth_max: int, budget: int, stats: dict):
    """Sign-change brackets of ``g`` on ``grid`` (decreasing), refined where roots may hide.

    ``value(i)`` is ``g(grid[i])``, memoised by the caller and asked for lazily: a cell needs
    only its own ends and its neighbours' (for ``L``), so a caller that stops after the first
    brackets never evaluates the rest of the grid.  The brackets and their order are those of
    an eager scan: every decision about a cell uses the same values either way.

    A cell ``[a, b]`` (width ``h``) whose end values have the same sign is bisected when
    ``|g(a)| + |g(b)| <= L h``: a Lipschitz-``L`` function must come at least that close to zero
    between its ends to cross it twice.  ``L`` is twice the largest secant slope of the cell
    and its two neighbours on the uniform grid, updated with the slopes of the halves.  A cell
    with exactly one end undefined (the edge of the family's domain) is bisected too.  Depth is
    at most ``depth_max``; at most ``budget`` extra evaluations are spent (cells are visited from
    the highest mid-stance height down).  Yields ``(a, g(a), b, g(b))`` in that order.
    """
    slopes: dict = {}

    def slope(i):
        if i not in slopes:
            slopes[i] = None
            if 0 <= i < len(grid) - 1 and value(i) is not None and value(i + 1) is not None:
                width = abs(grid[i + 1] - grid[i])
                slopes[i] = abs(value(i + 1) - value(i)) / width if width else None
        return slopes[i]

    def global_L():  # needed only by a cell without a neighbouring slope: then the whole grid is evaluated
        known = [v for v in (slope(i) for i in range(len(grid) - 1)) if v is not None]
        return 2 * max(known) if known else mpmath.mpf(0)

    def walk(a, fa, b, fb, L, depth):
        if fa is None and fb is None:
            return
        if fa is not None and fb is not None:
            if (fa > 0) != (fb > 0):
                yield a, fa, b, fb
                return
            if not abs(fa) + abs(fb) <= L * abs(b - a):
                return
        if depth >= depth_max or stats["refined"] >= budget:
            return
        m = (a + b) / 2
        fm = g(m)
        stats["refined"] += 1
        if fm is not None:
            half = abs(b - a) / 2
            for f in (fa, fb):
                if f is not None:
                    L = max(L, 2 * abs(fm - f) / half)
        yield from walk(a, fa, m, fm, L, depth + 1)
        yield from walk(m, fm, b, fb, L, depth + 1)

    for i in range(len(grid) - 1):
        if value(i) is None and value(i + 1) is None:
            continue  # no orbit at either end: walk() would yield nothing, whatever L
        near = [v for v in (slope(j) for j in range(max(i - 1, 0), min(i + 2, len(grid) - 1))) if v is not None]
        L = 2 * max(near) if near else global_L()
        yield from walk(grid[i], value(i), grid[i + 1], value(i + 1), L, 0)


def symmetric_candidates(model: SlipModel, policy, *, points: int = 40, dps: int = SCAN_DPS, limit: int | None = None,
                         report: dict | None = None, refine: int = 6, budget: int | None = None, progress=None,
                         locate: str = "mpfr"):
    """Candidate symmetric fixed points from the family of symmetric stance orbits.

    Scans the mid-stance height ``z_m`` (for 3DoF solving the apex-pitch condition for
    ``thetad_m`` at each ``z_m``), brackets the sign changes of ``g(z_m) = h2(x0, 2 zd0)`` and
    solves them at ``dps`` digits.  Each candidate is kept only if the FIRST touchdown of its
    liftoff state is at ``t = 2 zd0`` (the policy might hit the ground earlier) on the section
    (COM behind the toe).

    The scan is adaptive (see :func:`_adaptive_brackets`): a uniform grid of ``points`` heights,
    then cells where ``g`` could cross zero twice unseen (``|g_a| + |g_b| <= L h``, ``L`` a local
    Lipschitz estimate) are bisected up to ``refine`` levels, with at most ``budget`` extra
    evaluations (default ``4 * points``).  ``refine=0`` is the plain uniform grid.  Brackets are
    walked from the highest mid-stance height down; with ``limit`` the walk stops after that many
    valid candidates.  ``report`` (a dict), if given, receives ``min_abs_h2`` (smallest
    ``|g|`` seen), ``scanned`` (heights evaluated), ``refined`` (of these, added by the
    refinement), ``evaluated`` (heights with a liftoff and a flight) and ``brackets`` (sign
    changes), ``earlier_touchdown`` and ``off_section`` (roots rejected because the toe lands
    before ``t = 2 zd0``, or with the COM ahead of the toe: the leg on the wrong side).

    Parameters
    ----------
    points : int
        Uniform grid size, ``POINTS_MIN <= points <= POINTS_MAX``.
    refine : int
        Deepest bisection, ``0 <= refine <= REFINE_MAX``.
    budget : int, optional
        Extra evaluations allowed by the refinement (``0 <= budget <= 64 * POINTS_MAX``).
    progress : callable, optional
        Called as ``progress(done, at_most)`` after each scanned orbit (``at_most = points + budget``).
    locate : {"mpfr", "float64"}
        Arithmetic of the grid and refinement orbits, which only locate brackets: ``"mpfr"`` at
        ``dps`` digits, ``"float64"`` on the compiled double-precision core
        (:func:`symfactor.numeric.fast.stance_float64`; its values agree with MPFR's to about
        ``1e-12``, so the same cells are refined and bracketed).  With ``"mpfr"`` each bracket's
        ends are re-evaluated and its root solved at ``dps`` digits; with ``"float64"`` the root
        is solved on the float64 core and then finished at ``dps`` digits by quasi-Newton steps on
        all the family's parameters and conditions, to ``10^-(dps - 3)`` (one or two MPFR orbits,
        and a candidate the polish needs one Newton step fewer for); if that fails, as with
        ``"mpfr"``.  ``"float64"`` pays when the float64 core of the model is compiled anyway (numba: about 1.4 s to load from the cache,
        15-25 s to compile into an empty one) and the scan is long (the 3DoF pitch solve costs
        several stance orbits per height).

    Returns
    -------
    list of (x_touchdown, midstance_parameters), sorted by decreasing mid-stance height.

    Raises
    ------
    InvalidParameter
        Bad ``points``, ``refine``, ``budget``, ``limit``, ``locate`` or ``dps``, or ``E0`` too low
        for any symmetric stance orbit (``ydot^2 < 0`` at every mid-stance height).
    """
    check_points(points)
    check_refine(refine)
    check_dps(dps)
    if budget is None:
        budget = 4 * points
    if isinstance(budget, bool) or not isinstance(budget, int) or not 0 <= budget <= 64 * POINTS_MAX:
        raise InvalidParameter("budget", budget, f"an integer number of evaluations between 0 and {64 * POINTS_MAX}")
    if limit is not None and (isinstance(limit, bool) or not isinstance(limit, int) or limit < 1):
        raise InvalidParameter("limit", limit, "None or a positive integer number of candidates")
    if locate not in ("float64", "mpfr"):
        raise InvalidParameter("locate", locate, "'float64' or 'mpfr' (the arithmetic of the locating scan)")
    fam = _Family(model, policy, dps)
    out = []
    with mp.workdps(dps):
        tol = mpmath.mpf(10) ** (-(dps - SCAN_TOL_GUARD))
        tol_finish = mpmath.mpf(10) ** (-(dps - _FINISH_GUARD))
        rng = fam.z_range()
        if rng is None:
            e_min = fam.min_midstance_energy()
            if mp_const(model.E0) > e_min:  # a sliver of orbits between the grid points only
                if report is not None:
                    report.update(scanned=0, refined=0, evaluated=0, brackets=0, min_abs_h2=None)
                return []
            raise InvalidParameter(
                "E0", model.E0,
                f"E0 > {mpmath.nstr(e_min, 8)}, the least potential energy z_m + V at mid-stance (y = 0, zd = 0) "
                "over 0 < z_m < 1: with less energy the fore-aft speed ydot^2 = 2 (E0 - z_m - V) is negative at "
                "every mid-stance height, so there is no symmetric stance orbit (footnote 12) and no symmetric "
                "fixed point")
        lo_z, hi_z = rng

        # the parameters besides z_m (thetad_m in 3DoF, none in 2DoF) solve their apex conditions
        cache = {}
        pairs = model.reduced_pairs[1:]  # each extra parameter's position and rate: theta0 + thetad0 zd0 = 0

        def extras_for(zm, steps=_EXTRA_STEPS, lift=fam.liftoff, tol=tol):
            """Solve the apex conditions ``q0 + qd0 zd0 = 0`` of the parameters besides ``z_m`` on the
            liftoffs ``lift`` (quasi-Newton from ``0.05`` with a difference Jacobian towards 0: the
            conditions are nearly linear; with one parameter the secant method); ``()`` when there
            are none.  With ``steps < _EXTRA_STEPS`` (the coarse grid solve) the last iterate is
            accepted unconverged; None when there is no solution."""
            key = (mpmath.nstr(zm, dps), steps, lift == fam.liftoff, tol)
            if key in cache:
                return cache[key]

            def apex(prm):
                lo = lift(zm, *prm)
                if lo is None or not lo[fam.izd] > 0:
                    return None
                return [lo[ip] + lo[iv] * lo[fam.izd] for ip, iv in pairs]

            h = mpmath.mpf("0.05")
            x = tuple(h for _ in fam.zeros)
            Fx = apex(x)
            B = None if Fx is None else _fd_jacobian(apex, x, Fx, h)
            sol = None
            if B is not None:
                x, Fx, ok = _broyden(apex, x, Fx, B, tol, steps)
                if Fx is not None and (steps < _EXTRA_STEPS or ok):
                    sol = x
            cache[key] = sol
            return sol

        def g_scan(zm, steps=_EXTRA_STEPS, lift=fam.liftoff, tol=tol):
            thd = extras_for(zm, steps, lift, tol)
            if thd is None:
                return None
            lo = lift(zm, *thd)
            if lo is None:
                return None
            c = fam.conditions(lo)
            return None if c is None else c[0]

        def g(zm):
            return g_scan(zm)

        def params_of(zm):
            thd = extras_for(zm)
            return None if thd is None else (zm, *thd)

        # the grid uses a coarse pitch solve (2 secant steps) for 3DoF; brackets are refined fully.
        # The grid only locates brackets: with locate="float64" its liftoffs run on the float64
        # core (g agrees with MPFR's to ~1e-12; every bracket's ends are then re-evaluated and its
        # root solved at dps digits, as before)
        lift0 = fam.liftoff_float if locate == "float64" else fam.liftoff
        g0 = (lambda zm: g_scan(zm, 2, lift0))
        seen = []

        count = [0]

        def g_grid(zm):
            v = g0(zm)
            if v is not None:
                seen.append(abs(v))
            count[0] += 1
            if progress is not None:
                progress(count[0], points + budget)
            return v

        def all_conditions(prm, lift):
            lo = lift(*prm)
            c = None if lo is None else fam.conditions(lo)
            return None if c is None else list(c)

        def root_from_float(a, b):
            """The family member with every symmetric-flight condition at most ``tol_finish`` at ``dps``
            digits, located in the bracket ``[a, b]`` on the float64 core (full extra-parameter solve at
            both ends and the root, to ``_FLOAT_TOL``), then finished by a quasi-Newton iteration
            in MPFR on all the family's parameters and conditions (from the float64 root with its
            float64 difference Jacobian: a step or two).  None when any stage fails or the root
            leaves the bracket: the caller then solves the bracket in MPFR from its ends."""
            gf = (lambda zm: g_scan(zm, _EXTRA_STEPS, lift0, _FLOAT_TOL))
            ga, gb = gf(a), gf(b)
            if ga is None or gb is None or (ga > 0) == (gb > 0):
                return None
            zf = _secant_bisect(gf, a, b, ga, gb, _FLOAT_TOL)
            ef = None if zf is None else extras_for(zf, _EXTRA_STEPS, lift0, _FLOAT_TOL)
            if ef is None:
                return None
            x0 = (zf, *ef)
            Ff = all_conditions(x0, lift0)
            B = None if Ff is None else _fd_jacobian(lambda v: all_conditions(v, lift0), x0, Ff, _FLOAT_STEP)
            if B is None:
                return None
            mp_cond = (lambda v: all_conditions(v, fam.liftoff))
            x, _Fx, ok = _broyden(mp_cond, x0, mp_cond(x0), B, tol_finish, _FINISH_STEPS)
            return x if ok and min(a, b) <= x[0] <= max(a, b) else None

        grid = [hi_z - (hi_z - lo_z) * mpmath.mpf(i) / (points - 1) for i in range(points)]
        values: dict = {}

        def value(i):  # the grid is evaluated lazily, from the top: a limited scan stops early
            if i not in values:
                values[i] = g_grid(grid[i])
            return values[i]

        stats = {"refined": 0}
        brackets = 0
        rejected = {"earlier_touchdown": 0, "off_section": 0}
        for a, fa, b, fb in _adaptive_brackets(g_grid, grid, value, refine, budget, stats):
            if limit is not None and len(out) >= limit:
                break
            brackets += 1
            prm = root_from_float(a, b) if locate == "float64" else None
            if prm is None:  # the bracket solved at dps digits from its ends
                fa, fb = g(a), g(b)  # the full pitch solve at the ends (the same values in 2DoF)
                if fa is None or fb is None or (fa > 0) == (fb > 0):
                    continue
                zm = _secant_bisect(g, a, b, fa, fb, tol)
                if zm is None:
                    continue
                prm = params_of(zm)
            lo = None if prm is None else fam.liftoff(*prm)
            if lo is None:
                continue
            zd0 = lo[fam.izd]
            try:
                fl = touchdown(model, fam.cp, lo, dps=dps)
            except SymfactorError:
                continue
            if abs(fl.t - 2 * zd0) > mpmath.mpf(10) ** (-(dps // 2)):
                rejected["earlier_touchdown"] += 1
                continue
            if not fl.on_section:
                rejected["off_section"] += 1
                continue
            x = tuple(v if s == 1 else -v for v, s in zip(lo, model.G_signs))
            out.append((x, prm))
            if limit is not None and len(out) >= limit:
                break  # the rest of the grid is never evaluated
        if report is not None:
            report.update(min_abs_h2=min(seen) if seen else None, evaluated=len(seen), brackets=brackets,
                          scanned=count[0], refined=stats["refined"], **rejected)
    out.sort(key=lambda c: -c[1][0])
    return out


# ----------------------------------------------------------------------------- Newton
def _newton(rm: ReturnMap, x, tol, max_iter, residual_hint=None):
    """Damped Newton on R(x) - x with the precision ladder of :func:`symfactor.numeric.newton.newton`;
    returns (x, res, iterations, history, R result).  ``residual_hint``: see ``newton``.

    The last evaluations, and the returned residual and Jacobian, are always at the full working
    precision of ``rm``.
    """
    n = rm.n
    eye = mpmath.eye(n)
    maps = {rm.dps: rm}

    def at(p):
        if p not in maps:
            maps[p] = ReturnMap(rm.model, rm.compiled, dps=p)
        return maps[p]

    def evaluate(p, xx):
        with mp.workdps(at(p).precision.working_dps):
            rr = at(p).R(xx, jacobian=True)
            FF = [rr.x[i] - xx[i] for i in range(n)]
        return FF, rr.jacobian - eye, rr

    nr = newton(evaluate, x, dps=rm.dps, tol=tol, max_iter=max_iter, singular="D R - I is singular (an eigenvalue 1)",
                residual_hint=residual_hint)
    return nr.x, nr.residual, nr.iterations, nr.history, nr.evaluation


def _check_tol(tol):
    """``tol`` as a positive mpf below 1 (None: default), or InvalidParameter('tol')."""
    if tol is None:
        return None
    if isinstance(tol, bool):
        raise InvalidParameter("tol", tol, "a real number 0 < tol < 1 (e.g. '1e-25')")
    try:
        v = mpmath.mpf(tol) if isinstance(tol, (str, int, float, mpmath.mpf)) else mpmath.mpf(exact_constant(tol, "tol"))
    except (TypeError, ValueError, SymfactorError):
        raise InvalidParameter("tol", tol, "a real number 0 < tol < 1 (e.g. '1e-25')") from None
    if not (mpmath.isfinite(v) and 0 < v < 1):
        raise InvalidParameter("tol", tol, "a real number 0 < tol < 1 (e.g. '1e-25')")
    return v


def _check_int(value, name: str, lo: int, hi: int, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise InvalidParameter(name, value, f"an integer {what} between {lo} and {hi}")
    return value


def _gait_apex(rm: ReturnMap, r1):
    """``(z_LO + zd_LO^2 / 2, ydot_LO)`` from the liftoff state of ``R1`` (None if ``zd_LO <= 0``)."""
    full = r1.stance.x  # (y, z, [theta,] yd, zd, [thetad]) at liftoff
    zl = full[1]
    k = len(full) // 2  # velocities (yd, zd, ...) follow the positions (y, z, ...)
    yd, zd = full[k], full[k + 1]
    if not zd > 0:
        return None
    return (zl + zd * zd / 2, yd)


def _quality(rm: ReturnMap, x, res, it, hist, r, dps, tol, tol_v, midstance, coordinates) -> FixedPoint:
    """The :class:`FixedPoint` of a converged Newton run: eigenvalues, class, symmetry, apex."""
    n = rm.n
    J = r.jacobian
    E, _ = mpmath.eig(J)
    det = mpmath.det(J)
    r1 = r.factors[0]  # R1(x_bar) with its Jacobian, from the last Newton evaluation
    res1 = max(abs(r1.x[i] - x[i]) for i in range(n))
    res2, J2, note = None, None, ""
    try:  # R2(x_bar) may be undefined (toe below ground at G x_bar): then x_bar is not symmetric
        r2 = rm.R2(x, jacobian=True)
        res2 = max(abs(r2.x[i] - x[i]) for i in range(n))
        J2 = r2.jacobian
    except SymfactorError as exc:
        note = f"R2(x) is undefined: {exc}"
    sym_res = res1 if res2 is None else max(res1, res2)
    tol_sym = mpmath.mpf(10) ** (-(dps - 5)) if tol is None else max(tol_v * 10**5, mpmath.mpf(10) ** (-(dps - 5)))
    E1, _ = mpmath.eig(r1.jacobian)
    tol_class = mpmath.mpf(10) ** (-max(dps - 5, 5))
    stability, singular = classify(E, det, tol_class)
    return FixedPoint(
        x=tuple(x), residual=res, iterations=it, jacobian=J, eigenvalues=tuple(E), det=det,
        stability=stability, symmetric=bool(res2 is not None and sym_res <= tol_sym), dps=dps,
        coordinates=list(coordinates), R1_eigenvalues=tuple(E1), R1_jacobian=r1.jacobian,
        R2_jacobian=J2, singular=singular, symmetry_residual=sym_res, R1_residual=res1, R2_residual=res2,
        symmetry_note=note, history=hist, tol=tol_v, midstance=midstance, apex=_gait_apex(rm, r1), precision=rm.precision,
    )


def _check_common(dps, tol, max_iter, points, refine):
    check_dps(dps)
    _check_int(max_iter, "max_iter", 1, MAX_ITER_MAX, "Newton iteration limit")
    check_points(points)
    check_refine(refine)
    return _check_tol(tol)


def _scan_tolerance(dps: int):
    """The tolerance :func:`symmetric_candidates` solves its conditions to at ``min(SCAN_DPS, dps)``
    digits: a scan candidate's expected residual, the Newton ladder's ``residual_hint``."""
    return mpmath.mpf(10) ** (-(min(SCAN_DPS, dps) - SCAN_TOL_GUARD))


def _polish(rm, model, x, dps, tol, tol_v, max_iter, midstance, residual_hint=None) -> FixedPoint:
    with mp.workdps(rm.precision.working_dps):
        tv = mpmath.mpf(10) ** (-dps) if tol_v is None else tol_v
        x, res, it, hist, r = _newton(rm, x, tv, max_iter, residual_hint)
        if not res <= tv:
            raise NoConvergence("fixed-point Newton on R(x) - x", mpmath.nstr(res, 5), mpmath.nstr(tv, 5), it,
                                "try another --guess or a higher --dps")
        return _quality(rm, x, res, it, hist, r, dps, tol, tv, midstance, model.coordinate_names)


def find_fixed_point(model: SlipModel, policy, *, guess=None, dps: int = 30, tol=None, max_iter: int = 30,
                     candidate: int = 0, points: int = 40, refine: int = 6, progress=None,
                     locate: str = "mpfr") -> FixedPoint:
    """Symmetric fixed point of ``R = R2 o R1`` by structure-based guess and full Newton.

    Parameters
    ----------
    model : SlipModel
    policy : Policy or CallablePolicy
    guess : sequence, optional
        Reduced touchdown state to start Newton from; without it the family of symmetric stance
        orbits (footnote 12) is scanned for candidates.  A guess may converge to a non-symmetric
        fixed point: ``symmetric`` is then False (never an error).
    dps : int
        Working precision (``DPS_MIN``..``DPS_MAX`` of :mod:`symfactor.numeric._util`).
    tol : mpf, str, int or float, optional
        Accepted residual ``|R(x) - x|_inf``, a real number in ``(0, 1)``; default ``10**(-dps)``.
    max_iter : int
        Newton iteration limit, ``1..MAX_ITER_MAX`` (200).
    candidate : int
        Which scan candidate to polish (sorted by decreasing mid-stance height), ``0..points``.
    points : int
        Uniform scan grid size, ``POINTS_MIN..POINTS_MAX`` (3..2000).
    refine : int
        Depth of the adaptive scan refinement, ``0..REFINE_MAX`` (0: uniform grid only).
    progress : callable, optional
        ``progress(done, at_most)`` after each scanned orbit (see :func:`symmetric_candidates`).
    locate : {"mpfr", "float64"}
        Arithmetic of the scan's locating orbits (see :func:`symmetric_candidates`).

    Returns
    -------
    FixedPoint

    Raises
    ------
    NoSymmetricFixedPoint
        (a NoConvergence) The scan found no candidate (or fewer than ``candidate + 1``); the
        message says how many orbits were scanned and how many sign changes were seen.
    NoConvergence
        Newton did not reach ``tol`` (residual and tol in the message).
    InvalidParameter
        Bad input, or (without ``guess``) ``E0`` too low for any symmetric stance orbit.
    InvalidState, EnergyTooLow
        A guess off the section or with too little energy.

    References
    ----------
    Footnote 12, eqs. (24), (35), (50) and Appendix C of Altendorfer, Koditschek, Holmes (2004).
    """
    tol_v = _check_common(dps, tol, max_iter, points, refine)
    _check_int(candidate, "candidate", 0, points, "candidate index")
    rm = ReturnMap(model, policy, dps=dps)
    midstance = None
    with mp.workdps(rm.precision.working_dps):
        if guess is None:
            info: dict = {}
            cands = symmetric_candidates(model, policy, points=points, dps=min(SCAN_DPS, dps), limit=candidate + 1,
                                         report=info, refine=refine, progress=progress, locate=locate)
            if len(cands) <= candidate:
                raise NoSymmetricFixedPoint(policy, info, len(cands), candidate)
            x, midstance = cands[candidate]
            hint = _scan_tolerance(dps)
        else:
            x, hint = to_mpf_vector(guess, rm.n, "guess"), None
        return _polish(rm, model, x, dps, tol, tol_v, max_iter, midstance, hint)


def find_fixed_points(model: SlipModel, policy, *, dps: int = 30, tol=None, max_iter: int = 30, points: int = 40,
                      refine: int = 6, report: dict | None = None, progress=None) -> tuple[list, list]:
    """Every symmetric fixed point the (adaptive) scan of the symmetric stance orbits finds.

    Each candidate of :func:`symmetric_candidates` is polished by Newton; fixed points that agree
    to ``10**-(dps//2)`` are kept once.  Parameters as :func:`find_fixed_point`.

    Returns
    -------
    (fixed_points, failures)
        ``fixed_points``: list of FixedPoint by decreasing mid-stance height; ``failures``: one
        string per candidate whose polish failed (its scan point and the error).

    Raises
    ------
    NoSymmetricFixedPoint
        The scan found no candidate.
    InvalidParameter
        Bad input, or ``E0`` too low for any symmetric stance orbit.
    """
    tol_v = _check_common(dps, tol, max_iter, points, refine)
    rm = ReturnMap(model, policy, dps=dps)
    info = {} if report is None else report
    with mp.workdps(rm.precision.working_dps):
        cands = symmetric_candidates(model, policy, points=points, dps=min(SCAN_DPS, dps), report=info, refine=refine,
                                     progress=progress)
        if not cands:
            raise NoSymmetricFixedPoint(policy, info, 0, 0)
        out, failures = [], []
        same = mpmath.mpf(10) ** (-(dps // 2))
        for i, (x, mid) in enumerate(cands):
            try:
                fp = _polish(rm, model, x, dps, tol, tol_v, max_iter, mid, _scan_tolerance(dps))
            except SymfactorError as exc:
                failures.append(f"candidate {i} (scan point {fmt_vector(x)}): {type(exc).__name__}: {exc}")
                continue
            if any(max(abs(a - b) for a, b in zip(fp.x, q.x)) <= same for q in out):
                continue
            out.append(fp)
        return out, failures


# ----------------------------------------------------------------------------- continuation
def _with_param(model: SlipModel, policy, param: str, value):
    value = exact_constant(value, param)
    if isinstance(policy, Policy) and (param in policy.params or param in {s.name for s in policy.parameter_symbols}):
        return model, policy.with_params(**{param: value})
    if param in model.params:
        p = dict(model.params)
        p[param] = value
        return SlipModel(model.dof, model.V_r, model.V_p, p, model.name), policy
    raise InvalidParameter("param", param, "a parameter of the policy or of the model "
                           f"(policy: {sorted(getattr(policy, 'params', {}))}, model: {sorted(model.params)})")


def continuation(model: SlipModel, policy, param: str, values, *, guess=None, dps: int = 30, tol=None,
                 max_iter: int = 30, points: int = 40, refine: int = 6) -> list:
    """Fixed points along a parameter (e.g. ``k`` of (49) or ``E0``), each from the previous one.

    The first point uses ``guess`` (or the structural scan); each later Newton starts at the
    previous fixed point, falling back to the scan if that fails.

    Parameters
    ----------
    values : iterable
        At most ``CONTINUATION_MAX`` parameter values, each kept exact: strings through the
        whitelist parser (``"3.3"`` -> ``33/10``, ``"pi/2"``), ints, floats (their decimal repr),
        SymPy numbers.
    guess, dps, tol, max_iter, points, refine
        As :func:`find_fixed_point`.

    Returns
    -------
    list of (value, FixedPoint)

    Raises
    ------
    InvalidParameter
        ``param`` names no parameter of the policy or model, a value is not a real constant, or
        ``values`` is not an iterable of at most ``CONTINUATION_MAX`` values.
    """
    if not isinstance(param, str):
        raise InvalidParameter("param", param, "the name (a string) of a parameter of the policy or of the model")
    if isinstance(values, (str, bytes)):
        raise InvalidParameter("values", values, "an iterable of parameter values (e.g. a list), not one string")
    try:
        it = iter(values)
    except TypeError:
        raise InvalidParameter("values", values, "an iterable of parameter values") from None
    vals = []
    for v in it:
        if len(vals) >= CONTINUATION_MAX:
            raise InvalidParameter("values", f"more than {CONTINUATION_MAX} values",
                                   f"at most {CONTINUATION_MAX} parameter values per continuation")
        vals.append(v)
    _check_common(dps, tol, max_iter, points, refine)
    kw = dict(dps=dps, tol=tol, max_iter=max_iter, points=points, refine=refine)
    out = []
    prev = guess
    for v in vals:
        m, p = _with_param(model, policy, param, v)
        try:
            fp = find_fixed_point(m, p, guess=prev, **kw)
        except NoConvergence:
            if prev is None:
                raise
            fp = find_fixed_point(m, p, guess=None, **kw)
        out.append((v, fp))
        prev = fp.x
    return out
