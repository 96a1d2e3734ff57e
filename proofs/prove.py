"""The paper's gaits as computer-assisted proofs (issue 12): catalogue, runner and JSON.

Each :class:`Gait` names a model, a policy and the stability class the paper states for its
fixed point; :func:`prove_gaits` runs :func:`symfactor.numeric.ball.prove_fixed_point` on each
(existence and uniqueness in a box of radius <= 1e-20 at dps 30, Krawczyk; stability from
eigenvalue enclosures; the neutral case from the involution structure) and returns the JSON of
the ``prove`` contract::

    {"proofs": [{"id", "model", "policy", "params", "statement", "verdict", "box": {"center",
                 "radius"}, "eigenvalue_enclosures": [["re", "im", "radius"], ...], "stability",
                 "reason", "seconds", ...}], "summary": {...}}

Gaits:

* ``fig3a.k=...``: Fig. 3(a), policy (49) ``omega t + k acos(z0) + alpha_A`` with
  ``E0 = 2.1, gamma = 13, omega = 14, alpha_A = pi``; the paper: asymptotically stable for
  k < 1, neutral for k = 1 (R2 an involution), unstable for k > 1.
* ``fig5.3dof``: the Fig. 5 caption, 3DoF with policy (52), beta read from the horizontal
  (the reading under which the caption's fixed point exists; see the ``fig5.stable-3dof``
  claim): asymptotically stable, and ``DR`` singular (Sec. 3.4).
* ``det-misleads.2dof``: policy (49) with ``omega = 4, k = 0`` -- ``|det DR| < 1`` and yet a
  real eigenvalue below -1: proved unstable, with both facts proved from enclosures (the
  det test alone would suggest stability).  Found with the MPFR engine (a scan of omega, k).
"""

from __future__ import annotations

import fnmatch
import time
from dataclasses import dataclass

import sympy as sp
from symfactor.numeric.ball.arith import workprec
from symfactor.numeric.ball.proof import FixedPointProof, _det, prove_fixed_point
from symfactor.numeric.ball.roots import charpoly_eigenvalues
from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models import slip2d, slip3d
from symfactor.symbolic.policy import body_constant, rhex

__all__ = ["Gait", "PAPER_GAITS", "gait_ids", "prove_gait", "prove_gaits", "proofs_json", "interval_verdict"]

FIG3A_K = ("1/6", "1/2", "1", "2", "33/10")
FIG5_BETA = sp.Rational(10562, 10000)


@dataclass(frozen=True)
class Gait:
    """One gait to prove: ``build() -> (model, policy)`` and the class the paper states."""

    id: str
    ref: str
    build: object
    claim: str
    extra: str = ""


def _fig3a(k):
    return lambda: (slip2d(), rhex(14, sp.Rational(k), sp.pi))


def _paper_class(k: str) -> str:
    v = sp.Rational(k)
    return "asymptotically stable" if v < 1 else ("linearly neutral (elliptic)" if v == 1 else "unstable")


PAPER_GAITS = tuple(
    [Gait(f"fig3a.k={k}", "Fig. 3(a); eq. (49); Sec. 3.3.2", _fig3a(k), _paper_class(k)) for k in FIG3A_K]
    + [Gait("fig5.3dof", "Fig. 5 caption; eq. (52); Sec. 3.4",
            lambda: (slip3d(), body_constant(sp.pi / 2 - FIG5_BETA)), "asymptotically stable"),
       Gait("det-misleads.2dof", "eq. (49) with omega = 4, k = 0 (|det DR| < 1, a real eigenvalue < -1)",
            lambda: (slip2d(), rhex(4, 0, sp.pi)), "unstable", extra="det-misleads")]
)


def gait_ids() -> list[str]:
    return [g.id for g in PAPER_GAITS]


def _det_misleads(proof: FixedPointProof, J) -> tuple[bool, str]:
    """``|det DR| < 1`` and a real eigenvalue ``< -1``, both from enclosures over the box."""
    with workprec(proof.prec):
        d = _det(J)
        eig = charpoly_eigenvalues(J)
        if eig is None or not all(e.imag == 0 for e in eig):
            return False, "real eigenvalues not proved (the characteristic polynomial's roots not isolated as real)"
        low = min(eig, key=lambda e: float(e.real.mid())).real
        ok = bool(abs(d) < 1 and low < -1)
        pm = lambda b: f"{b.mid().str(12, radius=False)} +/- {float(b.rad()):.1e}"  # noqa: E731
        return ok, (f"|det DR| in {pm(abs(d))} < 1 and a real eigenvalue in {pm(low)} < -1 proved" if ok else
                    f"det {pm(d)}, smallest real eigenvalue {pm(low)}: not both proved")


def prove_gait(gait: Gait, *, dps: int = 30, **kw) -> dict:
    """Prove one catalogue gait; the JSON object of the contract."""
    model, policy = gait.build()
    proof = prove_fixed_point(model, policy, dps=dps, claim=gait.claim, keep_jacobian=bool(gait.extra), **kw)
    obj = proof.to_dict(gait.id)
    obj["ref"] = gait.ref
    with workprec(proof.prec):  # eigenvalue enclosures whose imaginary part excludes 0
        obj["nonreal_eigenvalues"] = sum(1 for e in proof.eigenvalues if not e.imag.contains(0))
    if gait.extra == "det-misleads":
        if proof.jacobian is None:
            ok, why = False, "no Jacobian enclosure"
        else:
            ok, why = _det_misleads(proof, proof.jacobian)
        obj["statement"] += "; moreover |det DR| < 1 and DR has a real eigenvalue < -1 (the det test alone misleads)"
        obj["reason"] += "; " + why
        if not ok:
            obj["verdict"] = "not proved"
    return obj


def prove_gaits(only: str | None = None, *, dps: int = 30, gaits=PAPER_GAITS) -> dict:
    """Prove the catalogue gaits whose id matches the glob ``only`` (all by default)."""
    chosen = [g for g in gaits if only is None or fnmatch.fnmatch(g.id, only)]
    if not chosen:
        raise InvalidParameter("--only", only, f"a glob matching some of {[g.id for g in gaits]}")
    t0 = time.perf_counter()
    proofs = [prove_gait(g, dps=dps) for g in chosen]
    return proofs_json(proofs, time.perf_counter() - t0, dps)


def proofs_json(proofs: list, wall: float, dps: int) -> dict:
    """The ``{"proofs", "summary"}`` object for a list of proof dicts."""
    n_ok = sum(p["verdict"] == "proved" for p in proofs)
    return {"proofs": proofs,
            "summary": {"proved": n_ok, "not_proved": len(proofs) - n_ok, "total": len(proofs), "dps": dps,
                        "ball_seconds": round(sum(p["seconds"] for p in proofs), 3),
                        "center_seconds": round(sum(p["center_seconds"] for p in proofs), 3),
                        "wall_seconds": round(wall, 3)}}


def interval_verdict(gait_id: str, dps: int = 30, center=None) -> dict:
    """The proof of one catalogue gait for ``symfactor check``: the proof's JSON object.

    ``center`` is the MPFR fixed point the check already computed (no second Newton search);
    memoise through :meth:`~symfactor.proofs.registry.CheckContext.cached` (see
    :func:`symfactor.proofs.interval_claims.interval_proof`).  A fixed-point/stability claim becomes
    ``proved`` with method ``interval`` when ``obj["verdict"] == "proved"`` and stays ``confirmed``
    (with ``obj["reason"]``) otherwise.
    """
    gait = next((g for g in PAPER_GAITS if g.id == gait_id), None)
    if gait is None:
        raise InvalidParameter("gait_id", gait_id, f"one of {gait_ids()}")
    return prove_gait(gait, dps=dps, center=center)
