"""The shared symmetry decisions against independent routes: the check_symmetry cache, one
reversor verified alone, the compiled screening of the symmetry solver, the compiled first pass of
_numeric_zero, the LLS gait-reversal candidates at the rational sample point, and lls() built once."""

import random

import pytest
import sympy as sp

from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models import hybrid
from symfactor.symbolic.models.lls import LLS_STATE, _lls, lls
from symfactor.symbolic.symmetry import _numeric_zero, _rational_point, instantiate_functions

x, y, theta, xd, yd, thetad = LLS_STATE


def _exact_diagonal(model):
    """Every sign vector decided on its own (no shared screening, no cache): exact expansion of
    eq. (7) proves; else exact substitution of a rational point and 50-digit evalf refutes; else
    simplify decides."""
    import itertools

    ph = model.first_phase
    X = list(ph.state)
    f = sp.Matrix([sp.sympify(e).subs(model.subs) for e in ph.field])
    pt = dict(zip(X, [sp.Rational(n, 97) for n in (3, -5, 11, 7, -2, 13)]))
    out = []
    for sg in itertools.product((1, -1), repeat=len(X)):
        G = sp.Matrix([a * b for a, b in zip(sg, X)])
        res = [sp.expand(e) for e in G.jacobian(X) * f + f.subs(dict(zip(X, G)), simultaneous=True)]
        if any(e != 0 and abs(complex(e.subs(pt).evalf(50))) > 1e-30 for e in res):
            continue
        if all(e == 0 or sp.simplify(e) == 0 for e in res):
            out.append(sg)
    return out


@pytest.mark.parametrize("d", [0, sp.Rational(-1, 400)])
def test_diagonal_reversors_match_the_exact_decision_of_all_64(d):
    model = lls(d=d)
    assert model.diagonal_reversors() == _exact_diagonal(model)


def test_cached_decision_equals_a_fresh_one_and_one_reversor_equals_all():
    for d in (0, sp.Rational(1, 1000)):
        model = lls(d=d)
        ph = model.first_phase
        every = {r.name: r.holds for r in model.verified_reversors()}
        for r in model.reversors:
            fresh = hybrid._check_symmetry(ph, r.map, r.kind, model.subs)  # not through the cache
            assert hybrid.check_symmetry(ph, r.map, r.kind, model.subs) is fresh
            assert model.verified_reversor(r.name).holds is fresh is every[r.name]
        assert every["fore-aft reversal"] is (d == 0)
    with pytest.raises(InvalidParameter, match="fore-aft reversal"):
        lls().verified_reversor("no such reversor")


def test_cache_key_tells_parameter_symbols_by_their_assumptions():
    model = lls(d=0)
    ph = model.first_phase
    G = (x, -y, -theta, -xd, yd, thetad)
    plain = {sp.Symbol(k): v for k, v in model.values.items()}  # not the field's real symbols: nothing bound
    assert hybrid.check_symmetry(ph, G, "reversal", model.subs) is True
    assert hybrid.check_symmetry(ph, G, "reversal", plain) is hybrid._check_symmetry(ph, G, "reversal", plain)


def _numeric_zero_by_subs(M, state, ranges, points=6, seed=2004, tol=1e-25):
    """The plain route: exact substitution and 30-digit N at every point."""
    M = instantiate_functions(M)
    rng = random.Random(seed)
    for _ in range(points):
        pt = _rational_point(rng, state, ranges)
        vals = [sp.N(e.subs(pt), 30) for e in M]
        if any((not v.is_number) or abs(complex(v)) > tol for v in vals):
            return False, (pt, vals)
    return True, None


@pytest.mark.parametrize("M", [
    sp.Matrix([sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1, sp.sqrt(y**2 + 1) ** 2 - y**2 - 1]),  # vanishes
    sp.Matrix([0, sp.atan(y / (x + 2)) - y / 3]),                                          # does not
    sp.Matrix([sp.Function("U")(x, y) - sp.Function("U")(x, -y)]),                         # undefined function
])
def test_numeric_zero_agrees_with_exact_substitution(M):
    ranges = [(-0.7, 0.7), (-0.5, 0.5)]
    fast = _numeric_zero(M, (x, y), ranges)
    plain = _numeric_zero_by_subs(M, (x, y), ranges)
    assert fast[0] == plain[0]
    if not plain[0]:  # the counterexample is the exact one
        assert fast[1][0] == plain[1][0] and [str(v) for v in fast[1][1]] == [str(v) for v in plain[1][1]]


def test_gait_reversal_candidates_agree_with_the_pi_over_6_point():
    from symfactor.proofs.claims_lls import gait_reversal_offsets

    cands, ok, generic = gait_reversal_offsets((1, -1, -1, -1, 1, 1))
    model = lls()
    ph = model.first_phase
    X = list(ph.state)
    d = sp.Symbol("d", real=True)
    f = sp.Matrix(ph.field).subs({s: v for s, v in model.subs.items() if s != d})
    G = sp.Matrix([a * b for a, b in zip((1, -1, -1, -1, 1, 1), X)])
    res = G.jacobian(X) * f + f.subs(dict(zip(X, G)), simultaneous=True)
    first = next(sp.expand(e) for e in res if sp.expand(e) != 0)
    pt = {x: sp.Rational(1, 300), y: sp.Rational(-1, 120), theta: sp.pi / 6, xd: sp.Rational(1, 7),
          yd: sp.Rational(1, 5), thetad: sp.Rational(2, 3)}
    other = sorted({r for r in sp.solve(first.subs(pt), d) if r.is_real})
    assert cands == other == [0] and ok and not generic


def test_lls_is_built_once_and_parameters_are_validated_as_before():
    assert lls() is lls() and lls() == _lls.__wrapped__()
    m = lls(d=0, k=4)
    assert m.values["d"] == 0 and m.values["k"] == 4 and m.values["m"] == lls().values["m"]
    assert m == hybrid.HybridModel(name=m.name, parameters=m.parameters, phases=m.phases, cycle=m.cycle,
                                   sections=m.sections, reversors=m.reversors, values={"d": 0, "k": 4}, doc=m.doc)
    with pytest.raises(InvalidParameter, match="'d'"):
        lls(d=1)
    with pytest.raises(InvalidParameter, match="'q'"):
        lls(q=1)


def test_symmetric_flag_equals_the_full_decision_when_the_reversor_is_left_undecided():
    import mpmath

    from symfactor.numeric.hybrid_fixed_point import fixed_points, symmetry_defect
    from symfactor.numeric.hybrid_map import HybridMap

    for d, guess in ((sp.Rational(-1, 400), ("-0.17", "1.36")), (0, ("-0.17", "0.01"))):
        fp = fixed_points(lls(d=d), dps=15, guess=list(guess))[0]
        hmap = HybridMap(lls(d=d), dps=15)
        ev = hmap(fp.x, jacobian=True)
        holds, defect = symmetry_defect(hmap, fp.x, ev)  # the reversor always decided
        tol = mpmath.mpf(10) ** -10
        lazy, lazy_defect = symmetry_defect(hmap, fp.x, ev, tol=tol)
        assert lazy_defect == defect and holds is (d == 0)
        assert lazy is (None if defect > tol else holds)
        assert fp.symmetric is bool(holds and defect <= tol) is (d == 0)
