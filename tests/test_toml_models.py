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


# ----------------------------------------------------------------------------- reviewer's refusals
def _energy_toml(positions, velocities, energy, extra=""):
    """A model file with one energy-derived phase (TOML arrays and strings via json.dumps)."""
    n = len(positions)
    return f"""
name = "e"
{extra}
[[phases]]
name = "p"
positions = {json.dumps(positions)}
velocities = {json.dumps(velocities)}
energy = {json.dumps(energy)}
[[cycle]]
phase = "p"
guard = "{positions[0]} - 1"
[[sections]]
coordinates = {json.dumps(velocities)}
sigma = {json.dumps(["0"] * n + velocities)}
pi = {json.dumps(velocities)}
"""


def _refused(tmp_path, capsys, text, field, command="models", name="m.toml"):
    """``symfactor COMMAND --model FILE`` exits 2 with one stderr line naming ``field``."""
    path = tmp_path / name
    path.write_bytes(text) if isinstance(text, bytes) else path.write_text(text)
    argv = ["models", "--model", str(path)] if command == "models" else \
        ["fixed-point", "--model", str(path), "--guess", "0.5", "--json"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0], err
    return err[0]


@pytest.mark.parametrize("command", ["models", "fixed-point"])
def test_a_large_dense_lagrangian_phase_is_refused_fast(command, tmp_path, capsys):
    import time

    q = [f"q{i}" for i in range(8)]
    v = [f"v{i}" for i in range(8)]
    T = " + ".join(f"{v[i]}*{v[j]}*(2 + cos({q[i]} - {q[j]}))/2" for i in range(8) for j in range(8))
    t0 = time.perf_counter()
    _refused(tmp_path, capsys, _energy_toml(q, v, T), "phases[0].positions", command)
    assert time.perf_counter() - t0 < 5
    X = [f"x{i}" for i in range(13)]
    big = _toml("-x").replace('state = ["x"]', f"state = {json.dumps(X)}").replace(
        'field = ["-x"]', f"field = {json.dumps(['0'] * 13)}").replace('"x - 1"', '"x0 - 1"')
    _refused(tmp_path, capsys, big, "phases[0].state", command)


def test_the_mass_matrix_is_regular_when_its_determinant_is_not_identically_zero():
    # det M = 1 - cos(y)^2/2 > 0 but structurally nontrivial: accepted; the field solves M qdd = b
    m = model_from_toml(_energy_toml(["y", "z"], ["yd", "zd"], "yd^2/2 + cos(y)*yd*zd/2 + zd^2/2 + z"))
    (ph,) = m.phases
    import sympy as sp

    y, z, yd, zd = ph.state
    M = sp.Matrix([[1, sp.cos(y) / 2], [sp.cos(y) / 2, 1]])
    pt = {y: sp.Rational(3, 10), z: 0, yd: sp.Rational(1, 7), zd: sp.Rational(-2, 5)}
    qdd = sp.Matrix(ph.field[2:]).subs(pt)
    # the Euler-Lagrange equations written out by hand: M qdd + (dM/dy yd) qd - dT/dy + dV/dq = 0
    Mp = M.subs(pt)
    lhs = Mp * qdd + M.diff(y).subs(pt) * pt[yd] * sp.Matrix([pt[yd], pt[zd]]) \
        - sp.Matrix([(-sp.sin(y) * yd * zd / 2).subs(pt), 0]) + sp.Matrix([0, 1])
    assert all(abs(sp.N(e, 30)) < 1e-25 for e in lhs)


def test_a_singular_mass_matrix_is_refused_naming_the_phase(tmp_path, capsys):
    E = "yd^2/2 + yd*zd + (sin(y)^2+cos(y)^2)*zd^2/2 + z"  # det M = sin^2 + cos^2 - 1 = 0
    line = _refused(tmp_path, capsys, _energy_toml(["y", "z"], ["yd", "zd"], E), "phases[0].energy")
    assert "'p'" in line and "singular" in line


def test_a_non_utf8_model_file_is_refused(tmp_path, capsys):
    _refused(tmp_path, capsys, b"\x00\xff", "UTF-8", name="a.toml")


@pytest.mark.parametrize("value", ['"no"', '"false"', "1"])
def test_positive_must_be_a_toml_boolean(value, tmp_path, capsys):
    text = _toml("-x").replace('name = "bad"', f'name = "bad"\n[parameters.k]\ndefault = "1"\npositive = {value}')
    _refused(tmp_path, capsys, text, "parameters.k.positive")


@pytest.mark.parametrize("bad, field", [("sin", "parameters.sin"), ("pi", "parameters.pi"), ("E", "parameters.E")])
def test_grammar_names_are_refused_as_parameter_names(bad, field, tmp_path, capsys):
    text = _toml("-x").replace('name = "bad"', f'name = "bad"\n[parameters.{bad}]\ndefault = "1"')
    _refused(tmp_path, capsys, text, field)


def test_a_phase_name_must_be_an_identifier(tmp_path, capsys):
    text = _toml("-x").replace('name = "p"', 'name = "a b"').replace('phase = "p"', 'phase = "a b"')
    _refused(tmp_path, capsys, text, "phases[0].name")


def test_a_raising_build_is_one_line(tmp_path, capsys):
    line = _refused(tmp_path, capsys, "def build():\n    raise TypeError('user bug\\nsecond line')\n", "build()",
                    name="mine.py")
    assert "raised TypeError: user bug" in line


@pytest.mark.parametrize("domain", ["1", "2*pi"])
def test_a_domain_without_a_state_variable_is_refused(domain, tmp_path, capsys):
    """``domain = ["1"]`` would hold everywhere and silently check nothing."""
    text = _toml("-x").replace('field = ["-x"]', f'field = ["-x"]\ndomain = ["{domain}"]')
    line = _refused(tmp_path, capsys, text, "phases[0].domain[0]")
    assert "no state variable" in line


def test_a_domain_of_the_state_is_kept():
    m = model_from_toml(_toml("-x").replace('field = ["-x"]', 'field = ["-x"]\ndomain = ["x"]'), "m.toml")
    assert [str(e) for e in m.phases[0].domain] == ["x"]
