"""``symfactor figures --model M``: the phase portrait of any HybridModel's return map.

Checks against independent routes: the marked fixed points against ``fixed-point --model lls
--all --json`` (a separate CLI run), the drawn orbits against ``P`` re-evaluated at twice the
precision, a 3-coordinate model file's fixed point against the closed form of its map (a matrix
exponential, ``mpmath.expm``); bad input is one line with exit 2, a foreign ``--out`` is refused.
"""

import json
import textwrap

import matplotlib
import mpmath
import numpy as np
import pytest

from symfactor.numeric.hybrid_map import HybridMap
from symfactor.proofs.cli import main
from symfactor.proofs.portrait import MARKERS, plot_model_portrait
from symfactor.symbolic.models.lls import lls

matplotlib.use("Agg")

DPS = 20
ARGS = ["--dps", str(DPS), "--strides", "8", "--starts", "2"]


@pytest.fixture(scope="module")
def portrait(tmp_path_factory):
    out = tmp_path_factory.mktemp("lls_portrait") / "fig"
    assert main(["figures", "--model", "lls", *ARGS, "--out", str(out), "--json"]) == 0
    return out, json.loads((out / "phase_portrait.json").read_text())


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_lls_files_are_written_with_a_manifest(portrait):
    out, d = portrait
    assert (out / "phase_portrait.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "phase_portrait.pdf").read_bytes()[:5] == b"%PDF-"
    assert (out / "phase_portrait.png").stat().st_size > 10_000
    assert (out / "phase_portrait.txt").read_text().strip() == d["caption"]
    manifest = json.loads((out / ".symfactor-manifest.json").read_text())
    assert set(json.dumps(manifest).split('"')) >= {"phase_portrait.png", "phase_portrait.pdf", "phase_portrait.json"}
    assert d["coordinates"] == ["delta", "omega"] and d["pairs"] == [[0, 1]]


def test_marked_fixed_points_agree_with_the_fixed_point_command(portrait, capsys):
    _out, d = portrait
    capsys.readouterr()
    assert main(["fixed-point", "--model", "lls", "--all", "--json", "--dps", str(DPS)]) == 0
    ref = json.loads(capsys.readouterr().out)
    assert len(ref) == len(d["fixed_points"]) >= 2
    key = lambda f: float(f["x"][0])  # noqa: E731
    for a, b in zip(sorted(d["fixed_points"], key=key), sorted(ref, key=key)):
        assert a["stability"] == b["stability"]
        np.testing.assert_allclose([float(v) for v in a["x"]], [float(v) for v in b["x"]], rtol=0, atol=1e-15)
    assert {f["stability"] for f in ref} >= {"asymptotically stable", "unstable"}
    # the figure draws each of them with the marker of its class, at its coordinates
    fig = plot_model_portrait(d)
    lines = [ln for ln in fig.axes[0].get_lines() if ln.get_marker() in {m for m, _ in MARKERS.values()}]
    for f in ref:
        marker, _ = MARKERS[f["stability"]]
        assert any(ln.get_marker() == marker and np.allclose(ln.get_xydata()[0], [float(v) for v in f["x"]], atol=1e-12)
                   for ln in lines)


def test_drawn_orbits_are_iterates_of_the_return_map(portrait):
    _out, d = portrait
    P = HybridMap(lls(), d["section"], 2 * DPS)
    done = [o for o in d["orbits"] if o["status"] == "ok"]
    assert {o["origin"] for o in done} >= {"grid", "near fixed point 0", "near fixed point 1"}
    with mpmath.workdps(2 * DPS):
        for o in done[:4]:
            for a, b in zip(o["points"][:3], o["points"][1:4]):
                assert np.allclose([float(v) for v in P([mpmath.mpf(v) for v in a]).x], b, rtol=1e-12, atol=1e-12)
    # a start near the stable gait approaches it
    stable = next(i for i, f in enumerate(d["fixed_points"]) if f["stability"] == "asymptotically stable")
    xb = np.array([float(v) for v in d["fixed_points"][stable]["x"]])
    for o in (o for o in done if o["origin"] == f"near fixed point {stable}"):
        dist = [np.linalg.norm(np.array(p) - xb) for p in o["points"]]
        assert dist[-1] < dist[0]


@pytest.mark.parametrize("param, name", [("d=abc", "d"), ("nope=1", "--param"), ("k=-1", "k"), ("d", "--param")])
def test_bad_param_is_one_line_exit_2(param, name, tmp_path, capsys):
    assert main(["figures", "--model", "lls", "--param", param, "--out", str(tmp_path / "o")]) == 2
    line = one_error_line(capsys)
    assert name in line and param.split("=")[-1] in line
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("argv, word", [
    (["--model", "slip2d"], "policy"),            # the SLIP view: a policy variable is unbound
    (["--model", "oscillator"], "box"),           # no scan box: no initial conditions
    (["--model", "lls", "--section", "nope"], "--section"),
    (["--model", "lls", "--section", "full"], "box"),  # the LLS (v, delta, omega) section has no scan box
    (["--model", "lls", "--starts", "0"], "--starts"),
    (["--model", "lls", "--only", "fig4"], "--only"),
    (["--param", "d=0"], "--model"),              # the paper's figures take no model parameters
])
def test_models_without_a_portrait_say_why(argv, word, tmp_path, capsys):
    assert main(["figures", *argv, "--out", str(tmp_path / "o")]) == 2
    assert word in one_error_line(capsys)


MODEL_3D = textwrap.dedent('''
    """A user's model: a damped oscillator and a decaying mode, strobed at T and kicked."""
    import sympy as sp
    from symfactor.symbolic.models.hybrid import (Guard, HybridModel, Parameter, Phase, Section, Transition,
                                                  real_symbols)

    q, p, r, s, qs, ps, rs = real_symbols(["q", "p", "r", "s", "qs", "ps", "rs"])
    c, a = real_symbols(["c", "a"])
    flow = Phase("flow", (q, p, r, s), (p, -q - c * p, -a * r, sp.Integer(1)))
    sec = Section("strobe", (qs, ps, rs), (qs, ps, rs, sp.Integer(0)), (q, p + sp.Rational(1, 2), r + 1),
                  box=((-2, 2), (-2, 2), (0, 3)))
    model = HybridModel("strobed3", (Parameter("c", sp.Rational(1, 5), lo=0, hi=2), Parameter("a", 1, lo=0, hi=5)),
                        (flow,), (Transition("flow", Guard("s = 1", s - 1, +1), t_max=5),), (sec,))
    ''')

MODEL_1D = textwrap.dedent('''
    import sympy as sp
    from symfactor.symbolic.models.hybrid import Guard, HybridModel, Parameter, Phase, Section, Transition, real_symbols

    r, s, rs = real_symbols(["r", "s", "rs"])
    model = HybridModel("decay1", (Parameter("a", 1, lo=0, hi=5),), (Phase("flow", (r, s), (-r, sp.Integer(1))),),
                        (Transition("flow", Guard("s = 1", s - 1, +1), t_max=5),),
                        (Section("strobe", (rs,), (rs, sp.Integer(0)), (r + 1,), box=((0, 3),)),))
    ''')


def test_a_three_coordinate_model_file_is_drawn_in_projections(tmp_path, capsys):
    path = tmp_path / "strobed3.py"
    path.write_text(MODEL_3D)
    out = tmp_path / "fig"
    out.mkdir()
    (out / "mine.txt").write_text("a user's file")
    argv = ["figures", "--model", str(path), "--param", "c=3/10", *ARGS, "--out", str(out)]
    assert main(argv) == 2  # a non-empty foreign --out is refused ...
    assert "--out" in one_error_line(capsys) and sorted(p.name for p in out.iterdir()) == ["mine.txt"]
    assert main([*argv, "--force", "--json"]) == 0  # ... and written into with --force, the user's file kept
    assert (out / "mine.txt").read_text() == "a user's file" and (out / "phase_portrait.pdf").exists()
    d = json.loads((out / "phase_portrait.json").read_text())
    assert d["pairs"] == [[0, 1], [0, 2], [1, 2]] and d["params"]["c"] == "3/10"
    fig = plot_model_portrait(d)
    assert [(ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes] == [("qs", "ps"), ("qs", "rs"), ("ps", "rs")]
    # independent route: P(x) = exp(A) x + (0, 1/2, 1), A = [[0, 1, 0], [-1, -c, 0], [0, 0, -a]]
    with mpmath.workdps(30):
        A = mpmath.matrix([[0, 1, 0], [-1, -mpmath.mpf(3) / 10, 0], [0, 0, -1]])
        M = mpmath.expm(A)
        x = mpmath.lu_solve(mpmath.eye(3) - M, mpmath.matrix([0, mpmath.mpf(1) / 2, 1]))
        ev = sorted((complex(e) for e in mpmath.eig(M)[0]), key=lambda z: (z.real, z.imag))
    (fp,) = d["fixed_points"]
    np.testing.assert_allclose([float(v) for v in fp["x"]], [float(v) for v in x], atol=1e-15)
    got = sorted((complex(float(re), float(im)) for re, im in fp["eigenvalues"]), key=lambda z: (z.real, z.imag))
    np.testing.assert_allclose(got, ev, atol=1e-15)
    assert fp["stability"] == "asymptotically stable"  # every |eigenvalue| < 1: exp(-0.15), exp(-1)


def test_a_one_dimensional_section_says_why(tmp_path, capsys):
    path = tmp_path / "decay1.py"
    path.write_text(MODEL_1D)
    assert main(["figures", "--model", str(path), "--out", str(tmp_path / "o")]) == 2
    line = one_error_line(capsys)
    assert "at least 2 coordinates" in line and "rs" in line
