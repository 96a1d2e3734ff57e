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


# ------------------------------------------------------------------ model-KIND dispatch (S4-H6)

_KIND_SOURCE = '''
def f(spec, args, m, policy, name, x):
    if isinstance(spec, HybridSweepSpec):      # 3: counted
        pass
    if not isinstance(spec, SweepSpec):        # 5: a single-raise type check, not counted
        raise TypeError(spec)
    if is_hybrid(args):                        # 7: counted
        pass
    y = 1 if type(x) is HybridMap else 2       # 9: counted
    if args.model in SLIP_NAMES:               # 10: counted
        pass
    match m:                                   # 12: counted (a class pattern of a model kind)
        case SlipModel():
            pass
    if isinstance(policy, CompiledPolicy):     # 15: a policy type, not the model's kind
        pass
    if name in BUILTIN_NAMES:                  # 17: loading (registry or file), not counted
        pass
    if type(x).__name__ == "FastReturnMap":    # 19: counted
        pass
    return [s for s in x if issubclass(s, ReturnMap)]  # 21: counted
'''


def test_scanner_counts_model_kind_dispatch(tmp_path):
    # each rule of the extended scanner on a file written here (the lines are marked in the source)
    (tmp_path / "numeric").mkdir()
    (tmp_path / "numeric" / "kinds.py").write_text(_KIND_SOURCE)
    hits = runpy.run_path(str(ROOT / "benchmarks" / "branches.py"))["branches"](tmp_path)
    assert [line for _, line, _ in hits] == [3, 7, 9, 10, 12, 19, 21]


def test_scanner_finds_no_kind_branch_in_the_changed_files():
    hits = runpy.run_path(str(ROOT / "benchmarks" / "branches.py"))["branches"](ROOT)
    changed = {"numeric/bifurcation.py", "proofs/cmd_sweep.py", "proofs/cmd_numeric.py", "proofs/cmd_prove.py",
               "proofs/cmd_analyze.py", "proofs/cmd_derive.py", "proofs/cmd_hybrid.py"}
    assert not [h for h in hits if h[0] in changed]


@pytest.mark.parametrize("model, kind", [("slip2d", "slip"), ("slip3d", "slip"), (None, "slip"), ("lls", "hybrid"),
                                         ("oscillator", "hybrid"), ("my/model.toml", "hybrid")])
def test_model_kind_is_the_one_name_table(model, kind):
    # the table the commands dispatch through, against the kinds written here (None: --model not given)
    import argparse

    from symfactor.proofs.cmd_hybrid import by_kind, is_hybrid, model_kind

    args = argparse.Namespace(**({} if model is None else {"model": model}))
    assert model_kind(args) == kind and is_hybrid(args) == (kind == "hybrid")
    assert by_kind(args, slip="S", hybrid="H") == {"slip": "S", "hybrid": "H"}[kind]


def test_cli_sweep_spec_is_registered_per_model_kind(tmp_path):
    # the SLIP spec built through the CLI's loader and dispatch equals SweepSpec.build called directly;
    # the HybridModel's equals HybridSweepSpec.build; another type is refused in one line
    from symfactor.proofs import cmd_sweep
    from symfactor.proofs.cli import build_parser

    assert {SlipModel, HybridModel} <= set(cmd_sweep._spec.registry)
    parser = build_parser()
    args = parser.parse_args(["sweep", "--policy", "pi/2 - k*t", "--grid", "k=0.5:1.5:3", "--out", str(tmp_path)])
    grid = [parse_grid(g) for g in args.grid]
    got = cmd_sweep._spec(cmd_sweep._model(args), args, grid, 30, tmp_path)
    pol = cmd_sweep._policy(args, ["k"])
    assert got == SweepSpec.build(slip2d(), pol, grid, out=str(tmp_path.resolve()))
    args = parser.parse_args(["sweep", "--model", "lls", "--grid", "d=0:1/100:2", "--out", str(tmp_path)])
    grid = [parse_grid(g) for g in args.grid]
    got = cmd_sweep._spec(cmd_sweep._model(args), args, grid, 20, tmp_path)
    assert got == HybridSweepSpec.build(lls(), grid, source="lls", dps=20, out=str(tmp_path.resolve()))
    with pytest.raises(InvalidParameter) as exc:
        cmd_sweep._spec(3.5, args, grid, 20, tmp_path)
    assert "'--model'" in str(exc.value) and "\n" not in str(exc.value)


def test_refine_uses_each_specs_own_map(tmp_path):
    # SweepSpec.exact_map is the ReturnMap of the grid point; HybridSweepSpec.exact_map wraps the HybridMap
    # (the refinement itself is tested end to end in test_atlas.py and test_sweep_hybrid.py)
    from symfactor.numeric.hybrid_map import HybridMap
    from symfactor.numeric.return_map import ReturnMap

    spec = SweepSpec.build(slip2d(), rhex(14, None, sp.pi), ["k=0.5:1.5:3"], out=str(tmp_path))
    x = ["0.8772", "-0.0764"]
    a = spec.exact_map({"k": sp.Integer(1)}, 20).R(x, jacobian=True)
    b = ReturnMap(slip2d(), rhex(14, 1, sp.pi), dps=20).R(x, jacobian=True)
    assert list(a.x) == list(b.x) and a.jacobian == b.jacobian
    hyb = HybridSweepSpec.build(lls(), ["d=0:1/100:2"], source="lls", dps=20, out=str(tmp_path))
    m = hyb.exact_map({"d": sp.Integer(0)}, 20)
    assert isinstance(m.hmap, HybridMap) and m.hmap.model.values["d"] == 0
    assert m.precision == m.hmap.precision


# ------------------------------------------------------------------ one float64 Newton (issue 9)

def _atan_map(p, raises=False):
    """R(x) = x - arctan(x - p): fixed point p; undamped Newton on it diverges from |x - p| > 1.39.

    A row beyond 1e6 fails (``ok`` false, or the whole call raises with ``raises``)."""
    from symfactor.symbolic.errors import InvalidState

    def evaluate(X, jacobian):
        ok = np.all(np.isfinite(X), axis=1) & np.all(np.abs(X) <= 1e6, axis=1)
        if raises and not ok.all():
            raise InvalidState("x", X.tolist(), "finite and below 1e6")
        u = X - p
        J = np.array([np.diag(1 - 1 / (1 + ui ** 2)) for ui in u]) if jacobian else None
        return X - np.arctan(u), J, ok
    return evaluate


def test_float_newton_damped_undamped_and_batched():
    from symfactor.numeric.float_newton import float_newton
    from symfactor.symbolic.errors import SymfactorError

    p = np.array([0.3, -0.7])
    ev = _atan_map(p)
    starts = np.array([[0.35, -0.6], [2.5, -0.7], [0.3, 1.5]])
    damped = float_newton(ev, starts, tol=1e-13, max_iter=60, damped=True)
    assert damped.converged.all()
    np.testing.assert_allclose(damped.x, np.tile(p, (3, 1)), rtol=0, atol=1e-12)  # the closed-form fixed point
    for b in range(3):  # each row is its own iteration: the batch equals one-row runs, bit for bit
        one = float_newton(ev, starts[b], tol=1e-13, max_iter=60, damped=True)
        assert np.array_equal(one.x[0], damped.x[b]) and one.iterations[0] == damped.iterations[b]
    # undamped from 2.2 away from p: the iteration overshoots (Newton on arctan diverges) until
    # the map fails there; the near start converges to the same point
    plain = float_newton(ev, starts, tol=1e-13, max_iter=60)
    assert not plain.converged[1:].any() and not plain.active[1:].any() and plain.converged[0]
    np.testing.assert_allclose(plain.x[0], p, rtol=0, atol=1e-12)
    # a raising map ends the rows still iterating; a row that converged before keeps its result
    dropped = float_newton(_atan_map(p, raises=True), starts, tol=1e-13, max_iter=60)
    assert dropped.converged.tolist() == [True, False, False] and not dropped.active.any()
    with pytest.raises(SymfactorError):
        float_newton(_atan_map(p, raises=True), starts, tol=1e-13, max_iter=60, errors="raise")
    # a step longer than max_step ends its row, unconverged (the sweep's branch-jump guard)
    capped = float_newton(ev, starts, tol=1e-13, max_iter=60, max_step=0.25, damped=True)
    assert capped.converged[0] and not capped.converged[1:].any() and not capped.active[1:].any()
    # residual and Jacobian are the map's at the returned point
    RX, J, _ = ev(damped.x, True)
    assert np.array_equal(np.max(np.abs(RX - damped.x), axis=1), damped.residual)
    with pytest.raises(InvalidParameter, match="errors"):
        float_newton(ev, starts, tol=1e-13, max_iter=3, errors="ignore")


def test_fast_fixed_point_and_sweep_newton_share_float_newton(monkeypatch):
    # both float64 callers go through numeric/float_newton.float_newton (counted by a wrapper),
    # and agree on the RHex (49) fixed point with the MPFR Newton of numeric/fixed_point.py
    import importlib

    from symfactor.numeric import float_newton as fn
    from symfactor.numeric.fast import FastReturnMap
    from symfactor.numeric.fixed_point import find_fixed_point

    sweep_mod = importlib.import_module("symfactor.numeric.sweep")
    calls = []
    real = fn.float_newton

    def counted(*a, **k):
        calls.append(k)
        return real(*a, **k)

    monkeypatch.setattr(fn, "float_newton", counted)
    monkeypatch.setattr(importlib.import_module("symfactor.numeric.fast"), "float_newton", counted)
    pol = rhex(14, 1, sp.pi)
    fm = FastReturnMap(slip2d(), pol)
    fp = fm.fixed_point((0.8772, -0.0764))
    rows = sweep_mod._Float64Point._newton(fm, [(0.8772, -0.0764), (0.88, -0.08)])
    assert [c.get("damped", False) for c in calls] == [True, False]
    hp = find_fixed_point(slip2d(), pol, dps=25, guess=("0.8772", "-0.0764"))
    ref = np.array([float(v) for v in hp.x])
    np.testing.assert_allclose(fp.x, ref, rtol=0, atol=1e-11)
    for r in rows:
        np.testing.assert_allclose(r["x"], ref, rtol=0, atol=1e-11)
