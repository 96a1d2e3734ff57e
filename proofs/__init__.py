"""symfactor.proofs: one check per claim of the paper, the checker, reports, figures and CLI."""
