"""Issue 9, library vs audit: ``symbolic/`` and ``numeric/`` hold mathematics only.

An AST scan of every module of the two packages: none imports the proofs layer (absolute
``symfactor.proofs`` or relative ``..proofs``), and none names a printed form, a finding or a
verdict of the paper's audit (identifiers, attribute names, keyword arguments, dictionary keys and
non-docstring string literals).  The paper's printed forms live in ``proofs/printed.py`` and the
comparisons in ``proofs/findings_*.py``; the scan would catch one moving back.

Layering of the first-root service (issue 9): ``symbolic/`` reaches ``numeric/`` only through
``symfactor.numeric.first_root.first_root_of_expression``, imported inside a function, and that
module imports no module of the numeric engine.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

import symfactor.numeric
import symfactor.symbolic

PACKAGES = {"symbolic": Path(symfactor.symbolic.__file__).parent, "numeric": Path(symfactor.numeric.__file__).parent}
#: Words of the audit; matched case-insensitively inside identifiers and string literals.
AUDIT_WORDS = re.compile(r"printed|finding|discrepan|typo", re.IGNORECASE)


def _modules():
    for name, root in PACKAGES.items():
        for path in sorted(root.rglob("*.py")):
            yield pytest.param(path, id=f"{name}/{path.relative_to(root)}")


def _docstring_nodes(tree) -> set[int]:
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                out.add(id(body[0].value))
    return out


def _package_of(path: Path) -> list[str]:
    """Dotted package of a module file, e.g. ``["symfactor", "symbolic", "models"]``."""
    for name, root in PACKAGES.items():
        if root in path.parents:
            return ["symfactor", name, *path.parent.relative_to(root).parts]
    raise AssertionError(path)


def _proofs_imports(tree, package: list[str]) -> list[str]:
    """Absolute names of every ``symfactor.proofs`` module the tree imports (relative ones resolved)."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            mod = ".".join(base + ([node.module] if node.module else []))
            found += [mod] + [f"{mod}.{a.name}" for a in node.names]
    return [m for m in found if m == "symfactor.proofs" or m.startswith("symfactor.proofs.")]


def _audit_names(tree) -> list[str]:
    docs = _docstring_nodes(tree)
    hits = []
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Name):
            names.append(node.id)
        elif isinstance(node, ast.Attribute):
            names.append(node.attr)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.append(node.name)
        elif isinstance(node, ast.arg):
            names.append(node.arg)
        elif isinstance(node, ast.keyword) and node.arg:
            names.append(node.arg)
        elif isinstance(node, ast.alias):
            names.append(node.asname or node.name)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs:
            names.append(node.value)
        hits += [f"line {getattr(node, 'lineno', '?')}: {n[:80]!r}" for n in names if AUDIT_WORDS.search(n)]
    return hits


@pytest.mark.parametrize("path", list(_modules()))
def test_library_module_is_mathematics_only(path):
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    assert not _proofs_imports(tree, _package_of(path)), f"{path} imports the proofs layer"
    hits = _audit_names(tree)
    assert not hits, f"{path} carries the paper's audit: {hits}"


def test_the_scan_can_fail():
    """Negative control: a module with a printed form, a finding and proofs imports is caught."""
    src = ("from symfactor.proofs.verdict import Verdict\nfrom ..proofs import printed\nfrom .. import proofs\n"
           "import symfactor.proofs.findings\nfrom .models import slip2d\n"
           "PRINTED_COEFFICIENT = 1\n\ndef f(printed_ok):\n    return {'verdict': 'discrepancy'}\n")
    tree = ast.parse(src)
    bad = _proofs_imports(tree, ["symfactor", "symbolic"])
    assert {"symfactor.proofs.verdict", "symfactor.proofs.printed", "symfactor.proofs", "symfactor.proofs.findings"} <= set(bad)
    assert not any("models" in b for b in bad)
    assert len(_audit_names(tree)) >= 3
    # a relative import one level deeper resolves too: symbolic/models -> ...proofs
    assert _proofs_imports(ast.parse("from ...proofs import cli"), ["symfactor", "symbolic", "models"])


#: The symbolic layer's one way into the numeric layer: the first-root service, imported inside a
#: function (numeric/first_root.py owns it and imports no module of the numeric engine).
NUMERIC_ENTRY = ("symfactor.numeric.first_root", "first_root_of_expression")


def _numeric_imports(tree, package: list[str]) -> list[tuple[str, str | None, bool, int]]:
    """``(module, name, at_import_time, line)`` of every ``symfactor.numeric`` import (relative resolved)."""
    found = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.Import):
                found.extend((a.name, None, not in_function, child.lineno) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                base = package[: len(package) - child.level + 1] if child.level else []
                mod = ".".join(base + ([child.module] if child.module else []))
                found.extend((mod, a.name, not in_function, child.lineno) for a in child.names)
            visit(child, inner)

    visit(tree, False)
    return [(m, n, top, line) for m, n, top, line in found
            if m == "symfactor.numeric" or m.startswith("symfactor.numeric.")
            or (m == "symfactor" and n == "numeric")]


def _entry_violations(tree, package) -> list[str]:
    return [f"line {line}: {m}{'' if n is None else ' ' + n}{' at import time' if top else ''}"
            for m, n, top, line in _numeric_imports(tree, package) if top or (m, n) != NUMERIC_ENTRY]


@pytest.mark.parametrize("path", [p for p in _modules() if p.values[0].is_relative_to(PACKAGES["symbolic"])])
def test_symbolic_reaches_numeric_only_through_the_first_root_entry_point(path):
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    bad = _entry_violations(tree, _package_of(path))
    assert not bad, f"{path} reaches the numeric layer other than through {'.'.join(NUMERIC_ENTRY)}: {bad}"


def test_the_first_root_service_imports_no_numeric_engine_module():
    path = PACKAGES["numeric"] / "first_root.py"
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    assert not _numeric_imports(tree, _package_of(path))
    mods = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    mods |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert {m for m in mods if m and m.startswith("symfactor")} == {"symfactor.symbolic.errors"}


def test_the_entry_point_scan_can_fail():
    """Negative control: an engine import, a second name, a top-level import of the entry point and
    a relative import are caught; the one entry point inside a function is not."""
    src = ("from symfactor.numeric.first_root import first_root_of_expression\n"
           "def f():\n    from symfactor.numeric.flight import touchdown\n"
           "    from ..numeric.first_root import first_root\n    import symfactor.numeric.stance\n"
           "    from symfactor import numeric\n"
           "def g():\n    from symfactor.numeric.first_root import first_root_of_expression\n")
    bad = _entry_violations(ast.parse(src), ["symfactor", "symbolic"])
    assert len(bad) == 5 and "at import time" in bad[0] and all("line 8" not in b for b in bad)


def test_every_audit_is_registered_for_an_existing_derivation():
    """The audit modules import cleanly and each audit names a registered derivation."""
    from symfactor.proofs import findings
    from symfactor.symbolic import derivation

    findings._load()
    derivation._load()
    assert set(findings._AUDITS) <= set(derivation._REGISTRY)
    assert len(findings._AUDITS) >= 15


def test_derivations_come_in_declared_module_order_whatever_was_imported_first(monkeypatch):
    """proofs.printed imports symbolic.flight_map first; the document order must not follow that."""
    import symfactor.proofs.printed  # noqa: F401
    from symfactor.symbolic import derivation

    monkeypatch.setattr(derivation, "get", lambda key: key)  # the order only, without running derivations
    keys = derivation.all_derivations()
    modules = [derivation._REGISTRY[k].__module__ for k in keys]
    assert keys[0] == "slip_model" and modules[-1] == "symfactor.symbolic.apex"
    ranks = [derivation.DERIVATION_MODULES.index(m) for m in modules]
    assert ranks == sorted(ranks)
