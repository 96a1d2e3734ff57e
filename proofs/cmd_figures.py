"""``symfactor figures``: the paper's Figs 2(a)-(d), 3(a)-(d), 4 and 5, recomputed.

Writes ``<name>.png``, ``<name>.pdf``, ``<name>.json`` (the data plotted, parameters and
caption) and ``<name>.txt`` (caption) per figure into ``--out``, all together and atomically
(:mod:`symfactor.proofs.output`); a ``--out`` holding files symfactor did not write is refused
unless ``--force``.
"""

from __future__ import annotations

import time


from .cli_common import DPS_RANGE, add_output_options, check_dps, emit_json, output_dir, split_list


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("figures", help="recompute the paper's figures (PNG, PDF, data)",
                              description=__doc__.splitlines()[0])
    add_output_options(p, "figures")
    p.add_argument("--only", default=None, metavar="fig3b,...",
                   help="comma-separated subset of fig2a fig2b fig2c fig2d fig3a fig3b fig3c fig3d fig4 fig5")
    p.add_argument("--dps", type=int, default=30, help=f"precision of the high-precision parts (Fig. 3(a)); default 30 ({DPS_RANGE[0]}..{DPS_RANGE[1]} digits on the command line)")
    p.add_argument("--json", action="store_true", help="print the list of files written as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(run=run)


def run(args) -> int:
    from .figures import FIGURES, write_figures

    check_dps(args.dps)
    only = split_list(args.only, "--only", choices=list(FIGURES))
    out = output_dir(args.out, force=args.force, command="figures", prune=False)  # --only keeps the others
    t0 = time.perf_counter()
    with out:
        recs = write_figures(out, only, dps=args.dps, progress=not (args.no_progress or args.json))
    elapsed = round(time.perf_counter() - t0, 2)
    if args.json:
        emit_json({"out": args.out, "figures": recs, "elapsed_s": elapsed})
    else:
        from rich.console import Console
        from rich.table import Table

        tab = Table(title=f"symfactor figures -> {args.out} ({elapsed} s)")
        tab.add_column("figure")
        tab.add_column("seconds", justify="right")
        tab.add_column("files")
        for r in recs:
            tab.add_row(r["figure"], str(r["seconds"]), ", ".join(f.rsplit("/", 1)[-1] for f in r["files"]))
        Console().print(tab)
    return 0
