"""Tests of the reports: JSON schema, Markdown table, LaTeX that compiles, terminal table."""

import io
import json
import shutil
import subprocess

import pytest

from symfactor.proofs.registry import Claim, ClaimResult, Outcome, Report
from symfactor.proofs.report import print_table, tex_escape, to_json, to_latex, to_markdown, write_reports

TRICKY = "x̄ ≈ (0.8772, −0.0764); 100% & $5 #_{^} ~ \\hat G ∘ f^t, θ̇0 ∈ S¹ \\ {±1}, ζ ≥ 1 — λ1 = −0.6956 + i0.7185 [bold]"


def _report():
    c1 = Claim("num.test.one", "Appendix C2 (0.6829)", TRICKY, "numeric", lambda ctx: None, "discrepancy")
    c2 = Claim("thm.test-two", "Theorem 4 — negative control", "a broken system", "counterexample", lambda ctx: None,
               "refuted")
    o1 = Outcome(c1, ClaimResult("discrepancy", "0.6829", "0.817105212343173062780029103178", "0.134205",
                                 "half a unit", TRICKY), 0.1)
    o2 = Outcome(c2, ClaimResult("refuted", None, "1.10269", "0.10269", "1e-22", "det != 1"), 0.2)
    return Report(30, (o1, o2), 1.25)


def test_json_schema_is_exact():
    d = json.loads(to_json(_report()))
    assert list(d) == ["dps", "claims", "summary", "unexpected", "elapsed_s"]
    assert d["summary"] == {"proved": 0, "confirmed": 0, "discrepancy": 1, "refuted": 1, "failed": 0}
    assert list(d["claims"][0]) == ["id", "ref", "statement", "method", "verdict", "expected", "as_expected",
                                    "paper_value", "computed_value", "abs_difference", "tolerance", "note"]
    assert d["unexpected"] == [] and d["claims"][0]["expected"] == "discrepancy" and d["claims"][0]["as_expected"]
    assert d["claims"][1]["paper_value"] is None


def test_markdown_has_the_table_and_notes():
    md = to_markdown(_report())
    assert "| id | ref | statement |" in md
    assert "num.test.one" in md and "refuted (expected)" in md
    assert md.count("\n| ") >= 3
    rows = [ln for ln in md.splitlines() if ln.startswith("| num.test.one")]
    assert len(rows) == 1 and rows[0].count(" | ") == 9  # ten cells: '|' in text is escaped
    assert "Every verdict as declared." in md


def test_reports_show_expected_against_got_when_a_verdict_moved():
    c = Claim("num.test.moved", "Appendix C2 (0.8772)", "a printed number", "numeric", lambda ctx: None, "confirmed")
    rep = Report(30, (Outcome(c, ClaimResult("discrepancy", "0.8772", "0.8790"), 0.1),), 0.1)
    assert rep.exit_status == 1
    md = to_markdown(rep)
    assert "discrepancy (expected confirmed)" in md and "`num.test.moved` (got discrepancy, expected confirmed)" in md
    assert json.loads(to_json(rep))["unexpected"] == ["num.test.moved"]
    from rich.console import Console

    buf = io.StringIO()
    print_table(rep, Console(file=buf, width=200))
    assert "got discrepancy, expected confirmed" in buf.getvalue()
    assert "(expected confirmed)" in to_latex(rep)


def test_tex_escape_handles_specials_and_unicode():
    s = tex_escape(TRICKY)
    for bad in ("%", "&", "#"):
        assert f"\\{bad}" in s
    assert "≈" not in s and "θ" not in s


@pytest.mark.latex
def test_latex_report_compiles_with_pdflatex(tmp_path):
    assert shutil.which("pdflatex"), "pdflatex is required (CI installs texlive-latex-base)"
    paths = write_reports(_report(), tmp_path, latex=True)
    proc = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "report.tex"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout[-2000:]
    assert (tmp_path / "report.pdf").stat().st_size > 1000
    assert json.loads(paths["json"].read_text())["dps"] == 30
    assert "num.test.one" in paths["md"].read_text()


def test_terminal_table_prints_rows_without_markup_loss():
    from rich.console import Console

    buf = io.StringIO()
    print_table(_report(), Console(file=buf, width=200))
    out = buf.getvalue()
    assert "Appendix C2 (0.6829)" in out and "discrepancy" in out and "refuted (expected)" in out
    assert "[bold]" in out  # user text is escaped, not interpreted as markup
    assert "failed 0" in out


def test_latex_of_a_real_run_compiles(tmp_path):
    from symfactor.proofs.registry import run_claims

    rep = run_claims(30, only="eq18*,lemma2.toy,num.dzeta*")
    (tmp_path / "r.tex").write_text(to_latex(rep))
    proc = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "r.tex"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout[-2000:]
