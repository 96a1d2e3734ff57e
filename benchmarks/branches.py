"""Count branches on the model or its dimension outside ``symbolic/models/`` (issue 9).

A *model branch* is an ``if``/``elif``/``while``/conditional expression/comprehension filter/
``match`` whose test (or subject) does one of:

* mentions the model's degrees of freedom (``dof``);
* compares a name with a built-in model's name (``"slip2d"``, ``"slip3d"``, ``"lls"``,
  ``"oscillator"``), also as membership in a literal tuple/list/set of them;
* compares a length/dimension-like value (``n``, ``self.n``, ``dim``, ``N``, ``len(...)``, ``x.shape[k]``) for
  equality with a literal state size (2, 3, 4, 6);
* compares one of the model's shape data (``section_dim``, ``state_dim``, ``symmetric_family``,
  ``reduced_pairs``, ...: what :class:`~symfactor.symbolic.models.slip.SlipModel` declares so
  that nobody needs ``dof``) with a literal number -- branching on that data is the same branch;
* dispatches on the model's *kind* through the type of an object the engine keeps per model kind
  (:data:`MODEL_TYPES`: the models ``SlipModel``/``HybridModel``, their sweep specifications
  ``SweepSpec``/``HybridSweepSpec``, maps ``ReturnMap``/``HybridMap``/``FastReturnMap``/ball maps,
  fixed points ``FixedPoint``/``HybridFixedPoint``/``FastFixedPoint``, grid-point solvers, ...):
  ``isinstance(x, C)``, ``issubclass(X, C)``, ``type(x) is C`` / ``==`` / ``in (...)``,
  ``type(x).__name__ == "C"``, or a ``match`` case pattern ``C()``;
* calls a model-kind predicate (:data:`MODEL_PREDICATES`: ``is_hybrid(args)``, ``is_slip(...)``),
  or tests membership in a named tuple of model names (:data:`MODEL_NAME_SETS`: ``SLIP_NAMES``);

unless the branch only refuses the input: an ``if`` without ``else`` whose body is a single
``raise`` and whose test is only type checks (type validation at an API boundary).

``name in BUILTIN_NAMES`` (the registry of built-in models against a model file path) is how a
model is *loaded*, the same for every kind, and is not counted; neither is a dispatch on a policy
or number type (``CompiledPolicy``, ``mpfr``), which is not the model's kind.  The declared
extension points are not branches either: a :func:`functools.singledispatch` registration per
kind, a method of each kind's class, and the one table that maps a ``--model`` name to its kind
(``proofs/cmd_hybrid.py`` ``model_kind``/``by_kind``: each command passes one runner per kind).

A comparison of two computed values (an input's shape against the model's ``section_dim``) is
validation against the model's data, not a branch on which model it is, and is not counted.
The count is a syntactic measurement (AST), so it over-counts rather than under-counts; each hit
is printed with its location so a reader can judge it, then a per-file table and the total.

Usage::

    python3 benchmarks/branches.py [--quiet]
"""

from __future__ import annotations

import ast
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("symbolic", "numeric", "proofs")
SIZES = {2, 3, 4, 6}
DIM_NAMES = {"n", "dim", "ndim", "N"}
MODEL_NAMES = {"slip2d", "slip3d", "lls", "oscillator"}
#: The model's shape data (``symbolic/models/slip.py``); compared with a literal it is a model branch.
SHAPE_NAMES = {"section_dim", "state_dim", "symmetric_family", "family", "_family", "reduced_pairs", "reduced_masses",
               "reduced_index", "configuration", "velocities", "masses", "G_signs", "G_hat_signs"}
#: Classes the engine keeps once per model kind (``grep -n "^class" numeric/ proofs/``): a type
#: dispatch on any of them is a branch on which kind of model runs.
MODEL_TYPES = {
    "SlipModel", "HybridModel", "ThresholdOscillator",                        # the models
    "SweepSpec", "HybridSweepSpec",                                           # numeric/sweep.py
    "_Float64Point", "_MpfrPoint", "_HybridPoint",                            # its grid-point solvers
    "ReturnMap", "HybridMap", "FastReturnMap", "_HybridR",                    # the maps
    "BallReturnMap", "BallHybridMap", "BallMap", "HybridBallMap",             # numeric/ball/
    "MapResult", "MapEvaluation", "StrideResult", "ApexResult",               # map evaluations
    "FixedPoint", "HybridFixedPoint", "FastFixedPoint", "FixedPointProof",    # fixed points and proofs
    "Orbit", "FastOrbit",
}
#: Predicates on which kind of model a command runs (``proofs/cmd_hybrid.py``).
MODEL_PREDICATES = {"is_hybrid", "is_slip", "is_slip2d", "is_slip3d", "is_lls", "is_oscillator"}
#: Named tuples of built-in model names (``x in SLIP_NAMES`` is ``x in ("slip2d", "slip3d")``).
MODEL_NAME_SETS = {"SLIP_NAMES"}


def _names(node: ast.AST) -> set[str]:
    out = set()
    for sub in ast.walk(node):
        if isinstance(sub, ast.Name):
            out.add(sub.id)
        elif isinstance(sub, ast.Attribute):
            out.add(sub.attr)
    return out


def _is_dim(p: ast.AST) -> bool:
    if isinstance(p, ast.Name) and p.id in DIM_NAMES:
        return True
    if isinstance(p, ast.Attribute) and p.attr in DIM_NAMES - {"ndim"}:  # self.n; not an array's rank a.ndim
        return True
    if isinstance(p, ast.Call) and isinstance(p.func, ast.Name) and p.func.id == "len":
        return True
    # x.shape[k]
    return (isinstance(p, ast.Subscript) and isinstance(p.value, ast.Attribute) and p.value.attr == "shape")


def _is_number(p: ast.AST) -> bool:
    return isinstance(p, ast.Constant) and isinstance(p.value, int) and not isinstance(p.value, bool)


def _mentions_model(test: ast.AST) -> bool:
    for node in ast.walk(test):
        if isinstance(node, ast.Attribute) and node.attr == "dof":
            return True
        if isinstance(node, ast.Name) and node.id == "dof":
            return True
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
                and node.func.id in ("isinstance", "issubclass") \
                and len(node.args) == 2 and _names(node.args[1]) & MODEL_TYPES:
            return True
        if isinstance(node, ast.Call) and _callee(node) in MODEL_PREDICATES:  # is_hybrid(args)
            return True
        if isinstance(node, ast.Compare):
            parts = [node.left, *node.comparators]
            consts = [e for p in parts for e in ((p,) if isinstance(p, ast.Constant) else
                                                    p.elts if isinstance(p, (ast.Tuple, ast.List, ast.Set)) else ())]
            if any(isinstance(e, ast.Constant) and e.value in MODEL_NAMES for e in consts):  # == "slip3d", in ("slip2d", ...)
                return True
            if any(_names(p) & MODEL_NAME_SETS for p in node.comparators):  # in SLIP_NAMES
                return True
            if any(_is_type_of(p) for p in parts):  # type(x) is SweepSpec, type(x).__name__ == "HybridMap"
                others = [p for p in parts if not _is_type_of(p)]
                if any(_names(p) & MODEL_TYPES or (isinstance(e, ast.Constant) and e.value in MODEL_TYPES)
                       for p in others for e in ast.walk(p)):
                    return True
            numbers = [p for p in parts if _is_number(p)]
            if numbers and any(_names(p) & SHAPE_NAMES for p in parts if not _is_number(p)):
                return True
            if all(isinstance(op, (ast.Eq, ast.NotEq)) for op in node.ops):
                sizes = any(p.value in SIZES for p in numbers)
                if sizes and any(_is_dim(p) for p in parts):
                    return True
    return False


def _callee(call: ast.Call) -> str | None:
    """The called name: ``f`` of ``f(...)`` or ``m.f(...)``."""
    f = call.func
    return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None


def _is_type_of(p: ast.AST) -> bool:
    """``type(x)`` or ``type(x).__name__`` (also ``x.__class__``)."""
    if isinstance(p, ast.Attribute) and p.attr in ("__name__", "__qualname__"):
        p = p.value
    if isinstance(p, ast.Attribute) and p.attr == "__class__":
        return True
    return isinstance(p, ast.Call) and isinstance(p.func, ast.Name) and p.func.id == "type" and len(p.args) == 1


def _case_names_type(pattern: ast.AST) -> bool:
    """A ``match`` case pattern ``SweepSpec()`` (a class pattern naming a model-kind class)."""
    return any(isinstance(p, ast.MatchClass) and _names(p.cls) & MODEL_TYPES for p in ast.walk(pattern))


def _only_refuses(node: ast.AST) -> bool:
    """An ``if`` whose test is a type check and whose body is one ``raise`` (validation)."""
    if not isinstance(node, ast.If) or node.orelse or len(node.body) != 1 or not isinstance(node.body[0], ast.Raise):
        return False
    calls = [n for n in ast.walk(node.test) if isinstance(n, ast.Call)]
    return bool(calls) and all(isinstance(c.func, ast.Name) and c.func.id in ("isinstance", "issubclass")
                               for c in calls) \
        and not any(_mentions_model(c) for c in ast.walk(node.test) if isinstance(c, ast.Compare)) \
        and "dof" not in _names(node.test)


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
                elif isinstance(node, ast.Match):
                    test = node.subject
                    if not _mentions_model(test):  # a case pattern naming a model or a size
                        for case in node.cases:
                            if any(isinstance(p, ast.Constant) and (p.value in MODEL_NAMES)
                                   for p in ast.walk(case.pattern)) or _case_names_type(case.pattern):
                                test = case.pattern
                                break
                        else:
                            continue
                        hits.append((rel, node.lineno, (ast.get_source_segment(src, node.subject) or "")[:80]))
                        continue
                elif isinstance(node, ast.comprehension):
                    for cond in node.ifs:
                        if _mentions_model(cond):
                            hits.append((rel, cond.lineno, ast.get_source_segment(src, cond) or ""))
                    continue
                if test is not None and _mentions_model(test) and not _only_refuses(node):
                    hits.append((rel, node.lineno, (ast.get_source_segment(src, test) or "")[:80]))
    return sorted(hits)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    hits = branches()
    if "--quiet" not in argv:
        for rel, line, text in hits:
            print(f"{rel}:{line}: {text}")
        print()
    per_file = Counter(h[0] for h in hits)
    if per_file:
        width = max(len(f) for f in per_file)
        print(f"{'file':<{width}}  branches")
        for rel in sorted(per_file):
            print(f"{rel:<{width}}  {per_file[rel]:>8}")
        print(f"{'total':<{width}}  {len(hits):>8}")
    print(f"model/dimension branches outside symbolic/models/: {len(hits)} in {len(per_file)} files")
    return 0


if __name__ == "__main__":
    sys.exit(main())
