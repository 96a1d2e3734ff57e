"""The stability diagram of an atlas: ``DIR/stability.png`` and ``DIR/stability.pdf`` (issue 11).

Each grid point is coloured by the most stable class among its fixed points (eigenvalue class,
``stability``:
asymptotically stable, neutral, unstable; grey where none was found).  The refined bifurcations
of ``DIR/bifurcations.json`` are drawn as markers per type (fold, period doubling,
Neimark-Sacker), joined into a curve where one refined point lies on each grid line; crossings
detected but not refined are small open markers.  The ``|det| = 1`` curves are dashed (zero
contours of ``abs_det - 1`` per branch, the refined ``abs-det-one`` points as open markers).  Two grid parameters are
needed (a one-parameter atlas is drawn as a strip).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from symfactor.numeric.bifurcation import BIFURCATIONS
from symfactor.numeric.sweep import open_atlas
from symfactor.symbolic.errors import InvalidParameter

from .output import OutputDir

__all__ = ["plot_atlas", "class_map", "FIGURE", "figure_names", "refuse_foreign"]

FIGURE = "stability"
_ORDER = ("asymptotically stable", "neutral", "unstable")
_COLOURS = ("#d9d9d9", "#e34a33", "#fdd49e", "#31a354")  # none, unstable, neutral, stable
_MARKERS = {"fold": ("s", "#08519c"), "period-doubling": ("^", "#54278f"), "neimark-sacker": ("D", "#a50f15"),
            "abs-det-one": ("o", "black")}


def class_map(ds) -> np.ndarray:
    """Per grid point: 3 stable, 2 neutral, 1 unstable, 0 no converged fixed point."""
    eig = ds["stability"].values
    conv = ds["converged"].values
    score = np.zeros(eig.shape[:-1], dtype=int)
    for val, name in ((1, "unstable"), (2, "neutral"), (3, "asymptotically stable")):
        hit = np.any((eig == name) & conv, axis=-1)
        score = np.where(hit, np.maximum(score, val), score)
    return score


def figure_names() -> list[str]:
    """The files :func:`plot_atlas` writes."""
    return [f"{FIGURE}.png", f"{FIGURE}.pdf"]


def refuse_foreign(out, names, *, force: bool = False, name: str = "--out") -> None:
    """Refuse (exit 2) to replace any of ``names`` in ``out`` that symfactor did not write.

    A file counts as symfactor's when the directory's manifest (:mod:`symfactor.proofs.output`)
    lists it with its current SHA-256; ``force`` replaces anything.
    """
    if force:
        return
    od = OutputDir(out, name=name)
    foreign = [n for n in od.foreign_files() if n in set(names)]
    if foreign:
        raise InvalidParameter(name, str(out), f"no {FIGURE}.png/.pdf, or ones symfactor wrote (found {', '.join(foreign)} "
                               "it did not write); choose another directory or pass --force")


def plot_atlas(out, *, force: bool = False) -> list[Path]:
    """Draw the stability diagram of the atlas in ``out``; returns the PNG and PDF paths.

    The figures are written through :class:`~symfactor.proofs.output.OutputDir` (atomically,
    recorded in the manifest); a ``stability.png``/``.pdf`` symfactor did not write is refused
    (:class:`InvalidParameter`, exit 2) unless ``force``.
    """
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415
    from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: PLC0415
    from matplotlib.lines import Line2D  # noqa: PLC0415
    from matplotlib.patches import Patch  # noqa: PLC0415

    out = Path(out)
    ds = open_atlas(out)
    refuse_foreign(out, figure_names(), force=force, name="DIR")
    dims = list(ds["n_fixed_points"].dims)
    if len(dims) > 2:
        raise InvalidParameter("atlas", str(out), f"a one- or two-parameter atlas to plot (it has {dims})")
    ds = ds[["stability", "converged", "abs_det"]].load()
    cls = class_map(ds)
    if len(dims) == 1:
        xname, yname = dims[0], None
        xv, yv = ds[xname].values, np.array([0.0, 1.0])
        C = np.vstack([cls, cls])
        A = np.stack([ds["abs_det"].values] * 2)
    else:
        yname, xname = dims  # first grid parameter on the vertical axis
        xv, yv = ds[xname].values, ds[yname].values
        C, A = cls, ds["abs_det"].values
    fig, ax = plt.subplots(figsize=(7, 5))
    cmap = ListedColormap(_COLOURS)
    ax.pcolormesh(xv, yv, C, cmap=cmap, norm=BoundaryNorm([-0.5, 0.5, 1.5, 2.5, 3.5], 4), shading="nearest")
    handles = [Patch(color=_COLOURS[3], label="stable"), Patch(color=_COLOURS[2], label="neutral"),
               Patch(color=_COLOURS[1], label="unstable"), Patch(color=_COLOURS[0], label="no fixed point")]
    if len(xv) > 1 and len(yv) > 1:
        drew = False
        for b in range(A.shape[-1]):
            field = np.ma.masked_invalid(A[..., b] - 1.0)
            if field.count() > 3 and field.min() < 0 < field.max():
                ax.contour(xv, yv, field, levels=[0.0], colors="black", linestyles="--", linewidths=1.0)
                drew = True
        if drew:
            handles.append(Line2D([], [], color="black", linestyle="--", label="|det| = 1"))
    bif = out / BIFURCATIONS
    if bif.exists():
        recs = json.loads(bif.read_text()).get("bifurcations", [])
        for kind, (mk, col) in _MARKERS.items():
            pts = [r for r in recs if r["type"] == kind]
            if not pts:
                continue
            ref = [r for r in pts if r.get("refined")]
            raw = [r for r in pts if not r.get("refined")]
            face = "none" if kind == "abs-det-one" else col
            for group, size, fc in ((ref, 22, face), (raw, 9, "none")):
                if group:
                    ax.scatter([float(r["params"][xname]) for r in group],
                               [float(r["params"][yname]) if yname else 0.5 for r in group],
                               marker=mk, s=size, facecolors=fc, edgecolors=col, linewidths=0.8, zorder=3)
            if yname:  # a curve through the refined points of one kind found along one axis, one per line
                for axis in {r["axis"] for r in ref}:
                    other = yname if axis == xname else xname
                    line = sorted((float(r["params"][other]), float(r["params"][axis])) for r in ref if r["axis"] == axis)
                    if len(line) > 1 and len({o for o, _ in line}) == len(line):
                        xs = [a for _, a in line] if axis == xname else [o for o, _ in line]
                        ys = [o for o, _ in line] if axis == xname else [a for _, a in line]
                        ax.plot(xs, ys, color=col, linewidth=1.0, linestyle="--" if kind == "abs-det-one" else "-",
                                zorder=2)
            handles.append(Line2D([], [], marker=mk, linestyle="", markerfacecolor=face, markeredgecolor=col,
                                  label=kind + ("" if ref else " (grid only)")))
    ax.set_xlabel(xname)
    if yname:
        ax.set_ylabel(yname)
    else:
        ax.set_yticks([])
    attrs = ds.attrs
    policy = f", policy {attrs.get('policy')}" if attrs.get("policy") else ""
    ax.set_title(f"{attrs.get('model')}{policy}  ({attrs.get('arith')})", fontsize=9)
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    try:
        # checked above; force=True here so atlas.zarr etc. (not in the manifest) are left alone
        with OutputDir(out, force=True, command="atlas-plot", name="DIR", prune=False) as od:
            for fname in figure_names():
                fig.savefig(od.path_for(fname), format=fname.rsplit(".", 1)[1], dpi=150, bbox_inches="tight")
    finally:
        plt.close(fig)
    return od.files
