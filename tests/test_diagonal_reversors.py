"""The symmetry solver's shared random-point refutation (HybridModel.diagonal_reversors) against
the full per-candidate decision (check_symmetry on every diagonal sign matrix)."""

import itertools

import pytest

from symfactor.symbolic.models import builtin_model
from symfactor.symbolic.models.hybrid import check_symmetry


@pytest.mark.parametrize("name", ["slip2d", "oscillator"])
@pytest.mark.parametrize("kind", ["reversal", "equivariance"])
def test_prefilter_keeps_every_symmetry(name, kind):
    model = builtin_model(name)
    ph = model.first_phase
    X = list(ph.state)
    full = [sg for sg in itertools.product((1, -1), repeat=len(X))
            if check_symmetry(ph, [a * b for a, b in zip(sg, X)], kind, model.subs)]
    assert model.diagonal_reversors(kind=kind) == full
    assert full and len(full) < 2 ** len(X)  # something was refuted: the filter had work to do
