"""Phase portraits of any HybridModel's return map: orbits on the section, fixed points marked.

One home for the portrait of a :class:`~symfactor.symbolic.models.hybrid.HybridModel` (used by
``symfactor figures --model`` and ``symfactor analyze --model``):

* :func:`iterate` -- one orbit of ``P`` (:class:`~symfactor.numeric.hybrid_map.HybridMap`) from a
  start, stopped where ``P`` cannot be evaluated or the orbit leaves a view box (its status says
  which);
* :func:`grid_starts` / :func:`near_starts` -- initial conditions: the cell centres of a regular
  grid over the section's scan box (about ``per_axis**2`` in any dimension, ``per_axis`` per axis
  for a 2-D section) and points near each fixed point;
* :func:`draw` -- the orbits in the plane of two coordinates with the fixed points marked by
  their stability class (:data:`MARKERS`);
* :func:`model_portrait` / :func:`plot_model_portrait` / :func:`write_model_portrait` -- the
  ``figures --model`` figure: every fixed point the scan finds
  (:func:`symfactor.numeric.hybrid_fixed_point.fixed_points`), orbits from the grid and from near
  the fixed points, one panel for a 2-D section, the coordinate-pair projections for a larger
  one; ``phase_portrait.png/.pdf/.json/.txt`` through an :class:`~symfactor.proofs.output.OutputDir`.

Plotting draws only numbers computed here; nothing is typed in.
"""

from __future__ import annotations

import itertools

import mpmath
import numpy as np

from symfactor.symbolic.errors import InvalidParameter, SymfactorError

__all__ = ["PORTRAIT_DPS", "MARKERS", "iterate", "grid_starts", "near_starts", "draw", "section_box",
           "model_portrait", "plot_model_portrait", "write_model_portrait", "PORTRAIT_FILES"]

#: Working precision of the orbit iterates (a picture: 15 digits are plenty).
PORTRAIT_DPS = 15
#: Fixed-point marker per stability class (matplotlib marker, colour).
MARKERS = {"asymptotically stable": ("o", "k"), "neutral": ("D", "tab:green"), "unstable": ("X", "tab:red")}
#: The files of ``figures --model``.
PORTRAIT_FILES = ("phase_portrait.png", "phase_portrait.pdf", "phase_portrait.json", "phase_portrait.txt")
#: Most coordinate-pair panels drawn for a section of more than 2 coordinates.
MAX_PANELS = 3


def iterate(P, x0, strides: int, view=None) -> dict:
    """The orbit ``x0, P(x0), ...`` (``strides`` strides) at :data:`PORTRAIT_DPS`.

    ``view``: ``(lo, hi)`` arrays; the orbit stops after the first point outside.  Returns
    ``{"start", "points", "status"}`` (``"ok"``, or why and at which stride it stopped).
    """
    with mpmath.workdps(PORTRAIT_DPS):
        x = [mpmath.mpf(v) for v in x0]
        pts, status = [[float(v) for v in x]], "ok"
        for s in range(strides):
            try:
                x = list(P(x).x)
            except SymfactorError as exc:
                status = f"stride {s + 1}: {type(exc).__name__}: {exc}"
                break
            pts.append([float(v) for v in x])
            if view is not None and not np.all((view[0] <= pts[-1]) & (pts[-1] <= view[1])):
                status = f"stride {s + 1}: left the view box"
                break
    return {"start": pts[0], "points": pts, "status": status}


def section_box(model, section) -> tuple[np.ndarray, np.ndarray] | None:
    """The section's scan box ``(lo, hi)`` as float arrays (parameters bound), or ``None``."""
    sec = model.section(section)
    if sec.box is None:
        return None
    lo = np.array([float(model.bind(b[0])) for b in sec.box])
    hi = np.array([float(model.bind(b[1])) for b in sec.box])
    return lo, hi


def grid_starts(lo, hi, per_axis: int) -> list[list[float]]:
    """Initial conditions over the box: the cell centres of a regular grid, about ``per_axis**2``
    of them in any dimension ``n``: ``m = max(1, round(per_axis ** (2 / n)))`` cells per axis
    (for a 2-D box exactly ``per_axis`` per axis)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    m = max(1, round(per_axis ** (2 / len(lo))))
    c = (np.arange(m) + 0.5) / m
    u = np.array(list(itertools.product(c, repeat=len(lo))))
    return (lo + u * (hi - lo)).tolist()


def near_starts(x, starts: int, radius: float, width: float) -> list[list[float]]:
    """``starts`` points offset from ``x`` along the first coordinate by ``radius * width * k / starts``."""
    out = []
    for k in range(1, starts + 1):
        p = [float(v) for v in x]
        p[0] += radius * width * k / starts
        out.append(p)
    return out


def draw(ax, orbits, fixed_points, i: int, j: int, names) -> None:
    """Orbits (dots, one colour each) in the ``(names[i], names[j])`` plane and the fixed points
    marked by stability class (:data:`MARKERS`; one legend entry per class)."""
    for k, o in enumerate(orbits):
        p = np.array(o["points"])
        ax.plot(p[:, i], p[:, j], ".", ms=2.5, color=f"C{k % 10}")
    seen = set()
    for fp in fixed_points:
        marker, colour = MARKERS.get(fp["stability"], ("+", "k"))
        xi, xj = float(fp["x"][i]), float(fp["x"][j])
        ax.plot(xi, xj, marker, ms=9, mfc="none" if marker != "X" else colour, mec=colour, mew=1.6,
                ls="none", label=fp["stability"] if fp["stability"] not in seen else None)
        seen.add(fp["stability"])
        ax.annotate(fp["stability"], (xi, xj), fontsize=7, xytext=(5, 5), textcoords="offset points")
    ax.set_xlabel(names[i])
    ax.set_ylabel(names[j])
    if seen:
        ax.legend(fontsize=7, loc="best")


def _refuse_unless_portrayable(model, section):
    if not model.runnable:
        raise InvalidParameter("--model", model.name, f"a model whose return map can be iterated; {model.name} has "
                               f"unbound policy variables {list(model.policy)} (the built-in SLIPs: `symfactor "
                               "figures` without --model draws the paper's figures)")
    sec = model.section(section)
    if len(sec.coordinates) < 2:
        raise InvalidParameter("--section", sec.name, f"a section of at least 2 coordinates for a phase portrait "
                               f"(section {sec.name!r} of {model.name} has 1: {sec.coordinate_names[0]})")
    if sec.box is None:
        raise InvalidParameter("--section", sec.name, f"a section with a scan box (section {sec.name!r} of "
                               f"{model.name} declares none: no initial conditions, no fixed-point scan)")
    return sec


def model_portrait(model, *, section: str | None = None, dps: int = 20, per_axis: int = 3, strides: int = 40,
                   near: int = 2, radius: float = 0.02, points: int = 9) -> dict:
    """The data of the ``figures --model`` phase portrait (plain lists and strings, JSON-safe).

    Fixed points: every one the scan finds at ``dps`` (their :meth:`to_dict`, with the stability
    class).  Orbits (``strides`` strides at :data:`PORTRAIT_DPS`): from :func:`grid_starts` over
    the section box (``per_axis``) and from ``near`` starts next to each fixed point; an orbit
    stops when it leaves the box enlarged by its width on every side.

    Raises
    ------
    InvalidParameter
        One line: a model with unbound policy variables, a 1-D section, a section without a box,
        or a return map that cannot be iterated from any start.
    """
    from symfactor.numeric.hybrid_fixed_point import fixed_points
    from symfactor.numeric.hybrid_map import HybridMap

    sec = _refuse_unless_portrayable(model, section)
    lo, hi = section_box(model, sec.name)
    width = hi - lo
    view = (lo - width, hi + width)
    try:
        fps = [fp.to_dict() for fp in fixed_points(model, section=sec.name, dps=dps, points=points)]
    except SymfactorError as exc:  # no fixed point is a portrait too (the orbits say what P does)
        fps, note = [], f"no fixed point found: {type(exc).__name__}: {exc}"
    else:
        note = ""
    P = HybridMap(model, sec.name, PORTRAIT_DPS)
    starts = [("grid", s) for s in grid_starts(lo, hi, per_axis)]
    starts += [(f"near fixed point {b}", s) for b, fp in enumerate(fps)
               for s in near_starts(fp["x"], near, radius, float(width[0]))]
    orbits = [dict(iterate(P, s, strides, view), origin=origin) for origin, s in starts]
    if not any(len(o["points"]) > 1 for o in orbits):
        raise InvalidParameter("--model", model.name, f"a return map that can be iterated: P of section {sec.name!r} "
                               f"failed at the first stride from every start ({orbits[0]['status']})")
    names = sec.coordinate_names
    pairs = list(itertools.combinations(range(len(names)), 2))[:MAX_PANELS]  # [(0, 1)] for a 2-D section
    params = {k: str(v) for k, v in model.values.items()}
    caption = (f"{model.name}: return map P on section {sec.name!r} ({', '.join(names)}), "
               f"{strides} strides of {len(orbits)} orbits ({len(starts) - near * len(fps)} from a grid over the scan "
               f"box, {near} next to each fixed point); {len(fps)} fixed point(s) found by the scan at dps {dps}, "
               "marked by stability class: " + (", ".join(f"({', '.join(f'{float(v):.6g}' for v in fp['x'])}) "
                                                         f"{fp['stability']}" for fp in fps) or "none")
               + (f". {note}" if note else "") + ". Parameters: "
               + ", ".join(f"{k} = {v}" for k, v in params.items()) + ".")
    return {"figure": "phase_portrait", "model": model.name, "section": sec.name, "coordinates": names,
            "params": params, "box": [lo.tolist(), hi.tolist()], "dps": dps, "orbit_dps": PORTRAIT_DPS,
            "strides": strides, "pairs": [list(p) for p in pairs], "fixed_points": fps, "orbits": orbits,
            "caption": caption}


def plot_model_portrait(d):
    """The figure of :func:`model_portrait` data: one panel per coordinate pair, the box dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import textwrap

    n = len(d["pairs"])
    fig, axes = plt.subplots(1, n, figsize=(6.4 * n if n > 1 else 6.6, 6.0), squeeze=False)
    fig.subplots_adjust(bottom=0.24, top=0.92, wspace=0.3)
    lo, hi = np.array(d["box"][0]), np.array(d["box"][1])
    for ax, (i, j) in zip(axes[0], d["pairs"]):
        draw(ax, d["orbits"], d["fixed_points"], i, j, d["coordinates"])
        ax.add_patch(matplotlib.patches.Rectangle((lo[i], lo[j]), hi[i] - lo[i], hi[j] - lo[j], fill=False, ls="--",
                                                  lw=0.8, ec="0.5"))
        pad_i, pad_j = 0.05 * (hi[i] - lo[i]), 0.05 * (hi[j] - lo[j])
        ax.set_xlim(lo[i] - pad_i, hi[i] + pad_i)
        ax.set_ylim(lo[j] - pad_j, hi[j] + pad_j)
    fig.suptitle(f"{d['model']}: phase portrait on section {d['section']!r}", fontsize=10)
    fig.text(0.01, 0.01, "\n".join(textwrap.wrap(d["caption"], 110 * n if n > 1 else 120)), fontsize=6.5,
             va="bottom", ha="left")
    return fig


def write_model_portrait(out, model, **kw) -> list[dict]:
    """Compute and write :data:`PORTRAIT_FILES` into the entered :class:`~symfactor.proofs.output.OutputDir`
    ``out`` (committed together when it exits).  Returns the ``figures`` records."""
    import json
    import time

    import matplotlib.pyplot as plt

    t0 = time.perf_counter()
    data = model_portrait(model, **kw)
    fig = plot_model_portrait(data)
    files = []
    for ext in ("png", "pdf"):
        fig.savefig(out.path_for(f"phase_portrait.{ext}"), dpi=150)
        files.append(str(out.final(f"phase_portrait.{ext}")))
    plt.close(fig)
    files.append(str(out.write_text("phase_portrait.json", json.dumps(data, indent=1, default=str))))
    files.append(str(out.write_text("phase_portrait.txt", data["caption"] + "\n")))
    return [{"figure": "phase_portrait", "files": files, "seconds": round(time.perf_counter() - t0, 2),
             "fixed_points": len(data["fixed_points"])}]
