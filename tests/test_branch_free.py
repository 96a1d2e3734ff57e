"""Issue 9: the model-kind dispatches are declared extension points, and the dimension rules are
one rule for any dimension (no branch on the model or its dimension outside symbolic/models/).

Independent routes: the dispatch is checked against the implementation each kind registers
(the HybridModel's prover refuses a policy exactly as prove_hybrid_fixed_point is documented to;
the SLIP's sweep spec equals SweepSpec.build called directly); the portrait's start grid against a
regular grid of cell centres written here with numpy (for a 2-D box the former rule, per_axis per
axis); parse_grid's one regex against the GridAxis built by hand; and
benchmarks/branches.py's scanner must not list the files changed here.
"""

import itertools
import runpy
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from symfactor.numeric.ball import prove_fixed_point
from symfactor.numeric.sweep import GridAxis, HybridSweepSpec, SweepSpec, parse_grid, sweep_spec
from symfactor.proofs.portrait import grid_starts
from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models import SlipModel, slip2d
from symfactor.symbolic.models.hybrid import HybridModel
from symfactor.symbolic.models.lls import lls
from symfactor.symbolic.policy import rhex

ROOT = Path(__file__).resolve().parents[1]


def test_prove_fixed_point_is_one_extension_point():
    # each kind registered its own prover; nothing else is accepted, with today's one-line message
    assert {SlipModel, HybridModel} <= set(prove_fixed_point.registry)
    with pytest.raises(InvalidParameter) as exc:
        prove_fixed_point(3.5, None)
    assert exc.value.args[0].count("\n") == 0 and "'model'" in str(exc.value)
    assert "a SlipModel (slip2d / slip3d) or a HybridModel" in str(exc.value)
    with pytest.raises(InvalidParameter, match="policy"):  # the HybridModel's prover: no policy
        prove_fixed_point(lls(), rhex(14, sp.Rational(1, 2), sp.pi))
    with pytest.raises(InvalidParameter, match="section"):  # the SLIP's prover: no section
        prove_fixed_point(slip2d(), rhex(14, sp.Rational(1, 2), sp.pi), section="touchdown")


def test_sweep_spec_dispatches_on_the_model_kind(tmp_path):
    pol = rhex(14, None, sp.pi)
    spec = sweep_spec(slip2d(), pol, ["k=0.5:1.5:3"], out=str(tmp_path))
    assert spec == SweepSpec.build(slip2d(), pol, ["k=0.5:1.5:3"], out=str(tmp_path))
    assert spec.arith == "float64"
    hyb = sweep_spec("lls", None, ["d=0:1/100:2"], dps=20, out=str(tmp_path))
    assert isinstance(hyb, HybridSweepSpec) and hyb.arith == "mpfr" and hyb.source == "lls"
    with pytest.raises(InvalidParameter, match="section"):  # a HybridModel option given to a SLIP
        sweep_spec(slip2d(), pol, ["k=0.5:1.5:3"], section="touchdown")
    with pytest.raises(InvalidParameter, match="policy"):  # a HybridModel's control law is its own
        sweep_spec("lls", pol, ["d=0:1/100:2"])
    with pytest.raises(InvalidParameter, match="'model'"):
        sweep_spec(3.5, None, ["d=0:1/100:2"])


@pytest.mark.parametrize("text, name, start, stop, n", [
    ("k=0:7/2:8", "k", 0, sp.Rational(7, 2), 8),
    (" k =0:1:3", "k", 0, 1, 3),           # blanks around the name, as before
    ("beta=pi/4:pi/2: 5", "beta", sp.pi / 4, sp.pi / 2, 5),
])
def test_parse_grid_one_regex(text, name, start, stop, n):
    assert parse_grid(text) == GridAxis(name, start, stop, n)


@pytest.mark.parametrize("text, expected", [
    ("k", "expected NAME=START:STOP:N"),
    ("k=0:1", "expected NAME=START:STOP:N"),
    ("k=0:1:2:3", "expected NAME=START:STOP:N"),
    ("1k=0:1:3", "expected NAME=START:STOP:N"),
    ("=0:1:3", "expected NAME=START:STOP:N"),
    (3, "expected NAME=START:STOP:N"),
    ("k=0:1:x", "with N an integer"),
])
def test_parse_grid_messages(text, expected):
    with pytest.raises(InvalidParameter) as exc:
        parse_grid(text)
    assert str(exc.value).startswith("parameter '--grid'") and str(exc.value).endswith(expected)


def _cell_centres(lo, hi, m):
    c = (np.arange(m) + 0.5) / m
    return [list(lo + np.array(p) * (hi - lo)) for p in itertools.product(c, repeat=len(lo))]


@pytest.mark.parametrize("per_axis", range(1, 9))
def test_grid_starts_in_2d_are_the_regular_grid(per_axis):
    lo, hi = np.array([-1.0, 0.25]), np.array([2.0, 3.0])
    assert np.array_equal(grid_starts(lo, hi, per_axis), _cell_centres(lo, hi, per_axis))


@pytest.mark.parametrize("n, per_axis, m", [(3, 3, 2), (3, 8, 4), (4, 3, 2), (4, 8, 3), (6, 3, 1), (6, 8, 2)])
def test_grid_starts_one_rule_for_any_dimension(n, per_axis, m):
    # about per_axis**2 starts in any dimension: m = round(per_axis ** (2 / n)) cells per axis
    lo, hi = -np.arange(1.0, n + 1), np.arange(1.0, n + 1) ** 2
    got = np.array(grid_starts(lo, hi, per_axis))
    assert got.shape == (m ** n, n)
    np.testing.assert_allclose(got, _cell_centres(lo, hi, m), rtol=0, atol=1e-15)
    assert np.all((lo < got) & (got < hi))


def test_scanner_finds_no_branch_in_the_changed_files():
    hits = runpy.run_path(str(ROOT / "benchmarks" / "branches.py"))["branches"](ROOT)
    changed = {"numeric/ball/proof.py", "numeric/ball/hybrid_proof.py", "proofs/portrait.py",
               "symbolic/characteristics.py"}
    assert not [h for h in hits if h[0] in changed]
    assert not [h for h in hits if h[0] == "numeric/sweep.py" and ("isinstance" in h[2] or "parts" in h[2])]
