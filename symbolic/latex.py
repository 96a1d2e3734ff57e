"""LaTeX of the derivations, labelled with the paper's equation numbers.

:func:`derivation_latex` typesets one derivation's steps and equations (the mathematics);
:func:`latex_of` is ``sympy.latex`` with the paper's symbol names; :func:`compile_pdf` compiles
a document with ``pdflatex``.  The document itself -- preamble, the comparison with the paper
after each derivation, writing it into a user directory -- is the proofs layer's
(:mod:`symfactor.proofs.latex_document`).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import sympy as sp

from .derivation import Derivation, Equation
from .errors import SymfactorError

__all__ = ["derivation_latex", "escape_text", "compile_pdf", "latex_of"]


def escape_text(text: str) -> str:
    """Escape LaTeX specials in plain text, keeping ``$...$`` math untouched."""
    out, math = [], False
    for part in text.split("$"):
        if math:
            out.append(part)
        else:
            for a, b in (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("#", r"\#"),
                         ("_", r"\_"), ("{", r"\{"), ("}", r"\}"), ("~", r"\textasciitilde{}"),
                         ("^", r"\^{}")):
                part = part.replace(a, b)
            out.append(part)
        math = not math
    return "$".join(out)


def _equation(eq: Equation) -> str:
    tag = eq.label.strip("()") if eq.label else ""
    body = eq.latex()
    if len(body) > 1500:  # very long expressions: keep them breakable
        body = r"\begin{split}" + body.replace(" + ", r" \\ &+ ", 40).replace("=", "&=", 1) + r"\end{split}"
    env = "equation" if tag else "equation*"
    tag_cmd = rf"\tag{{{tag}}}" if tag else ""
    note = f"\n\\emph{{{escape_text(eq.note)}}}\n" if eq.note else ""
    return f"\\begin{{{env}}}{tag_cmd}\n{body}\n\\end{{{env}}}{note}"


def derivation_latex(d: Derivation) -> str:
    """LaTeX for one derivation: a subsection with its steps (no comparison with the paper)."""
    refs = ", ".join(d.refs)
    lines = [f"\\subsection*{{{escape_text(d.title)}}}", f"\\textbf{{Paper:}} {escape_text(refs)}. "
             f"\\textbf{{Status:}} {'proved' if d.proved else 'NOT proved'}.\n"]
    for step in d.steps:
        lines.append(_equation(step) if isinstance(step, Equation) else escape_text(str(step)) + "\n")
    return "\n".join(lines)


def compile_pdf(tex_path: Path) -> Path:
    """Compile ``tex_path`` with ``pdflatex`` (twice, non-interactive); return the PDF path.

    Raises
    ------
    SymfactorError
        If ``pdflatex`` is missing or the document does not compile (the log tail is included).
    """
    exe = shutil.which("pdflatex")
    if exe is None:
        raise SymfactorError("pdflatex not found: install texlive-latex-base (apt-get install texlive-latex-base)")
    tex_path = Path(tex_path)
    for _ in range(2):
        proc = subprocess.run([exe, "-interaction=nonstopmode", "-halt-on-error", tex_path.name],
                              cwd=tex_path.parent, capture_output=True, text=True, timeout=300)
        if proc.returncode != 0:
            tail = "\n".join(proc.stdout.splitlines()[-15:])
            raise SymfactorError(f"pdflatex failed on {tex_path}:\n{tail}")
    return tex_path.with_suffix(".pdf")


def latex_of(expr) -> str:
    """``sympy.latex`` with the paper's symbol names (``zd0`` -> ``\\dot z_0`` ...)."""
    names = {"zd0": r"\dot{z}_0", "thetad0": r"\dot{\theta}_0", "theta0": r"\theta_0", "z0": "z_0",
             "zd": r"\dot{z}", "yd": r"\dot{y}", "thetad": r"\dot{\theta}"}
    return sp.latex(expr, symbol_names={s: names[s.name] for s in sp.sympify(expr).free_symbols
                                        if getattr(s, "name", None) in names})
