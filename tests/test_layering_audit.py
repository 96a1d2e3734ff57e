"""Issue 9, library vs audit: ``symbolic/`` and ``numeric/`` hold mathematics only.

An AST scan of every module of the two packages: none imports the proofs layer (absolute
``symfactor.proofs`` or relative ``..proofs``), and none names a printed form, a finding or a
verdict of the paper's audit (identifiers, attribute names, keyword arguments, dictionary keys and
non-docstring string literals).  The paper's printed forms live in ``proofs/printed.py`` and the
comparisons in ``proofs/findings_*.py``; the scan would catch one moving back.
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
