"""Derivations as data: steps, results and the identities that were established.

Every symbolic result of :mod:`symfactor.symbolic` is returned as a :class:`Derivation`: a
titled sequence of steps (text and equations labelled with the paper's equation numbers), the
main SymPy result, whether every identity it asserts was *proved* (``simplify(lhs - rhs) == 0``
and evaluation at random rational points), and ``data``, the further derived pieces.  This is
mathematics only: comparing it with the paper's text and formulas -- the audit --
is the proofs layer's (:mod:`symfactor.proofs.findings`); nothing is re-derived there.

Derivation functions register themselves with :func:`register`; :func:`all_derivations` runs
them all (each once, cached).
"""

from __future__ import annotations

import importlib
import random
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import sympy as sp

__all__ = [
    "Equation", "Derivation", "register", "all_derivations", "get", "identity_holds", "DERIVATION_MODULES",
]

#: Modules whose import registers derivations (in document order).
DERIVATION_MODULES = (
    "symfactor.symbolic.model_derivation",
    "symfactor.symbolic.symmetry",
    "symfactor.symbolic.flight_map",
    "symfactor.symbolic.characteristics",
    "symfactor.symbolic.involution",
    "symfactor.symbolic.body_frame",
    "symfactor.symbolic.apex",
)


@dataclass(frozen=True)
class Equation:
    """One displayed equation ``lhs = rhs`` with the paper's label (``"(33)"``) or ``""``."""

    lhs: Any
    rhs: Any
    label: str = ""
    note: str = ""

    def latex(self) -> str:
        from .latex import latex_of

        lhs = self.lhs if isinstance(self.lhs, str) else latex_of(self.lhs)
        rhs = self.rhs if isinstance(self.rhs, str) else latex_of(self.rhs)
        return f"{lhs} = {rhs}"


@dataclass(frozen=True)
class Derivation:
    """A derivation of one of the paper's symbolic results.

    Parameters
    ----------
    key : str
        Stable identifier, e.g. ``"flight_det_2d"``.
    title : str
        Section title for reports.
    refs : tuple of str
        Paper equations/claims covered, e.g. ``("(30)", "(31)")``.
    steps : tuple
        Text paragraphs (``str``, LaTeX allowed) and :class:`Equation` objects, in order.
    result : Any
        The main result (a SymPy expression, matrix, set or dict of them).
    proved : bool
        Whether every identity asserted by this derivation was established.
    data : dict
        Derived pieces beyond ``result`` (expressions, symbols, sets, which identities hold), for
        the layers that read a derivation (the audit, :mod:`symfactor.proofs.findings`).
    seconds : float
        Time the derivation took (filled by :func:`all_derivations`).
    """

    key: str
    title: str
    refs: tuple[str, ...]
    steps: tuple[Any, ...]
    result: Any = None
    proved: bool = True
    data: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)
    seconds: float = field(default=0.0, compare=False)

    def latex(self) -> str:
        """LaTeX for this derivation: a subsection with its steps."""
        from .latex import derivation_latex

        return derivation_latex(self)


_REGISTRY: dict[str, Callable[[], Derivation]] = {}
_CACHE: dict[str, Derivation] = {}


def register(key: str):
    """Decorator registering a zero-argument function returning a :class:`Derivation`."""

    def deco(fn: Callable[[], Derivation]):
        _REGISTRY[key] = fn
        return fn

    return deco


def _load() -> None:
    for mod in DERIVATION_MODULES:
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as exc:  # a derivation module not written yet
            if exc.name != mod:
                raise


def get(key: str) -> Derivation:
    """Run (once) and return the registered derivation ``key``."""
    _load()
    if key not in _CACHE:
        start = time.perf_counter()
        d = _REGISTRY[key]()
        object.__setattr__(d, "seconds", time.perf_counter() - start)
        _CACHE[key] = d
    return _CACHE[key]


def all_derivations() -> list[Derivation]:
    """All registered derivations, in :data:`DERIVATION_MODULES` order, then registration order
    (independent of which module happened to be imported first)."""
    _load()
    rank = {m: i for i, m in enumerate(DERIVATION_MODULES)}
    keys = sorted(_REGISTRY, key=lambda k: rank.get(_REGISTRY[k].__module__, len(rank)))  # stable sort
    return [get(k) for k in keys]


def identity_holds(lhs, rhs, symbols: Sequence[sp.Symbol], ranges=None, *, points: int = 8,
                   seed: int = 2004, tol: float = 1e-25, simplify: bool = True) -> bool:
    """Establish ``lhs == rhs``: ``lhs - rhs`` is exactly zero **and** vanishes at random rational points.

    The exact test is :func:`symfactor.symbolic.zero.is_zero` (``expand``, ``cancel``, then
    ``simplify``: the cheapest exact rewriting that reaches ``0``).

    The numerical evaluation (the expression compiled once, 45 digits; :func:`_evaluator`) at
    ``points`` random rational points drawn from
    ``ranges`` (default ``(-0.9, 0.9)`` per symbol) guards against a wrong simplification;
    ``simplify`` guards against a coincidence at the points.  Both must hold.
    """
    diff = sp.sympify(lhs) - sp.sympify(rhs)
    if isinstance(diff, sp.MatrixBase):
        return all(identity_holds(e, 0, symbols, ranges, points=points, seed=seed, tol=tol, simplify=simplify)
                   for e in diff)
    ranges = ranges or [(-0.9, 0.9)] * len(symbols)
    rng = random.Random(seed)
    value = _evaluator(diff, symbols)
    for _ in range(points):
        subs = {s: sp.Rational(rng.randint(int(lo * 1000), int(hi * 1000)), 1000) for s, (lo, hi) in zip(symbols, ranges)}
        val = value(subs)
        if val is None or abs(val) > tol:
            return False
    if not simplify:
        return True
    from .zero import is_zero

    return is_zero(diff)  # expand, cancel, then simplify: exact routes, cheapest first


def _evaluator(expr, symbols: Sequence[sp.Symbol]):
    """``subs -> complex value or None`` (not a number) of ``expr`` at exact rational ``subs``.

    The expression compiled once by ``lambdify`` to mpmath and evaluated at 45 digits (the
    tolerance of :func:`identity_holds` is far above its rounding); where it cannot be compiled
    (or the point leaves its domain), SymPy's adaptive ``evalf`` at 30 digits.
    """
    import mpmath

    def slow(subs):
        val = expr.evalf(30, subs=subs)
        return complex(val) if val.is_number else None

    symbols = list(symbols)
    if not expr.free_symbols <= set(symbols):
        return slow
    try:
        fn = sp.lambdify(symbols, expr, modules="mpmath")
    except Exception:  # an object lambdify cannot print: evaluate with evalf
        return slow

    def fast(subs):
        try:
            with mpmath.mp.workdps(45):
                v = fn(*[mpmath.mpf(r.p) / r.q for r in (subs[s] for s in symbols)])
                return complex(mpmath.mpc(v))
        except Exception:  # a pole or branch the compiled form does not handle: evalf decides
            return slow(subs)

    return fast
