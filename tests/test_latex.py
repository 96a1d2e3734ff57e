"""``symfactor derive latex``: the standalone document compiles with pdflatex.

CI installs texlive-latex-base; a missing pdflatex is a FAILURE here, not a skip.
"""

import re
import shutil

from symfactor.proofs import cli
from symfactor.proofs.findings import all_findings
from symfactor.symbolic.derivation import Equation, all_derivations


def test_latex_document_compiles_and_contains_every_label(tmp_path, monkeypatch, capsys):
    assert shutil.which("pdflatex"), "pdflatex is required (apt-get install texlive-latex-base)"
    monkeypatch.setattr(cli, "COMMANDS", {"derive": "cmd_derive"})
    code = cli.main(["derive", "latex", "--out", str(tmp_path), "--pdf"])
    assert code == 0, capsys.readouterr().err
    tex = next(tmp_path.glob("*.tex")).read_text()
    pdf = next(tmp_path.glob("*.pdf"))
    assert pdf.stat().st_size > 1000
    labels = {s.label.strip("()") for d in all_derivations() for s in d.steps if isinstance(s, Equation) and s.label}
    assert {"30", "31", "33", "40", "42", "43", "50"} <= labels
    tags = set(re.findall(r"\\tag\{([^}]*)\}", tex))
    assert labels <= tags, sorted(labels - tags)
    for _, f in all_findings():
        assert f.printed in tex


def test_pdf_text_contains_every_equation_label_and_section(tmp_path):
    """Issue 5: the compiled PDF (not only the .tex) shows every equation label it claims."""
    import subprocess

    from symfactor.proofs.latex_document import write

    assert shutil.which("pdftotext"), "pdftotext is required (apt-get install poppler-utils)"
    paths = write(tmp_path, pdf=True)
    text = subprocess.run(["pdftotext", "-layout", str(paths["pdf"]), "-"], capture_output=True, text=True,
                          check=True).stdout
    flat = re.sub(r"\s+", "", text)
    labels = {s.label for d in all_derivations() for s in d.steps if isinstance(s, Equation) and s.label}
    missing = sorted(lab for lab in labels if re.sub(r"\s+", "", lab if lab.startswith("(") else f"({lab})") not in flat)
    assert not missing, missing
    for title in ("The SLIP model", "Time-reversal symmetry", "Flight-map Jacobian determinant", "eq. (50)",
                  "PDE of globally singular", "characteristics", "Lemma 2", "Body-frame", "Appendix B"):
        assert title.replace(" ", "") in flat, title
