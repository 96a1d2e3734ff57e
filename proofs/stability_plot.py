"""Figure: eigenvalue moduli of fixed-point branches against a parameter, stability changes marked.

Input is the JSON object of ``symfactor continuation`` (:func:`symfactor.proofs.cmd_hybrid.continuation_json`);
output one PNG.  Plotting only: every number is computed before.
"""

from __future__ import annotations

__all__ = ["plot_moduli"]


def plot_moduli(obj: dict, path) -> None:
    """Write the figure of ``obj`` (branches, changes) to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    colours = ["tab:blue", "tab:red", "tab:green", "tab:purple"]
    for b, branch in enumerate(obj["branches"]):
        pts = branch["points"]
        if not pts:
            continue
        xs = [float(p["value"]) for p in pts]
        n = len(pts[0]["moduli"])
        for i in range(n):
            ys = [sorted(float(m) for m in p["moduli"])[i] for p in pts]
            ax.plot(xs, ys, "-o", ms=2.5, color=colours[b % len(colours)], lw=1.2,
                    label=f"branch {b + 1}" if i == 0 else None, alpha=1.0 if i == n - 1 else 0.6)
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    for ch in obj["changes"]:
        v = float(ch["value"])
        ax.axvline(v, color="0.4", lw=0.8, ls=":")
        ax.annotate(f"{ch['kind']}\n{obj['param']} = {float(ch['value']):.1e}", (v, 1.0), xytext=(5, 12),
                    textcoords="offset points", fontsize=7)
    ax.set_yscale("log")
    ax.set_xlabel(f"{obj['param']} [{obj.get('unit', '')}]")
    ax.set_ylabel("|eigenvalue| of DP")
    ax.set_title(f"{obj['model']}: eigenvalue moduli of the gait branches", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
