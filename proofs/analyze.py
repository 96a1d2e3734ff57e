"""The whole story of one leg-angle policy: ``symfactor analyze``.

For a user's policy :math:`\\phi(t, x_0)` on a SLIP model this module assembles, from the other
layers (nothing is re-derived here):

* the symbolic flight-map determinant :math:`\\det D_xF_2` (eqs. (31), (33)) and its closed form at
  a symmetric fixed point (Section 3.1.2, eq. (50) for policy (49)) --
  :mod:`symfactor.symbolic.flight_map`;
* whether the policy is globally singular (PDE (40)) and the sensing it needs (Sections 3.2.1,
  3.3.1: liftoff variables used, explicit or implicit velocity sensing) --
  :func:`symfactor.symbolic.characteristics.classify_singular`;
* whether :math:`R_2 = F_2\\circ G` is an involution (Lemma 2, Appendix A) --
  :func:`symfactor.symbolic.involution.check_flight_involution`;
* the symmetric fixed points with eigenvalues, determinant and stability class --
  :func:`symfactor.numeric.fixed_point.find_fixed_point` -- and, at each, the closed-form
  determinant evaluated at the numerical :math:`\\bar x` beside the Jacobian's (eq. (35));
* a phase portrait of the return map around the first fixed point (double-precision path).

:func:`analyze` returns the result as a dict with the keys of the ``derive`` and ``fixed-point``
JSON outputs, grouped as ``{"symbolic": {...}, "fixed_points": [{...}], "sensing": {...}}``;
:func:`write_analysis` writes ``analysis.json``, ``analysis.md`` and ``phase_portrait.png/.pdf``.
"""

from __future__ import annotations

import json
import time

import mpmath
import numpy as np
import sympy as sp

from symfactor.numeric.precision import CONVERSION_GUARD_DIGITS
from symfactor.symbolic.errors import InvalidParameter, SymfactorError
from symfactor.symbolic.models import SlipModel
from symfactor.symbolic.policy import Policy

__all__ = ["analyze", "write_analysis", "markdown", "markdown_tail", "write_result", "phase_portrait", "print_summary"]


def _safe(fn, *args):
    try:
        return fn(*args), None
    except SymfactorError as exc:
        return None, f"{type(exc).__name__}: {exc}"


def _closed_form_at(model: SlipModel, expr, x, dps: int):
    """Evaluate the closed-form ``det D_xF_2(G x_bar)`` (a SymPy expression in touchdown
    coordinates) at the numerical fixed point ``x`` (decimal strings); None if not a real number."""
    if expr is None:
        return None
    g = dps + CONVERSION_GUARD_DIGITS
    subs = dict(zip(model.reduced, [sp.Float(mpmath.nstr(v, g), g) for v in x]))
    val = sp.N(expr.subs(subs), dps)
    if not val.is_number:
        return None
    c = complex(val)
    return sp.re(val) if abs(c.imag) <= 1e-25 * max(1.0, abs(c)) else None


def _fixed_points(model, policy, guess, dps, max_fixed_points):
    """Polish a guess, or the first ``max_fixed_points`` candidates of ONE scan of the symmetric
    stance orbits (footnote 12); failures are recorded in the returned error list."""
    from symfactor.numeric.fixed_point import SCAN_DPS, NoSymmetricFixedPoint, find_fixed_point, symmetric_candidates

    out, errors = [], []
    if guess is not None:
        try:
            out.append(find_fixed_point(model, policy, guess=guess, dps=dps))
        except SymfactorError as exc:
            errors.append(f"from guess {list(guess)}: {type(exc).__name__}: {exc}")
        return out, errors
    info: dict = {}
    try:
        cands = symmetric_candidates(model, policy, dps=min(SCAN_DPS, dps), limit=max_fixed_points, report=info)
    except SymfactorError as exc:
        errors.append(f"scan of the symmetric stance orbits: {type(exc).__name__}: {exc}")
        return out, errors
    if not cands:
        exc = NoSymmetricFixedPoint(policy, info, 0)
        errors.append(f"{type(exc).__name__}: {exc}")
    for i, (x, _) in enumerate(cands):
        try:
            out.append(find_fixed_point(model, policy, guess=x, dps=dps))
        except SymfactorError as exc:
            start = ", ".join(mpmath.nstr(v, 10) for v in x)
            errors.append(f"candidate {i} (scan point ({start})): {type(exc).__name__}: {exc}")
    return out, errors


def analyze(model: SlipModel, policy: Policy, *, guess=None, dps: int = 30, max_fixed_points: int = 3) -> dict:
    """Analyse one policy on one model (see the module docstring).

    Parameters
    ----------
    model : SlipModel
    policy : Policy
    guess : sequence of str, optional
        Start for the fixed-point Newton iteration (reduced touchdown coordinates); without it
        the family of symmetric stance orbits is scanned (footnote 12).
    dps : int
        Working precision of the fixed points.
    max_fixed_points : int
        How many scan candidates to polish.

    Returns
    -------
    dict
        ``{"model", "policy", "symbolic": {"det", "det_at_symmetric_fixed_point",
        "globally_singular", "residual", "counterexample", "involution", "condition", ...},
        "fixed_points": [{"x", "coordinates", "residual", "iterations", "eigenvalues", "det",
        "stability", "symmetric", "dps", "det_closed_form", "abs_difference", ...}],
        "sensing": {...}, "errors": [...], "elapsed_s"}``.
    """
    from symfactor.proofs.cmd_derive import det_json, involution_json, singular_json

    if not isinstance(model, SlipModel):
        raise InvalidParameter("model", type(model).__name__, "a SlipModel")
    if not isinstance(policy, Policy):
        raise InvalidParameter("policy", type(policy).__name__, "a Policy (symfactor.symbolic.policy)")
    policy.bound(model)  # unknown parameters -> InvalidPolicy, before any work
    if not (isinstance(dps, int) and 15 <= dps <= 1000):
        raise InvalidParameter("dps", dps, "an integer between 15 and 1000")
    t0 = time.perf_counter()
    errors = []
    det, e = _safe(det_json, model, policy)
    if e:
        errors.append(f"det: {e}")
    sing, e = _safe(singular_json, model, policy)
    if e:
        errors.append(f"singular: {e}")
    inv, e = _safe(involution_json, model, policy)
    if e:
        errors.append(f"involution: {e}")
    symbolic = {
        "det": det["det"] if det else None,
        "det_at_symmetric_fixed_point": det["det_at_symmetric_fixed_point"] if det else None,
        "latex": det["latex"] if det else None,
        "globally_singular": sing["globally_singular"] if sing else None,
        "residual": sing["residual"] if sing else None,
        "counterexample": sing["counterexample"] if sing else None,
        "singular_proof": sing.get("proof") if sing else None,
        "apex_form": sing.get("apex_form") if sing else None,
        "involution": inv["involution"] if inv else None,
        "involution_status": inv.get("status") if inv else None,
        "condition": inv["condition"] if inv else None,
        "involution_counterexample": inv["counterexample"] if inv else None,
        "involution_proof": inv.get("proof") if inv else None,
    }
    at_fp = None
    if det is not None:
        from symfactor.symbolic.flight_map import det_at_symmetric_fixed_point

        at_fp, e = _safe(det_at_symmetric_fixed_point, model, policy)
    fps, errs = _fixed_points(model, policy, guess, dps, max_fixed_points)
    errors += errs
    fixed = []
    for fp in fps:
        d = fp.to_dict()
        d["spectral_radius"] = mpmath.nstr(fp.spectral_radius, dps)
        d["R1_eigenvalues"] = [[mpmath.nstr(mpmath.re(v), 12), mpmath.nstr(mpmath.im(v), 12)] for v in fp.R1_eigenvalues]
        d["det_closed_form"] = None
        d["abs_difference"] = None
        if fp.symmetric and at_fp is not None:
            try:
                val = _closed_form_at(model, at_fp, fp.x, dps)
            except (TypeError, ValueError, SymfactorError):
                val = None
            if val is not None:
                with mpmath.mp.workdps(dps):
                    v = mpmath.mpf(str(val))
                    d["det_closed_form"] = mpmath.nstr(abs(v), dps)
                    d["abs_difference"] = mpmath.nstr(abs(abs(v) - abs(fp.det)), 5)
        fixed.append(d)
    sensing = dict(sing["sensing"]) if sing and sing.get("sensing") else {}
    if symbolic["globally_singular"] is not None:
        sensing["globally_singular"] = symbolic["globally_singular"]
    return {
        "model": repr(model),
        "policy": {"expr": sp.sstr(policy.expr), "params": {k: sp.sstr(v) for k, v in policy.params.items()},
                   "active_after": policy.active_after, "bound": sp.sstr(policy.bound(model))},
        "coordinates": list(model.coordinate_names),
        "symbolic": symbolic,
        "fixed_points": fixed,
        "sensing": sensing,
        "errors": errors,
        "dps": dps,
        "elapsed_s": round(time.perf_counter() - t0, 2),
    }


# ---------------------------------------------------------------------------- phase portrait
def phase_portrait(model: SlipModel, policy: Policy, result: dict, *, strides: int = 150, starts: int = 6):
    """Orbits of ``R`` (double-precision path) around the first fixed point of ``result``.

    2DoF: the ``(z0, zd0)`` plane; 3DoF: ``(zd0, theta0)`` and ``(zd0, thetad0)`` projections.
    Returns ``(figure, data)`` or ``(None, reason)`` when there is no fixed point.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from symfactor.numeric.fast import FastReturnMap

    from .portrait import draw

    if not result["fixed_points"]:
        return None, "no fixed point found: no phase portrait"
    xb = np.array([float(v) for v in result["fixed_points"][0]["x"]])
    fm = FastReturnMap(model, policy)
    layout = model.portrait  # the model's projections, start offsets and coordinate names
    step = np.array(layout["step"])
    X0 = [xb + step * (i + 1) / starts for i in range(starts)]
    orbs = [fm.orbit(x, strides) for x in X0]
    pairs, names = list(layout["pairs"]), list(layout["names"])
    fig, axes = plt.subplots(1, len(pairs), figsize=layout["figsize"], squeeze=False)
    axes = list(axes[0])
    fp0 = result["fixed_points"][0]
    for ax, (i, j) in zip(axes, pairs):
        draw(ax, [{"points": o.points} for o in orbs], [fp0], i, j, names)
    fig.suptitle(f"phi = {result['policy']['bound']}\nfixed point {fp0['stability']}"
                 f" (spectral radius {float(fp0['spectral_radius']):.5f}); {strides} strides from {starts} starts", fontsize=8)
    fig.tight_layout()
    data = {"strides": strides, "orbits": [o.points.tolist() for o in orbs], "status": [o.status for o in orbs],
            "messages": [o.message for o in orbs]}
    return fig, data


# ---------------------------------------------------------------------------- reports
def markdown(result: dict) -> str:
    """``analysis.md``: the analysis as a readable report."""
    s = result["symbolic"]
    lines = ["# symfactor analyze", "", f"- model: `{result['model']}`",
             f"- policy: `phi = {result['policy']['expr']}` with {result['policy']['params'] or 'no parameters'}, "
             f"active after {result['policy']['active_after']}",
             f"- bound: `phi = {result['policy']['bound']}`", "",
             "## Flight-map determinant (eqs. (31), (33))", "",
             f"`det D_xF_2 = {s['det']}` at `t = t_TD(x0)`", "",
             f"At a symmetric fixed point (touchdown coordinates): `det D_xF_2(G x_bar) = {s['det_at_symmetric_fixed_point']}`",
             "", "## Global singularity (PDE (40)) and sensing (Sections 3.2.1, 3.3.1)", "",
             f"- globally singular: **{s['globally_singular']}** -- {s.get('singular_proof')}",
             f"- residual of (40): `{s['residual']}`"]
    if s.get("counterexample"):
        lines.append(f"- counterexample: `{s['counterexample']}`")
    se = result["sensing"]
    if se:
        lines += [f"- liftoff variables used: {se.get('uses')}; time used: {se.get('uses_time')}; "
                  f"explicit velocity sensing: {se.get('explicit_velocity') or 'none'}; apex detection: "
                  f"{se.get('apex_detection')}; velocity sensing needed: **{se.get('velocity_sensing')}** ({se.get('note')})"]
    lines += ["", "## Is R2 = F2 o G an involution? (Lemma 2, Appendix A)", "",
              f"- involution: **{s['involution']}** ({s.get('involution_status')}) -- {s.get('involution_proof')}",
              f"- condition: `{s['condition']}`"]
    if s.get("involution_counterexample"):
        lines.append(f"- counterexample: `{s['involution_counterexample']}`")
    lines += fixed_points_section(result, 8, lambda f, ev: [
        f"- x = ({', '.join(f['x'])}) in ({', '.join(f['coordinates'])}); symmetric: {f['symmetric']}; "
        f"residual {f['residual']} after {f['iterations']} Newton iterations",
        f"- eigenvalues: {ev}",
        f"- det D_xR(x_bar) = {f['det']}; closed form |det D_xF_2(G x_bar)| = {f['det_closed_form']} "
        f"(|difference| {f['abs_difference']})",
        f"- stability (eigenvalue class): **{f['stability']}**; singular (det = 0): {f['singular']}",
        ""])
    return "\n".join(lines + markdown_tail(result))


def fixed_points_section(result: dict, digits: int, body) -> list[str]:
    """The ``## Fixed points`` section of an ``analysis.md``: a ``### Fixed point i`` heading per point.

    ``body(f, eigenvalues)`` gives the lines of the point ``f`` under its heading; ``eigenvalues``
    is its eigenvalue list as text, to ``digits`` significant digits.
    """
    lines = ["", f"## Fixed points (dps {result['dps']})", ""]
    if not result["fixed_points"]:
        lines.append("No fixed point found.")
    for i, f in enumerate(result["fixed_points"]):
        ev = ", ".join(f"{float(a):.{digits}g}{float(b):+.{digits}g}i" for a, b in f["eigenvalues"])
        lines += [f"### Fixed point {i + 1}", ""] + body(f, ev)
    return lines


def markdown_tail(result: dict) -> list[str]:
    """The end of every ``analysis.md``: the notes (errors met on the way) and the phase portrait."""
    lines = []
    if result["errors"]:
        lines += ["## Notes", ""] + [f"- {e}" for e in result["errors"]]
    if result.get("phase_portrait"):
        lines += ["", "## Phase portrait", "", "![phase portrait](phase_portrait.png)"]
    return lines + [""]


def print_summary(result: dict, console=None) -> None:
    """Terminal summary (rich)."""
    from rich.console import Console
    from rich.table import Table

    console = console or Console()
    s = result["symbolic"]
    console.print(f"[bold]symfactor analyze[/bold]  phi = {result['policy']['bound']}  ({result['model']})")
    tab = Table(show_header=True, header_style="bold")
    tab.add_column("question")
    tab.add_column("answer")
    tab.add_row("det D_xF_2 at symmetric fixed point", str(s["det_at_symmetric_fixed_point"]))
    tab.add_row("globally singular (40)", str(s["globally_singular"]))
    se = result["sensing"]
    tab.add_row("sensing", f"uses {se.get('uses')}, velocity sensing: {se.get('velocity_sensing')}" if se else "?")
    tab.add_row("R2 involution (Lemma 2)", f"{s['involution']} ({s.get('involution_status')})")
    for i, f in enumerate(result["fixed_points"]):
        ev = ", ".join(f"{float(a):.6g}{float(b):+.6g}i" for a, b in f["eigenvalues"])
        tab.add_row(f"fixed point {i + 1}", f"({', '.join(v[:12] for v in f['x'])})  symmetric={f['symmetric']}")
        tab.add_row("  eigenvalues", ev)
        cf = f"{float(f['det_closed_form']):.12g}" if f["det_closed_form"] else "-"
        tab.add_row("  |det DR(x_bar)| / closed form", f"{abs(float(f['det'])):.12g} / {cf}")
        tab.add_row("  stability", f["stability"] + (" (singular: det = 0)" if f.get("singular") else ""))
    if not result["fixed_points"]:
        tab.add_row("fixed points", "none found")
    console.print(tab)
    for e in result["errors"]:
        console.print(f"[yellow]note:[/yellow] {e}")


def write_analysis(out_dir, model: SlipModel, policy: Policy, *, guess=None, dps: int = 30,
                   portrait: bool = True, strides: int = 150) -> dict:
    """Run :func:`analyze` and write ``analysis.json``, ``analysis.md`` and the phase portrait.

    ``out_dir`` is an entered :class:`~symfactor.proofs.output.OutputDir` or a path (committed
    here); the files appear together, atomically, when the analysis is done, or not at all.
    """
    from .output import OutputDir

    if not isinstance(out_dir, OutputDir):
        with OutputDir(out_dir, command="analyze") as od:
            return write_analysis(od, model, policy, guess=guess, dps=dps, portrait=portrait, strides=strides)
    out = out_dir
    result = analyze(model, policy, guess=guess, dps=dps)
    return write_result(out, result, (lambda: phase_portrait(model, policy, result, strides=strides)) if portrait
                        else None, markdown)


def write_result(out, result: dict, portrait, render) -> dict:
    """Put an analysis into the entered ``OutputDir`` ``out``: ``phase_portrait.png/.pdf`` (from
    ``portrait()``, a ``(figure, data)`` pair, or ``(None, reason)``; ``portrait=None`` for none),
    ``analysis.json`` and ``analysis.md`` (``render(result)``)."""
    import matplotlib.pyplot as plt

    result["phase_portrait"] = None
    if portrait is not None:
        fig, data = portrait()
        if fig is not None:
            for ext in ("png", "pdf"):
                fig.savefig(out.path_for(f"phase_portrait.{ext}"), dpi=140)
            plt.close(fig)
            result["phase_portrait"] = {"files": ["phase_portrait.png", "phase_portrait.pdf"], **data}
        else:
            result["errors"].append(data)
    out.write_text("analysis.json", json.dumps(result, indent=1, default=str))
    out.write_text("analysis.md", render(result))
    return result
