"""The HybridModel protocol and the generic engine: the threshold oscillator against its closed form,
reversors decided, bad models refused."""

import mpmath
import pytest
import sympy as sp

from symfactor.numeric.hybrid_map import HybridMap
from symfactor.proofs.claims_framework import toy
from symfactor.symbolic.errors import InvalidModel, InvalidParameter, InvalidState
from symfactor.symbolic.models import builtin_models
from symfactor.symbolic.models.hybrid import Guard, HybridModel, Parameter, Phase, Section, Transition, real_symbols
from symfactor.symbolic.models.oscillator import threshold_oscillator


@pytest.mark.parametrize("params", [{}, {"k": "0.5"}, {"damping": "0.2"}, {"shear": "0.3"}])
def test_oscillator_engine_matches_closed_form_flow_and_findroot(params):
    """Engine (Taylor flow + Descartes first root) vs expm flow + mpmath.findroot and the
    implicit-function Jacobian of the hand-rolled toy, at 30 digits."""
    sysm = toy(**params)
    with mpmath.workdps(30):
        for x0 in [(mpmath.mpf("0.5"), mpmath.mpf("0.2")), (mpmath.mpf("0.45"), mpmath.mpf("0.1"))]:
            ref = sysm.G(sysm.F(x0))
            ev = sysm.engine()(x0, jacobian=True)
            assert max(abs(a - b) for a, b in zip(ev.x, ref)) < mpmath.mpf(10) ** -26
            assert abs(ev.times[0] - sysm.time(x0)) < mpmath.mpf(10) ** -26
            J = sysm.jacobian_S_closed_form(x0)
            assert mpmath.mnorm(ev.jacobian - J, 1) < mpmath.mpf(10) ** -24


def test_reversors_are_decided_not_declared():
    assert [r.holds for r in threshold_oscillator().verified_reversors()] == [True]
    assert [r.holds for r in threshold_oscillator(damping="1/5").verified_reversors()] == [False]
    assert [r.holds for r in threshold_oscillator(shear="1/3").verified_reversors()] == [False]


def test_builtin_registry_lists_four_models_with_sections_and_parameters():
    ms = builtin_models()
    assert list(ms) == ["slip2d", "slip3d", "lls", "oscillator"]
    for name, m in ms.items():
        d = m.to_dict(verify=False)
        assert d["sections"] and d["parameters"] and all("unit" in p for p in d["parameters"])
    assert ms["lls"].section().coordinate_names == ["delta", "omega"]
    assert not ms["slip2d"].runnable  # the leg angle phi is a policy variable


def _tiny(**kw):
    (q,) = real_symbols(["q"])
    (a,) = real_symbols(["a"])
    base = dict(name="tiny", parameters=(Parameter("c", 1, lo=0, hi=2),), phases=(Phase("p", (q,), (-q,)),),
                cycle=(Transition("p", Guard("g", q - sp.Rational(1, 2), -1)),),
                sections=(Section("s", (a,), (a,), (q,)),))
    base.update(kw)
    return HybridModel(**base)


def test_bad_models_are_refused_naming_the_field():
    (q, z) = real_symbols(["q", "z"])
    with pytest.raises(InvalidModel, match="cycle\\[0\\].phase"):
        _tiny(cycle=(Transition("nope", Guard("g", q, -1)),))
    with pytest.raises(InvalidModel, match="guards.g.direction"):
        Guard("g", q, 0)
    with pytest.raises(InvalidModel, match="phases.p.field"):
        _tiny(phases=(Phase("p", (q,), (-z,)),))
    with pytest.raises(InvalidParameter, match="'c'"):
        _tiny(values={"c": 3})
    with pytest.raises(InvalidModel, match="sections.s.pi"):
        _tiny(sections=(Section("s", (q,), (q,), (q, q)),))


def test_engine_refuses_a_start_past_the_guard_and_keeps_precision():
    P = HybridMap(_tiny(), dps=20)
    r = P(["1"])
    with mpmath.workdps(20):
        assert abs(r.times[0] - mpmath.log(2)) < mpmath.mpf(10) ** -18
    with pytest.raises(InvalidState):
        P(["0.25"])


def test_exact_number_keeps_the_sign_of_a_negative_mpf():
    """Continuation feeds mpf parameter values back into models (mpf.man_exp drops the sign)."""
    from symfactor.symbolic.expressions import exact_number

    assert exact_number(mpmath.mpf("-0.5")) == sp.Rational(-1, 2)
    assert exact_number(mpmath.mpf(-3)) == -3


def test_models_command_json_describes_lls(capsys):
    import json

    from symfactor.proofs.cli import main

    assert main(["models", "--model", "lls", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert {p["name"]: p["unit"] for p in d["parameters"]}["d"] == "m"
    assert [s["coordinates"] for s in d["sections"]] == [["delta", "omega"], ["v", "delta", "omega"]]
    assert {r["name"]: r["holds"] for r in d["reversors"]}["fore-aft reversal"] is False
    assert d["phases"][0]["derived_from"] == "lagrangian"
    assert main(["models", "--model", "nope"]) == 2
