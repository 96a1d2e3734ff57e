"""Claims of group "LLS (Schmitt & Holmes 2000)": what the paper's framework says about the Lateral Leg Spring.

The paper's conclusion names the LLS as the next target of the symmetry-factored return map.
These claims take the LLS model (:mod:`symfactor.symbolic.models.lls`, built through the public
HybridModel API) and decide, by computation, which of the paper's statements carry over:

* derived symbolically: the stance field from the Lagrangian (against Newton-Euler), its
  invariants (energy, angular momentum about the foot), its diagonal time-reversal symmetries for
  generic ``d`` and at ``d = 0``, and the set of ``d`` for which the heading-preserving
  reflection-plus-reversal (the symmetry a symmetric gait would need) exists;
* carried over: Theorem 1 (the stance flow preserves volume at fixed time); the conserved energy
  gives the eigenvalue 1 of the 3-D map;
* not carried over: the factorisation into involutions (Lemma 1) and the point-Liouville property
  (Theorem 4, ``|det DP| = 1`` at symmetric fixed points) -- refuted at the symmetric gait of
  ``d = 0``: the touchdown foot placement is a projection of the liftoff set, so ``P`` is not a
  product of two involutions of the section;
* the stability change of the stable gait at ``d = 0`` through the eigenvalue ``-1`` (a flip),
  with ``-1`` an exact eigenvalue at ``d = 0`` (no torque, ``omega`` conserved in stance).
"""

from __future__ import annotations

import mpmath
import sympy as sp

from symfactor.numeric.hybrid_fixed_point import fixed_points
from symfactor.numeric.hybrid_map import HybridMap
from symfactor.symbolic.derivation import identity_holds
from symfactor.symbolic.models.hybrid import check_symmetry
from symfactor.symbolic.models.lls import LLS_STATE, lls, lls_lagrangian

from .generic_claims import phase_dets
from .registry import ClaimResult, claim, nstr
from .verdict import Verdict

__all__ = ["diagonal_reversors", "gait_reversal_offsets"]

GROUP = "LLS (Schmitt & Holmes 2000)"
#: 4-digit starting points for Newton (the fixed points themselves are computed; ``symfactor
#: fixed-point --model lls --all`` finds them by a scan).
_STABLE_GUESS = ("-0.17", "1.36")
_STABLE_GUESS_D0 = ("-0.17", "0.01")


def diagonal_reversors(model, kind="reversal") -> list[tuple[int, ...]]:
    """Sign vectors ``s`` with ``diag(s)`` a reversal (or equivariance) of the stance field (decided)."""
    return model.diagonal_reversors(kind=kind)


def gait_reversal_offsets(signs) -> tuple[list, bool, bool]:
    """For which hip offsets ``d`` is ``diag(signs)`` a time reversal of the stance field?

    Candidates: the real roots in ``d`` of the first non-vanishing residual component of (7) at a
    rational state point (other parameters at their defaults); each candidate is then decided
    exactly.  The point has ``theta = 0``, so the component is algebraic in ``d`` with rational
    coefficients (no ``sin``/``cos`` surds for ``solve`` to eliminate); any point where it does not
    vanish for every ``d`` is sound, as a symmetry for some ``d`` makes every component vanish at
    every point (``theta = pi/6`` is the fallback).  Returns
    ``(offsets, holds_at_candidates, holds_generic)``.
    """
    model = lls()
    ph = model.phases[0]
    X = list(ph.state)
    d = sp.Symbol("d", real=True)
    f = sp.Matrix(ph.field).subs({s: v for s, v in model.subs.items() if s != d})
    G = sp.Matrix([a * b for a, b in zip(signs, X)])
    res = G.jacobian(X) * f + f.subs(dict(zip(X, G)), simultaneous=True)
    comps = [sp.expand(e) for e in res if sp.expand(e) != 0]
    if not comps:
        return [], True, True
    for th in (sp.Integer(0), sp.pi / 6):  # the second point only if the first gives no condition on d
        pt = {X[0]: sp.Rational(1, 300), X[1]: sp.Rational(-1, 120), X[2]: th,
              X[3]: sp.Rational(1, 7), X[4]: sp.Rational(1, 5), X[5]: sp.Rational(2, 3)}
        at_pt = comps[0].subs(pt)
        if sp.expand(at_pt) != 0:
            break
    cands = sorted({r for r in sp.solve(at_pt, d) if r.is_real})
    ok = all(check_symmetry(ph, list(G), "reversal", dict(model.with_params(d=r).subs)) for r in cands)
    return cands, ok, False


def _fixed_point(dval, guess, dps):
    return fixed_points(lls(d=sp.Rational(dval)), dps=dps, guess=list(guess))[0]


def _fp(ctx, dval, guess, dps=None):
    dps = dps or min(ctx.dps, 30)
    return ctx.cached("lls-fp", _fixed_point, dval, tuple(str(g) for g in guess), dps)


@claim("lls.stance.lagrangian", f"{GROUP}: stance equations",
       "the stance field derived from the Lagrangian (Euler-Lagrange) is Newton-Euler for a leg force along the leg",
       "symbolic", expect=Verdict.PROVED)
def _lagrangian(ctx):
    x, y, theta = LLS_STATE[:3]
    L, eta = lls_lagrangian()
    k, d, m, I, eta0 = (sp.Symbol(n, real=True) for n in ("k", "d", "m", "I", "eta0"))
    h = sp.Matrix([x + d * sp.sin(theta), y + d * sp.cos(theta)])
    F = -k * (eta - eta0) * h / eta
    r = h - sp.Matrix([x, y])
    newton = [F[0] / m, F[1] / m, -(r[0] * F[1] - r[1] * F[0]) / I]  # theta clockwise
    field = lls().phases[0].field
    syms = sorted(set().union(*(sp.sympify(e).free_symbols for e in field)), key=str)
    ranges = [(0.1, 0.9)] * len(syms)
    ok = identity_holds(sp.Matrix(field[3:]), sp.Matrix(newton), syms, ranges)
    return ClaimResult(Verdict.PROVED if ok else Verdict.REFUTED, None, "M qdd = -grad V with M = diag(m, m, I)", None, None,
                       "Euler-Lagrange equations of L = m|c'|^2/2 + I theta'^2/2 - k(eta - eta0)^2/2, eta = |c + d e(theta)|"
                       " (foot at the origin), against F = -k(eta - eta0)(h - f)/eta and the clockwise torque (h - c) x F;"
                       " simplify and 8 rational points, parameters symbolic.")


@claim("lls.invariants", f"{GROUP}: invariants of stance",
       "energy (Legendre transform) and angular momentum about the foot (Noether, rotation about the foot) are conserved",
       "symbolic", expect=Verdict.PROVED)
def _invariants(ctx):
    ph = lls().phases[0]
    checks = ph.check_invariants()
    ok = all(checks.values())
    J = ph.invariants["angular momentum about the foot"]
    return ClaimResult(Verdict.PROVED if ok else Verdict.REFUTED, None, f"J = {sp.sstr(J)}", None, None,
                       f"Lie derivatives along the stance field vanish with all parameters symbolic: {checks}.")


@claim("lls.stance.reversors", f"{GROUP}: time-reversal symmetries of the stance field",
       "for d != 0 the diagonal time reversals of the stance field are exactly T (velocities) and the mirror reversal "
       "x -> -x; at d = 0 there are eight", "symbolic", expect=Verdict.PROVED)
def _reversors(ctx):
    gen = ctx.cached("lls-diag", lambda: diagonal_reversors(lls()))
    zero = ctx.cached("lls-diag0", lambda: diagonal_reversors(lls(d=0)))
    want = {(1, 1, 1, -1, -1, -1), (-1, 1, -1, 1, -1, 1)}
    ok = set(gen) == want and len(zero) == 8 and want <= set(zero)
    return ClaimResult(Verdict.PROVED if ok else Verdict.REFUTED, None, f"d = -0.0025: {gen}; d = 0: {len(zero)}", None, None,
                       "all 64 sign matrices on (x, y, theta, xd, yd, thetad) decided (exact expansion of eq. (7), "
                       f"refutation at random rational points). d = 0 adds {sorted(set(zero) - set(gen))}.")


@claim("lls.gait-reversal.d", f"{GROUP}: reflection-plus-reversal of the gait",
       "the heading-preserving reflection-plus-reversal (x, -y, -theta, -xd, yd, thetad) is a symmetry of the stance "
       "exactly when d = 0, and then the gait's stance orbit is symmetric under it", "symbolic", expect=Verdict.PROVED)
def _gait_reversal(ctx):
    cands, ok, generic = ctx.cached("lls-gait-d", lambda: gait_reversal_offsets((1, -1, -1, -1, 1, 1)))
    fp = _fp(ctx, "0", _STABLE_GUESS_D0)
    sym_ok = fp.symmetric
    good = cands == [0] and ok and not generic and sym_ok
    return ClaimResult(Verdict.PROVED if good else Verdict.REFUTED, None, f"d in {cands}", None, None,
                       f"roots in d of the residual of (7) at a rational state: {cands}; each decided exactly "
                       f"({'holds' if ok else 'fails'}); generic d: {'holds' if generic else 'fails'}. At d = 0 the gait "
                       f"(delta, omega) = {nstr(fp.x, 12)} is symmetric: liftoff leg at pi + beta, heading -delta, same "
                       f"omega to {mpmath.nstr(fp.symmetry_defect, 3)}. For d != 0 the reflection maps the model with d to "
                       "the one with -d (fore and aft swap), so no gait is reversal-symmetric.")


@claim("lls.thm1.liouville", f"{GROUP}: Theorem 1 carries over",
       "the stance flow preserves volume at fixed time: det Phi(t) = 1 (Hamiltonian stance)", "numeric",
       expect=Verdict.CONFIRMED)
def _liouville(ctx):
    dps = min(ctx.dps, 30)
    ((_name, det),) = phase_dets(lls(), ("-0.2", "1.5"), None, dps)  # the generic Theorem 1, off the orbit
    with mpmath.mp.workdps(dps):
        tol = mpmath.mpf(10) ** (-(dps - 6))
        ok = abs(det - 1) <= tol
        return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "det Phi = 1", nstr(det, dps), nstr(abs(det - 1), 3),
                           nstr(tol, 3), "state-transition matrix of the stance field (variational equations) at the "
                           "liftoff time from touchdown (delta, omega) = (-0.2, 1.5).")


@claim("lls.thm4.point-liouville", f"{GROUP}: Theorem 4 does not carry over",
       "|det DP| = 1 at the symmetric gait (d = 0) of the LLS step map P = M o F", "counterexample", expect=Verdict.REFUTED)
def _point_liouville(ctx):
    fp = _fp(ctx, "0", _STABLE_GUESS_D0)
    det = fp.det
    tol = mpmath.mpf(10) ** (-(fp.dps - 5))
    ok = abs(abs(det) - 1) <= tol
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "|det DP| = 1", nstr(det, 15), nstr(abs(abs(det) - 1), 5),
                       nstr(tol, 3),
                       f"symmetric gait at d = 0: (delta, omega) = {nstr(fp.x, 12)}, eigenvalues "
                       f"{[mpmath.nstr(e, 12) for e in fp.eigenvalues]}. Theorem 4 needs P = R2 o R1 with involutions; "
                       "the LLS touchdown places the foot from the body frame, a projection of the 4-D liftoff set "
                       "(leg angle, v, delta, omega) onto the 3-D touchdown set, so no such factorisation exists and "
                       "volume is contracted: asymptotic stability is possible (and found).")


@claim("lls.lemma1.factorisation", f"{GROUP}: Lemma 1 does not carry over",
       "S = G_s o F with the section reversal G_s: (delta, omega) -> (-delta, omega) is an involution (d = 0)",
       "counterexample", expect=Verdict.REFUTED)
def _factorisation(ctx):
    dps = min(ctx.dps, 30)
    model = lls(d=0)
    P = HybridMap(model, dps=dps)
    M = lambda v: (-v[0], -v[1])  # noqa: E731  P = M o F, so F = M o P
    with mpmath.mp.workdps(dps):
        def S(x):
            F = M(P(x).x)
            return (-F[0], F[1])

        x = (mpmath.mpf("-0.2"), mpmath.mpf("0.8"))
        defect = max(abs(a - b) for a, b in zip(S(S(x)), x))
        tol = mpmath.mpf(10) ** (-(dps - 5))
        return ClaimResult(Verdict.CONFIRMED if defect <= tol else Verdict.REFUTED, "S o S = id", nstr(defect, 6), nstr(defect, 6),
                           nstr(tol, 3), "at (delta, omega) = (-0.2, 0.8): the reversed stance from G_s(F(x)) starts "
                           "with a freshly placed foot, not the reflected liftoff foot, so it does not retrace the orbit.")


@claim("lls.energy-eigenvalue", f"{GROUP}: the 3-D map",
       "the step map in (v, delta, omega) has the eigenvalue 1 (conserved energy); its other eigenvalues are those of "
       "the map at fixed energy", "numeric", expect=Verdict.CONFIRMED)
def _energy_eig(ctx):
    fp = _fp(ctx, "-0.0025", _STABLE_GUESS)
    dps = fp.dps
    model = lls()
    with mpmath.mp.workdps(dps):
        vals = {k: mpmath.mpf(int(v.p)) / int(v.q) for k, v in model.values.items() if v.is_Rational}
        v = mpmath.sqrt((2 * vals["E"] - vals["I"] * fp.x[1] ** 2) / vals["m"])
        J = HybridMap(model, "full", dps=dps)([v, fp.x[0], fp.x[1]], jacobian=True).jacobian
        E, _ = mpmath.eig(J)
        one = min(E, key=lambda e: abs(e - 1))
        rest = sorted((e for e in E if e is not one), key=lambda e: float(mpmath.re(e)))
        ref = sorted(fp.eigenvalues, key=lambda e: float(mpmath.re(e)))
        diff = max([abs(one - 1)] + [abs(a - b) for a, b in zip(rest, ref)])
        tol = mpmath.mpf(10) ** (-(dps - 8))
        return ClaimResult(Verdict.CONFIRMED if diff <= tol else Verdict.REFUTED, "eigenvalue 1", nstr(one, 12), nstr(diff, 3),
                           nstr(tol, 3), f"3-D eigenvalues {[mpmath.nstr(e, 12) for e in E]}; 2-D {[mpmath.nstr(e, 12) for e in ref]}.")


@claim("lls.d0.eigenvalue-minus-one", f"{GROUP}: d = 0",
       "at d = 0 the stance exerts no torque, omega is conserved in stance, and -1 is an exact eigenvalue of DP",
       "symbolic", expect=Verdict.PROVED)
def _d0(ctx):
    model = lls(d=0)
    f = model.phases[0].field
    thdd = sp.simplify(model.bind(f[5]))
    fp = _fp(ctx, "0", _STABLE_GUESS_D0)
    J = fp.jacobian
    ok = thdd == 0 and abs(J[1, 0]) <= mpmath.mpf(10) ** (-(fp.dps - 5)) and abs(J[1, 1] + 1) <= mpmath.mpf(10) ** (-(fp.dps - 5))
    return ClaimResult(Verdict.PROVED if ok else Verdict.REFUTED, None, f"thetadd = {thdd}", None, None,
                       "theta'' = 0 identically at d = 0, so omega' = -omega under P = M o F: the row (0, -1) of DP "
                       f"(computed {nstr(J[1, 0], 5)}, {nstr(J[1, 1], 12)}) gives the eigenvalue -1 for every d = 0 gait.")


@claim("lls.stability-change", f"{GROUP}: stability against the hip offset d",
       "the stable gait is asymptotically stable for d < 0 (hip behind the COM) and unstable for d > 0; at d = 0 an "
       "eigenvalue crosses -1 (flip)", "numeric", expect=Verdict.CONFIRMED)
def _stability(ctx):
    at0 = _fp(ctx, "0", _STABLE_GUESS_D0).x
    lo = _fp(ctx, "-1/1000000", at0, 20)  # Newton from the computed d = 0 gait
    hi = _fp(ctx, "1/1000000", [2 * a - b for a, b in zip(at0, lo.x)], 20)  # continued linearly in d through it
    crit_lo = min(lo.eigenvalues, key=lambda e: abs(e + 1))
    crit_hi = min(hi.eigenvalues, key=lambda e: abs(e + 1))
    ok = (lo.stability == "asymptotically stable" and hi.stability == "unstable"
          and abs(crit_lo) < 1 < abs(crit_hi) and abs(crit_lo + 1) < mpmath.mpf("1e-3")
          and abs(mpmath.im(crit_lo)) < mpmath.mpf("1e-10") and abs(mpmath.im(crit_hi)) < mpmath.mpf("1e-10"))
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.REFUTED, "change at d = 0", f"rho - 1 = {mpmath.nstr(lo.spectral_radius - 1, 5)}"
                       f" at d = -1e-6, {mpmath.nstr(hi.spectral_radius - 1, 5)} at d = 1e-6", None, None,
                       f"critical eigenvalues {mpmath.nstr(crit_lo, 12)} and {mpmath.nstr(crit_hi, 12)} (real, through -1). "
                       "The sign change of rho - 1 between d = -1e-6 and d = 1e-6 brackets the flip; this claim does not refine it "
                       "(symfactor continuation --model lls --vary d=... does, by numeric.hybrid_continuation.stability_change).")


