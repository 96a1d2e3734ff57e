"""``symfactor check``: run every claim of the paper as a check and report.

``symfactor check [--dps N] [--only PATTERN] [--json] [--out DIR] [--latex] [--pdf]``

Runs the selected checks with a progress bar, prints the table (ref, statement, verdict, paper
value, our value, |difference|) and writes ``report.json`` and ``report.md`` (and with
``--latex`` ``report.tex``; ``--pdf`` also compiles it) into DIR (default
``./symfactor-report``).  ``--json`` prints the JSON report on stdout instead of the table.
Exit status 0 when no check failed or was refuted unexpectedly, 1 otherwise.
"""

from __future__ import annotations

import sys

from symfactor.symbolic.errors import InvalidParameter

from .cli_common import check_dps, output_dir

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("check", help="run every claim of the paper as a check (the main job)",
                              description=__doc__.splitlines()[0])
    p.add_argument("--dps", type=int, default=30, help="working precision in decimal digits (default 30)")
    p.add_argument("--only", default=None, metavar="PATTERN",
                   help="comma-separated globs/substrings matched against claim ids and refs, e.g. 'fig3*,Theorem 4'")
    p.add_argument("--json", action="store_true", help="print the JSON report on stdout")
    p.add_argument("--out", default="symfactor-report", metavar="DIR", help="report directory (default ./symfactor-report)")
    p.add_argument("--latex", action="store_true", help="also write report.tex")
    p.add_argument("--pdf", action="store_true", help="with --latex: compile report.tex with pdflatex")
    p.add_argument("--list", action="store_true", help="list the selected claims without running them")
    p.set_defaults(run=run)


def run(args) -> int:
    from . import report as rep
    from .registry import run_claims, select

    check_dps(args.dps)
    output_dir(args.out)
    claims = select(args.only)
    if not claims:
        raise InvalidParameter("--only", args.only, "a pattern matching at least one claim id or ref (see --list)")
    if args.list:
        for c in claims:
            print(f"{c.id:32s} {c.method:15s} {c.ref}: {c.statement}")
        return 0
    console = rep.make_console(stderr=bool(args.json))
    progress = rep.progress_runner(console)
    with progress(len(claims)) as cb:
        report = run_claims(args.dps, claims=claims, progress=cb)
    rep.write_reports(report, args.out, latex=args.latex or args.pdf, pdf=args.pdf)
    if args.json:
        sys.stdout.write(rep.to_json(report) + "\n")
    else:
        rep.print_table(report, console)
        console.print(f"reports written to {args.out}/report.json, report.md"
                      + (", report.tex" if (args.latex or args.pdf) else ""))
    return report.exit_status
