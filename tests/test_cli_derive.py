"""Tests of ``symfactor derive`` (det, singular, involution) through the CLI entry point."""

import json

import pytest

from symfactor.proofs import cli


@pytest.fixture
def run(monkeypatch, capsys):
    # only the derive command: the parser must not depend on other helpers' modules here
    monkeypatch.setattr(cli, "COMMANDS", {"derive": "cmd_derive"})

    def _run(*argv):
        code = cli.main(list(argv))
        out = capsys.readouterr()
        return code, out.out, out.err
    return _run


RHEX = ["--policy", "omega*t + k*acos(z0) + alpha_A", "--param", "omega=14", "--param", "alpha_A=pi"]


def test_det_json_keys(run):
    code, out, _ = run("derive", "det", *RHEX, "--param", "k=1/6", "--json")
    assert code == 0
    obj = json.loads(out)
    assert set(obj) == {"det", "det_at_symmetric_fixed_point", "latex"}
    assert "zd0" in obj["det"] and "sqrt(1 - z**2)" in obj["det_at_symmetric_fixed_point"]


def test_det_k_one_at_fixed_point_is_one(run):
    code, out, _ = run("derive", "det", *RHEX, "--param", "k=1", "--json")
    assert code == 0 and json.loads(out)["det_at_symmetric_fixed_point"] == "1"


def test_singular_json(run):
    code, out, _ = run("derive", "singular", "--policy", "2*pi - beta", "--param", "beta=6/5",
                       "--active-after", "apex", "--json")
    obj = json.loads(out)
    assert code == 0 and obj["globally_singular"] is True and obj["counterexample"] is None
    code, out, _ = run("derive", "singular", *RHEX, "--param", "k=2", "--json")
    obj = json.loads(out)
    assert obj["globally_singular"] is False and obj["counterexample"]["t_is_touchdown"] is True
    assert {"globally_singular", "residual", "counterexample"} <= set(obj)


def test_singular_3dof(run):
    code, out, _ = run("derive", "singular", "--model", "slip3d", "--policy", "2*pi - 1 - theta0 - thetad0*t", "--json")
    assert code == 0 and json.loads(out)["globally_singular"] is True


def test_involution_json(run):
    code, out, _ = run("derive", "involution", *RHEX, "--param", "k=1", "--json")
    obj = json.loads(out)
    assert code == 0 and {"involution", "condition", "counterexample", "proved", "status"} <= set(obj)
    assert obj["involution"] is True and obj["proved"] is True and obj["status"] == "proved"
    code, out, _ = run("derive", "involution", *RHEX, "--param", "k=2", "--json")
    obj = json.loads(out)
    assert (obj["involution"], obj["proved"], obj["status"]) == (False, True, "refuted")
    assert float(obj["counterexample"]["residual"]) != 0


def test_involution_undecided_when_the_toe_starts_below_ground(run):
    """The review's case: without alpha_A = pi the toe is below ground at every candidate liftoff state."""
    code, out, err = run("derive", "involution", "--model", "slip2d", "--policy", "omega*t + k*acos(z0)",
                         "--param", "omega=14", "--param", "k=1/6", "--json")
    obj = json.loads(out)
    assert code == 0 and err == ""
    assert (obj["involution"], obj["proved"], obj["status"], obj["counterexample"]) == (False, False, "undecided", None)
    assert "toe at or below the ground" in obj["proof"] and "candidates=" not in obj["proof"]
    assert obj["evidence"]["valid"] == 0


@pytest.mark.parametrize("expr", ["__import__('os').system('true')", "z0.real", "lambda: 1", "foo*t", "t +", "[t]"])
def test_unsafe_or_malformed_expression_exits_2(run, expr):
    code, out, err = run("derive", "det", "--policy", expr, "--json")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("symfactor: error:")


def test_missing_parameter_exits_2(run):
    code, _, err = run("derive", "det", "--policy", "omega*t", "--json")
    assert code == 2 and "omega" in err


def test_console_entry_point_with_all_commands(capsys):
    """The real parser (every subcommand module present) dispatches ``derive``."""
    code = cli.main(["derive", "singular", "--policy", "omega*(t - zd0) + 3", "--param", "omega=2", "--json"])
    obj = json.loads(capsys.readouterr().out)
    assert code == 0 and obj["globally_singular"] is True


def test_latex_without_pdf_writes_tex(run, tmp_path):
    code, out, _ = run("derive", "latex", "--out", str(tmp_path))
    assert code == 0 and "tex:" in out
    assert (tmp_path / "symfactor-derivations.tex").read_text().startswith(r"\documentclass")
