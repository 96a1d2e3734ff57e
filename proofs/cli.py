"""The ``symfactor`` command line.

Subcommands: ``check`` (all proof-checks, the main job), ``derive`` (symbolic results and the
LaTeX document), ``fixed-point`` and ``orbit`` (numerics for any model and policy), ``analyze``
(the whole story of one policy) and ``figures``.

Bad input exits with status 2 and one line on stderr naming the problem; never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from symfactor.symbolic.errors import SymfactorError

# subcommand -> module under symfactor.proofs providing ``add_parser(subparsers)`` and ``run(args)``.
COMMANDS = {
    "check": "cmd_check",
    "derive": "cmd_derive",
    "fixed-point": "cmd_numeric",
    "orbit": "cmd_numeric",
    "analyze": "cmd_analyze",
    "figures": "cmd_figures",
    "prove": "cmd_prove",
    "models": "cmd_models",
    "continuation": "cmd_hybrid",
    "sweep": "cmd_sweep", "atlas": "cmd_sweep",
}


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2
        sys.stderr.write(f"symfactor: error: {message}\n")
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="symfactor", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    seen = set()
    for name, module in COMMANDS.items():
        if module in seen:
            continue
        seen.add(module)
        importlib.import_module(f"symfactor.proofs.{module}").add_parser(sub)
    return parser


def main(argv=None) -> int:
    """Run one subcommand; returns the exit status.

    0 success, 1 a result the command flags (``check``: a verdict other than the declared one),
    2 bad input (one line on stderr), 141 the reader of stdout closed the pipe, 130 interrupted (Ctrl-C: one line ``symfactor: interrupted``;
    outputs are committed only by a run that finished, see :mod:`symfactor.proofs.output`).
    """
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        return int(args.run(args) or 0)
    except SymfactorError as exc:
        sys.stderr.write(f"symfactor: error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("symfactor: interrupted\n")
        sys.stderr.flush()
        return 130
    except BrokenPipeError:
        # the reader of our stdout went away (``symfactor ... | head``): stop quietly, as a Unix
        # filter does; point stdout at /dev/null so the interpreter's final flush cannot fail too
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
