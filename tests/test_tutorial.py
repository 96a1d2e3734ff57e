"""docs/define-a-model.md is executed: its files written, its shell and Python blocks run in order."""

import os
import re
import shlex
from pathlib import Path

import mpmath

DOC = Path(__file__).resolve().parent.parent / "docs" / "define-a-model.md"
_BLOCK = re.compile(r"```(\w+)([^\n]*)\n(.*?)```", re.S)


def _blocks():
    return [(lang, meta.strip(), body) for lang, meta, body in _BLOCK.findall(DOC.read_text(encoding="utf-8"))]


def test_tutorial_has_every_step():
    langs = [b[0] for b in _blocks()]
    assert langs.count("toml") >= 1 and langs.count("sh") >= 4 and langs.count("python") >= 2
    text = " ".join(b[2] for b in _blocks() if b[0] == "sh")
    for cmd in ("models", "derive det", "fixed-point", "--all", "--claims", "continuation"):
        assert cmd in text


def test_tutorial_runs(tmp_path):
    from symfactor.proofs.cli import main

    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        for lang, meta, body in _blocks():
            if lang == "toml":
                (tmp_path / meta.split("=", 1)[1]).write_text(body, encoding="utf-8")
            elif lang == "sh":
                for line in body.strip().splitlines():
                    argv = shlex.split(line)
                    assert argv[0] == "symfactor"
                    assert main(argv[1:]) == 0, line
            elif lang == "python":
                exec(compile(body, f"{DOC.name}:python", "exec"), {"__name__": "__tutorial__"})  # noqa: S102 - our doc
                assert mpmath.mp.dps == 15
    finally:
        os.chdir(cwd)
    assert (tmp_path / "sweep" / "eigenvalue_moduli.png").exists()
