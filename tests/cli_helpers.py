"""Helpers of the in-process CLI tests: a parser with the numeric subcommands only, and one run.

Import ``numeric_only`` into a test module (it is autouse there) and call ``run(capsys, argv)``.
"""

import pytest

from symfactor.proofs import cli


@pytest.fixture(autouse=True)
def numeric_only(monkeypatch):
    """Build the parser with only ``fixed-point`` and ``orbit`` (no other subcommand module is imported)."""
    monkeypatch.setattr(cli, "COMMANDS", {"fixed-point": "cmd_numeric", "orbit": "cmd_numeric"})


def run(capsys, argv):
    """``(exit code, stdout, stderr)`` of ``symfactor argv`` run in-process."""
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err
