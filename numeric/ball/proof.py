"""Computer-assisted proof of a fixed point of ``R = R2 o R1`` and of its stability class.

Theorem proved (when ``verdict == "proved"``)
--------------------------------------------
For the model and policy given, the return map ``R`` of eq. (24) is defined and C^1 on the box
``X = x_c + [-r, r]^n`` and has **exactly one fixed point** ``x*`` in ``X``; its linearisation
``DR(x*)`` has the stated stability class.

Formulation: the FULL fixed-point problem ``F(x) = R(x) - x = 0`` on the reduced touchdown
section, by the Krawczyk operator (:mod:`.krawczyk`).  ``K(X)`` inside ``X`` gives existence
and uniqueness in ``X`` directly; no symmetry is assumed for this part.

Stability from rigorous enclosures of the eigenvalues of ``DR`` over ``X`` (which contains
``DR(x*)``), by ``acb_mat.eig`` (or, where it does not isolate them, as the roots of the
characteristic polynomial, :func:`.roots.charpoly_eigenvalues`):

* all ``|lambda| < 1`` proved, AND the independent bound ``rho(A) <= ||V^-1 A V||_inf < 1`` for
  every ``A`` in the ball ``DR(X)`` (``V`` approximate eigenvectors, :func:`spectral_radius_bound`):
  **asymptotically stable**;
* some ``|lambda| > 1`` proved: **unstable**;
* otherwise **linearly neutral (elliptic)** is proved from the factorisation when

  1. ``R2`` is an involution (symbolic Lemma 2 certificate of
     :func:`symfactor.symbolic.involution.check_flight_involution`, e.g. policy (49) with
     k = 1), and ``R1`` is one (time reversal of the stance flow, eqs. (8), (28), with
     ``y_LO > 0`` proved on the box so that Sigma o Pi = id on the reset state);
  2. ``x*`` is symmetric: ``R1 R R1 = R1 R2 = R^{-1}``, so ``R1(x*)`` is a fixed point of
     ``R``; ``R1(X)`` lies in a larger box ``X'`` on which Krawczyk proves uniqueness too,
     hence ``R1(x*) = x*`` and ``R2(x*) = x*``;
  3. then ``DR1(x*)^2 = I`` and ``DR2(x*)^2 = I``, so both determinants are ``+-1``; each
     enclosure excludes one of the two values, and the two signs are equal, so
     ``det DR(x*) = 1`` EXACTLY (for the 2DoF SLIP both are ``-1``);
  4. by 2., ``DR1(x*) DR(x*) DR1(x*) = DR(x*)^-1``: with 3. the characteristic polynomial of
     ``DR(x*)`` (even degree ``n = 2m``) is self-reciprocal, ``lambda^-m p(lambda) = q(mu)`` with
     ``mu = lambda + 1/lambda``; the ``m`` roots of ``q`` proved real, simple and with
     ``mu^2 - 4 < 0`` give ``n`` distinct non-real eigenvalues on the unit circle
     (:func:`.roots.unit_circle_spectrum`).  For ``n = 2`` this is ``tr^2 - 4 < 0``: a non-real
     pair ``lambda, conj(lambda)`` with ``|lambda|^2 = det = 1``.

  Nothing beyond linear neutrality is claimed (no KAM statement).

A singular map (``det DR`` enclosure containing 0, e.g. Fig. 5 where (52) makes ``DR``
globally singular) needs nothing special: the eigenvalue enclosures decide the class.

Assumptions that remain: the model equations (13), (17), (19), (23), (24) as implemented in
SymPy; python-flint / Arb's ball arithmetic being correct; the project's Taylor tape computing
the recurrences of the SymPy field it is compiled from.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

import mpmath
import sympy as sp
from flint import acb, acb_mat, arb, arb_mat

from symfactor.symbolic.errors import InvalidParameter, NoConvergence, SymfactorError
from symfactor.symbolic.models import SlipModel

from ..precision import CONVERSION_GUARD_DIGITS, ball_bits
from .arith import BallError, to_ball, workprec
from .krawczyk import KrawczykResult, krawczyk
from .return_map import BallReturnMap
from .roots import charpoly_eigenvalues, unit_circle_spectrum

__all__ = ["FixedPointProof", "prove_fixed_point", "STABILITY_CLASSES", "dyadic_radius", "default_radius", "jacobian_prec_for"]

STABILITY_CLASSES = ("asymptotically stable", "unstable", "linearly neutral (elliptic)", "undecided")



def centre_balls(center, names, dps: int) -> tuple[list, tuple]:
    """The box centre as exact balls (the midpoints of the converted numbers, radius 0) and its
    decimal text, at the current ``workprec``; ``names`` are the coordinates it must match."""
    c = [to_ball(v, "center") for v in center]
    if len(c) != len(names):
        raise InvalidParameter("center", center, f"{len(names)} numbers {tuple(names)}")
    c = [arb(v.mid()) for v in c]
    return c, tuple(v.str(dps + CONVERSION_GUARD_DIGITS, radius=False) for v in c)


def eigenvalue_enclosures(J, details: dict) -> list | None:
    """Enclosures of the eigenvalues of the ball matrix ``J``: by ``acb_mat.eig``, else as the roots of
    its characteristic polynomial (:func:`.roots.charpoly_eigenvalues`); ``None``, with the reason in
    ``details["eigen"]``, when neither route isolates them."""
    eigs = _eigen_enclosures(J)
    if eigs is None:  # the second route: the roots of the characteristic polynomial
        eigs = charpoly_eigenvalues(J)
    if eigs is None:
        details["eigen"] = "eigenvalues not isolated by acb_mat.eig nor as roots of the characteristic polynomial"
    return eigs

def dyadic_radius(r) -> arb:
    """The largest power of two ``<= r`` (an exact radius not above the requested one).

    ``r`` is an exact number (int, Rational, decimal string, mpf); the comparison is exact.
    """
    from symfactor.symbolic.expressions import exact_number  # noqa: PLC0415

    if isinstance(r, mpmath.mpf):
        sign, man, exp, _bc = r._mpf_
        v = sp.Integer(-man if sign else man) * sp.Integer(2) ** exp if man else sp.Integer(0)
    else:
        v = exact_number(r, "radius")
    if not (v.is_real and v > 0):
        raise InvalidParameter("radius", r, "a positive box radius")
    k = int(sp.floor(sp.log(v, 2).evalf(30)))
    while sp.Integer(2) ** k > v:
        k -= 1
    while sp.Integer(2) ** (k + 1) <= v:
        k += 1
    return arb((1, k))  # exactly 2^k


def default_radius(dps: int) -> sp.Rational:
    """Default box radius ``10^-(dps - min(10, dps // 3))``: well above the MPFR centre's error
    ``~10^-dps`` (Krawczyk's offset) and small enough for the enclosures over the box to decide."""
    return sp.Rational(1, 10 ** (dps - min(10, dps // 3)))


def jacobian_prec_for(dps: int) -> int:
    """Arb bits for the enclosures over the box: enough to resolve the neutral case's larger box
    ``X'`` (radius ``10^-(dps//3)``) to ``10^-3`` of its radius with 24 bits to spare, and at least
    64 (68 at dps 30: ``DR(X)`` to about ``1e-11``, Krawczyk contraction about ``1e-9``)."""
    return max(64, int(math.ceil((dps // 3 + 3) * math.log2(10))) + 24)


def _s(b: arb, digits: int) -> str:
    return b.mid().str(digits, radius=False)


@dataclass(frozen=True)
class FixedPointProof:
    """Outcome of :func:`prove_fixed_point` (a theorem when ``verdict == "proved"``).

    Attributes
    ----------
    verdict : {"proved", "not proved"}
    statement : str
        The theorem, in words, with the box.
    existence : bool
        Krawczyk proved a unique fixed point in the box.
    stability : str
        One of :data:`STABILITY_CLASSES` (``"undecided"`` when the enclosures do not decide).
    claim : str or None
        The stability class that was to be proved (the verdict requires it to match).
    center : tuple of str
        Box centre (exact dyadic numbers, printed to ``dps + 10`` digits).
    radius : arb
        Exact box radius.
    eigenvalues : list of acb
        Enclosures of the eigenvalues of ``DR`` over the box.
    det : arb
        Enclosure of ``det DR`` over the box.
    reason : str
        Why the verdict is what it is (the certificates used, or the one that failed).
    seconds : float
        Wall time of the proof (ball arithmetic only; ``center_seconds`` for the MPFR centre).
    details : dict
        Krawczyk contraction/offset, step counts, the neutral-case certificates, precision.
    jacobian : list of lists of arb or None
        Enclosure of ``DR`` over the box (kept with ``keep_jacobian=True``; not serialised).
    """

    model: str
    policy: str
    params: dict
    statement: str
    verdict: str
    existence: bool
    stability: str
    claim: str | None
    center: tuple
    radius: arb
    eigenvalues: list
    det: arb | None
    reason: str
    seconds: float
    center_seconds: float
    dps: int
    prec: int
    details: dict = field(default_factory=dict)
    jacobian: list | None = field(default=None, repr=False, compare=False)

    def to_dict(self, id: str = "") -> dict:
        """The JSON object of the ``prove`` contract."""
        d = self.dps
        eig = [[_s(e.real, d), _s(e.imag, d), f"{float(max(e.real.rad(), e.imag.rad())):.3e}"] for e in self.eigenvalues]
        return {
            "id": id,
            "model": self.model,
            "policy": self.policy,
            "params": dict(self.params),
            "statement": self.statement,
            "verdict": self.verdict,
            "box": {"center": list(self.center), "radius": f"{float(self.radius):.6e}"},
            "eigenvalue_enclosures": eig,
            "det": None if self.det is None else [_s(self.det, d), f"{float(self.det.rad()):.3e}"],
            "stability": self.stability,
            "claim": self.claim,
            "existence": self.existence,
            "reason": self.reason,
            "seconds": round(self.seconds, 3),
            "center_seconds": round(self.center_seconds, 3),
            "dps": d,
            "prec": self.prec,
            "details": self.details,
        }


def _eigen_enclosures(J):
    """Rigorous eigenvalue enclosures of the ball matrix ``J`` (Arb; ``None`` if not isolated)."""
    A = acb_mat([[acb(v) for v in row] for row in J])
    for kw in ({}, {"algorithm": "rump"}, {"multiple": True}):
        try:
            E = A.eig(**kw)
        except ValueError:
            continue
        if all(e.is_finite() for e in E):
            return list(E)
    return None


def _classify(eigs, rho_bound=None):
    """Class from eigenvalue enclosures; "asymptotically stable" also needs ``rho_bound < 1``
    (the independent similarity-norm bound of :func:`spectral_radius_bound`) when given."""
    mags = [abs(e) for e in eigs]
    if all(m < 1 for m in mags) and (rho_bound is None or rho_bound < 1):
        return "asymptotically stable"
    if any(m > 1 for m in mags):
        return "unstable"
    return "undecided"


def spectral_radius_bound(J):
    """Rigorous upper bound of the spectral radius of EVERY matrix in the ball matrix ``J``.

    With ``V`` the (exact, midpoint) approximate eigenvector matrix of ``mid J`` and ``W`` a ball
    enclosure of ``V^-1``, every ``A`` in ``J`` has ``rho(A) = rho(V^-1 A V) <= ||W J V||_inf``
    (inclusion principle).  This does not rely on how ``acb_mat.eig`` treats ball input.
    Returns ``None`` when ``V`` is not invertible in ball arithmetic.
    """
    n = len(J)
    A = acb_mat([[acb(v) for v in row] for row in J])
    Am = acb_mat([[acb(A[i, j].real.mid(), A[i, j].imag.mid()) for j in range(n)] for i in range(n)])
    try:
        _E, R = Am.eig(right=True, algorithm="approx")
    except (ValueError, NotImplementedError):
        return None
    V = acb_mat([[acb(R[i, j].real.mid(), R[i, j].imag.mid()) for j in range(n)] for i in range(n)])
    try:
        W = V.inv()
    except ZeroDivisionError:
        return None
    M = W * A * V
    return max(sum((abs(M[i, j]) for j in range(n)), arb(0)) for i in range(n))


def _det(J):
    """Enclosure of ``det J`` for the ball matrix ``J`` (``arb_mat.det``)."""
    return arb_mat(J).det()


def _trace(J):
    return sum((J[i][i] for i in range(len(J))), arb(0))


def _params(model, policy):
    out = {k: str(v) for k, v in model.params.items()}
    out.update({k: str(v) for k, v in getattr(policy, "params", {}).items()})
    return out


@functools.singledispatch
def prove_fixed_point(model, policy=None, *, guess=None, dps: int = 30, radius=None, center=None,
                      claim: str | None = None, prec: int | None = None, order: int | None = None,
                      remainder_factor=None, neutral_radius=None, keep_jacobian: bool = False,
                      jacobian_prec: int | None = None, section: str | None = None) -> FixedPointProof:
    """Prove existence, uniqueness and the stability class of a fixed point of ``R`` in a box.

    One extension point (:func:`functools.singledispatch` on the model's type): each model kind
    registers its prover next to its implementation, so no caller branches on the kind.  A
    :class:`~symfactor.symbolic.models.SlipModel` is proved here (this docstring is the SLIP's);
    a :class:`~symfactor.symbolic.models.hybrid.HybridModel` (its control law part of its
    equations: ``policy`` must be ``None``; ``section`` picks the section) by
    :func:`~.hybrid_proof.prove_hybrid_fixed_point`, registered in :mod:`.hybrid_proof`.  Any
    other type is refused (:class:`InvalidParameter`).

    Parameters
    ----------
    model : SlipModel
    policy : Policy
        A SymPy policy (callables cannot be enclosed).
    guess : sequence, optional
        Starting point of the MPFR fixed-point search (default: the symmetric-orbit scan).
    dps : int
        Digits of the MPFR centre; the Arb precision is ``ceil(dps log2 10) + 40`` bits
        (:func:`symfactor.numeric.precision.ball_bits`).
    radius : number, optional
        Box radius; the largest power of two not above it is used.  Default
        :func:`default_radius`: ``10^-(dps-10)`` from dps 30 on (so ``<= 1e-20`` at dps 30),
        ``10^-(dps - dps//3)`` below (``1e-10`` at dps 15, where a box of ``1e-5`` is too wide for
        the eigenvalue enclosures to decide the class).
    center : sequence, optional
        Box centre (exact numbers); default the MPFR fixed point.  (A shifted centre is an
        honesty test: the proof must then fail.)
    claim : str, optional
        Stability class to prove; the verdict is "proved" only if it is the one proved.
    prec, order : int, optional
        Arb bits and Taylor order (defaults from ``dps``).
    jacobian_prec : int, optional
        Arb bits of the enclosure of ``R`` and ``DR`` over the box(es) (default
        :func:`jacobian_prec_for`).  ``R(c)`` at the centre is enclosed at ``prec``: it decides
        the Krawczyk offset, so it must be far tighter than the box.  ``DR(X)`` only enters
        through ``(I - C DR(X)) (X - c)`` and the eigenvalue enclosures, which need about 12
        digits; a lower precision (and the Taylor order it implies) is still rigorous and makes
        the variational pass, the bulk of the proof, several times cheaper.
    remainder_factor : number, optional
        Honesty tests: inflate the Taylor remainder balls by this factor.
    neutral_radius : number, optional
        Radius of the larger uniqueness box ``X'`` of the neutral-case argument (default
        ``10^-(dps/3)``).
    keep_jacobian : bool
        Keep the ``DR`` enclosure on the result (for further certificates on it).

    Returns
    -------
    FixedPointProof
    """
    raise InvalidParameter("model", model, "a SlipModel (slip2d / slip3d) or a HybridModel")


@prove_fixed_point.register(SlipModel)
def _prove_slip(model: SlipModel, policy=None, *, guess=None, dps: int = 30, radius=None, center=None,
                claim: str | None = None, prec: int | None = None, order: int | None = None,
                remainder_factor=None, neutral_radius=None, keep_jacobian: bool = False,
                jacobian_prec: int | None = None, section: str | None = None) -> FixedPointProof:
    """:func:`prove_fixed_point` of a SlipModel (the parameters are documented there)."""
    if section is not None:
        raise InvalidParameter("section", section, "None for a SlipModel (its section is the touchdown section)")
    if claim is not None and claim not in STABILITY_CLASSES[:3]:
        raise InvalidParameter("claim", claim, f"one of {STABILITY_CLASSES[:3]}")
    from symfactor.numeric._util import check_dps  # noqa: PLC0415

    check_dps(dps)
    from symfactor.symbolic.policy import Policy  # noqa: PLC0415

    if not isinstance(policy, Policy):
        raise InvalidParameter("policy", policy, "a SymPy Policy (a callable policy has no expression to enclose)")
    prec = ball_bits(dps) if prec is None else prec
    jprec = min(prec, jacobian_prec_for(dps)) if jacobian_prec is None else jacobian_prec
    n = len(model.reduced)
    t_center = time.perf_counter()
    fp = None
    if center is None:
        from symfactor.numeric.fixed_point import find_fixed_point  # noqa: PLC0415 - MPFR centre (a guess only)

        try:
            fp = find_fixed_point(model, policy, guess=guess, dps=dps)
        except NoConvergence as exc:  # no centre: nothing to prove (bad input stays an error)
            r = dyadic_radius(default_radius(dps) if radius is None else radius)
            return _result(model, getattr(policy, "name", "") or str(policy), _params(model, policy),
                           "R = R2 o R1 has a fixed point near the MPFR centre", False, "undecided", claim, (), r, [],
                           None, f"no MPFR fixed point to centre the box on: {exc}", time.perf_counter(), 0.0, dps,
                           prec, {"prec": prec})
        center = fp.x
    center_seconds = time.perf_counter() - t_center
    t0 = time.perf_counter()
    r = dyadic_radius(default_radius(dps) if radius is None else radius)
    params = _params(model, policy)
    pol_txt = getattr(policy, "name", "") or str(policy)
    pol_expr = str(getattr(policy, "expr", policy))
    details: dict = {"prec": prec, "jacobian_prec": jprec}
    eigs: list = []
    det = None
    stability = "undecided"
    existence = False
    with workprec(prec):
        c, center_txt = centre_balls(center, model.coordinate_names, dps)
        brm = BallReturnMap(model, policy, prec=prec, order=order, remainder_factor=remainder_factor)
        brj = brm if jprec == prec else BallReturnMap(model, policy, prec=jprec, order=order,
                                                      remainder_factor=remainder_factor)
        box = [arb(v, r) for v in c]

        def stmt(stab):
            return (f"R = R2 o R1 ({model!r}, policy phi = {pol_expr}) has exactly one fixed point x* in the box "
                    f"|x - c|_inf <= {float(r):.3e} around c = ({', '.join(v[:dps] for v in center_txt)}); "
                    f"DR(x*) is {stab}")

        try:
            rc = brm.R(c)
            rb = brj.R(box, jacobian=True)
        except (BallError, SymfactorError, ZeroDivisionError, ValueError) as exc:
            return _result(model, pol_txt, params, stmt(claim or "classified"), False, "undecided", claim, center_txt,
                           r, [], None, f"enclosure failed: {exc}", t0, center_seconds, dps, prec, details)
        F = [a - b for a, b in zip(rc.x, c)]
        J = [[rb.jacobian[i][j] - (1 if i == j else 0) for j in range(n)] for i in range(n)]
        kr = krawczyk(c, r, F, J)
        existence = kr.contained
        details.update({
            "krawczyk_contraction": kr.contraction, "krawczyk_offset": kr.offset,
            "residual_enclosure": [f"{float(abs(v.mid())):.3e} +/- {float(v.rad()):.3e}" for v in F],
            "stance_steps": rb.stance.steps, "touchdown_cells": rb.flight.cells,
            "liftoff_time": [_s(rb.stance.t, dps), f"{float(rb.stance.t.rad()):.3e}"],
            "touchdown_time": [_s(rb.flight.t, dps), f"{float(rb.flight.t.rad()):.3e}"],
            "stance_radius_growth": rb.stance.growth,
            "jacobian_radius": f"{max(float(v.rad()) for row in rb.jacobian for v in row):.3e}",
        })
        DR = rb.jacobian
        det = _det(DR)
        details["singular"] = bool(det.contains(0))
        eigs = eigenvalue_enclosures(DR, details)
        if eigs is None:
            eigs = []
            stability = "undecided"
        else:
            rho = spectral_radius_bound(DR)
            details["spectral_radius_bound"] = None if rho is None else f"{float(arb(rho.upper())):.12f}"
            stability = _classify(eigs, rho)
        neutral_reason = ""
        if existence and stability == "undecided":
            stability, neutral_reason, extra = _neutral(model, policy, brj, c, rc, rb, dps, neutral_radius)
            neutral_eigs = extra.pop("_eigs", None)
            details.update(extra)
            if stability == "linearly neutral (elliptic)":
                details["acb_eig"] = [e.str(8) for e in eigs]
                eigs = neutral_eigs
        if not existence:
            reason = (f"Krawczyk: K(X) not inside X (contraction {kr.contraction:.3g}, centre offset {kr.offset:.3g} "
                      "in units of the radius)")
        elif stability == "undecided":
            reason = "existence and uniqueness proved; the eigenvalue enclosures do not decide the stability class" + (
                f" ({neutral_reason})" if neutral_reason else "")
        elif claim is not None and claim != stability:
            reason = f"existence and uniqueness proved, but the proved class is '{stability}', not the claimed '{claim}'"
        else:
            how = {"asymptotically stable": "all eigenvalue enclosures inside the unit disc",
                   "unstable": "an eigenvalue enclosure outside the unit disc",
                   "linearly neutral (elliptic)": neutral_reason}[stability]
            reason = (f"Krawczyk K(X) inside X (contraction {kr.contraction:.3g}); {how}"
                      + ("; det DR enclosure contains 0 (singular map)" if details["singular"] else ""))
        ok = existence and stability != "undecided" and (claim is None or claim == stability)
        return _result(model, pol_txt, params, stmt(claim or (stability if stability != "undecided" else "classified")),
                       ok, stability, claim, center_txt, r, eigs, det, reason, t0, center_seconds, dps, prec, details,
                       existence=existence, jacobian=DR if keep_jacobian else None)


def _result(model, pol, params, statement, ok, stability, claim, center, r, eigs, det, reason, t0, cs, dps, prec,
            details, existence=False, jacobian=None):
    return FixedPointProof(model=repr(model), policy=pol, params=params, statement=statement,
                           verdict="proved" if ok else "not proved", existence=existence, stability=stability,
                           claim=claim, center=center, radius=r, eigenvalues=list(eigs), det=det, reason=reason,
                           seconds=time.perf_counter() - t0, center_seconds=cs, dps=dps, prec=prec, details=details,
                           jacobian=jacobian)


def _neutral(model, policy, brm, c, rc, rb, dps, neutral_radius):
    """The neutral (elliptic) case from the involution structure (see the module docstring).

    ``rc`` is the enclosure of ``R(c)`` already computed at the full precision; ``brm`` encloses
    over the larger box ``X'`` (at the Jacobian precision)."""
    from symfactor.symbolic.involution import check_flight_involution, stance_lemma2_proof  # noqa: PLC0415

    extra: dict = {}
    inv = check_flight_involution(model, policy)
    extra["R2_involution"] = inv.status
    if inv.status != "proved":
        return "undecided", f"R2 is not proved an involution (Lemma 2 status '{inv.status}')", extra
    st_ok, _steps = stance_lemma2_proof()
    extra["R1_involution"] = "proved" if st_ok else "not proved"
    r1 = rb.factors[0]
    if not (st_ok and r1.lifts_back):
        return "undecided", "R1 not proved an involution on the box (y_LO > 0 or the stance Lemma 2 failed)", extra
    rp = dyadic_radius(sp.Rational(1, 10 ** max(dps // 3, 5)) if neutral_radius is None else neutral_radius)
    cb = [arb(v, rp) for v in c]
    try:
        rbig = brm.R(cb, jacobian=True)
    except (BallError, SymfactorError, ZeroDivisionError, ValueError) as exc:
        return "undecided", f"enclosure over the larger box failed: {exc}", extra
    n = len(c)
    kb = krawczyk(c, rp, [a - b for a, b in zip(rc.x, c)],
                  [[rbig.jacobian[i][j] - (1 if i == j else 0) for j in range(n)] for i in range(n)])
    extra["symmetric_box_radius"] = f"{float(rp):.3e}"
    extra["symmetric_box_krawczyk"] = kb.contraction
    if not kb.contained:
        return "undecided", "uniqueness in the larger box X' not proved", extra
    big = [arb(v, rp) for v in c]
    if not all(b.contains_interior(v) for b, v in zip(big, r1.x)):
        return "undecided", "R1(X) not proved inside X'", extra
    # R1(x*) is a fixed point of R (R1 R R1 = R^-1) inside X', where the fixed point is unique:
    # R1(x*) = x* and R2(x*) = R(x*) = x* (Definition 6)
    extra["symmetric"] = True
    d1 = _det(r1.jacobian)
    d2 = _det(rb.factors[1].jacobian)
    extra["det_DR1"] = [_s(d1, dps), f"{float(d1.rad()):.3e}"]
    extra["det_DR2"] = [_s(d2, dps), f"{float(d2.rad()):.3e}"]
    s1, s2 = _unit_sign(d1), _unit_sign(d2)
    if s1 is None or s1 != s2:
        return "undecided", "det DR1, det DR2 not isolated at the same value +1 or -1", extra
    tr = _trace(rb.jacobian)
    extra["trace"] = [_s(tr, dps), f"{float(tr.rad()):.3e}"]
    # det DR(x*) = 1 and DR1 DR DR1 = DR^-1 (R1 R R1 = R^-1 at the symmetric x*): the spectrum is
    # self-reciprocal, and unit_circle_spectrum proves it on the unit circle (for n = 2: tr^2 - 4 < 0)
    eigs, mus, disc = unit_circle_spectrum(rb.jacobian)
    if eigs is None:
        return "undecided", mus, extra
    worst = max(disc, key=lambda b: float(b.mid()))
    extra["discriminant"] = [_s(worst, dps), f"{float(worst.rad()):.3e}"]
    extra["chebyshev_roots"] = [[_s(v, dps), f"{float(v.rad()):.3e}"] for v in mus]
    extra["_eigs"] = eigs
    return ("linearly neutral (elliptic)",
            "R1, R2 involutions (stance time reversal; Lemma 2 for the flight policy, proved symbolically); the fixed "
            f"point is symmetric (unique in X' of radius {float(rp):.2e} which contains R1(X)); "
            f"det DR1 = det DR2 = {s1:+d} (enclosures {_pm(d1)}, {_pm(d2)} exclude {-s1:+d}), so det DR(x*) = 1 exactly and the spectrum is "
            "self-reciprocal (DR1 DR DR1 = DR^-1); mu = lambda + 1/lambda real with mu^2 - 4 in "
            f"{', '.join(_pm(v) for v in disc)} < 0: {len(eigs)} distinct non-real eigenvalues on the unit circle",
            extra)


def _unit_sign(d: arb):
    """``+1`` or ``-1`` if the enclosure ``d`` of a number known to be ``+-1`` excludes the other value, else None."""
    plus, minus = bool(d.contains(1)), bool(d.contains(-1))
    return None if plus == minus else (1 if plus else -1)


def _pm(b: arb) -> str:
    return f"{_s(b, 12)} +/- {float(b.rad()):.1e}"
