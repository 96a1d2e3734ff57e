"""The claim registry: one check per claim of the paper, verdicts, and the runner.

Every statement of Altendorfer, Koditschek and Holmes (2004) that can be checked -- a theorem, a
lemma, a definition stating a property, a numbered relation, a figure, a printed number -- is a
:class:`Claim`.  A claim knows where it comes from (``ref``, e.g. ``"Theorem 3, eq. (9)-(10)"``),
what it says (a one-line ``statement``), how it is checked (``method``: a ``symbolic`` proof, a
``numeric`` confirmation, or a ``counterexample``) and a function that runs the check and
returns a :class:`ClaimResult`.  A result may name the method that decided it (``interval``: a
computer-assisted proof in ball arithmetic, :mod:`symfactor.proofs.interval_claims`); the report
shows that method in place of the declared one.

Verdicts (:data:`VERDICTS`):

``proved``
    a symbolic identity was established (``simplify`` and evaluation at random rational points),
    or (method ``interval``) a theorem was proved in ball arithmetic (Krawczyk existence and
    uniqueness in a box, eigenvalue enclosures);
``confirmed``
    numerics agree with the paper to its printed digits or stated tolerance;
``discrepancy``
    the paper's printed statement, formula or number differs from what is derived or computed --
    a *result*, whose note says how and why, with both values;
``refuted``
    the statement is false for the system checked (negative controls: there the theorem's
    hypothesis is broken on purpose);
``failed``
    the check itself could not run (an exception): a bug.

Every claim declares the verdict it expects (``expect=`` in :func:`claim`; never ``failed``):
the pinned verdict is our statement of what the paper says against what we compute -- ``proved``
or ``confirmed`` where the paper is right, ``discrepancy`` where we found it differs,
``refuted`` for negative controls.  An outcome whose verdict differs from the declared one is
*unexpected* and makes ``symfactor check`` exit 1: a printed number that stops being reproduced
fails the run instead of appearing as one more ``discrepancy``.

Claims register themselves with :func:`claim` when their module (listed in
:data:`CLAIM_MODULES`) is imported; :func:`run_claims` runs a selection and returns a
:class:`Report`.  Expensive computations shared between claims (fixed points per ``(k, dps)``)
go through :meth:`CheckContext.cached`.
"""

from __future__ import annotations

import fnmatch
import importlib
import time
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import mpmath

from symfactor.numeric.precision import check_dps

from .verdict import CLAIM_VERDICTS, EXPECTABLE, Verdict

__all__ = [
    "Verdict", "VERDICTS", "EXPECTABLE", "METHODS", "CLAIM_MODULES", "ClaimResult", "Claim", "Outcome", "Report",
    "CheckContext", "claim", "all_claims", "get_claim", "select", "run_claim", "run_claims",
    "nstr", "compare_printed", "clear_cache",
]

#: Verdicts of a claim (members of the one :class:`~symfactor.proofs.verdict.Verdict`), in report order.
VERDICTS = CLAIM_VERDICTS
METHODS = ("symbolic", "numeric", "counterexample", "interval")

#: Modules whose import registers claims, in paper order.
CLAIM_MODULES = (
    "symfactor.proofs.claims_framework",
    "symfactor.proofs.claims_slip",
    "symfactor.proofs.claims_flight",
    "symfactor.proofs.claims_singular",
    "symfactor.proofs.claims_figures",
    "symfactor.proofs.claims_appendix",
    "symfactor.proofs.claims_numbers",
    "symfactor.proofs.claims_lls",
)


def _opt_str(value, name: str) -> str | None:
    if value is None:
        return None
    if isinstance(value, str):
        return value
    if isinstance(value, (mpmath.mpf, mpmath.mpc)):
        return nstr(value)
    return str(value)


@dataclass(frozen=True)
class ClaimResult:
    """The outcome of one check.

    Parameters
    ----------
    verdict : {"proved", "confirmed", "discrepancy", "refuted", "failed"}
    paper_value : str or None
        What the paper prints (a number, a formula, a statement), as text.
    computed_value : str or None
        What symfactor computed, at full working precision.
    abs_difference : str or None
        ``|paper - computed|`` where both are numbers.
    tolerance : str or None
        The tolerance the verdict was decided with.
    note : str
        How the check was done; for a discrepancy, how and why the values differ.
    method : {"symbolic", "numeric", "counterexample", "interval"} or None
        The method that decided this verdict when it is not the claim's declared one (e.g.
        ``interval`` for a numeric claim proved in ball arithmetic); ``None``: the declared one.
    """

    verdict: Verdict
    paper_value: str | None = None
    computed_value: str | None = None
    abs_difference: str | None = None
    tolerance: str | None = None
    note: str = ""
    method: str | None = None

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise ValueError(f"ClaimResult.verdict: received {self.verdict!r}, expected one of {tuple(map(str, VERDICTS))}")
        object.__setattr__(self, "verdict", Verdict(self.verdict))
        for name in ("paper_value", "computed_value", "abs_difference", "tolerance"):
            object.__setattr__(self, name, _opt_str(getattr(self, name), name))
        if not isinstance(self.note, str):
            raise ValueError(f"ClaimResult.note: received {type(self.note).__name__}, expected str")
        if self.method is not None and self.method not in METHODS:
            raise ValueError(f"ClaimResult.method: received {self.method!r}, expected None or one of {METHODS}")


@dataclass(frozen=True)
class Claim:
    """One claim of the paper and the function checking it.

    Parameters
    ----------
    id : str
        Stable identifier, e.g. ``"thm4.toy"``; ``--only`` patterns match it (and ``ref``).
    ref : str
        Where in the paper, e.g. ``"Theorem 3, eq. (9)-(10)"``.
    statement : str
        The claim in one line.
    method : {"symbolic", "numeric", "counterexample"}
    func : callable
        ``func(ctx: CheckContext) -> ClaimResult``.
    expect : {"proved", "confirmed", "discrepancy", "refuted"}
        The verdict this claim is pinned to (``refuted`` for negative controls).
    section : str
        Module/section label for grouping in reports.
    """

    id: str
    ref: str
    statement: str
    method: str
    func: Callable[["CheckContext"], ClaimResult] = field(repr=False, compare=False)
    expect: Verdict | str = ""
    section: str = ""

    @property
    def expected_refuted(self) -> bool:
        """True for negative controls (``expect == "refuted"``)."""
        return self.expect == Verdict.REFUTED

    def __post_init__(self):
        if self.expect not in EXPECTABLE:
            raise ValueError(f"Claim {self.id!r}: expect {self.expect!r}, expected one of {tuple(map(str, EXPECTABLE))}")
        object.__setattr__(self, "expect", Verdict(self.expect))
        if self.method not in METHODS:
            raise ValueError(f"Claim {self.id!r}: method {self.method!r}, expected one of {METHODS}")
        if not self.id or not self.ref or not self.statement:
            raise ValueError(f"Claim {self.id!r}: id, ref and statement must be non-empty")


@dataclass(frozen=True)
class Outcome:
    """A claim together with its result and the seconds its check took."""

    claim: Claim
    result: ClaimResult
    seconds: float

    @property
    def unexpected(self) -> bool:
        """True when the verdict is not the declared one (this makes ``symfactor check`` exit 1)."""
        return self.result.verdict != self.claim.expect

    @property
    def method(self) -> str:
        """The method that decided the verdict: the result's when it names one, else the claim's."""
        return self.result.method or self.claim.method

    def as_dict(self) -> dict[str, Any]:
        r = self.result
        return {
            "id": self.claim.id, "ref": self.claim.ref, "statement": self.claim.statement,
            "method": self.method, "verdict": r.verdict.value, "expected": self.claim.expect.value,
            "as_expected": not self.unexpected, "paper_value": r.paper_value,
            "computed_value": r.computed_value, "abs_difference": r.abs_difference,
            "tolerance": r.tolerance, "note": r.note,
        }


@dataclass(frozen=True)
class Report:
    """All outcomes of one run, with the precision and the elapsed wall time."""

    dps: int
    outcomes: tuple[Outcome, ...]
    elapsed_s: float

    @property
    def summary(self) -> dict[str, int]:
        counts = {v.value: 0 for v in VERDICTS}
        for o in self.outcomes:
            counts[o.result.verdict] += 1
        return counts

    @property
    def unexpected(self) -> tuple[Outcome, ...]:
        """Outcomes whose verdict differs from the declared one."""
        return tuple(o for o in self.outcomes if o.unexpected)

    @property
    def exit_status(self) -> int:
        """0 when every verdict is the declared one, 1 otherwise."""
        return 1 if any(o.unexpected for o in self.outcomes) else 0

    def as_dict(self) -> dict[str, Any]:
        """The JSON report (schema of issue 4)."""
        return {"dps": self.dps, "claims": [o.as_dict() for o in self.outcomes],
                "summary": self.summary, "unexpected": [o.claim.id for o in self.unexpected],
                "elapsed_s": round(self.elapsed_s, 3)}


# ------------------------------------------------------------------------------ context
_SHARED: dict[tuple, Any] = {}


def clear_cache(name: str | None = None) -> None:
    """Forget the shared computations (fixed points, orbits, proofs), or only those cached under ``name``."""
    if name is None:
        _SHARED.clear()
        return
    for key in [k for k in _SHARED if k[0] == name]:
        del _SHARED[key]


@dataclass
class CheckContext:
    """What a check function receives: the working precision and the shared cache.

    ``cached(name, fn, *args)`` computes ``fn(*args)`` once per ``(name, args, dps)`` for the whole
    process, so that e.g. the fixed point for ``k = 1`` at dps 30 is found once and used by every
    claim about it.  ``fn`` is called with precision scoped to ``dps``.
    """

    dps: int = 30

    def __post_init__(self):
        check_dps(self.dps, "CheckContext.dps", lo=15, note="the claims' default tolerance 10^-(dps-5) needs 10 digits")

    def cached(self, name: str, fn: Callable[..., Any], *args) -> Any:
        key = (name, args, self.dps)
        if key not in _SHARED:
            with mpmath.mp.workdps(self.dps):
                _SHARED[key] = fn(*args)
        return _SHARED[key]

    @property
    def tol(self) -> mpmath.mpf:
        """Default agreement tolerance ``10^-(dps-5)``."""
        return mpmath.mpf(10) ** (-(self.dps - 5))


# ------------------------------------------------------------------------------ registry
_CLAIMS: dict[str, Claim] = {}


def _where(func) -> tuple:
    code = getattr(func, "__code__", None)
    return (func.__module__, func.__qualname__, getattr(code, "co_firstlineno", None))


def claim(id: str, ref: str, statement: str, method: str, *, expect: str):
    """Decorator registering ``func(ctx) -> ClaimResult`` as a claim pinned to verdict ``expect``."""

    def deco(func):
        section = func.__module__.rsplit(".", 1)[-1].replace("claims_", "")
        if id in _CLAIMS:
            prev = _CLAIMS[id].func
            # the same function of the same module registering again (a module re-import) is harmless;
            # any other function claiming an existing id is a duplicate
            if _where(prev) != _where(func):
                raise ValueError(f"claim id {id!r}: received a second registration by "
                                 f"{func.__module__}.{func.__qualname__}, expected a unique id "
                                 f"(already registered by {prev.__module__}.{prev.__qualname__})")
        _CLAIMS[id] = Claim(id, ref, statement, method, func, expect, section)
        return func

    return deco


def _load() -> None:
    for mod in CLAIM_MODULES:
        importlib.import_module(mod)


def all_claims() -> list[Claim]:
    """Every registered claim, in module (paper-section) and registration order."""
    _load()
    return list(_CLAIMS.values())


def get_claim(id: str) -> Claim:
    _load()
    if id not in _CLAIMS:
        raise KeyError(f"no claim {id!r}; known: {sorted(_CLAIMS)}")
    return _CLAIMS[id]


def select(pattern: str | None) -> list[Claim]:
    """Claims whose id or ref matches ``pattern``.

    ``pattern`` is a comma-separated list of shell-style globs or substrings, matched
    case-insensitively against the id and the ref (``"fig3*"``, ``"Theorem 4"``, ``"(50)"``).
    """
    claims = all_claims()
    if not pattern:
        return claims
    pats = [p.strip().lower() for p in pattern.split(",") if p.strip()]

    def hit(c: Claim) -> bool:
        keys = (c.id.lower(), c.ref.lower())
        for p in pats:
            for k in keys:
                if p in k or fnmatch.fnmatchcase(k, p):
                    return True
        return False

    return [c for c in claims if hit(c)]


def run_claim(c: Claim, ctx: CheckContext) -> Outcome:
    """Run one check; an exception becomes verdict ``failed`` with the error in the note."""
    start = time.perf_counter()
    try:
        with mpmath.mp.workdps(ctx.dps):
            result = c.func(ctx)
        if not isinstance(result, ClaimResult):
            raise TypeError(f"check {c.id} returned {type(result).__name__}, expected ClaimResult")
    except Exception as exc:  # the check could not run: a bug, reported as such
        tb = traceback.extract_tb(exc.__traceback__)
        where = f" at {tb[-1].filename.rsplit('/', 1)[-1]}:{tb[-1].lineno}" if tb else ""
        result = ClaimResult(Verdict.FAILED, note=f"check could not run: {type(exc).__name__}: {exc}{where}")
    return Outcome(c, result, time.perf_counter() - start)


def run_claims(dps: int = 30, only: str | None = None,
               progress: Callable[[Claim, Outcome | None], None] | None = None,
               claims: Iterable[Claim] | None = None, jobs: int = 1) -> Report:
    """Run the selected claims at precision ``dps`` and return the :class:`Report`.

    ``progress(claim, None)`` is called before and ``progress(claim, outcome)`` after each check.
    ``jobs > 1`` runs them in that many worker processes (:func:`_run_parallel`); the report
    lists the outcomes in the selection's order either way.
    """
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise ValueError(f"run_claims.jobs: received {jobs!r}, expected an integer >= 1")
    ctx = CheckContext(dps)
    chosen = list(claims) if claims is not None else select(only)
    start = time.perf_counter()
    if jobs > 1 and len({c.section for c in chosen}) > 1:
        outcomes = _run_parallel(chosen, dps, jobs, progress)
        return Report(dps, tuple(outcomes), time.perf_counter() - start)
    outcomes = []
    for c in chosen:
        if progress:
            progress(c, None)
        o = run_claim(c, ctx)
        outcomes.append(o)
        if progress:
            progress(c, o)
    return Report(dps, tuple(outcomes), time.perf_counter() - start)


# ------------------------------------------------------------------------------ parallel runner
#: Sections run in one task because they share an expensive cached computation: the 3DoF
#: fixed point of Fig. 5 (``fig5-fixed-point``, a few seconds) serves claims_figures and
#: claims_singular; claims_numbers reads the figures' fixed points.
_GROUP_OF = {"singular": "figures", "numbers": "figures"}
#: Relative CPU seconds of each task run alone at dps 30 (measured, used only to hand the
#: longest tasks out first; an unknown section counts 1).
_COST_HINT = {"figures": 15.0, "lls": 6.0, "slip": 5.0, "flight": 4.5, "appendix": 3.5, "framework": 1.3}
_QUEUE = None
_INTERRUPTED = "interrupted"  # sent by a worker whose check raised KeyboardInterrupt
_PENDING: dict[str, Claim] = {}  # the claims of the current parallel run, inherited by the forked workers


def _worker_init(queue) -> None:
    """Pool worker start-up: Ctrl-C is the parent's to handle (it terminates the pool)."""
    import signal

    global _QUEUE
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _QUEUE = queue


def _run_group(ids: list[str], dps: int) -> None:
    """Run the claims ``ids`` in this worker, in order, with this worker's own shared cache;
    each start and each result goes to the parent through the queue."""
    ctx = CheckContext(dps)
    for i in ids:
        _QUEUE.put((i, None, 0.0))
        try:
            o = run_claim(_PENDING[i], ctx)
        except KeyboardInterrupt:  # raised by a check itself: the run is interrupted, as in one process
            _QUEUE.put((i, _INTERRUPTED, 0.0))
            return
        _QUEUE.put((i, o.result, o.seconds))


def _run_parallel(chosen: list[Claim], dps: int, jobs: int, progress) -> list[Outcome]:
    """Run ``chosen`` on ``jobs`` worker processes (a :class:`multiprocessing.pool.Pool`).

    One task per section (claim module), so that the computations a module's claims share
    through :meth:`CheckContext.cached` are made once, in one worker; sections sharing an
    expensive computation form one task (:data:`_GROUP_OF`).  Tasks are handed out longest
    first (:data:`_COST_HINT`, a scheduling hint only), which balances the workers.  A worker recomputes everything it reports (each
    process has its own cache; nothing is kept across runs).  Ctrl-C terminates the workers and
    re-raises :class:`KeyboardInterrupt` in the caller.
    """
    import multiprocessing as mp
    import queue as queue_mod

    groups: dict[str, list[str]] = {}
    for c in chosen:
        groups.setdefault(_GROUP_OF.get(c.section, c.section), []).append(c.id)
    by_id = {c.id: c for c in chosen}
    ctx = mp.get_context("fork")
    q = ctx.Queue()
    results: dict[str, Outcome] = {}
    _PENDING.clear()
    _PENDING.update(by_id)
    pool = ctx.Pool(min(jobs, len(groups)), initializer=_worker_init, initargs=(q,))
    try:
        order = sorted(groups, key=lambda g: -_COST_HINT.get(g, 1.0))
        tasks = [pool.apply_async(_run_group, (groups[g], dps)) for g in order]
        while len(results) < len(by_id):
            try:
                cid, result, seconds = q.get(timeout=0.2)
            except queue_mod.Empty:
                for t in tasks:
                    if t.ready() and not t.successful():
                        t.get()  # re-raises the worker's error
                continue
            if result == _INTERRUPTED:
                raise KeyboardInterrupt
            c = by_id[cid]
            if result is None:
                if progress:
                    progress(c, None)
                continue
            results[cid] = Outcome(c, result, seconds)
            if progress:
                progress(c, results[cid])
        pool.close()
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()
        _PENDING.clear()
    return [results[c.id] for c in chosen]


# ------------------------------------------------------------------------------ helpers
def nstr(x, digits: int | None = None) -> str:
    """A number at full working precision (``mp.dps`` digits) as a decimal string."""
    digits = digits or mpmath.mp.dps
    if isinstance(x, (list, tuple)):
        return "(" + ", ".join(nstr(v, digits) for v in x) + ")"
    if isinstance(x, mpmath.mpc) or isinstance(x, complex):
        x = mpmath.mpc(x)
        sign = "-" if x.imag < 0 else "+"
        return f"{mpmath.nstr(x.real, digits)} {sign} {mpmath.nstr(abs(x.imag), digits)}i"
    return mpmath.nstr(mpmath.mpf(x), digits)


def _decimals(printed: str) -> int:
    """Decimal places of the last printed digit: ``"0.8772"`` -> 4, ``"1e-7"`` -> 7,
    ``"2.5e-3"`` -> 4, ``"12"`` -> 0, ``"1.5e2"`` -> -1 (the last digit is the tens)."""
    s = printed.strip().lstrip("+-").lower()
    mant, _, exp = s.partition("e")
    frac = len(mant.split(".")[1]) if "." in mant else 0
    return frac - (int(exp) if exp else 0)


def compare_printed(printed: str, computed, *, note: str = "", explain: str = "") -> ClaimResult:
    """Compare a number printed in the paper with our value: ``confirmed`` when the computed
    value rounds to the printed digits (|difference| <= half a unit in the last printed place),
    otherwise ``discrepancy`` with ``explain`` appended to the note.
    """
    p = mpmath.mpf(printed)
    c = mpmath.mpf(computed)
    d = abs(p - c)
    half = mpmath.mpf(5) * mpmath.mpf(10) ** (-(_decimals(printed) + 1))
    ok = d <= half
    text = note
    if not ok and explain:
        text = f"{note} {explain}".strip()
    return ClaimResult(Verdict.CONFIRMED if ok else Verdict.DISCREPANCY, printed, nstr(c), mpmath.nstr(d, 6),
                       f"half a unit of the last printed digit ({mpmath.nstr(half, 2)})", text)
