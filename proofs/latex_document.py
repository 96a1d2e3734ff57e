"""Writing the derivation document: ``symfactor derive latex --out DIR [--pdf]``.

The document itself is mathematics and lives in :mod:`symfactor.symbolic.latex`
(:func:`~symfactor.symbolic.latex.document`, :func:`~symfactor.symbolic.latex.compile_pdf`); this
module owns only putting it into a user's directory, through the atomic
:class:`~symfactor.proofs.output.OutputDir`, so the symbolic layer never imports the proofs layer.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from symfactor.proofs.output import OutputDir
from symfactor.symbolic.errors import SymfactorError
from symfactor.symbolic.latex import compile_pdf, document

__all__ = ["write"]


def write(out_dir, *, pdf: bool = False, name: str = "symfactor-derivations", force: bool = False) -> dict[str, Path]:
    """Write ``name.tex`` (and with ``pdf=True`` the compiled ``name.pdf``) into ``out_dir``.

    Through :class:`symfactor.proofs.output.OutputDir`: refused (``InvalidParameter('--out')``)
    when ``out_dir`` holds files symfactor did not write, unless ``force``; the document (and PDF)
    appear atomically once complete.  The document is built before the directory is touched.
    """
    if pdf and shutil.which("pdflatex") is None:
        raise SymfactorError("pdflatex not found: install texlive-latex-base (apt-get install texlive-latex-base)")
    od = OutputDir(out_dir, force=force, command="derive latex").check()
    text = document()
    with od:
        paths = {"tex": od.write_text(f"{name}.tex", text)}
        if pdf:
            compile_pdf(od.path_for(f"{name}.tex"))
            od.path_for(f"{name}.pdf")
            paths["pdf"] = od.final(f"{name}.pdf")
    return paths
