"""``symfactor analyze`` for any HybridModel (``--model lls``, a model file): the whole story of one model.

Assembled from the other layers (nothing is re-derived here):

* the model's description with every reversor decided for the bound parameters --
  :meth:`~symfactor.symbolic.models.hybrid.HybridModel.to_dict` (as ``symfactor models``);
* every fixed point the scan finds, with eigenvalues, ``det DP``, stability class and the
  symmetry test -- :func:`symfactor.numeric.hybrid_fixed_point.fixed_points` (as
  ``fixed-point --all``);
* at each fixed point, the Section-2 claims (Definition 2, invariants, Theorems 1-4, Lemmas 1-3) --
  :func:`symfactor.proofs.generic_claims.generic_claims` (as ``models --claims``);
* a phase portrait: iterates of the return map ``P`` (:class:`~symfactor.numeric.hybrid_map.HybridMap`)
  from points near each fixed point, in the section coordinates (first two coordinates), drawn
  with the shared pieces of :mod:`symfactor.proofs.portrait`.

:func:`write_hybrid_analysis` writes ``analysis.json``, ``analysis.md`` and
``phase_portrait.png/.pdf`` through an :class:`~symfactor.proofs.output.OutputDir`.
"""

from __future__ import annotations

import mpmath

from symfactor.symbolic.errors import SymfactorError

from .analyze import fixed_points_section, markdown_tail, write_result
from .portrait import PORTRAIT_DPS, draw, iterate, near_starts, section_box

__all__ = ["analyze_hybrid", "hybrid_phase_portrait", "hybrid_markdown", "print_hybrid_summary",
           "write_hybrid_analysis", "PORTRAIT_DPS"]

def analyze_hybrid(model, *, dps: int = 20, guess=None, points: int = 9) -> dict:
    """Description, fixed points and their generic claims of ``model`` (a dict for ``analysis.json``)."""
    from symfactor.numeric.hybrid_fixed_point import fixed_points

    from .generic_claims import generic_claims

    desc = model.to_dict()
    errors, fps = [], []
    try:
        fps = fixed_points(model, dps=dps, guess=guess, points=points)
    except SymfactorError as exc:
        errors.append(f"fixed points: {type(exc).__name__}: {exc}")
    out = []
    for fp in fps:
        d = fp.to_dict()
        d["spectral_radius"] = mpmath.nstr(fp.spectral_radius, dps)
        try:
            d["claims"] = [{"ref": ref, "statement": st, "verdict": r.verdict, "computed": r.computed_value,
                            "note": r.note} for ref, st, r in generic_claims(model, fp)]
        except SymfactorError as exc:
            d["claims"] = []
            errors.append(f"claims at fixed point {d['x']}: {type(exc).__name__}: {exc}")
        out.append(d)
    return {"model": model.name, "description": desc, "section": model.section().name,
            "coordinates": model.section().coordinate_names, "dps": dps, "fixed_points": out,
            "reversors": [{"name": r["name"], "kind": r["kind"], "phase": r["phase"], "holds": r["holds"]}
                          for r in desc["reversors"]], "errors": errors}


def hybrid_phase_portrait(model, result: dict, *, strides: int = 40, starts: int = 3, radius: float = 0.02):
    """Orbits of ``P`` from ``starts`` points near each fixed point (offsets ``radius * k / starts``
    along the first coordinate, relative to the section box's width when it has one), drawn by
    :func:`symfactor.proofs.portrait.draw` (fixed points marked by stability class).

    Returns ``(figure, data)``, or ``(None, reason)`` without a fixed point.  An orbit that leaves
    the model's domain stops there (its status says where).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from symfactor.numeric.hybrid_map import HybridMap

    if not result["fixed_points"]:
        return None, "no fixed point found: no phase portrait"
    P = HybridMap(model, result["section"], PORTRAIT_DPS)
    names = result["coordinates"]
    box = section_box(model, result["section"])
    width = 1.0 if box is None else float(box[1][0] - box[0][0])
    orbits = [dict(fixed_point=b, **iterate(P, x, strides))
              for b, fp in enumerate(result["fixed_points"]) for x in near_starts(fp["x"], starts, radius, width)]
    i, j = (0, 1) if len(names) > 1 else (0, 0)
    fig, ax = plt.subplots(figsize=(6.4, 5.4))
    draw(ax, orbits, result["fixed_points"], i, j, names)
    ax.set_title(f"{model.name}: return map on section {result['section']!r}, {strides} strides from "
                 f"{starts} starts per fixed point", fontsize=8)
    fig.tight_layout()
    return fig, {"strides": strides, "dps": PORTRAIT_DPS, "coordinates": [names[i], names[j]], "orbits": orbits}


def hybrid_markdown(result: dict) -> str:
    """``analysis.md`` for a HybridModel."""
    d = result["description"]
    lines = ["# symfactor analyze", "", f"- model: `{result['model']}` -- {d['doc']}",
             "- parameters: " + ", ".join(f"{p['name']} = {p['value']} {p['unit']}".rstrip() for p in d["parameters"]),
             f"- section `{result['section']}`: coordinates ({', '.join(result['coordinates'])})", "",
             "## Reversors (Definition 2), decided for these parameters", ""]
    lines += [f"- {r['name']} ({r['kind']} of phase {r['phase']!r}): **{r['holds']}**" for r in result["reversors"]]
    lines += fixed_points_section(result, 10, lambda f, ev: [
        f"- x = ({', '.join(f['x'])}); symmetric: {'not tested' if f['symmetric'] is None else f['symmetric']}; "
        f"residual {f['residual']} after "
        f"{f['iterations']} Newton iterations",
        f"- eigenvalues: {ev} (moduli {', '.join(m[:12] for m in f['moduli'])})",
        f"- det DP = {f['det']}; stability: **{f['stability']}**", "",
        "| claim | statement | verdict | computed |", "|---|---|---|---|",
        *(f"| {c['ref']} | {c['statement']} | {c['verdict']} | {c['computed']} |" for c in f["claims"]),
        ""])
    return "\n".join(lines + markdown_tail(result))


def print_hybrid_summary(result: dict, console=None) -> None:
    """Terminal summary (rich)."""
    from rich.console import Console
    from rich.table import Table

    console = console or Console()
    console.print(f"[bold]symfactor analyze[/bold]  {result['model']} on section {result['section']!r} "
                  f"({', '.join(result['coordinates'])})")
    tab = Table(show_header=True, header_style="bold")
    tab.add_column("question")
    tab.add_column("answer")
    for r in result["reversors"]:
        tab.add_row(f"reversor {r['name']} ({r['kind']})", str(r["holds"]))
    for n, f in enumerate(result["fixed_points"]):
        ev = ", ".join(f"{float(a):.6g}{float(b):+.6g}i" for a, b in f["eigenvalues"])
        sym = "not tested" if f["symmetric"] is None else f["symmetric"]
        tab.add_row(f"fixed point {n + 1}", f"({', '.join(v[:12] for v in f['x'])})  symmetric={sym}")
        tab.add_row("  eigenvalues", ev)
        tab.add_row("  stability", f["stability"])
        for c in f["claims"]:
            tab.add_row(f"  {c['ref']}", f"{c['verdict']}: {c['statement']}")
    if not result["fixed_points"]:
        tab.add_row("fixed points", "none found")
    console.print(tab)
    for e in result["errors"]:
        console.print(f"[yellow]note:[/yellow] {e}")


def write_hybrid_analysis(out, model, *, dps: int = 20, guess=None, portrait: bool = True, strides: int = 40,
                          points: int = 9) -> dict:
    """Run :func:`analyze_hybrid` and write ``analysis.json``, ``analysis.md`` and the phase portrait
    into the entered :class:`~symfactor.proofs.output.OutputDir` ``out`` (atomically, together)."""
    result = analyze_hybrid(model, dps=dps, guess=guess, points=points)
    return write_result(out, result, (lambda: hybrid_phase_portrait(model, result, strides=strides)) if portrait
                        else None, hybrid_markdown)
