"""Computer-assisted proof of a fixed point of the return map of any HybridModel and of its stability.

Theorem proved (when ``verdict == "proved"``)
--------------------------------------------
For the model (its parameter values bound) and the section given, the return map
``P = post o Pi o cycle o Sigma`` (:class:`~.hybrid_map.BallHybridMap`) is defined and C^1 on the
box ``X = c + [-r, r]^n`` and has **exactly one fixed point** ``x*`` in ``X``; ``DP(x*)`` has the
stated stability class.

Formulation: the full fixed-point problem ``F(x) = P(x) - x = 0`` on the section (for the LLS:
``(delta, omega)`` at fixed energy ``E``), by the Krawczyk operator (:mod:`.krawczyk`); no
symmetry is assumed.  Stability from rigorous eigenvalue enclosures of ``DP`` over ``X`` with the
classification of :mod:`.proof` (all ``|lambda| < 1`` and the similarity-norm bound < 1:
asymptotically stable; some ``|lambda| > 1``: unstable).  The neutral (elliptic) class needs
the SLIP's factorisation ``R = R2 o R1`` into involutions; a HybridModel's map is not factored
here, so a neutral fixed point stays ``undecided`` with that reason.

Assumptions that remain: the model's SymPy equations; python-flint / Arb being correct; the
engine's Taylor tape computing the recurrences of the SymPy field it is compiled from.
"""

from __future__ import annotations

import time

import sympy as sp
from flint import arb

from symfactor.symbolic.errors import InvalidParameter, InvalidState, NoConvergence, NoLiftoff, SymfactorError
from symfactor.symbolic.models.hybrid import HybridModel

from ..precision import ball_bits
from .arith import BallError, workprec
from .hybrid_map import BallHybridMap
from .krawczyk import krawczyk
from .proof import (STABILITY_CLASSES, FixedPointProof, _classify, _det, _result, _s, centre_balls,
                    eigenvalue_enclosures, default_radius, dyadic_radius, jacobian_prec_for, prove_fixed_point,
                    spectral_radius_bound)

__all__ = ["prove_hybrid_fixed_point", "prove_hybrid_fixed_points", "POLICY_LABEL"]

#: ``policy`` of a HybridModel proof: the control law (if any) is part of the model's equations.
POLICY_LABEL = "model-defined"


def _mpfr_centres(model, section, guess, dps):
    from symfactor.numeric.hybrid_fixed_point import fixed_points  # noqa: PLC0415 - MPFR centre (a guess only)

    return fixed_points(model, section=section, dps=dps, guess=guess)


def prove_hybrid_fixed_points(model: HybridModel, *, section: str | None = None, dps: int = 30, **kw) -> list:
    """Every fixed point the MPFR scan of the section's box finds, each proved by
    :func:`prove_hybrid_fixed_point` (keyword arguments passed on)."""
    t = time.perf_counter()
    fps = _mpfr_centres(model, section, None, dps)
    each = (time.perf_counter() - t) / max(len(fps), 1)
    return [prove_hybrid_fixed_point(model, section=section, dps=dps, center=fp.x, center_seconds=each, **kw)
            for fp in fps]


def prove_hybrid_fixed_point(model: HybridModel, *, section: str | None = None, guess=None, dps: int = 30,
                             radius=None, center=None, claim: str | None = None, prec: int | None = None,
                             order: int | None = None, remainder_factor=None, keep_jacobian: bool = False,
                             jacobian_prec: int | None = None, center_seconds: float = 0.0) -> FixedPointProof:
    """Prove existence, uniqueness and the stability class of a fixed point of ``P`` in a box.

    Parameters
    ----------
    model : HybridModel
        Runnable (policy variables bound).
    section : str, optional
        Section name (default the model's first).
    guess : sequence, optional
        Start of the MPFR Newton that finds the centre (default: the section's scan, which must
        find exactly one fixed point; use :func:`prove_hybrid_fixed_points` for all).
    dps : int
        Digits of the MPFR centre; Arb precision ``ceil(dps log2 10) + 40`` bits (:func:`~symfactor.numeric.precision.ball_bits`).
    radius : number, optional
        Box radius (largest power of two not above it; default
        :func:`~.proof.default_radius`, ``<= 1e-20`` at dps 30).
    center : sequence, optional
        Exact box centre (default the MPFR fixed point; a shifted centre is an honesty test).
    claim : str, optional
        Stability class to prove; the verdict is "proved" only if it is the one proved.
    prec, order, jacobian_prec : int, optional
        As for :func:`~.proof.prove_fixed_point`: ``P(c)`` at ``prec``, ``P`` and ``DP`` over the
        box at ``jacobian_prec`` (default :func:`~.proof.jacobian_prec_for`).
    remainder_factor : number, optional
        Honesty tests: inflate every Taylor remainder ball.

    Returns
    -------
    FixedPointProof
        ``policy`` is :data:`POLICY_LABEL`; ``details["section"]`` names the section.

    Raises
    ------
    InvalidParameter
        Bad input: not a runnable HybridModel, an unknown section or claim, a centre of the wrong
        length, no guess while the scan finds several fixed points (or the section has no scan
        box).  A guess from which the MPFR Newton does not converge is not an error: the verdict
        is "not proved" with that reason, as for every failed certificate.
    """
    if not isinstance(model, HybridModel):
        raise InvalidParameter("model", model, "a HybridModel (lls, oscillator, a model file)")
    if not model.runnable:
        raise InvalidParameter("model", model.name, f"a model with its policy variables {list(model.policy)} bound")
    if claim is not None and claim not in STABILITY_CLASSES[:3]:
        raise InvalidParameter("claim", claim, f"one of {STABILITY_CLASSES[:3]}")
    from symfactor.numeric._util import check_dps  # noqa: PLC0415

    check_dps(dps)
    sec = model.section(section)
    n = len(sec.coordinates)
    prec = ball_bits(dps) if prec is None else prec
    jprec = min(prec, jacobian_prec_for(dps)) if jacobian_prec is None else jacobian_prec
    r = dyadic_radius(default_radius(dps) if radius is None else radius)
    params = {k: sp.sstr(v) for k, v in model.values.items()}
    details: dict = {"section": sec.name, "coordinates": sec.coordinate_names, "prec": prec, "jacobian_prec": jprec,
                     "formulation": "Krawczyk on F(x) = P(x) - x on the section (no symmetry reduction)"}
    if center is None:
        t_c = time.perf_counter()
        try:
            fps = _mpfr_centres(model, sec.name, guess, dps)
        except (NoConvergence, InvalidState, NoLiftoff) as exc:  # no centre: nothing to prove (bad input stays an error)
            return _result(model, POLICY_LABEL, params, "P has a fixed point near the MPFR centre", False, "undecided",
                           claim, (), r, [], None, f"no MPFR fixed point to centre the box on: {exc}",
                           time.perf_counter(), 0.0, dps, prec, details)
        if len(fps) != 1:
            found = "; ".join("(" + ", ".join(f"{float(v):.6g}" for v in fp.x) + ")" for fp in fps)
            raise InvalidParameter("guess", None, f"a starting point: the scan found {len(fps)} fixed points "
                                   f"{found} (or prove them all with prove_hybrid_fixed_points)")
        center = fps[0].x
        center_seconds = time.perf_counter() - t_c
    t0 = time.perf_counter()
    with workprec(prec):
        c, center_txt = centre_balls(center, sec.coordinate_names, dps)

        def stmt(stab):
            return (f"P = post o Pi o cycle o Sigma of {model!r} on section '{sec.name}' ({', '.join(sec.coordinate_names)}) "
                    f"has exactly one fixed point x* in the box |x - c|_inf <= {float(r):.3e} around "
                    f"c = ({', '.join(v[:dps] for v in center_txt)}); DP(x*) is {stab}")

        try:
            bm = BallHybridMap(model, sec.name, prec=prec, order=order, remainder_factor=remainder_factor)
            bj = bm if jprec == prec else BallHybridMap(model, sec.name, prec=jprec, order=order,
                                                         remainder_factor=remainder_factor)
        except InvalidParameter as exc:
            return _result(model, POLICY_LABEL, params, stmt(claim or "classified"), False, "undecided", claim,
                           center_txt, r, [], None, f"the ball path cannot handle this model: {exc}", t0,
                           center_seconds, dps, prec, details)
        details["starts_on_guard"] = list(bm.starts_on_guard)
        box = [arb(v, r) for v in c]
        try:
            pc = bm(c)
            pb = bj(box, jacobian=True)
        except (BallError, SymfactorError, ZeroDivisionError, ValueError) as exc:
            return _result(model, POLICY_LABEL, params, stmt(claim or "classified"), False, "undecided", claim,
                           center_txt, r, [], None, f"enclosure failed: {exc}", t0, center_seconds, dps, prec, details)
        F = [a - b for a, b in zip(pc.x, c)]
        DP = pb.jacobian
        J = [[DP[i][j] - (1 if i == j else 0) for j in range(n)] for i in range(n)]
        kr = krawczyk(c, r, F, J)
        existence = kr.contained
        details.update({
            "krawczyk_contraction": kr.contraction, "krawczyk_offset": kr.offset,
            "residual_enclosure": [f"{float(abs(v.mid())):.3e} +/- {float(v.rad()):.3e}" for v in F],
            "steps": [fl.steps for fl in pb.flows],
            "event_times": [[_s(fl.t, dps), f"{float(fl.t.rad()):.3e}"] for fl in pc.flows],
            "event_newton_contracted": [fl.newton_contracted for fl in pb.flows],
            "radius_growth": [fl.growth for fl in pb.flows],
            "jacobian_radius": f"{max(float(v.rad()) for row in DP for v in row):.3e}",
        })
        det = _det(DP)
        details["singular"] = bool(det.contains(0))
        eigs = eigenvalue_enclosures(DP, details)
        if eigs is None:
            eigs, stability = [], "undecided"
        else:
            rho = spectral_radius_bound(DP)
            details["spectral_radius_bound"] = None if rho is None else f"{float(arb(rho.upper())):.12f}"
            stability = _classify(eigs, rho)
        if not existence:
            reason = (f"Krawczyk: K(X) not inside X (contraction {kr.contraction:.3g}, centre offset {kr.offset:.3g} "
                      "in units of the radius)")
        elif stability == "undecided":
            reason = ("existence and uniqueness proved; the eigenvalue enclosures do not decide the stability class "
                      "(the neutral case needs a factorisation into involutions, done for the SLIP only)")
        elif claim is not None and claim != stability:
            reason = f"existence and uniqueness proved, but the proved class is '{stability}', not the claimed '{claim}'"
        else:
            how = {"asymptotically stable": "all eigenvalue enclosures inside the unit disc",
                   "unstable": "an eigenvalue enclosure outside the unit disc"}[stability]
            reason = (f"Krawczyk K(X) inside X (contraction {kr.contraction:.3g}); {how}"
                      + ("; det DP enclosure contains 0 (singular map)" if details["singular"] else ""))
        ok = existence and stability != "undecided" and (claim is None or claim == stability)
        return _result(model, POLICY_LABEL, params,
                       stmt(claim or (stability if stability != "undecided" else "classified")), ok, stability, claim,
                       center_txt, r, eigs, det, reason, t0, center_seconds, dps, prec, details,
                       existence=existence, jacobian=DP if keep_jacobian else None)


@prove_fixed_point.register(HybridModel)
def _prove_hybrid(model: HybridModel, policy=None, *, guess=None, dps: int = 30, radius=None, center=None,
                  claim: str | None = None, prec: int | None = None, order: int | None = None,
                  remainder_factor=None, neutral_radius=None, keep_jacobian: bool = False,
                  jacobian_prec: int | None = None, section: str | None = None) -> FixedPointProof:
    """:func:`~.proof.prove_fixed_point` of a HybridModel: :func:`prove_hybrid_fixed_point` (no policy)."""
    if policy is not None or neutral_radius is not None:
        raise InvalidParameter("policy", policy, f"None for the HybridModel {model.name} (its control law is part "
                               "of the model; neutral_radius is the SLIP's)")
    return prove_hybrid_fixed_point(model, section=section, guess=guess, dps=dps, radius=radius, center=center,
                                    claim=claim, prec=prec, order=order, remainder_factor=remainder_factor,
                                    keep_jacobian=keep_jacobian, jacobian_prec=jacobian_prec)
