"""How a numerically confirmed fixed-point/stability claim becomes an interval proof (issue 12).

A claim module computes its numeric evidence as before (MPFR fixed points, orbits) and then
hands its ``confirmed`` :class:`~.registry.ClaimResult` to :func:`upgrade` together with the
ball-arithmetic proofs (:func:`interval_proof`) of the gaits it is about:

* every proof ``proved`` (and its extra requirement met, e.g. a non-real pair, a symmetric fixed
  point): verdict ``proved`` with method ``interval``; the note states the theorems (box, the
  certificates) and keeps the numeric evidence, marked as confirmed only (not part of the proof);
* a proof fails: the claim stays ``confirmed`` and the note gives the prover's reason;
* the numeric evidence did not confirm: its verdict stands (a proof of the local statement does not
  overrule a refuted orbit figure); the proofs are reported in the note.

Each gait is proved once per check run and precision (:meth:`~.registry.CheckContext.cached`),
centred on the MPFR fixed point the check already computed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

from symfactor.symbolic.errors import SymfactorError

from .registry import ClaimResult

__all__ = ["interval_proof", "upgrade", "nonreal_pair", "symmetric"]


def interval_proof(ctx, gait_id: str, center=None) -> dict:
    """The JSON object of the ball-arithmetic proof of catalogue gait ``gait_id`` at ``ctx.dps``
    (memoised per check run), centred on ``center`` (the MPFR fixed point) when given.

    A prover error that is a :class:`SymfactorError` becomes ``verdict: "not proved"`` with the
    error as the reason; anything else is a bug and propagates (the claim then ``failed``).
    """
    from .prove import interval_verdict  # noqa: PLC0415 - python-flint only when a proof is asked for

    def run(gid):
        try:
            return interval_verdict(gid, ctx.dps, center=center)
        except SymfactorError as exc:
            return {"id": gid, "verdict": "not proved", "reason": f"prover error: {exc}", "statement": ""}

    return ctx.cached("interval", run, gait_id)


def nonreal_pair(p: dict) -> tuple[bool, str]:
    """A 2x2 ``DR`` whose two eigenvalue enclosures both exclude the real axis."""
    ok = p.get("nonreal_eigenvalues", 0) >= 2
    return ok, "" if ok else "a non-real eigenvalue pair not proved (an imaginary-part enclosure contains 0)"


def symmetric(p: dict) -> tuple[bool, str]:
    """The neutral-case certificate proved ``R1(x*) = R2(x*) = x*`` (Definition 6)."""
    ok = bool(p.get("details", {}).get("symmetric"))
    return ok, "" if ok else "symmetry R1(x*) = R2(x*) = x* not proved (needs the neutral-case certificate)"


def _proof_text(p: dict) -> str:
    return f"[{p['id']}] {p['statement']} ({p['reason']}; {p.get('seconds', 0):.2f} s)"


def upgrade(result: ClaimResult, proofs: Sequence[dict], proves: str,
            require: Callable[[dict], tuple[bool, str]] | None = None) -> ClaimResult:
    """``result`` (the numeric evidence) upgraded to an interval proof where the proofs allow.

    Parameters
    ----------
    result : ClaimResult
        The claim's numeric verdict and note.
    proofs : sequence of dict
        :func:`interval_proof` objects of the gaits the claim is about.
    proves : str
        What the proofs establish of the claim's statement, in words (the rest stays confirmed).
    require : callable, optional
        ``require(proof) -> (ok, why_not)``: a further certificate the claim needs from each proof.
    """
    failed = []
    for p in proofs:
        ok, why = (p["verdict"] == "proved", p.get("reason", ""))
        if ok and require is not None:
            ok, why = require(p)
        if not ok:
            failed.append(f"{p['id']}: {why}")
    if result.verdict != "confirmed":
        status = "proved" if not failed else "not proved (" + "; ".join(failed) + ")"
        return replace(result, note=f"{result.note} Interval proofs of the fixed points: {status}.")
    if failed:
        return replace(result, note=(f"{result.note} Interval proof NOT obtained, so the verdict stays confirmed: "
                                     + "; ".join(failed) + "."))
    computed = f"proved: {proves}" + (f"; numerically {result.computed_value}" if result.computed_value else "")
    note = (f"Proved in ball arithmetic (Arb; Krawczyk existence and uniqueness in the box, eigenvalue enclosures): "
            f"{proves}. " + " ".join(_proof_text(p) for p in proofs)
            + f" Confirmed numerically (evidence, not part of the proof): {result.note}")
    return replace(result, verdict="proved", computed_value=computed, note=note, method="interval")
