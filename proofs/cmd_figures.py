"""``symfactor figures``: the paper's Figs 2(a)-(d), 3(a)-(d), 4 and 5, recomputed.

``figures --model M [--param NAME=VALUE ...] [--section S]`` draws instead the phase portrait of
any HybridModel's return map (:mod:`symfactor.proofs.portrait`): orbits from a grid over the
section's box and near each fixed point, the fixed points found by the scan marked with their
stability class (``phase_portrait.png/.pdf/.json/.txt``).  Without ``--model``: the paper's
figures of the built-in SLIPs.

Writes ``<name>.png``, ``<name>.pdf``, ``<name>.json`` (the data plotted, parameters and
caption) and ``<name>.txt`` (caption) per figure into ``--out``, all together and atomically
(:mod:`symfactor.proofs.output`); a ``--out`` holding files symfactor did not write is refused
unless ``--force``.
"""

from __future__ import annotations

import time


from symfactor.symbolic.errors import InvalidParameter

from .cli_common import DPS_RANGE, add_output_options, check_count, check_dps, emit_json, output_dir, split_list


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("figures", help="recompute the paper's figures (PNG, PDF, data)",
                              description=__doc__.splitlines()[0])
    add_output_options(p, "figures")
    p.add_argument("--only", default=None, metavar="fig3b,...",
                   help="comma-separated subset of fig2a fig2b fig2c fig2d fig3a fig3b fig3c fig3d fig4 fig5")
    p.add_argument("--dps", type=int, default=30, help=f"precision of the high-precision parts (Fig. 3(a)); default 30 ({DPS_RANGE[0]}..{DPS_RANGE[1]} digits on the command line)")
    p.add_argument("--model", default=None, metavar="M",
                   help="draw the phase portrait of this HybridModel instead: a built-in (symfactor models, e.g. "
                        "lls) or a model file PATH (.toml, or .py: your own code, imported)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="--model: a model parameter (number or constant expression); repeatable")
    p.add_argument("--section", default=None, help="--model: the section (default the model's first)")
    p.add_argument("--strides", type=int, default=40, help="--model: strides per orbit (1..2000, default 40)")
    p.add_argument("--starts", type=int, default=3, metavar="N",
                   help="--model: initial conditions on a regular grid over the section box, N x N for a 2-D "
                        "section, about N*N cells in any dimension (1..8, default 3)")
    p.add_argument("--json", action="store_true", help="print the list of files written as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(run=run)


def run(args) -> int:
    from .figures import FIGURES, write_figures

    check_dps(args.dps)
    if args.model is not None:
        return run_model(args)
    for opt, default in (("param", []), ("section", None), ("strides", 40), ("starts", 3)):
        if getattr(args, opt) != default:
            given = getattr(args, opt)
            raise InvalidParameter(f"--{opt}", " ".join(given) if isinstance(given, list) else given,
                                   "--model M with it (the paper's figures take none)")
    only = split_list(args.only, "--only", choices=list(FIGURES))
    out = output_dir(args.out, force=args.force, command="figures", prune=False)  # --only keeps the others
    t0 = time.perf_counter()
    with out:
        recs = write_figures(out, only, dps=args.dps, progress=not (args.no_progress or args.json))
    elapsed = round(time.perf_counter() - t0, 2)
    _report(args, recs, elapsed)
    return 0


def run_model(args) -> int:
    """``figures --model M``: the phase portrait of M's return map."""
    from .cmd_hybrid import load_model
    from .portrait import write_model_portrait

    if args.only is not None:
        raise InvalidParameter("--only", args.only, "no --only with --model (it draws one phase portrait)")
    strides = check_count(args.strides, "--strides", 1, 2000)
    starts = check_count(args.starts, "--starts", 1, 8)
    model = load_model(args.model, args.param)
    names = [sec.name for sec in model.sections]
    if args.section is not None and args.section not in names:  # one line before anything is computed
        raise InvalidParameter("--section", args.section, f"a section of {model.name}: one of {names}")
    out = output_dir(args.out, force=args.force, command="figures", prune=False)
    t0 = time.perf_counter()
    with out:
        recs = write_model_portrait(out, model, section=args.section, dps=args.dps, per_axis=starts, strides=strides)
    _report(args, recs, round(time.perf_counter() - t0, 2))
    return 0


def _report(args, recs, elapsed) -> None:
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
