"""User model files: the built-in SLIP 2DoF as TOML through the generic engine, and refusals."""

import json
from pathlib import Path

import mpmath
import pytest

from symfactor.numeric.fixed_point import find_fixed_point
from symfactor.numeric.hybrid_fixed_point import fixed_points
from symfactor.proofs.cli import main
from symfactor.symbolic.models import slip2d
from symfactor.symbolic.models.model_file import ModelFileError, load_model_file, model_from_toml
from symfactor.symbolic.policy import rhex

DATA = Path(__file__).parent / "data"


def test_slip2d_toml_reproduces_the_builtin_k1_fixed_point():
    dps = 30
    ref = find_fixed_point(slip2d(), rhex(omega=14, k=1, alpha_A="pi"), dps=dps)  # SLIP engine
    model = load_model_file(DATA / "slip2d.toml")
    guess = [mpmath.nstr(v, 4) for v in ref.x]  # 4-digit start: the generic Newton does the rest
    (fp,) = fixed_points(model, dps=dps, guess=guess)
    with mpmath.workdps(dps):
        for a, b in zip(fp.x, ref.x):
            assert abs(a - b) <= mpmath.mpf(10) ** (-(dps - 2))
        ev_ref = sorted(ref.eigenvalues, key=lambda v: float(mpmath.im(v)))
        ev = sorted(fp.eigenvalues, key=lambda v: float(mpmath.im(v)))
        for a, b in zip(ev, ev_ref):
            assert abs(a - b) <= mpmath.mpf(10) ** (-(dps - 8))
    assert fp.stability == ref.stability


BAD = {
    "code in an expression": ('__import__("os").system("true")', "phases[0].field[0]"),
    "dunder name": ("x.__class__", "phases[0].field[0]"),
    "unknown function": ("eval(x)", "phases[0].field[0]"),
    "lambda": ("(lambda: 1)()", "phases[0].field[0]"),
}


def _toml(field0: str) -> str:
    """A minimal model file whose only field component is ``field0`` (a TOML basic string)."""
    return f"""
name = "bad"
[[phases]]
name = "p"
state = ["x"]
field = [{json.dumps(field0)}]
[[cycle]]
phase = "p"
guard = "x - 1"
[[sections]]
coordinates = ["a"]
sigma = ["a"]
pi = ["x"]
"""


@pytest.mark.parametrize("case", sorted(BAD))
def test_toml_with_code_is_refused_naming_the_field(case, tmp_path, capsys):
    text, field = BAD[case]
    with pytest.raises(ModelFileError) as exc:
        model_from_toml(_toml(text), "m.toml")
    assert exc.value.field == field
    path = tmp_path / "m.toml"
    path.write_text(_toml(text))
    assert main(["fixed-point", "--model", str(path), "--guess", "0.5", "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0]


def test_toml_dunder_parameter_and_unknown_key_are_refused():
    with pytest.raises(ModelFileError, match="parameters.__class__"):
        model_from_toml('[parameters.__class__]\ndefault = "1"\n', "m.toml")
    with pytest.raises(ModelFileError, match="model.exec"):
        model_from_toml('exec = "1"\n', "m.toml")


def test_a_valid_toml_oscillator_runs_and_a_python_file_model_loads(tmp_path):
    toml = _toml("-x").replace('guard = "x - 1"', 'guard = "x - 1/2"\ndirection = -1')
    m = model_from_toml(toml, "osc.toml")
    from symfactor.numeric.hybrid_map import HybridMap

    r = HybridMap(m, dps=20)(["1"])
    with mpmath.workdps(20):  # x' = -x from 1 reaches 1/2 at t = log 2
        assert abs(r.times[0] - mpmath.log(2)) < mpmath.mpf(10) ** -18
    py = tmp_path / "mine.py"
    py.write_text("from symfactor.symbolic.models.lls import lls\nmodel = lls(d=0)\n")
    assert load_model_file(py).values["d"] == 0
    bad = tmp_path / "broken.py"
    bad.write_text("raise RuntimeError('user bug')\n")
    with pytest.raises(ModelFileError, match="user bug"):
        load_model_file(bad)
