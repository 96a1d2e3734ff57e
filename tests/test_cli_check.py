"""Tests of ``symfactor check``: JSON on stdout, report files, exit statuses, bad input."""

import json

import pytest

from symfactor.proofs import cmd_check, registry
from symfactor.proofs.registry import ClaimResult


def _main(argv):
    from symfactor.proofs.cli import main

    return main(argv)


def test_check_json_and_reports(tmp_path, capsys):
    rc = _main(["check", "--only", "lemma2.toy,thm4*", "--json", "--out", str(tmp_path), "--latex"])
    out = capsys.readouterr().out
    d = json.loads(out)
    assert rc == 0
    assert d["dps"] == 30 and {c["id"] for c in d["claims"]} >= {"lemma2.toy", "thm4.point-liouville.toy"}
    assert d["summary"]["failed"] == 0
    assert (tmp_path / "report.json").exists() and (tmp_path / "report.md").exists() and (tmp_path / "report.tex").exists()
    assert json.loads((tmp_path / "report.json").read_text())["claims"] == d["claims"]


def test_check_table_on_stdout(tmp_path, capsys):
    rc = _main(["check", "--only", "eq15*", "--out", str(tmp_path), "--dps", "20"])
    out = capsys.readouterr().out
    assert rc == 0 and "eq. (15)" in out and "proved" in out and "dps 20" in out


def test_only_matching_nothing_exits_2(tmp_path, capsys):
    assert _main(["check", "--only", "no-such-claim", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--only" in err and len(err.strip().splitlines()) == 1


def test_bad_dps_exits_2(tmp_path, capsys):
    assert _main(["check", "--dps", "5", "--out", str(tmp_path)]) == 2
    assert "--dps" in capsys.readouterr().err


def test_list_runs_nothing(capsys):
    assert _main(["check", "--list", "--only", "fig3*"]) == 0
    assert "fig3a.det-vs-eq50" in capsys.readouterr().out


@pytest.fixture
def unexpected_claim():
    registry.all_claims()

    @registry.claim("zz.test.unexpected", "Test (0)", "a claim refuted although nobody expected it", "numeric",
                    expect="confirmed")
    def _f(ctx):
        return ClaimResult("refuted", note="deliberately refuted")

    yield "zz.test.unexpected"
    registry._CLAIMS.pop("zz.test.unexpected", None)


def test_unexpected_refutation_exits_1(tmp_path, capsys, unexpected_claim):
    assert _main(["check", "--only", unexpected_claim, "--out", str(tmp_path)]) == 1
    assert "unexpected" in capsys.readouterr().out


def test_parser_is_registered():
    import argparse

    p = argparse.ArgumentParser()
    sub = p.add_subparsers()
    cmd_check.add_parser(sub)
    a = p.parse_args(["check", "--dps", "50", "--only", "x", "--json", "--latex"])
    assert a.dps == 50 and a.only == "x" and a.json and a.latex and a.out == "symfactor-report"
