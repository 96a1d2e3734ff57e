"""symfactor.numeric.ball: rigorous enclosures of the return map in ball arithmetic (issue 12).

python-flint's ``arb`` balls carry every number with its error: the stance flow is enclosed
by a validated Taylor method (a priori Picard box, Lagrange remainder over it), the liftoff and
touchdown times by interval Newton with first-root certificates, and the fixed point of
``R = R2 o R1`` is proved to exist and be unique in a box by the Krawczyk operator
(:mod:`.krawczyk`), its stability class from rigorous eigenvalue enclosures (:mod:`.proof`).
Any HybridModel (the LLS, the oscillator, model files) goes through the same pieces: a validated
flow of each phase to its guard (:mod:`.hybrid_flow`), ``P`` and ``DP`` over a box
(:mod:`.hybrid_map`) and the proof (:mod:`.hybrid_proof`).
"""

from .arith import BallError, to_ball, workprec
from .hybrid_proof import prove_hybrid_fixed_point, prove_hybrid_fixed_points
from .proof import FixedPointProof, prove_fixed_point

__all__ = ["BallError", "to_ball", "workprec", "FixedPointProof", "prove_fixed_point", "prove_hybrid_fixed_point",
           "prove_hybrid_fixed_points"]
