"""Count branches on the model or its dimension outside ``symbolic/models/`` (issue 9).

A *model branch* is an ``if``/``elif``/conditional expression/``match`` whose test mentions the
model's degrees of freedom (``dof``), compares its name with a built-in model's, or compares a length/dimension-like name
(``n``, ``dim``, ``len(...)``) for equality with a literal state size (2, 3, 4, 6).  The count is a syntactic
measurement (AST), so it over-counts rather than under-counts; each hit is printed with its
location so a reader can judge it.

Usage::

    python3 benchmarks/branches.py [--quiet]
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("symbolic", "numeric", "proofs")
SIZES = {2, 3, 4, 6}
DIM_NAMES = {"n", "dim", "ndim", "N"}


def _mentions_model(test: ast.AST) -> bool:
    for node in ast.walk(test):
        if isinstance(node, ast.Attribute) and node.attr == "dof":
            return True
        if isinstance(node, ast.Name) and node.id == "dof":
            return True
        if isinstance(node, ast.Compare) and all(isinstance(op, (ast.Eq, ast.NotEq)) for op in node.ops):
            parts = [node.left, *node.comparators]
            sizes = any(isinstance(p, ast.Constant) and p.value in SIZES for p in parts)
            dims = any(
                (isinstance(p, ast.Name) and p.id in DIM_NAMES)
                or (isinstance(p, ast.Call) and isinstance(p.func, ast.Name) and p.func.id == "len")
                for p in parts
            )
            names = any(isinstance(p, ast.Constant) and p.value in {"slip2d", "slip3d"} for p in parts)
            if (sizes and dims) or names:
                return True
    return False


def branches(root: Path = ROOT) -> list[tuple[str, int, str]]:
    hits = []
    for layer in LAYERS:
        for path in sorted((root / layer).rglob("*.py")):
            rel = path.relative_to(root).as_posix()
            if rel.startswith("symbolic/models/"):
                continue
            src = path.read_text()
            for node in ast.walk(ast.parse(src)):
                test = None
                if isinstance(node, (ast.If, ast.IfExp, ast.While)):
                    test = node.test
                elif isinstance(node, ast.comprehension):
                    for cond in node.ifs:
                        if _mentions_model(cond):
                            hits.append((rel, cond.lineno, ast.get_source_segment(src, cond) or ""))
                    continue
                if test is not None and _mentions_model(test):
                    hits.append((rel, node.lineno, (ast.get_source_segment(src, test) or "")[:80]))
    return hits


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    hits = branches()
    if "--quiet" not in argv:
        for rel, line, text in hits:
            print(f"{rel}:{line}: {text}")
    files = sorted({h[0] for h in hits})
    print(f"model/dimension branches outside symbolic/models/: {len(hits)} in {len(files)} files")
    return 0


if __name__ == "__main__":
    sys.exit(main())
