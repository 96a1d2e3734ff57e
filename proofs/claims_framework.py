"""Claims of Section 2 (hybrid-system framework): Theorems 1-4, Lemmas 1-3, Definitions 1-3,
eqs. (7), (8), (9)-(10), (11), (12).

The theorems are about *general* hybrid systems, so besides the SLIP instances (checked in
:mod:`claims_slip`, :mod:`claims_flight`, :mod:`claims_appendix`) they are checked here on a
system of our own that is not a SLIP: a **threshold oscillator**,

.. math::  \\dot q = p,\\quad \\dot p = -q - c\\,p, \\qquad G = \\mathrm{diag}(1, -1),

with the threshold function (a clock-and-position threshold, structurally like (19))

.. math::  h_k(x_0, t) = q(t) + k\\,q_0 - (c_0 + c_1 t),

and the time-reversed flow map :math:`S = G\\circ F`, :math:`F(x_0) = f^{t(x_0)}(x_0)`,
:math:`t(x_0) = \\min_{t>0}\\{h_k(x_0,t)=0\\}`.  For ``c = 0`` the field is reversible, and for
``k = 1`` the threshold satisfies Lemma 2 (derived symbolically below), so Theorem 4 predicts
``|det DS| = 1`` at fixed points.  Negative controls break one hypothesis each, and there the
conclusion is *refuted* (the claims declare ``expected_refuted=True``): ``k != 1`` (Lemma 2 fails;
controls of Lemmas 1-2 and Theorems 3-4), a shear ``a != 0`` (``qdot = p + a q, pdot = -q - a p``:
still Hamiltonian, but eq. (7) fails; controls of Definition 2 and Lemma 1) and a damping ``c != 0``
(not Hamiltonian, ``det Phi(t) = exp(-c t) != 1``; control of Theorem 1).

Everything about the toy is computed here: closed-form/expm flow, first root of the threshold
(the engine's first-root service on the closed-form flow), exact Jacobian by the implicit-function
theorem, cross-checked against central finite differences at doubled precision.
"""

from __future__ import annotations

import functools
import random
from dataclasses import dataclass

import mpmath
import sympy as sp

from symfactor.symbolic.derivation import identity_holds
from symfactor.symbolic.errors import InvalidParameter, NoConvergence, NoTouchdown

from .registry import ClaimResult, claim, nstr
from .verdict import Verdict

__all__ = ["ThresholdOscillator", "toy", "check_reversibility", "check_lemma2", "check_lemma1",
           "check_theorem2", "check_involution_det", "check_theorem4", "check_lemma3",
           "check_liouville_flow", "nonlinear_involution_det"]


# ============================================================================ the toy system
@functools.cache
def _engine(k: str, damping: str, shear: str, c0: str, c1: str, dps: int):
    """The threshold oscillator's HybridMap, built once per parameters and precision (a pure construction)."""
    from symfactor.numeric.hybrid_map import HybridMap
    from symfactor.symbolic.models.oscillator import threshold_oscillator

    model = threshold_oscillator(k=k, damping=damping, shear=shear, c0=c0, c1=c1)
    return HybridMap(model, dps=dps)


@dataclass(frozen=True)
class ThresholdOscillator:
    """A two-dimensional hybrid system of our own (not a SLIP) for the Section-2 theorems.

    Parameters
    ----------
    k : number
        Threshold gain; ``k = 1`` satisfies Lemma 2.
    damping : number
        ``c`` in ``pdot = -q - a p - c p``; ``0`` makes ``G = diag(1, -1)`` a time-reversal symmetry
        (with ``shear = 0``).
    shear : number
        ``a`` in ``qdot = p + a q, pdot = -q - a p - c p``: Hamiltonian (``H = (q^2 + p^2)/2 + a q p``)
        and volume preserving, but *not* reversible under ``G`` for ``a != 0``.
    c0, c1 : number
        The clock ``c0 + c1 t`` in the threshold.
    q_bar : number
        Fixed-point family parameter used to seed the fixed-point search.
    """

    k: str = "1"
    damping: str = "0"
    shear: str = "0"
    c0: str = "0.6"
    c1: str = "0.5"
    q_bar: str = "0.5"

    def __post_init__(self):
        for name in ("k", "damping", "shear", "c0", "c1", "q_bar"):
            try:
                mpmath.mpf(getattr(self, name))
            except (TypeError, ValueError):
                raise InvalidParameter(name, getattr(self, name), "a real number (decimal string)") from None
        if mpmath.mpf(self.c1) == 0:
            raise InvalidParameter("c1", self.c1, "a non-zero clock rate")

    # -------------------------------------------------------------- dynamics
    def _num(self, name: str):
        """The parameter ``name`` as an mpf at the current precision, parsed once per precision
        (the flows below are evaluated thousands of times by the first-root scans)."""
        memo = self.__dict__.setdefault("_parsed", {})  # not a field: equality and hash are unchanged
        key = (name, mpmath.mp.prec)
        if key not in memo:
            memo[key] = mpmath.mpf(getattr(self, name))
        return memo[key]

    @property
    def A(self):
        key = ("A", mpmath.mp.prec)
        memo = self.__dict__.setdefault("_parsed", {})
        if key not in memo:
            a, c = self._num("shear"), self._num("damping")
            memo[key] = mpmath.matrix([[a, 1], [-1, -a - c]])
        return memo[key]

    def field(self, x):
        A = self.A
        return (A[0, 0] * x[0] + A[0, 1] * x[1], A[1, 0] * x[0] + A[1, 1] * x[1])

    def stm(self, t):
        """State-transition matrix ``exp(A t)`` (the flow is linear)."""
        if self._num("damping") == 0 and self._num("shear") == 0:
            c, s = mpmath.cos(t), mpmath.sin(t)
            return mpmath.matrix([[c, s], [-s, c]])
        # 2 x 2 closed form (Cayley-Hamilton): exp(M) = e^m (C I + S (M - m I)), m = tr M / 2,
        # d^2 = m^2 - det M, C = cosh d, S = sinh(d)/d (cos, sin for d^2 < 0; C = S = 1 at d = 0);
        # the same matrix as mpmath.expm at a fraction of its cost (h is scanned on a fine grid)
        M = self.A * t
        m = (M[0, 0] + M[1, 1]) / 2
        d2 = m * m - (M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0])
        if d2 > 0:
            d = mpmath.sqrt(d2)
            C, S = mpmath.cosh(d), mpmath.sinh(d) / d
        elif d2 < 0:
            d = mpmath.sqrt(-d2)
            C, S = mpmath.cos(d), mpmath.sin(d) / d
        else:
            C, S = mpmath.mpf(1), mpmath.mpf(1)
        e = mpmath.exp(m)
        return mpmath.matrix([[e * (C + S * (M[0, 0] - m)), e * S * M[0, 1]],
                              [e * S * M[1, 0], e * (C + S * (M[1, 1] - m))]])

    def flow(self, x0, t):
        P = self.stm(t)
        return (P[0, 0] * x0[0] + P[0, 1] * x0[1], P[1, 0] * x0[0] + P[1, 1] * x0[1])

    @staticmethod
    def G(x):
        return (x[0], -x[1])

    def h(self, x0, t):
        """Threshold function ``h_k(x0, t) = q(t) + k q0 - c0 - c1 t``."""
        return self.flow(x0, t)[0] + self._num("k") * x0[0] - self._num("c0") - self._num("c1") * t

    def time(self, x0, t_max=12):
        """First root ``t > 0`` of the threshold equation, to working precision, by the engine's one
        first-root service (:func:`symfactor.numeric.first_root.first_root`) on the closed-form flow."""
        from symfactor.numeric.first_root import first_root

        x0 = tuple(mpmath.mpf(v) for v in x0)
        c1 = mpmath.mpf(self.c1)
        root = first_root(lambda s: self.h(x0, s), lambda s: self.field(self.flow(x0, s))[0] - c1,
                          0, t_max, dps=mpmath.mp.dps, step=0.01)
        if root.t is None:
            raise NoTouchdown(f"threshold oscillator: h_k(x0, t) has no root in (0, {t_max}] for x0 = {nstr(x0, 8)}",
                              t_max, x0)
        return root.t

    def F(self, x0):
        return self.flow(x0, self.time(x0))

    def engine(self):
        """The general engine on this system: :func:`symfactor.symbolic.models.oscillator.threshold_oscillator`
        through :class:`symfactor.numeric.hybrid_map.HybridMap` (Taylor flow, rigorous first root), at ``mp.dps``."""
        return _engine(self.k, self.damping, self.shear, self.c0, self.c1, max(mpmath.mp.dps, 10))

    def S(self, x0):
        """``S = G o F`` by the general engine."""
        return tuple(self.engine()(x0).x)

    def S_prime(self, x0):
        """Reverse-time flow map ``S' = F o G`` (Lemma 3)."""
        return self.F(self.G(x0))

    def jacobian_S(self, x0):
        """``D S(x0)`` from the general engine's variational equations (event-time corrected)."""
        return self.engine()(x0, jacobian=True).jacobian

    def jacobian_S_closed_form(self, x0):
        """Exact ``D S(x0) = G (Phi + f(x(t)) grad t)`` with ``grad t = -grad h / dh/dt``."""
        x0 = tuple(mpmath.mpf(v) for v in x0)
        t1 = self.time(x0)
        P = self.stm(t1)
        x1 = self.flow(x0, t1)
        f1 = self.field(x1)
        dh_dt = f1[0] - mpmath.mpf(self.c1)
        grad_h = (P[0, 0] + mpmath.mpf(self.k), P[0, 1])
        grad_t = (-grad_h[0] / dh_dt, -grad_h[1] / dh_dt)
        J = mpmath.matrix(2, 2)
        for i in range(2):
            for j in range(2):
                J[i, j] = P[i, j] + f1[i] * grad_t[j]
        return mpmath.matrix([[J[0, 0], J[0, 1]], [-J[1, 0], -J[1, 1]]])

    def fd_jacobian_S(self, x0):
        """Central finite differences of ``S`` at doubled precision (independent route)."""
        with mpmath.mp.workdps(2 * mpmath.mp.dps):
            eps = mpmath.mpf(10) ** (-(mpmath.mp.dps // 2 - 2))
            x0 = [mpmath.mpf(v) for v in x0]
            J = mpmath.matrix(2, 2)
            for j in range(2):
                xp, xm = list(x0), list(x0)
                xp[j] += eps
                xm[j] -= eps
                sp_, sm_ = self.S(xp), self.S(xm)
                for i in range(2):
                    J[i, j] = (sp_[i] - sm_[i]) / (2 * eps)
        return J * 1

    def seed_fixed_point(self):
        """A fixed point of ``S`` for the reversible ``k = 1`` system, from the structure:
        ``q(t*) = q_bar``, ``p(t*) = -p_bar`` and ``c0 + c1 t* = 2 q_bar`` give
        ``t* = (2 q_bar - c0)/c1``, ``p_bar = q_bar tan(t*/2)``."""
        qb = mpmath.mpf(self.q_bar)
        ts = (2 * qb - mpmath.mpf(self.c0)) / mpmath.mpf(self.c1)
        return (qb, qb * mpmath.tan(ts / 2))

    def fixed_point(self, max_iter=60):
        """A fixed point of ``S``: Gauss-Newton with minimum-norm steps on ``S(x) - x`` from the
        seed (the fixed points of these systems form curves, so ``DS - 1`` is rank deficient and
        the pseudo-inverse step keeps the convergence quadratic)."""
        x = self.seed_fixed_point()
        tol = mpmath.mpf(10) ** (-(mpmath.mp.dps - 4))
        for it in range(max_iter):
            r = [a - b for a, b in zip(self.S(x), x)]
            res = max(abs(v) for v in r)
            if res < tol:
                return x, res, it
            J = self.jacobian_S(x) - mpmath.eye(2)
            U, sv, V = mpmath.svd_r(J)
            rhs = U.T * mpmath.matrix(r)
            step = mpmath.matrix(2, 1)
            for i in range(2):
                if sv[i] > sv[0] * mpmath.mpf(10) ** (-(mpmath.mp.dps // 2)):
                    step[i] = rhs[i] / sv[i]
            dx = V.T * step
            x = (x[0] - dx[0], x[1] - dx[1])
        raise NoConvergence("toy fixed point", res, tol, max_iter)


def toy(**kw) -> ThresholdOscillator:
    return ThresholdOscillator(**kw)


def _points(n, center, radius, seed=2004):
    rng = random.Random(seed)
    return [tuple(mpmath.mpf(c) + mpmath.mpf(rng.randint(-1000, 1000)) / 1000 * mpmath.mpf(radius) for c in center)
            for _ in range(n)]


def _tol(extra=6):
    return mpmath.mpf(10) ** (-(mpmath.mp.dps - extra))


# ============================================================================ check functions
def check_reversibility(system: ThresholdOscillator) -> ClaimResult:
    """Eq. (7) ``D_x G f = -f o G`` symbolically, and eq. (8) ``G f^t = f^{-t} G`` numerically."""
    q, p = sp.symbols("q p", real=True)
    cval, aval = sp.nsimplify(system.damping), sp.nsimplify(system.shear)
    f = sp.Matrix([p + aval * q, -q - aval * p - cval * p])
    Gm = sp.diag(1, -1)
    lhs = Gm * f
    rhs = -f.subs({q: q, p: -p}, simultaneous=True)
    ok7 = identity_holds(lhs, rhs, [q, p])
    res7 = sp.simplify(lhs - rhs)
    worst = mpmath.mpf(0)
    for x in _points(6, (0.3, 0.2), 0.5):
        for t in (mpmath.mpf("0.37"), mpmath.mpf("1.9")):
            a = system.G(system.flow(x, t))
            b = system.flow(system.G(x), -t)
            worst = max(worst, abs(a[0] - b[0]), abs(a[1] - b[1]))
    ok8 = worst < _tol()
    note = (f"threshold oscillator qdot = p + a q, pdot = -q - a p - c p with a = {system.shear}, c = {system.damping}, "
            "G = diag(1, -1). "
            f"(7): D_x G f + f(Gx) = {sp.sstr(list(res7))} (simplify and 8 rational points); "
            f"(8): max |G f^t(x) - f^-t(G x)| = {mpmath.nstr(worst, 3)} over 6 points x 2 times.")
    if ok7 and ok8:
        return ClaimResult(Verdict.PROVED, "D_xG·f = −f∘G ⟺ G∘f^t = f^−t∘G", "both hold; (7) residual 0",
                           mpmath.nstr(worst, 3), nstr(_tol()), note)
    return ClaimResult(Verdict.REFUTED, "D_xG·f = −f∘G ⟺ G∘f^t = f^−t∘G",
                       f"(7) residual {sp.sstr(list(res7))}; (8) defect {mpmath.nstr(worst, 6)}",
                       mpmath.nstr(worst, 6), nstr(_tol()),
                       note + " The equivalence (7)⟺(8) is seen in that both fail together.")


def lemma2_symbolic(k) -> sp.Expr:
    """The Lemma-2 residual ``h(G f^t x0, t)`` on the threshold surface ``h(x0, t) = 0`` for the
    undamped toy (derived here: flow in closed form, ``p0`` eliminated with the threshold)."""
    q0, p0, t, c0, c1 = sp.symbols("q0 p0 t c0 c1", real=True)
    k = sp.nsimplify(k)
    qt = q0 * sp.cos(t) + p0 * sp.sin(t)
    pt = -q0 * sp.sin(t) + p0 * sp.cos(t)
    x1 = (qt, -pt)  # G f^t(x0)
    q_of_x1_at_t = x1[0] * sp.cos(t) + x1[1] * sp.sin(t)
    h_x1 = q_of_x1_at_t + k * x1[0] - c0 - c1 * t
    p0_on_threshold = sp.solve(sp.Eq(qt + k * q0 - c0 - c1 * t, 0), p0)[0]
    return sp.simplify(sp.factor(sp.simplify(h_x1.subs(p0, p0_on_threshold))))


def check_lemma2(system: ThresholdOscillator) -> ClaimResult:
    """Lemma 2, eq. (12): ``h(G f^{t(x0)}(x0), t(x0)) = 0``: symbolic residual (undamped) and a
    numeric evaluation at points near the fixed point (every system)."""
    worst, at = mpmath.mpf(0), None
    x_seed = system.seed_fixed_point()
    for x in _points(5, x_seed, 0.05):
        t1 = system.time(x)
        r = abs(system.h(system.S(x), t1))
        if r > worst:
            worst, at = r, (x, t1)
    sym = lemma2_symbolic(system.k) if mpmath.mpf(system.damping) == 0 and mpmath.mpf(system.shear) == 0 else None
    note = ("threshold oscillator, h_k = q(t) + k q0 − c0 − c1 t. " +
            (f"Symbolic residual on h(x0,t) = 0 (p0 eliminated): {sp.sstr(sym)}. " if sym is not None else
             "Damped field: no closed-form residual; numeric only. ") +
            f"Numeric max |h(S(x0), t(x0))| over 5 points near the fixed-point family = {mpmath.nstr(worst, 3)}.")
    if worst < _tol() and (sym is None or sym == 0):
        return ClaimResult(Verdict.PROVED if sym is not None else Verdict.CONFIRMED, "h(G∘f^t(x0), t(x0)) = 0 ∀ x0",
                           "0" if sym is not None else mpmath.nstr(worst, 3), mpmath.nstr(worst, 3),
                           nstr(_tol()), note)
    x, t1 = at
    return ClaimResult(Verdict.REFUTED, "h(G∘f^t(x0), t(x0)) = 0 ∀ x0",
                       f"counterexample x0 = {nstr(x, 12)}, t = {nstr(t1, 12)}: residual {nstr(worst, 12)}",
                       mpmath.nstr(worst, 6), nstr(_tol()), note)


def check_lemma1(system: ThresholdOscillator) -> ClaimResult:
    """Lemma 1, eq. (11): if ``t o S = t`` then ``S o S = id`` -- both evaluated near the fixed point."""
    dt, dss = mpmath.mpf(0), mpmath.mpf(0)
    for x in _points(5, system.seed_fixed_point(), 0.05, seed=7):
        dt = max(dt, abs(system.time(system.S(x)) - system.time(x)))
        y = system.S(system.S(x))
        dss = max(dss, abs(y[0] - x[0]), abs(y[1] - x[1]))
    note = (f"threshold oscillator k = {system.k}, a = {system.shear}, c = {system.damping}: max |t(S(x0)) − t(x0)| = {mpmath.nstr(dt, 3)}, "
            f"max |S(S(x0)) − x0| = {mpmath.nstr(dss, 3)} over 5 points near the fixed-point family.")
    if dt < _tol() and dss < _tol():
        return ClaimResult(Verdict.CONFIRMED, "t∘S = t ⇒ S∘S = id", f"|t∘S − t| ≤ {mpmath.nstr(dt, 3)}, |S∘S − id| ≤ {mpmath.nstr(dss, 3)}",
                           mpmath.nstr(dss, 3), nstr(_tol()), note)
    if dt >= _tol() and dss >= _tol():
        return ClaimResult(Verdict.REFUTED, "S∘S = id", f"|S∘S − id| = {mpmath.nstr(dss, 6)} (t∘S ≠ t as well)",
                           mpmath.nstr(dss, 6), nstr(_tol()), note + " The hypothesis t∘S = t fails and so does the conclusion.")
    return ClaimResult(Verdict.REFUTED, "t∘S = t ⇒ S∘S = id", f"|t∘S − t| = {mpmath.nstr(dt, 6)}, |S∘S − id| = {mpmath.nstr(dss, 6)}",
                       mpmath.nstr(dss, 6), nstr(_tol()), note + " Hypothesis and conclusion disagree: the lemma is contradicted.")


def check_theorem2(system: ThresholdOscillator) -> ClaimResult:
    """Theorem 2: a fixed point of ``S = G o F`` lies on a symmetric orbit:
    ``G f^s(x) = f^{t - s}(x)`` for ``s`` in ``[0, t]``."""
    x, res, _ = system.fixed_point()
    t1 = system.time(x)
    worst = mpmath.mpf(0)
    for i in range(11):
        s = t1 * i / 10
        a = system.G(system.flow(x, s))
        b = system.flow(x, t1 - s)
        worst = max(worst, abs(a[0] - b[0]), abs(a[1] - b[1]))
    note = (f"threshold oscillator k = {system.k}: fixed point x̄ = {nstr(x, 12)} (residual {mpmath.nstr(res, 3)}), "
            f"t(x̄) = {nstr(t1, 12)}; max |G f^s(x̄) − f^(t−s)(x̄)| over 11 times s ∈ [0, t] = {mpmath.nstr(worst, 3)}.")
    verdict = Verdict.CONFIRMED if worst < _tol() else Verdict.REFUTED
    return ClaimResult(verdict, "G∘f^s(x̄) = f^(t̄−s)(x̄), s ∈ [0, t̄]", f"max defect {mpmath.nstr(worst, 6)}",
                       mpmath.nstr(worst, 3), nstr(_tol()), note)


def nonlinear_involution_det() -> tuple[bool, sp.Expr, sp.Expr]:
    """Theorem 3 on a nonlinear involution ``G(x, y) = (x, x^2 - y)``: ``G o G = id`` and
    ``det DG = -1`` on its fixed set ``y = x^2/2`` (symbolic)."""
    x, y = sp.symbols("x y", real=True)
    G = sp.Matrix([x, x**2 - y])
    GG = G.subs({x: G[0], y: G[1]}, simultaneous=True)
    inv = identity_holds(GG, sp.Matrix([x, y]), [x, y])
    D = G.jacobian([x, y])
    det_fix = sp.simplify(D.det().subs(y, x**2 / 2))
    chain = sp.simplify(D.subs({x: G[0], y: G[1]}, simultaneous=True) * D - sp.eye(2))  # eq. (9)
    return inv and chain == sp.zeros(2, 2), det_fix, sp.simplify(det_fix**2)


def check_involution_det(system: ThresholdOscillator) -> ClaimResult:
    """Theorem 3, eqs. (9)-(10): ``det^2 D S(x̄) = 1`` at a fixed point of an involution; exact
    Jacobian cross-checked with finite differences."""
    x, res, _ = system.fixed_point()
    J = system.jacobian_S(x)
    Jfd = system.fd_jacobian_S(x)
    jac_err = max(abs(J[i, j] - Jfd[i, j]) for i in range(2) for j in range(2))
    JJ = J * J
    sq = max(abs(JJ[i, j] - (1 if i == j else 0)) for i in range(2) for j in range(2))
    d = mpmath.det(J)
    note = (f"threshold oscillator k = {system.k}, c = {system.damping}: fixed point x̄ = {nstr(x, 12)}; "
            f"DS(x̄) from the implicit-function theorem agrees with central differences to {mpmath.nstr(jac_err, 3)}; "
            f"|DS(x̄)·DS(x̄) − 1| = {mpmath.nstr(sq, 3)} (eq. (10)); det DS(x̄) = {nstr(d, 15)}.")
    dev = abs(d**2 - 1)
    if dev < _tol(8) and sq < _tol(8):
        return ClaimResult(Verdict.CONFIRMED, "det² D_xS(x̄) = 1", f"det = {nstr(d)}", mpmath.nstr(dev, 3), nstr(_tol(8)), note)
    return ClaimResult(Verdict.REFUTED, "det² D_xS(x̄) = 1", f"det = {nstr(d)}", mpmath.nstr(dev, 6), nstr(_tol(8)),
                       note + " S is not an involution here, and det² ≠ 1.")


def check_theorem4(system: ThresholdOscillator) -> ClaimResult:
    """Theorem 4 (point Liouville): ``|det D S(x̄)| = 1`` at a fixed point of ``S = G o F``."""
    x, res, _ = system.fixed_point()
    J = system.jacobian_S(x)
    d = mpmath.det(J)
    dev = abs(abs(d) - 1)
    eig = mpmath.eig(J)[0]
    note = (f"threshold oscillator (k = {system.k}, shear a = {system.shear}, damping c = {system.damping}, clock {system.c0} + {system.c1} t): "
            f"fixed point x̄ = {nstr(x, 12)} (|S(x̄) − x̄| = {mpmath.nstr(res, 3)}); det DS(x̄) = {nstr(d, 20)}; "
            f"eigenvalues {', '.join(nstr(e, 10) for e in eig)}.")
    if dev < _tol(8):
        return ClaimResult(Verdict.CONFIRMED, "|det D_xS(x̄)| = 1", nstr(abs(d)), mpmath.nstr(dev, 3), nstr(_tol(8)), note)
    return ClaimResult(Verdict.REFUTED, "|det D_xS(x̄)| = 1", nstr(abs(d)), mpmath.nstr(dev, 6), nstr(_tol(8)),
                       note + " A hypothesis of Theorem 4 is broken in this system, and the conclusion fails.")


def check_lemma3(system: ThresholdOscillator) -> ClaimResult:
    """Lemma 3: if ``S = G o F`` is an involution so is ``S' = F o G``."""
    worst_s, worst_sp = mpmath.mpf(0), mpmath.mpf(0)
    for x in _points(5, system.seed_fixed_point(), 0.05, seed=11):
        y = system.S(system.S(x))
        worst_s = max(worst_s, abs(y[0] - x[0]), abs(y[1] - x[1]))
        xg = system.G(x)
        y = system.S_prime(system.S_prime(xg))
        worst_sp = max(worst_sp, abs(y[0] - xg[0]), abs(y[1] - xg[1]))
    note = (f"threshold oscillator k = {system.k}: max |S∘S − id| = {mpmath.nstr(worst_s, 3)}, "
            f"max |S'∘S' − id| = {mpmath.nstr(worst_sp, 3)} (S' = F∘G at G-images of 5 points).")
    ok = worst_s < _tol() and worst_sp < _tol()
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "S∘S = id ⇒ S'∘S' = id",
                       f"|S'∘S' − id| ≤ {mpmath.nstr(worst_sp, 3)}", mpmath.nstr(worst_sp, 3), nstr(_tol()), note)


def check_liouville_flow(system: ThresholdOscillator) -> ClaimResult:
    """Theorem 1 / Definition 1 / Sec. 2.2: the fixed-time flow preserves volume
    (``det Phi(t) = 1``), the degenerate system ``h = t - tbar`` too, but a state-dependent
    threshold makes ``det D F != 1`` in general.  ``det Phi(t)`` (matrix exponential) is compared
    with Liouville's formula ``exp(t tr A)`` as an independent route."""
    times = ("0.3", "1.7", "4.1")
    dets = [mpmath.det(system.stm(mpmath.mpf(tt))) for tt in times]
    trA = system.A[0, 0] + system.A[1, 1]
    route = max(abs(d - mpmath.exp(trA * mpmath.mpf(tt))) for d, tt in zip(dets, times))
    worst_phi = max(abs(d - 1) for d in dets)
    x = _points(1, (0.45, 0.3), 0.0)[0]
    J = system.jacobian_S(x)
    dF = -mpmath.det(J)  # det G = -1
    flow_ok = worst_phi < _tol()
    thr_ok = abs(dF - 1) > mpmath.mpf("1e-3")
    note = (f"threshold oscillator (shear a = {system.shear}, damping c = {system.damping}; tr A = {nstr(trA, 6)}, Hamiltonian "
            f"iff c = 0): det Φ(t) at t = {', '.join(times)} is {', '.join(nstr(d, 12) for d in dets)} (Liouville's "
            f"exp(t tr A) agrees to {mpmath.nstr(route, 3)}), max |det Φ(t) − 1| = {mpmath.nstr(worst_phi, 3)}: volume "
            f"{'preserved' if flow_ok else 'NOT preserved'} (the degenerate threshold h = t − t̄ gives F = f^t̄ with this det); "
            f"with the state-dependent threshold h_k, det DF(x0) at x0 = {nstr(x, 6)} is {nstr(dF, 15)} "
            f"({'≠ 1, as Sec. 2.2 says' if thr_ok else '= 1 to 1e-3'}).")
    if route > _tol():
        raise NoConvergence("det Φ(t) vs exp(t tr A)", route, _tol(), 1, "the matrix exponential is inaccurate")
    ok = flow_ok and thr_ok
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "det D f^t = 1; det DF ≠ 1 for state-dependent thresholds",
                       f"|det Φ − 1| ≤ {mpmath.nstr(worst_phi, 3)}; det DF = {nstr(dF, 12)}",
                       mpmath.nstr(worst_phi, 3), nstr(_tol()), note)


# ============================================================================ registered claims
_GOOD = dict(k="1", damping="0")
_BAD_K = dict(k="1.3", damping="0")
_BAD_FIELD = dict(k="1", shear="0.1")
_DAMPED = dict(k="1", damping="0.2")


@claim("def2.eq7-8.toy", "Definition 2, eqs. (7)-(8)",
       "G is a time-reversal symmetry: D_xG·f = −f∘G, equivalently G∘f^t = f^−t∘G (own hybrid system)", "symbolic", expect=Verdict.PROVED)
def _def2_toy(ctx):
    return check_reversibility(toy(**_GOOD))


@claim("def2.eq7-8.toy-sheared", "Definition 2, eqs. (7)-(8) — negative control",
       "a sheared Hamiltonian field is not reversible under G = diag(1,−1): (7) and (8) both fail", "counterexample",
       expect=Verdict.REFUTED)
def _def2_toy_bad(ctx):  # noqa: D401 - the sheared (Hamiltonian, non-reversible) field
    return check_reversibility(toy(**_BAD_FIELD))


@claim("thm1.liouville", "Theorem 1, eqs. (5)-(6); Definition 1; Sec. 2.2",
       "Hamiltonian flows preserve volume at fixed time; a state-dependent threshold breaks it", "numeric", expect=Verdict.CONFIRMED)
def _thm1(ctx):
    return check_liouville_flow(toy(**_GOOD))


@claim("thm1.liouville.toy-damped", "Theorem 1, eqs. (5)-(6) — negative control (Hamiltonian structure broken)",
       "a damped (non-Hamiltonian) flow does not preserve volume: det Φ(t) ≠ 1", "counterexample", expect=Verdict.REFUTED)
def _thm1_bad(ctx):
    return check_liouville_flow(toy(**_DAMPED))


@claim("thm2.symmetric-orbit.toy", "Theorem 2; Definition 3",
       "a fixed point of S = G∘F lies on a symmetric (G-invariant) orbit (own hybrid system)", "numeric", expect=Verdict.CONFIRMED)
def _thm2(ctx):
    return check_theorem2(toy(**_GOOD))


@claim("thm3.involution-det.symbolic", "Theorem 3, eqs. (9)-(10)",
       "an involution has det D_xG = ±1 at its fixed points (nonlinear involution (x, x² − y))", "symbolic", expect=Verdict.PROVED)
def _thm3_sym(ctx):
    ok, det_fix, sq = nonlinear_involution_det()
    note = ("G(x, y) = (x, x² − y): G∘G = id and eq. (9) DG(G(x))·DG(x) = 1 proved (simplify + rational points); "
            f"on the fixed set y = x²/2, det DG = {sp.sstr(det_fix)}, det² = {sp.sstr(sq)}.")
    return ClaimResult(Verdict.PROVED if ok and sq == 1 else Verdict.REFUTED, "det² D_xG(x̄) = 1", f"det = {sp.sstr(det_fix)}",
                       None, None, note)


@claim("thm3.involution-det.toy", "Theorem 3, eqs. (9)-(10)",
       "det² D_xS(x̄) = 1 at a fixed point of the involution S = G∘F (own hybrid system)", "numeric", expect=Verdict.CONFIRMED)
def _thm3_toy(ctx):
    return check_involution_det(toy(**_GOOD))


@claim("lemma1.toy", "Lemma 1, eq. (11)", "if t∘S = t then S = G∘F is an involution (own hybrid system)", "numeric", expect=Verdict.CONFIRMED)
def _lemma1(ctx):
    return check_lemma1(toy(**_GOOD))


@claim("lemma2.toy", "Lemma 2, eq. (12)",
       "h(G∘f^t(x0), t(x0)) = 0 for the threshold h_1 = q(t) + q0 − c(t) (own hybrid system)", "symbolic", expect=Verdict.PROVED)
def _lemma2(ctx):
    return check_lemma2(toy(**_GOOD))


@claim("lemma2.toy-k", "Lemma 2, eq. (12) — negative control",
       "a threshold gain k ≠ 1 breaks the Lemma-2 condition (counterexample point)", "counterexample",
       expect=Verdict.REFUTED)
def _lemma2_bad(ctx):
    return check_lemma2(toy(**_BAD_K))


@claim("lemma1.toy-k", "Lemma 1, eq. (11) — negative control",
       "with k ≠ 1, t∘S ≠ t and S is not an involution", "counterexample", expect=Verdict.REFUTED)
def _lemma1_bad(ctx):
    return check_lemma1(toy(**_BAD_K))


@claim("thm4.point-liouville.toy", "Theorem 4",
       "|det D_xS(x̄)| = 1 at a fixed point of S = G∘F when t is S-invariant (own hybrid system)", "numeric", expect=Verdict.CONFIRMED)
def _thm4(ctx):
    return check_theorem4(toy(**_GOOD))


@claim("thm4.point-liouville.toy-k", "Theorem 4 — negative control (Lemma 2 broken)",
       "threshold gain k ≠ 1: |det D_xS(x̄)| ≠ 1 at the fixed point", "counterexample", expect=Verdict.REFUTED)
def _thm4_bad_k(ctx):
    return check_theorem4(toy(**_BAD_K))


@claim("lemma1.toy-sheared", "Lemma 1, eq. (11) — negative control (eq. (7) broken)",
       "non-reversible (sheared, still Hamiltonian) field: t∘S ≠ t and S = G∘F is no involution", "counterexample",
       expect=Verdict.REFUTED)
def _lemma1_bad_field(ctx):
    return check_lemma1(toy(**_BAD_FIELD))


@claim("thm3.involution-det.toy-k", "Theorem 3, eq. (10) — negative control",
       "S = G∘F with k ≠ 1 is not an involution: det² D_xS(x̄) ≠ 1", "counterexample", expect=Verdict.REFUTED)
def _thm3_bad(ctx):
    return check_involution_det(toy(**_BAD_K))


@claim("lemma3.toy", "Lemma 3", "S = G∘F an involution ⇒ S' = F∘G an involution (own hybrid system)", "numeric", expect=Verdict.CONFIRMED)
def _lemma3(ctx):
    return check_lemma3(toy(**_GOOD))
