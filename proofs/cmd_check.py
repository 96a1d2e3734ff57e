"""``symfactor check``: run every claim of the paper as a check and report.

``symfactor check [--dps N] [--only PATTERN] [--jobs N] [--json] [--out DIR] [--latex] [--pdf]``

Runs the selected checks with a progress bar, prints the table (ref, statement, verdict, paper
value, our value, |difference|) and writes ``report.json`` and ``report.md`` (and with
``--latex`` ``report.tex``; ``--pdf`` also compiles it) into DIR (default
``./symfactor-report``).  ``--json`` prints the JSON report on stdout instead of the table.
Every claim declares the verdict it expects (:mod:`symfactor.proofs.registry`); exit status 0
when every verdict is the declared one, 1 otherwise (a failed check, or any verdict that moved,
e.g. a printed number no longer reproduced).  ``--out`` is refused (exit 2) when it holds files
symfactor did not write, unless ``--force``; the reports are written together, atomically.
``--jobs N`` runs the claims in N worker processes (default: the number of usable cores;
``--jobs 1`` runs them in this process, one after the other); the report is the same.
"""

from __future__ import annotations

import os
import sys

from symfactor.symbolic.errors import InvalidParameter

from .cli_common import DPS_RANGE, add_output_options, check_dps, output_dir, split_list

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("check", help="run every claim of the paper as a check (the main job)",
                              description=__doc__.splitlines()[0])
    p.add_argument("--dps", type=int, default=30, help=f"working precision in decimal digits (default 30) ({DPS_RANGE[0]}..{DPS_RANGE[1]} digits on the command line)")
    p.add_argument("--only", default=None, metavar="PATTERN",
                   help="comma-separated globs/substrings matched against claim ids and refs, e.g. 'fig3*,Theorem 4'")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="worker processes (default: the number of usable cores; 1 = sequential, in this process)")
    p.add_argument("--json", action="store_true", help="print the JSON report on stdout")
    add_output_options(p, "symfactor-report", what="report directory")
    p.add_argument("--latex", action="store_true", help="also write report.tex")
    p.add_argument("--pdf", action="store_true", help="with --latex: compile report.tex with pdflatex")
    p.add_argument("--list", action="store_true", help="list the selected claims without running them")
    p.set_defaults(run=run)


def run(args) -> int:
    from . import report as rep
    from .registry import run_claims, select

    check_dps(args.dps)
    jobs = len(os.sched_getaffinity(0)) if args.jobs is None else args.jobs
    if jobs < 1:
        raise InvalidParameter("--jobs", args.jobs, "an integer >= 1 (worker processes)")
    split_list(args.only, "--only")
    claims = select(args.only)
    if not claims:
        raise InvalidParameter("--only", args.only, "a pattern matching at least one claim id or ref (see --list)")
    if args.list:
        for c in claims:
            print(f"{c.id:32s} {c.method:15s} {c.expect:12s} {c.ref}: {c.statement}")
        return 0
    if args.pdf:
        import shutil

        if shutil.which("pdflatex") is None:
            raise InvalidParameter("--pdf", "pdflatex not found", "pdflatex on PATH (apt-get install texlive-latex-base)")
    out = output_dir(args.out, force=args.force, command="check")  # refused now, before the run
    console = rep.make_console(stderr=bool(args.json))
    progress = rep.progress_runner(console)
    with progress(len(claims)) as cb:
        report = run_claims(args.dps, claims=claims, progress=cb, jobs=jobs)
    with out:
        paths = rep.write_reports(report, out, latex=args.latex or args.pdf, pdf=args.pdf)
    if args.json:
        sys.stdout.write(rep.to_json(report) + "\n")
    else:
        rep.print_table(report, console)
        console.print("reports written to " + ", ".join(str(p) for p in paths.values()))
    return report.exit_status
