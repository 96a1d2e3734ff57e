"""Reports of a ``symfactor check`` run: terminal table, JSON, Markdown and LaTeX.

* :func:`print_table` -- a rich table (ref, statement, verdict, paper value, our value,
  |difference|), then the summary;
* :func:`to_json` / :func:`write_json` -- exactly the schema of issue 4
  (``{"dps", "claims": [...], "summary", "elapsed_s"}``);
* :func:`to_markdown` -- a table and, below it, the full note of every claim;
* :func:`to_latex` -- a standalone article (``amsmath``, ``longtable``, ``geometry``: all in
  ``texlive-latex-base``) that compiles with ``pdflatex``; :func:`write_reports` writes them all.
"""

from __future__ import annotations

import json
from pathlib import Path

from .registry import VERDICTS, Report
from .verdict import Verdict

__all__ = ["make_console", "print_table", "to_json", "to_markdown", "to_latex", "write_reports", "progress_runner",
           "VERDICT_STYLE"]

VERDICT_STYLE = {Verdict.PROVED: "bold green", Verdict.CONFIRMED: "green", Verdict.DISCREPANCY: "yellow",
                 Verdict.REFUTED: "magenta", Verdict.FAILED: "bold red"}


def _short(text: str | None, n: int) -> str:
    if text is None:
        return "—"
    text = " ".join(str(text).split())
    return text if len(text) <= n else text[: n - 1] + "…"


def _verdict_label(o) -> str:
    """The verdict, with the declared one beside it when they differ: ``"confirmed (expected
    discrepancy)"``; negative controls read ``"refuted (expected)"``; a verdict decided by another
    method than the declared one names it: ``"proved (interval)"``."""
    v = o.result.verdict
    if o.result.method and o.result.method != o.claim.method:
        v = f"{v} ({o.result.method})"  # e.g. "proved (interval)": decided by a method other than the declared one
    if o.unexpected:
        return f"{v} (expected {o.claim.expect})"
    if v == "refuted":
        return "refuted (expected)"
    return str(v)


def make_console(stderr: bool = False):
    """A rich console; 180 columns wide when the output is not a terminal (files, pipes, CI logs)."""
    from rich.console import Console

    c = Console(stderr=stderr)
    return c if c.is_terminal else Console(stderr=stderr, width=180)


def print_table(report: Report, console=None, *, width: int = 40) -> None:
    """Print the claim table and the summary with rich."""
    from rich.markup import escape
    from rich.table import Table

    console = console or make_console()
    table = Table(title=f"symfactor check — {len(report.outcomes)} claims at dps {report.dps}",
                  show_lines=False, expand=False)
    for col, kw in (("ref", {"max_width": 26}), ("statement", {"max_width": width}), ("verdict", {}),
                    ("paper", {"max_width": 24}), ("ours", {"max_width": 36}), ("|diff|", {"max_width": 12})):
        table.add_column(col, overflow="fold", **kw)
    for o in report.outcomes:
        r = o.result
        table.add_row(escape(o.claim.ref), escape(_short(o.claim.statement, 120)),
                      f"[{VERDICT_STYLE[r.verdict]}]{_verdict_label(o)}[/]",
                      escape(_short(r.paper_value, 60)), escape(_short(r.computed_value, 80)),
                      escape(_short(r.abs_difference, 14)))
    console.print(table)
    s = report.summary
    parts = [f"[{VERDICT_STYLE[v]}]{v} {s[v]}[/]" for v in VERDICTS]
    console.print("  ".join(parts) + f"   elapsed {report.elapsed_s:.1f} s")
    for o in report.unexpected:
        console.print(f"[bold red]unexpected:[/] {escape(o.claim.id)} ({escape(o.claim.ref)}): got {o.result.verdict}, "
                      f"expected {o.claim.expect} — {escape(o.result.note)}")
    if not report.unexpected:
        console.print(f"every verdict as declared ({len(report.outcomes)} claims)")


def progress_runner(console=None):
    """A context manager yielding a ``progress(claim, outcome)`` callback drawing a rich bar."""
    from contextlib import contextmanager

    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    @contextmanager
    def cm(total: int):
        with Progress(TextColumn("[bold]checking[/]"), BarColumn(), MofNCompleteColumn(),
                      TimeElapsedColumn(), TextColumn("{task.description}"), console=console,
                      transient=True) as prog:
            task = prog.add_task("", total=total)

            def cb(c, outcome):
                if outcome is None:
                    prog.update(task, description=c.id)
                else:
                    prog.advance(task)

            yield cb

    return cm


def to_json(report: Report) -> str:
    return json.dumps(report.as_dict(), indent=2, ensure_ascii=False)


def _md_cell(text: str | None) -> str:
    if text is None:
        return "—"
    return " ".join(str(text).split()).replace("|", "\\|")


def to_markdown(report: Report) -> str:
    s = report.summary
    lines = [
        "# symfactor check report",
        "",
        "Claims of Altendorfer, Koditschek & Holmes (2004), *Stability Analysis of Legged Locomotion "
        "Models by Symmetry-Factored Return Maps*, IJRR 23:979–999, checked one by one.",
        "",
        f"Working precision: **{report.dps} digits**; elapsed {report.elapsed_s:.1f} s.",
        "",
        "Summary: " + ", ".join(f"{v} **{s[v]}**" for v in VERDICTS),
        "",
        ("Every verdict as declared." if not report.unexpected else
         "**Verdicts differing from the declared ones:** " + ", ".join(
             f"`{o.claim.id}` (got {o.result.verdict}, expected {o.claim.expect})" for o in report.unexpected) + "."),
        "",
        "| id | ref | statement | method | expected | verdict | paper value | our value | abs difference | tolerance |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for o in report.outcomes:
        r = o.result
        lines.append("| " + " | ".join(_md_cell(v) for v in (
            o.claim.id, o.claim.ref, o.claim.statement, o.method, o.claim.expect, _verdict_label(o), r.paper_value,
            r.computed_value, r.abs_difference, r.tolerance)) + " |")
    lines += ["", "## Notes", ""]
    for o in report.outcomes:
        lines += [f"### `{o.claim.id}` — {o.claim.ref}: {_verdict_label(o)}", "",
                  f"*{o.claim.statement}*", "", o.result.note or "(no note)", ""]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------ LaTeX
_TEX_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
                "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}
_UNICODE = {"≈": r"$\approx$", "≠": r"$\neq$", "≤": r"$\leq$", "≥": r"$\geq$", "−": "-", "×": r"$\times$",
            "→": r"$\to$", "↦": r"$\mapsto$", "∘": r"$\circ$", "∈": r"$\in$", "π": r"$\pi$", "φ": r"$\phi$",
            "Φ": r"$\Phi$", "θ": r"$\theta$", "ζ": r"$\zeta$", "ψ": r"$\psi$", "ω": r"$\omega$",
            "α": r"$\alpha$", "β": r"$\beta$", "γ": r"$\gamma$", "λ": r"$\lambda$", "τ": r"$\tau$",
            "Δ": r"$\Delta$", "Σ": r"$\Sigma$", "Π": r"$\Pi$", "∂": r"$\partial$", "√": r"$\surd$",
            "±": r"$\pm$", "∓": r"$\mp$", "·": r"$\cdot$", "…": r"\dots{}", "—": "---", "–": "--",
            "²": r"$^2$", "³": r"$^3$", "¹": r"$^1$", "⁻": r"$^-$", "ż": r"$\dot z$", "ẏ": r"$\dot y$",
            "θ̇": r"$\dot\theta$", "̇": "", "̄": "", "̂": "", "’": "'", "‘": "`", "“": "``", "”": "''",
            "∇": r"$\nabla$", "∞": r"$\infty$", "⇒": r"$\Rightarrow$", "⟺": r"$\Leftrightarrow$",
            "∀": r"$\forall$", "∃": r"$\exists$", "ε": r"$\varepsilon$", "σ": r"$\sigma$", "ρ": r"$\rho$",
            "μ": r"$\mu$", "η": r"$\eta$", "κ": r"$\kappa$", "ν": r"$\nu$", "ξ": r"$\xi$", "χ": r"$\chi$",
            "Ĝ": r"$\hat G$", "x̄": r"$\bar x$", "|": r"$|$", "<": r"$<$", ">": r"$>$", "ł": r"\l{}"}


def tex_escape(text: str | None) -> str:
    """Plain text (with unicode math) as safe LaTeX."""
    if text is None:
        return "---"
    out = []
    i = 0
    text = str(text)
    while i < len(text):
        two = text[i:i + 2]
        if two in _UNICODE:
            out.append(_UNICODE[two])
            i += 2
            continue
        ch = text[i]
        if ch in _TEX_SPECIAL:
            out.append(_TEX_SPECIAL[ch])
        elif ch in _UNICODE:
            out.append(_UNICODE[ch])
        elif ord(ch) < 128:
            out.append(ch)
        else:
            out.append("?")
        i += 1
    return "".join(out)


def _tex_break(text: str | None) -> str:
    """Escape and allow line breaks inside long numbers."""
    s = tex_escape(text)
    for a in (",", ".", "-", "="):
        s = s.replace(a, a + r"\allowbreak{}")
    return s


def _is_latex(text: str | None) -> bool:
    """Derivation findings carry LaTeX (``\\frac``...); plain values do not."""
    if not text or "\\" not in text or len(text) > 400:
        return False
    if any(ord(ch) > 127 for ch in text) or "$" in text or "%" in text or "#" in text:
        return False
    return text.count("{") == text.count("}") and text.count("\\left") == text.count("\\right")


def _cell(text: str | None) -> str:
    """A table cell: LaTeX from the derivations as inline math, anything else escaped."""
    if _is_latex(text):
        return r"\(" + text + r"\)"
    return _tex_break(text)


def to_latex(report: Report) -> str:
    s = report.summary
    rows = []
    for o in report.outcomes:
        r = o.result
        rows.append(" & ".join([
            r"\texttt{" + _tex_break(o.claim.id) + "}", tex_escape(o.claim.ref), tex_escape(o.claim.statement),
            r"\textbf{" + tex_escape(_verdict_label(o)) + "}", _cell(r.paper_value),
            _cell(r.computed_value),
            _tex_break(r.abs_difference)]) + r" \\ \hline")
    notes = []
    for o in report.outcomes:
        notes.append(r"\item[\texttt{" + tex_escape(o.claim.id) + "}] (" + tex_escape(o.claim.ref) + ", "
                     + tex_escape(_verdict_label(o)) + ") " + tex_escape(o.result.note or "(no note)"))
    summary = ", ".join(f"{v} {s[v]}" for v in VERDICTS)
    summary += "; " + ("every verdict as declared" if not report.unexpected else "verdicts differing from the declared ones: "
                       + ", ".join(f"{o.claim.id} (got {o.result.verdict}, expected {o.claim.expect})"
                                   for o in report.unexpected))
    return "\n".join([
        r"\documentclass[9pt]{article}",
        r"\usepackage[a4paper,landscape,margin=1.2cm]{geometry}",
        r"\usepackage{amsmath,amssymb,longtable,array}",
        r"\setlength{\parindent}{0pt}",
        r"\renewcommand{\arraystretch}{1.15}",
        r"\begin{document}",
        r"\section*{symfactor check report}",
        r"Claims of Altendorfer, Koditschek and Holmes (2004), \emph{Stability Analysis of Legged "
        r"Locomotion Models by Symmetry-Factored Return Maps}, IJRR 23:979--999, checked one by one. "
        + f"Working precision {report.dps} digits; elapsed {report.elapsed_s:.1f} s. Summary: {tex_escape(summary)}.",
        r"\small",
        r"\newcolumntype{P}[1]{>{\raggedright\arraybackslash}p{#1}}",
        r"\begin{longtable}{|P{2.6cm}|P{2.8cm}|P{5.2cm}|P{1.7cm}|P{3.0cm}|P{5.4cm}|P{1.8cm}|}",
        r"\hline \textbf{id} & \textbf{ref} & \textbf{statement} & \textbf{verdict} & \textbf{paper} & "
        r"\textbf{ours} & \textbf{$|$diff$|$} \\ \hline \endhead",
        *rows,
        r"\end{longtable}",
        r"\section*{Notes}",
        r"\begin{description}",
        *notes,
        r"\end{description}",
        r"\end{document}",
        "",
    ])


def write_reports(report: Report, out, *, latex: bool = False, pdf: bool = False) -> dict[str, Path]:
    """Write ``report.json`` and ``report.md`` (and ``report.tex``, compiled when ``pdf``) together.

    ``out`` is an :class:`~symfactor.proofs.output.OutputDir` already entered (the caller commits
    it with the rest of its files) or a path (a fresh ``OutputDir`` is committed here).  Either way
    the files appear together, atomically, or not at all (see :mod:`symfactor.proofs.output`).
    """
    from .output import OutputDir

    if not isinstance(out, OutputDir):
        with OutputDir(out, command="check") as od:
            return write_reports(report, od, latex=latex, pdf=pdf)
    paths = {"json": out.write_text("report.json", to_json(report) + "\n"),
             "md": out.write_text("report.md", to_markdown(report))}
    if latex:
        paths["tex"] = out.write_text("report.tex", to_latex(report))
        if pdf:
            from symfactor.symbolic.latex import compile_pdf

            compile_pdf(out.path_for("report.tex"))
            out.path_for("report.pdf")
            paths["pdf"] = out.final("report.pdf")
    return paths
