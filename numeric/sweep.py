"""Stability atlases: all symmetric fixed points over a parameter grid, in a Zarr store (issue 11).

:func:`sweep` evaluates, at every point of a rectangular grid of model and policy parameters, all
symmetric fixed points of ``R = R2 o R1`` the structural scan finds, plus every branch continued
from the neighbouring grid point by warm-started Newton, with eigenvalues, ``|det|``, the stability
class, the residual and a converged flag.  The result is an :class:`xarray.Dataset` written to
``DIR/atlas.zarr``.

Execution
---------
The grid is cut into chunks; one dask task computes one chunk (:func:`compute_chunk`), writes it
into the store with a region write and then writes the chunk's done-marker
``DIR/chunks/<id>.json`` (atomically, last).  A chunk counts as finished only when its marker
exists, so an interrupted chunk is recomputed; a rerun with the same ``DIR`` skips finished
chunks.  Scheduling is dask.distributed's: an in-process :class:`~dask.distributed.LocalCluster`
(``workers`` processes) or an existing scheduler (``scheduler="tcp://HOST:PORT"``).  At most a
few tasks per worker are in flight and tasks return only counts, so the client's memory does not
grow with the grid.

Branches
--------
At every grid point (``scan_every = 1``; see :func:`sweep` for a sparser scan) the fixed points are ordered by decreasing touchdown height ``z`` and stored
in that order along ``branch`` (ties in ``z`` to 1e-9, e.g. a fixed touchdown angle, by decreasing
last coordinate; a canonical order, independent of the chunking); ``n_fixed_points`` holds
how many were found (more than ``max_branches`` are reported by ``n_fixed_points > max_branches``, never
silently dropped from the count).  ``symmetric`` is a tri-state ``int8`` (:data:`SYMMETRIC_FLAGS`):
1 symmetric, 0 tested and not symmetric, -1 not tested (a HybridModel section that declares no
symmetry test, or an empty branch slot); ``n_errors`` counts the solver errors at each grid point
(a model that cannot be built there, a scan or a Newton start that raised rather than converging
or not), so "no fixed point found" and "the solver failed" are told apart; each chunk's marker
keeps the first messages.  Continuation between grid points matches fixed points by
distance (:mod:`symfactor.numeric.bifurcation`).

Arithmetic
----------
``float64``: :class:`symfactor.numeric.fast.FastReturnMap` (public API only): one scan for any
family dimension, ``symmetric_fixed_points`` on the model's ``symmetric_family`` (every branch of
the curve of symmetric stance orbits, computed once per model) screened by ``R2_batch``, and
Newton on ``R_batch`` with the exact Jacobian.
``mpfr``: :func:`symfactor.numeric.fixed_point.symmetric_candidates` and
:func:`~symfactor.numeric.fixed_point.find_fixed_point` at ``dps`` digits (values stored as
float64).

Any HybridModel (:class:`HybridSweepSpec`: a built-in such as ``lls`` or a model file, rebuilt on
each worker from its source, or a HybridModel object, pickled by value to the workers): ``mpfr`` only, the scan and Newton of
:mod:`symfactor.numeric.hybrid_fixed_point` (``scan`` + ``fixed_point_at``, as ``fixed_points``)
at ``dps`` digits, warm-started from the neighbours' fixed points; the ``coordinate`` dimension is
named by the section's coordinates and the branches are ordered by the first of them.
"""

from __future__ import annotations

import functools
import json
import os
import re
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sympy as sp

from symfactor.symbolic.errors import InvalidParameter, SymfactorError
from symfactor.symbolic.expressions import exact_number, parse_constant
from symfactor.symbolic.models import SlipModel
from symfactor.symbolic.policy import Policy

from ._util import check_dps

__all__ = ["GridAxis", "SweepSpec", "HybridSweepSpec", "parse_grid", "sweep", "sweep_spec", "compute_chunk", "chunk_ids",
           "open_atlas", "run_sweep", "SweepFailed", "STABILITY_CLASSES", "ATLAS", "MARKERS"]

ATLAS = "atlas.zarr"
MARKERS = "chunks"
SPEC = "sweep.json"
STABILITY_CLASSES = ("asymptotically stable", "neutral", "unstable")
_STR = "<U21"
#: Classification tolerance of float64 fixed points (eigenvalue modulus vs 1, |det| vs 0).
FLOAT_CLASS_TOL = 1e-9
#: Accepted float64 fixed-point residual |R(x) - x|_inf.
FLOAT_TOL = 1e-10
#: Two fixed points at one grid point are the same if their states differ by less than this.
SAME_POINT = 1e-7
#: Mid-stance heights of the float64 scan (2DoF): FastReturnMap's default grid (200 points on
#: [0.5, 0.999]) misses close root pairs near the low end (e.g. z_m ~ 0.509 for (49) at k = 3/4,
#: omega = 14, found by the MPFR scan); this one is 4x finer and starts near 0.  The scan itself is
#: :meth:`_Float64Point._scan` on the model's family of symmetric stance orbits, which grades this
#: grid towards each branch end (:data:`SCAN_EDGE`) and bisects it where the branch moves by more
#: than :data:`SCAN_DX` between neighbours (the family is computed once per model).
SCAN_Z = np.linspace(0.005, 0.9995, 800)
#: Where the mid-stance curve stops existing inside the scan range (``E0 - z_m - V = 0``: the curve
#: has a square-root end, e.g. z_m ~ 0.5046 for E0 = 2.1, gamma = 13), ``points`` mid-stance
#: heights ``z_end + width * s^2`` (s uniform in (0, 1]) are added on the curve's side.
SCAN_EDGE = {"width": 0.02, "points": 200}
#: The scan grid is bisected until neighbouring curve points differ by at most this (max-norm).
SCAN_DX = 1e-3
#: A scan root ``x`` is kept only if ``|R(x) - x|_inf <= SCAN_SCREEN``: larger means that the flight
#: from ``G x`` touches down before the symmetric time ``2 zd0`` (the first-touchdown rule), so it
#: is not a fixed point.  Genuine roots (refined on the curve to ~1e-12) sit many orders below.
SCAN_SCREEN = 1e-3
#: Models (and their scan curves, ~0.25 MB each) kept per worker: at least a chunk's length along
#: a model-parameter axis, so a chunk builds each of its curves once.
CURVES_KEPT = 64
#: A warm start (a neighbour's fixed point) closer than this to a fixed point already found at the
#: grid point is taken to continue that branch and is not iterated again.
WARM_SKIP = 0.02
#: The atlas's ``symmetric`` values (int8) and their meanings (also its ``flag_values`` /
#: ``flag_meanings`` attributes): -1 is "not tested", never "not symmetric".
SYMMETRIC_FLAGS = {1: "symmetric", 0: "not_symmetric", -1: "not_tested"}
#: Solver-error messages kept per chunk in its done-marker (``n_errors`` counts them all).
ERRORS_KEPT = 5


# ============================================================================ the grid
@dataclass(frozen=True)
class GridAxis:
    """One grid parameter: ``n`` equally spaced exact values from ``start`` to ``stop``.

    Attributes
    ----------
    name : str
        Parameter of the policy (e.g. ``k``) or of the model (``E0``, ``gamma``, ...).
    start, stop : sympy.Expr
        Exact end points (``stop`` included).
    n : int
        Number of values (``>= 1``; with 1 the axis is the single value ``start``).
    """

    name: str
    start: sp.Expr
    stop: sp.Expr
    n: int

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise InvalidParameter("grid name", self.name, "a parameter name (identifier)")
        object.__setattr__(self, "start", exact_number(self.start, f"{self.name} start"))
        object.__setattr__(self, "stop", exact_number(self.stop, f"{self.name} stop"))
        if isinstance(self.n, bool) or not isinstance(self.n, int) or not 1 <= self.n <= 100_000:
            raise InvalidParameter(f"grid {self.name} N", self.n, "an integer number of points between 1 and 100000")
        if self.n > 1 and not self.stop > self.start:
            raise InvalidParameter(f"grid {self.name}", f"{self.start}:{self.stop}", "START < STOP")

    def exact(self, i: int) -> sp.Expr:
        """The ``i``-th value, exact."""
        if self.n == 1:
            return self.start
        return self.start + (self.stop - self.start) * sp.Rational(i, self.n - 1)

    @property
    def values(self) -> np.ndarray:
        """The values as float64."""
        return np.array([float(self.exact(i)) for i in range(self.n)])

    def to_dict(self) -> dict:
        return {"name": self.name, "start": str(self.start), "stop": str(self.stop), "n": self.n}


#: ``NAME=START:STOP:N``: an identifier (blanks around it allowed), then three ``:``-separated fields.
_GRID_SPEC = re.compile(r"\s*(?P<name>[^\W\d]\w*)\s*=(?P<start>[^:]*):(?P<stop>[^:]*):(?P<n>[^:]*)")


def parse_grid(text: str) -> GridAxis:
    """``"NAME=START:STOP:N"`` (START, STOP constant expressions such as ``0``, ``3.5``, ``pi/2``)."""
    m = _GRID_SPEC.fullmatch(text) if isinstance(text, str) else None
    if m is None:
        raise InvalidParameter("--grid", text, "NAME=START:STOP:N")
    name = m["name"]
    try:
        n = int(m["n"])
    except ValueError:
        raise InvalidParameter("--grid", text, "NAME=START:STOP:N with N an integer") from None
    return GridAxis(name, parse_constant(m["start"], f"--grid {name} START"),
                    parse_constant(m["stop"], f"--grid {name} STOP"), n)


# ============================================================================ the specification
def _grid_axes(grid) -> tuple:
    """The grid's axes, each parameter once."""
    axes = tuple(_as_axes(grid))
    names = [a.name for a in axes]
    if len(set(names)) != len(names):
        raise InvalidParameter("grid", names, "each grid parameter once")
    return axes


def _check_options(dps, max_branches, scan_every) -> None:
    """The options both sweep specifications share, validated once."""
    check_dps(dps, "dps")
    if isinstance(max_branches, bool) or not isinstance(max_branches, int) or not 1 <= max_branches <= 64:
        raise InvalidParameter("max_branches", max_branches, "an integer between 1 and 64")
    if isinstance(scan_every, bool) or not isinstance(scan_every, int) or scan_every < 1:
        raise InvalidParameter("scan_every", scan_every, "a positive integer (1: scan at every grid point)")


def _chunk_lengths(axes, chunks, default_2d: int, default_1d: int) -> tuple:
    """Chunk lengths per axis: the given ones (one number for all axes, or one per axis), else the defaults."""
    if chunks is None:
        return tuple(max(1, min(a.n, default_2d if len(axes) > 1 else default_1d)) for a in axes)
    chunks = tuple(int(c) for c in (chunks if np.iterable(chunks) else [chunks] * len(axes)))
    if len(chunks) != len(axes) or any(c < 1 for c in chunks):
        raise InvalidParameter("chunks", chunks, f"{len(axes)} positive chunk lengths")
    return chunks


class _Grid:
    """What both specifications derive from their axes and section coordinates."""

    @property
    def shape(self) -> tuple:
        return tuple(a.n for a in self.axes)

    @property
    def n(self) -> int:
        return len(self.coordinates)


@dataclass(frozen=True)
class SweepSpec(_Grid):
    """Everything a worker needs to compute a chunk (picklable: plain SymPy objects and dicts).

    The model and policy are rebuilt on the worker from their parts (a
    :class:`~symfactor.symbolic.models.SlipModel` holds mapping proxies, which do not pickle).
    """

    dof: int
    V_r: sp.Expr
    V_p: sp.Expr
    model_params: dict
    model_name: str
    policy_expr: sp.Expr
    policy_params: dict
    active_after: str
    policy_name: str
    axes: tuple
    chunks: tuple
    arith: str = "float64"
    dps: int = 30
    max_branches: int = 6
    out: str = ""
    coordinates: tuple = ()
    scan_every: int = 1

    # -------------------------------------------------------------- construction
    @classmethod
    def build(cls, model: SlipModel, policy: Policy, grid, *, arith="float64", dps=30, chunks=None,
              max_branches=6, out="", scan_every=1) -> "SweepSpec":
        if not isinstance(model, SlipModel):
            raise InvalidParameter("model", type(model).__name__, "a SlipModel (slip2d(), slip3d(), ...)")
        if not isinstance(policy, Policy):
            raise InvalidParameter("policy", type(policy).__name__, "a Policy (symbolic.policy)")
        axes = _grid_axes(grid)
        names = [a.name for a in axes]
        pol_names = {s.name for s in policy.parameter_symbols}
        for a in axes:
            if a.name not in pol_names and a.name not in model.params:
                raise InvalidParameter("grid", a.name, f"a parameter of the policy {sorted(pol_names)} or of the "
                                       f"model {sorted(model.params)}")
        if arith not in ("float64", "mpfr"):
            raise InvalidParameter("arith", arith, "'float64' or 'mpfr'")
        _check_options(dps, max_branches, scan_every)
        chunks = _chunk_lengths(axes, chunks, 8, 32)
        missing = sorted(s.name for s in policy.parameter_symbols
                         if s.name not in policy.params and s.name not in names and s.name != "E0")
        if missing:
            raise InvalidParameter("policy", policy.name or str(policy.expr), f"values for its parameters {missing} "
                                   "(--param NAME=VALUE or --grid)")
        return cls(model.dof, model.V_r, model.V_p, dict(model.params), model.name, policy.expr,
                   {k: v for k, v in policy.params.items() if k not in names}, policy.active_after,
                   policy.name or str(policy.expr), axes, chunks, arith, dps, max_branches, str(out),
                   tuple(model.coordinate_names), scan_every)

    # -------------------------------------------------------------- views
    def model_at(self, values: dict) -> SlipModel:
        p = dict(self.model_params)
        p.update({k: v for k, v in values.items() if k in self.model_params})
        return SlipModel(self.dof, self.V_r, self.V_p, p, self.model_name, check=False)

    def policy_at(self, values: dict) -> Policy:
        p = dict(self.policy_params)
        p.update({k: v for k, v in values.items() if k not in self.model_params})
        return Policy(self.policy_expr, p, self.active_after, self.policy_name)

    def fixed_params(self) -> dict:
        """Parameters held fixed over the grid (model and policy), as exact strings."""
        grid = {a.name for a in self.axes}
        out = {k: str(v) for k, v in self.model_params.items() if k not in grid}
        out.update({k: str(v) for k, v in self.policy_params.items() if k not in grid})
        return out

    def to_dict(self) -> dict:
        return {"model": self.model_name, "dof": self.dof, "potential": str(self.V_r * self.V_p),
                "policy": self.policy_name, "policy_expr": sp.sstr(self.policy_expr),
                "active_after": self.active_after, "fixed_params": self.fixed_params(),
                "grid": [a.to_dict() for a in self.axes], "chunks": list(self.chunks), "arith": self.arith,
                "dps": self.dps, "max_branches": self.max_branches, "scan_every": self.scan_every}

    def point_solver(self):
        """The solver of one grid point: float64 (:class:`_Float64Point`) or MPFR (:class:`_MpfrPoint`)."""
        return _Float64Point(self) if self.arith == "float64" else _MpfrPoint(self)

    def exact_map(self, values: dict, dps: int):
        """The MPFR return map at the exact grid ``values`` (``R(x, jacobian=)``, ``precision``), ``dps`` digits."""
        from .return_map import ReturnMap  # noqa: PLC0415

        return ReturnMap(self.model_at(values), self.policy_at(values), dps=dps)

    def store_attrs(self, version: str) -> dict:
        """The atlas attributes of this sweep (``version``: symfactor's)."""
        return {"model": self.model_name, "dof": self.dof, "potential": str(self.V_r * self.V_p),
                "policy": self.policy_name, "policy_expr": sp.sstr(self.policy_expr),
                "active_after": self.active_after, "fixed_params": json.dumps(self.fixed_params()),
                "grid": json.dumps([a.to_dict() for a in self.axes]), "dps": self.dps, "arith": self.arith,
                "max_branches": self.max_branches, "scan_every": self.scan_every, "version": version,
                "stability_tolerance": FLOAT_CLASS_TOL if self.arith == "float64" else f"1e-{max(self.dps - 5, 5)}",
                "branch_order": "decreasing touchdown height z (x[..., 0], to 1e-9), then decreasing last coordinate"}


@dataclass(frozen=True)
class HybridSweepSpec(_Grid):
    """A sweep of any :class:`~symfactor.symbolic.models.hybrid.HybridModel` (picklable).

    The worker rebuilds the model from its ``source`` (a built-in name or a model file path) and
    the exact parameter values, or, for a HybridModel object given without ``source`` (e.g. built
    in Python), unpickles ``model`` (a HybridModel pickles by value; ``source`` is then the label
    ``python:NAME`` and ``to_dict`` carries the model's ``digest``, so a rerun resumes only the
    same model).  The engine is :mod:`symfactor.numeric.hybrid_fixed_point` (MPFR at ``dps``; values stored as
    float64); the ``coordinate`` dimension is named by the section's coordinates.
    """

    source: str
    model_name: str
    model_values: dict
    section: str
    axes: tuple
    chunks: tuple
    arith: str = "mpfr"
    dps: int = 20
    max_branches: int = 6
    out: str = ""
    coordinates: tuple = ()
    scan_every: int = 1
    scan_points: int = 9
    model: object = None

    @classmethod
    def build(cls, model, grid, *, source=None, section=None, arith="mpfr", dps=20, chunks=None, max_branches=6,
              out="", scan_every=1, scan_points=9) -> "HybridSweepSpec":
        from symfactor.symbolic.models import BUILTIN_NAMES  # noqa: PLC0415
        from symfactor.symbolic.models.hybrid import HybridModel  # noqa: PLC0415

        if isinstance(model, str):
            source = model
            model = _load_hybrid(source, {})
        if not isinstance(model, HybridModel):
            raise InvalidParameter("model", type(model).__name__, "a HybridModel, a built-in name or a model file path")
        by_value = None
        if source is None:  # a HybridModel object: shipped to the workers by value (pickled)
            import pickle  # noqa: PLC0415

            try:
                pickle.loads(pickle.dumps(model))
            except Exception as exc:  # noqa: BLE001 - e.g. a SymPy Function class defined in a user's script
                raise InvalidParameter("model", model.name, f"a HybridModel that pickles to the workers (or "
                                       f"source=PATH of its model file): {type(exc).__name__}: {exc}") from None
            by_value, source = model, f"python:{model.name}"
        elif source not in BUILTIN_NAMES and not str(source).endswith((".toml", ".py")):
            raise InvalidParameter("source", source, "a built-in model name or a model file PATH (.toml or .py)")
        if not model.runnable:
            raise InvalidParameter("model", model.name, f"a runnable model (unbound policy variables {list(model.policy)})")
        if arith != "mpfr":
            raise InvalidParameter("arith", arith, "'mpfr' (a HybridModel runs on the MPFR engine; the float64 core "
                                   "is SLIP-only)")
        axes = _grid_axes(grid)
        params = {p.name: p for p in model.parameters}
        for a in axes:
            if a.name not in params:
                raise InvalidParameter("grid", a.name, f"a parameter of the model {model.name}: {sorted(params)}")
            for v in (a.start, a.stop):
                params[a.name].validate(v)
        _check_options(dps, max_branches, scan_every)
        if isinstance(scan_points, bool) or not isinstance(scan_points, int) or not 3 <= scan_points <= 12:
            raise InvalidParameter("scan_points", scan_points, "an integer between 3 and 12")
        chunks = _chunk_lengths(axes, chunks, 4, 8)
        sec = model.section(section)
        if sec.box is None:  # the scan is the sweep's only seed: without a box every grid point is empty
            raise InvalidParameter("section", sec.name, f"a section of {model.name} with a scan box (box = [[lo, hi], "
                                   "...]): the sweep scans it at every grid point, and this one declares none")
        values = {k: sp.sstr(v) for k, v in model.values.items()}
        return cls(str(source), model.name, values, sec.name, axes, chunks, arith, dps, max_branches, str(out),
                   tuple(sec.coordinate_names), scan_every, scan_points, by_value)

    def model_at(self, values: dict):
        """The model with the fixed values and the grid point's ``values`` (exact)."""
        grid = {a.name for a in self.axes}
        base = {k: v for k, v in self.model_values.items() if k not in grid}
        return _load_hybrid(self.source if self.model is None else self.model, {**base, **values})

    def fixed_params(self) -> dict:
        grid = {a.name for a in self.axes}
        return {k: v for k, v in self.model_values.items() if k not in grid}

    def to_dict(self) -> dict:
        return {"model": self.model_name, "source": self.source, "section": self.section,
                "fixed_params": self.fixed_params(), "grid": [a.to_dict() for a in self.axes],
                "chunks": list(self.chunks), "arith": self.arith, "dps": self.dps, "max_branches": self.max_branches,
                "scan_every": self.scan_every, "scan_points": self.scan_points, "coordinates": list(self.coordinates),
                **({} if self.model is None else {"digest": _model_digest(self.model)})}

    def point_solver(self):
        """The solver of one grid point (:class:`_HybridPoint`, MPFR)."""
        return _HybridPoint(self)

    def exact_map(self, values: dict, dps: int):
        """The MPFR section map at the exact grid ``values``, with a ReturnMap's ``R(x, jacobian=)`` and
        ``precision`` (:class:`_HybridR`), ``dps`` digits."""
        from .hybrid_map import HybridMap  # noqa: PLC0415

        return _HybridR(HybridMap(self.model_at(values), self.section, dps))

    def store_attrs(self, version: str) -> dict:
        """The atlas attributes of this sweep (``version``: symfactor's)."""
        return {"model": self.model_name, "source": self.source, "section": self.section, "policy": "",
                "fixed_params": json.dumps(self.fixed_params()), "grid": json.dumps([a.to_dict() for a in self.axes]),
                "dps": self.dps, "arith": self.arith, "max_branches": self.max_branches,
                "scan_every": self.scan_every, "version": version, "stability_tolerance": f"1e-{max(self.dps - 5, 5)}",
                "engine": "symfactor.numeric.hybrid_fixed_point (MPFR; stored as float64)",
                "branch_order": f"decreasing {self.coordinates[0]} (x[..., 0], to 1e-9), then decreasing last coordinate"}


class _HybridR:
    """A :class:`~symfactor.numeric.hybrid_map.HybridMap` with the ``R(x, jacobian=)`` call of a ReturnMap."""

    def __init__(self, hmap):
        self.hmap = hmap
        self.precision = hmap.precision

    def R(self, x, jacobian=True):
        return self.hmap(list(x), jacobian=jacobian)


@functools.singledispatch
def sweep_spec(model, policy, grid, *, arith=None, dps=30, chunks=None, max_branches=6, out="", scan_every=1,
               section=None, source=None):
    """The sweep specification of ``model``: one extension point on the model's kind.

    :func:`functools.singledispatch` on the type of ``model``; each model kind registers its
    specification builder (:meth:`SweepSpec.build` for a SlipModel, registered below), so
    :func:`sweep` does not branch on the kind.  This default is the HybridModel's: a
    HybridModel, a built-in model name or a model file path (:meth:`HybridSweepSpec.build`
    refuses anything else); ``policy`` must be ``None`` and ``arith`` defaults to ``mpfr``.
    """
    if policy is not None:
        raise InvalidParameter("policy", policy, "None for a HybridModel (its control law is part of the model)")
    return HybridSweepSpec.build(model, grid, source=source, section=section, arith=arith or "mpfr", dps=dps,
                                 chunks=chunks, max_branches=max_branches, out=out, scan_every=scan_every)


@sweep_spec.register(SlipModel)
def _slip_sweep_spec(model, policy, grid, *, arith=None, dps=30, chunks=None, max_branches=6, out="", scan_every=1,
                     section=None, source=None):
    """A SlipModel's :class:`SweepSpec` (``arith`` default ``float64``; its section is the touchdown section)."""
    for name, value in (("section", section), ("source", source)):
        if value is not None:
            raise InvalidParameter(name, value, "None for a SlipModel (a HybridModel option)")
    return SweepSpec.build(model, policy, grid, arith=arith or "float64", dps=dps, chunks=chunks,
                           max_branches=max_branches, out=out, scan_every=scan_every)


_HYBRID_BASE: dict = {}


def _mtime(path) -> float | None:
    try:
        return os.stat(path).st_mtime_ns
    except OSError:
        return None


def _model_digest(model) -> str:
    """SHA-256 of a HybridModel's description (phases, cycle, sections, reversors, parameters, values),
    from ``srepr`` text: the same for the same model in any process."""
    import hashlib  # noqa: PLC0415

    sr = lambda exprs: tuple(sp.srepr(e) for e in exprs)  # noqa: E731
    text = repr((model.key, [p.to_dict() for p in model.parameters], model.policy,
                 [(ph.name, sr(ph.state), sorted((k, sp.srepr(v)) for k, v in ph.invariants.items())) for ph in model.phases],
                 [(s.name, sr(s.coordinates), sr(s.symmetry or ()), s.symmetry_reversor,
                   sr(e for b in (s.box or ()) for e in b)) for s in model.sections],
                 [(tr.guard.name, tr.target) for tr in model.cycle],
                 [(r.name, r.phase, r.kind, sr(r.map)) for r in model.reversors]))
    return hashlib.sha256(text.encode()).hexdigest()


def _load_hybrid(source, values: dict):
    """A built-in model or a model file (loaded once per process and file version), or a HybridModel
    object itself, with exact ``values``."""
    from symfactor.symbolic.models import BUILTIN_NAMES, builtin_model  # noqa: PLC0415

    if not isinstance(source, str):
        base = source
        return base.with_params(**{k: v if isinstance(v, sp.Basic) else parse_constant(str(v), k)
                                   for k, v in values.items()}) if values else base
    key = source if source in BUILTIN_NAMES else (source, _mtime(source))
    if key not in _HYBRID_BASE:
        if source in BUILTIN_NAMES:
            base = builtin_model(source)
        elif str(source).endswith((".toml", ".py")):
            from symfactor.symbolic.models.model_file import load_model_file  # noqa: PLC0415

            base = load_model_file(source)
        else:
            raise InvalidParameter("--model", source, "a built-in model name or a model file PATH (.toml or .py)")
        _HYBRID_BASE[key] = base
    base = _HYBRID_BASE[key]
    if not values:
        return base
    return base.with_params(**{k: v if isinstance(v, sp.Basic) else parse_constant(str(v), k) for k, v in values.items()})


def _as_axes(grid):
    if isinstance(grid, GridAxis):
        return [grid]
    if isinstance(grid, str):
        return [parse_grid(grid)]
    if isinstance(grid, dict):
        out = []
        for k, v in grid.items():
            if isinstance(v, GridAxis):
                out.append(v)
            elif isinstance(v, str):
                out.append(parse_grid(f"{k}={v}"))
            else:
                try:
                    a, b, n = v
                except (TypeError, ValueError):
                    raise InvalidParameter("grid", {k: v}, "NAME: (START, STOP, N) or 'START:STOP:N'") from None
                out.append(GridAxis(k, a, b, n))
        if not out:
            raise InvalidParameter("grid", grid, "at least one grid parameter")
        return out
    try:
        items = list(grid)
    except TypeError:
        raise InvalidParameter("grid", grid, "GridAxis objects, 'NAME=START:STOP:N' strings or a dict") from None
    if not items:
        raise InvalidParameter("grid", grid, "at least one grid parameter")
    return [x if isinstance(x, GridAxis) else parse_grid(x) for x in items]


# ============================================================================ chunks
def chunk_ids(spec: SweepSpec) -> list[tuple]:
    """Block indices of all chunks, in C order."""
    counts = [-(-a.n // c) for a, c in zip(spec.axes, spec.chunks)]
    return [tuple(int(v) for v in idx) for idx in np.ndindex(*counts)]


def _chunk_slices(spec: SweepSpec, cid) -> tuple:
    return tuple(slice(i * c, min((i + 1) * c, a.n)) for i, c, a in zip(cid, spec.chunks, spec.axes))


def _chunk_name(cid) -> str:
    return "_".join(str(i) for i in cid)


def _write_atomic(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _marker(out: Path, cid) -> Path:
    return out / MARKERS / f"{_chunk_name(cid)}.json"


# ============================================================================ solving one grid point
class _Float64Point:
    """float64 fixed points at grid points, through FastReturnMap's public API.

    The policy is lambdified once with its parameters as arguments and handed to
    :class:`~symfactor.numeric.fast.FastReturnMap` as a
    :class:`~symfactor.numeric.fast.NumericPolicy` bound to each grid point's values (no SymPy
    work per grid point); the model is rebuilt only when a model parameter changes.
    """

    def __init__(self, spec: SweepSpec):
        from symfactor.symbolic.models import t as t_sym  # noqa: PLC0415

        self.spec = spec
        self._maps: dict = {}
        self._curves: dict = {}
        self._compiled = None
        # grid points of a chunk that share one model (its extent along the policy-parameter axes)
        self._points_per_model = int(np.prod([c for a, c in zip(spec.axes, spec.chunks)
                                              if a.name not in spec.model_params]))
        model = spec.model_at({})
        expr = spec.policy_expr
        self._psyms = sorted((s for s in expr.free_symbols if s.name in set(spec.policy_params) | {a.name for a in spec.axes}
                              | {"E0"}), key=lambda s: s.name)
        lift = tuple(model.liftoff)
        args = (t_sym, *lift, *self._psyms)
        self._f = sp.lambdify(args, expr, "numpy")
        self._ft = sp.lambdify(args, sp.diff(expr, t_sym), "numpy")
        self._fx = sp.lambdify(args, [sp.diff(expr, v) for v in lift], "numpy")

    def _policy(self, values):
        from .fast import NumericPolicy  # noqa: PLC0415

        allv = {**self.spec.model_params, **self.spec.policy_params, **values}
        pv = tuple(float(allv[s.name]) for s in self._psyms)
        f, ft, fx = self._f, self._ft, self._fx

        def phi(tt, x0):
            tt = np.asarray(tt, dtype=float)
            return np.broadcast_to(np.asarray(f(tt, *x0, *pv), dtype=float), tt.shape)

        def dphi_dt(tt, x0):
            tt = np.asarray(tt, dtype=float)
            return np.broadcast_to(np.asarray(ft(tt, *x0, *pv), dtype=float), tt.shape)

        def dphi_dx0(tt, x0):
            return np.array([float(v) for v in fx(float(tt), *x0, *pv)], dtype=float)

        return NumericPolicy(phi, dphi_dt, dphi_dx0, self.spec.active_after, self.spec.policy_name)

    def _model_key(self, values) -> tuple:
        return tuple(sorted((k, str(v)) for k, v in values.items() if k in self.spec.model_params))

    def _map(self, values):
        from .fast import FastReturnMap  # noqa: PLC0415

        mkey = self._model_key(values)
        if mkey not in self._maps:
            if len(self._maps) >= CURVES_KEPT:
                del self._maps[next(iter(self._maps))]
            self._maps[mkey] = self.spec.model_at(values)
        model = self._maps[mkey]
        if self._compiled is None:  # does the tape compiler take the policy? (then the flight runs in machine code)
            from .fast import float_policy  # noqa: PLC0415

            try:
                self._compiled = float_policy(model, self.spec.policy_at(values)) is not None
            except SymfactorError:
                self._compiled = False
        return FastReturnMap(model, self.spec.policy_at(values) if self._compiled else self._policy(values))

    def solve(self, values, warm, scan: bool = True, errors: list | None = None) -> list:
        # ``errors`` (see _HybridPoint.solve) is not filled on the float64 path: a raising scan here
        # also means "no symmetric stance orbit at these parameters" (an answer), which this path
        # does not yet tell apart from a failure
        fm = self._map(values)
        roots = []
        if scan:
            try:
                roots = self._scan(fm, values)
            except SymfactorError:
                roots = []
        found = []
        for f in self._newton(fm, roots) if len(roots) else []:  # the scan's roots: one batch
            if f is not None and not any(np.max(np.abs(f["x"] - g["x"])) < SAME_POINT for g in found):
                found.append(f)
        for guess in warm:  # then each warm start in turn, unless it continues a branch already found
            if any(np.max(np.abs(np.asarray(guess) - f["x"])) < WARM_SKIP for f in found):
                continue
            f = self._newton(fm, [guess])[0]
            if f is not None and not any(np.max(np.abs(f["x"] - g["x"])) < SAME_POINT for g in found):
                found.append(f)
        return found

    def _scan(self, fm, values) -> list:
        """Footnote 12 scan: the roots of the symmetric-flight condition along the family of symmetric stance orbits.

        The family (every branch of its curve, :meth:`FastReturnMap.symmetric_family
        <symfactor.numeric.fast.FastReturnMap.symmetric_family>`) depends on the model only, so it
        is computed once per model on :data:`SCAN_Z`, graded towards each branch end
        (:data:`SCAN_EDGE`) and, where a model serves several grid points, bisected until
        neighbouring points differ by at most :data:`SCAN_DX`.  At each grid point the condition
        ``h2(G x, 2 zd0) = 0`` (the policy lambdified once, this point's parameter values bound)
        is refined on each branch's cubic spline to ``1e-12`` in ``z_m`` and evaluated exactly
        at the roots (:meth:`FastReturnMap.symmetric_fixed_points
        <symfactor.numeric.fast.FastReturnMap.symmetric_fixed_points>` with ``exact=False``); a
        root that the flight ``R2`` moves by more than :data:`SCAN_SCREEN` is dropped, the others
        are polished by Newton on the full map (:meth:`_newton`).
        """
        allv = {**self.spec.model_params, **self.spec.policy_params, **values}
        pv = tuple(float(allv[s.name]) for s in self._psyms)
        key = self._model_key(values)
        fam = self._curves.get(key)
        if fam is None:
            if len(self._curves) >= CURVES_KEPT:  # the oldest goes (a chunk walks its models in order)
                del self._curves[next(iter(self._curves))]
            fam = self._curves[key] = fm.symmetric_family(
                SCAN_Z, grade=SCAN_EDGE, bisect_dx=SCAN_DX if self._points_per_model > 1 else None)
        f = self._f

        def phi(T, X0):
            return np.broadcast_to(np.asarray(f(T, *X0.T, *pv), dtype=float), T.shape)

        return fm.symmetric_fixed_points(family=fam, condition=lambda X: fm.touchdown_condition(X, phi), exact=False,
                                         ztol=1e-12, screen=SCAN_SCREEN)

    @staticmethod
    def _newton(fm, X, tol=1e-13, max_iter=12) -> list:
        """Newton on ``R(x) = x`` from each row of ``X``, all rows at once (one
        :meth:`FastReturnMap.R_batch` with the exact Jacobian per iteration; a warm start: no line
        search; a step longer than 0.25 in the max-norm is a jump to another branch and is
        refused).  Returns, per row, the fixed point's record or None."""
        from .fixed_point import classify  # noqa: PLC0415
        from .float_newton import float_newton  # noqa: PLC0415

        def rows(Xr, jacobian):
            r = fm.R_batch(Xr, jacobian=jacobian)
            return r.x, r.jacobian, np.array([st == "ok" for st in r.status])

        # the one float64 Newton (numeric/float_newton.py): batched, undamped, a jump > 0.25 refused
        nr = float_newton(rows, X, tol=tol, max_iter=max_iter, max_step=0.25)
        X, res, J = nr.x, nr.residual, nr.jacobian
        B = len(X)
        ok = nr.converged | (nr.active & (res <= FLOAT_TOL))  # iterations used up: accepted at FLOAT_TOL
        out = [None] * B
        idx = np.flatnonzero(ok)
        if idx.size == 0:
            return out
        r1 = fm.R1_batch(X[idx])
        for j, b in enumerate(idx):
            if r1.status[j] != "ok":
                continue
            ev = np.linalg.eigvals(J[b]).astype(complex)
            det = float(np.linalg.det(J[b]))
            stab, singular = classify(list(ev), det, FLOAT_CLASS_TOL)
            out[b] = {"x": X[b].copy(), "eigenvalues": ev, "abs_det": abs(det), "stability": stab,
                      "singular": bool(singular), "symmetric": bool(np.max(np.abs(r1.x[j] - X[b])) < 1e-9),
                      "residual": float(res[b]), "converged": bool(res[b] <= FLOAT_TOL)}
        return out


class _MpfrPoint:
    """MPFR fixed points at grid points (symmetric_candidates + find_fixed_point at ``dps``)."""

    def __init__(self, spec: SweepSpec):
        self.spec = spec

    def solve(self, values, warm, scan: bool = True, errors: list | None = None) -> list:
        from .fixed_point import SCAN_DPS, find_fixed_point, symmetric_candidates  # noqa: PLC0415
        from symfactor.symbolic.errors import NoConvergence  # noqa: PLC0415

        model, policy = self.spec.model_at(values), self.spec.policy_at(values)
        dps = self.spec.dps
        cands = []
        if scan:
            try:
                cands = [c[0] for c in symmetric_candidates(model, policy, dps=min(SCAN_DPS, dps))]
            except SymfactorError:
                cands = []
        found = []
        for guess in cands + [tuple(str(float(v)) for v in w) for w in warm]:
            g = np.array([float(v) for v in guess])
            if any(np.max(np.abs(g - f["x"])) < SAME_POINT for f in found):
                continue
            try:
                fp = find_fixed_point(model, policy, guess=guess, dps=dps)
            except NoConvergence:  # Newton from this start did not converge: no fixed point from it
                continue
            except SymfactorError as exc:  # it raised: an error, not "no fixed point"
                _record(errors, f"newton from {tuple(float(v) for v in guess)}", exc)
                continue
            x = np.array([float(v) for v in fp.x])
            if any(np.max(np.abs(x - f["x"])) < SAME_POINT for f in found):
                continue
            ev = np.array([complex(v) for v in fp.eigenvalues])
            found.append({"x": x, "eigenvalues": ev, "abs_det": float(abs(fp.det)), "stability": fp.stability,
                          "singular": bool(fp.singular), "symmetric": bool(fp.symmetric),
                          "residual": float(fp.residual), "converged": bool(fp.residual <= fp.tol)})
        return found


class _HybridPoint:
    """Fixed points of a HybridModel at grid points: the scan and Newton of
    :mod:`symfactor.numeric.hybrid_fixed_point` at ``dps`` (:func:`~symfactor.numeric.hybrid_fixed_point.scan`
    then :func:`~symfactor.numeric.hybrid_fixed_point.fixed_point_at`, as in ``fixed_points``), plus
    Newton warm-started at the neighbours' fixed points.

    A Newton start that does not converge (:class:`NoConvergence`) yields no fixed point; anything
    else that raises -- the model or map cannot be built at the grid point, the scan fails (e.g.
    its box is empty there), a Newton start raises -- is a solver error, appended to ``errors``
    (one line each) and counted in the atlas's ``n_errors``, never reported as "none found"."""

    def __init__(self, spec: "HybridSweepSpec"):
        self.spec = spec

    def solve(self, values, warm, scan: bool = True, errors: list | None = None) -> list:
        from symfactor.symbolic.errors import NoConvergence  # noqa: PLC0415

        from .hybrid_fixed_point import fixed_point_at  # noqa: PLC0415
        from .hybrid_fixed_point import scan as hybrid_scan  # noqa: PLC0415
        from .hybrid_map import HybridMap  # noqa: PLC0415

        spec = self.spec
        try:
            hmap = HybridMap(spec.model_at(values), spec.section, spec.dps)
        except SymfactorError as exc:
            _record(errors, "map", exc)
            return []
        cands = []
        if scan:
            info: dict = {}
            try:
                cands = hybrid_scan(hmap, points=spec.scan_points, report=info)
            except SymfactorError as exc:
                _record(errors, "scan", exc)
            if info.get("errors") and errors is not None:  # scan's Newton starts that raised
                errors += [f"scan newton start: {info['first_error']}"] * info["errors"]
        found = []
        for k, guess in enumerate(list(cands) + [tuple(repr(float(v)) for v in w) for w in warm]):
            g = np.array([float(v) for v in guess])
            near = WARM_SKIP if k >= len(cands) else SAME_POINT
            if any(np.max(np.abs(g - f["x"])) < near for f in found):
                continue
            try:
                fp = fixed_point_at(hmap, guess)
            except NoConvergence:  # Newton from this start did not converge: no fixed point from it
                continue
            except SymfactorError as exc:
                _record(errors, f"newton from {tuple(float(v) for v in guess)}", exc)
                continue
            x = np.array([float(v) for v in fp.x])
            if any(np.max(np.abs(x - f["x"])) < SAME_POINT for f in found):
                continue
            found.append({"x": x, "eigenvalues": np.array([complex(v) for v in fp.eigenvalues]),
                          "abs_det": float(abs(fp.det)), "stability": fp.stability, "singular": bool(fp.singular),
                          "symmetric": -1 if fp.symmetric is None else int(fp.symmetric),
                          "residual": float(fp.residual), "converged": True})
        return found


def _record(errors: list | None, where: str, exc: BaseException) -> None:
    """Append a solver error (as opposed to a search that found nothing) to ``errors``, one line."""
    if errors is not None:
        errors.append(f"{where}: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}")


_SOLVERS: dict = {}


def _solver(spec: SweepSpec):
    key = (repr(spec.to_dict()), spec.arith)
    if key not in _SOLVERS:
        _SOLVERS.clear()
        _SOLVERS[key] = spec.point_solver()
    return _SOLVERS[key]


def _empty_block(spec: SweepSpec, shape) -> dict:
    B, n = spec.max_branches, spec.n
    return {
        "x": np.full(shape + (B, n), np.nan),
        "eigenvalues": np.full(shape + (B, n), np.nan + 0j, dtype=complex),
        "abs_det": np.full(shape + (B,), np.nan),
        "stability": np.full(shape + (B,), "", dtype=_STR),
        "singular": np.zeros(shape + (B,), dtype=bool),
        "symmetric": np.full(shape + (B,), -1, dtype=np.int8),
        "residual": np.full(shape + (B,), np.nan),
        "converged": np.zeros(shape + (B,), dtype=bool),
        "n_fixed_points": np.zeros(shape, dtype=np.int16),
        "n_errors": np.zeros(shape, dtype=np.int16),
        "messages": [],
    }


def _neighbours(done: dict, local: tuple, step: int, shape=None) -> list:
    """Fixed points already computed one step away (``step`` -1: behind, +1: ahead) along each axis."""
    out = []
    for ax in reversed(range(len(local))):
        j = local[ax] + step
        if j < 0 or (shape is not None and j >= shape[ax]):
            continue
        out.extend(f["x"] for f in done.get(local[:ax] + (j,) + local[ax + 1:], []))
    return out


def _solve_block(spec: SweepSpec, slices) -> tuple[dict, int]:
    """All fixed points on the grid points of one chunk, walked in C order with warm starts."""
    shape = tuple(s.stop - s.start for s in slices)
    blk = _empty_block(spec, shape)
    solver = _solver(spec)
    done: dict = {}
    errors: dict = {}  # grid point -> solver-error messages
    order = list(np.ndindex(*shape))
    every = spec.scan_every
    for n, local in enumerate(order):  # forward: scan (every ``scan_every``-th point) + warm starts
        values = {a.name: a.exact(s.start + i) for a, s, i in zip(spec.axes, slices, local)}
        warm = _neighbours(done, local, -1)
        errors[local] = []
        done[local] = solver.solve(values, warm, scan=(every == 1 or n % every == 0 or not warm),
                                   errors=errors[local])
    if every > 1:  # backward: continue branches a later scan found back through the chunk
        for local in reversed(order):
            values = {a.name: a.exact(s.start + i) for a, s, i in zip(spec.axes, slices, local)}
            have = [f["x"] for f in done[local]]
            new = [w for w in _neighbours(done, local, +1, shape)
                   if not any(np.max(np.abs(w - h)) < WARM_SKIP for h in have)]
            if new:
                done[local] = done[local] + [f for f in solver.solve(values, new, scan=False, errors=errors[local])
                                             if not any(np.max(np.abs(f["x"] - h)) < SAME_POINT for h in have)]
    total = 0
    for local in order:
        pts = sorted(done[local], key=lambda f: (-round(float(f["x"][0]), 9), -float(f["x"][-1])))
        blk["n_fixed_points"][local] = len(pts)
        blk["n_errors"][local] = min(len(errors[local]), np.iinfo(np.int16).max)
        index = [s.start + i for s, i in zip(slices, local)]
        blk["messages"] += [{"index": index, "error": e} for e in errors[local]][: ERRORS_KEPT - len(blk["messages"])]
        total += len(pts)
        for b, f in enumerate(pts[: spec.max_branches]):
            for key in ("x", "eigenvalues", "abs_det", "stability", "singular", "symmetric", "residual",
                        "converged"):
                blk[key][local + (b,)] = f[key]
    return blk, total


# ============================================================================ the store
def _dataset(spec: SweepSpec, blk: dict, slices=None):
    import xarray as xr  # noqa: PLC0415

    gdims = [a.name for a in spec.axes]
    var = {
        "x": (gdims + ["branch", "coordinate"], blk["x"]),
        "eigenvalues": (gdims + ["branch", "eigen"], blk["eigenvalues"]),
        "abs_det": (gdims + ["branch"], blk["abs_det"]),
        "stability": (gdims + ["branch"], blk["stability"]),
        "singular": (gdims + ["branch"], blk["singular"]),
        "symmetric": (gdims + ["branch"], blk["symmetric"]),
        "residual": (gdims + ["branch"], blk["residual"]),
        "converged": (gdims + ["branch"], blk["converged"]),
        "n_fixed_points": (gdims, blk["n_fixed_points"]),
        "n_errors": (gdims, blk["n_errors"]),
    }
    return xr.Dataset(var)


def _attrs(spec: SweepSpec) -> dict:
    from importlib.metadata import PackageNotFoundError, version  # noqa: PLC0415

    try:
        ver = version("symfactor")
    except PackageNotFoundError:
        ver = "unknown"
    return spec.store_attrs(ver)


def _init_store(spec: SweepSpec, out: Path) -> None:
    """Create ``DIR/atlas.zarr`` (metadata and coordinates only; data chunks written by tasks)."""
    import dask.array as da  # noqa: PLC0415
    import xarray as xr  # noqa: PLC0415

    shape = spec.shape
    B, n = spec.max_branches, spec.n
    ch = spec.chunks
    gdims = [a.name for a in spec.axes]

    def lazy(extra, dtype, fill):
        return da.full(shape + extra, fill, dtype=dtype, chunks=ch + extra)

    ds = xr.Dataset({
        "x": (gdims + ["branch", "coordinate"], lazy((B, n), float, np.nan)),
        "eigenvalues": (gdims + ["branch", "eigen"], lazy((B, n), complex, np.nan)),
        "abs_det": (gdims + ["branch"], lazy((B,), float, np.nan)),
        "stability": (gdims + ["branch"], lazy((B,), _STR, "")),
        "singular": (gdims + ["branch"], lazy((B,), bool, False)),
        "symmetric": (gdims + ["branch"], lazy((B,), np.int8, -1),
                      {"flag_values": list(SYMMETRIC_FLAGS), "flag_meanings": " ".join(SYMMETRIC_FLAGS.values()),
                       "description": "1 symmetric, 0 tested and not symmetric, -1 not tested (the section "
                                      "declares no symmetry test, or no fixed point in this branch slot)"}),
        "residual": (gdims + ["branch"], lazy((B,), float, np.nan)),
        "converged": (gdims + ["branch"], lazy((B,), bool, False)),
        "n_fixed_points": (gdims, lazy((), np.int16, 0)),
        "n_errors": (gdims, lazy((), np.int16, 0),
                     {"description": "solver errors at the grid point (raised, not 'no fixed point found'); "
                                     "the chunk markers chunks/*.json keep the first messages"}),
    }, coords={**{a.name: a.values for a in spec.axes}, "branch": np.arange(B),
               "coordinate": list(spec.coordinates), "eigen": np.arange(n)}, attrs=_attrs(spec))
    tmp = out / (ATLAS + ".init")
    if tmp.exists():
        shutil.rmtree(tmp)
    ds.to_zarr(tmp, mode="w", compute=False, zarr_format=2, consolidated=True)
    os.replace(tmp, out / ATLAS)


def compute_chunk(spec: SweepSpec, cid) -> dict:
    """Compute one chunk and write it into ``spec.out``: region write, then the done-marker.

    Returns ``{"chunk", "points", "fixed_points", "skipped", "seconds"}`` (small: the data go to
    the store, not back to the client).  A chunk whose marker exists is skipped.
    """
    out = Path(spec.out)
    mk = _marker(out, cid)
    if mk.exists():
        info = json.loads(mk.read_text())
        info["skipped"] = True
        return info
    t0 = time.perf_counter()
    log = out / MARKERS / f"{_chunk_name(cid)}.started.{os.getpid()}"
    _write_atomic(log, b"")
    slices = _chunk_slices(spec, cid)
    blk, total = _solve_block(spec, slices)
    ds = _dataset(spec, blk)
    region = {a.name: s for a, s in zip(spec.axes, slices)}
    ds.to_zarr(out / ATLAS, region=region, zarr_format=2, consolidated=False)
    info = {"chunk": list(cid), "points": int(np.prod([s.stop - s.start for s in slices])),
            "fixed_points": int(total), "errors": int(blk["n_errors"].sum()), "error_examples": blk["messages"],
            "seconds": time.perf_counter() - t0, "pid": os.getpid()}
    _write_atomic(mk, json.dumps(info).encode())
    info["skipped"] = False
    return info


# ============================================================================ driver
def _prepare(spec: SweepSpec, out: Path) -> None:
    """Create or validate ``DIR`` for this spec (never reuse a directory of another sweep)."""
    out.mkdir(parents=True, exist_ok=True)
    spec_file = out / SPEC
    want = spec.to_dict()
    if spec_file.exists():
        try:
            have = json.loads(spec_file.read_text())
        except (OSError, ValueError):
            have = None
        if have != want:
            raise InvalidParameter("--out", str(out), "a new directory, or the directory of this same sweep to "
                                   "resume (it holds a different sweep; sweep.json differs)")
        if (out / ATLAS).exists():
            _check_schema(out)
            return
    elif (out / ATLAS).exists() or (out / MARKERS).exists():
        raise InvalidParameter("--out", str(out), "a new directory, or one made by symfactor sweep (it has an "
                               "atlas.zarr but no sweep.json)")
    _init_store(spec, out)
    _write_atomic(spec_file, json.dumps(want, indent=2).encode())


def _check_schema(out: Path) -> None:
    """Refuse to resume an atlas of the older layout (``symmetric`` bool, no ``n_errors``): its chunks
    would be written with the tri-state int8 flag cast to bool (-1, "not tested", as True)."""
    import zarr  # noqa: PLC0415

    try:
        group = zarr.open_group(str(out / ATLAS), mode="r")
        ok = "n_errors" in group and group["symmetric"].dtype == np.int8
    except Exception:  # noqa: BLE001 -- a store zarr cannot read is refused the same way
        ok = False
    if not ok:
        raise InvalidParameter("--out", str(out), "a new directory: its atlas.zarr has an older layout (symmetric "
                               "as bool, no n_errors) that this version cannot resume")


def run_sweep(spec: SweepSpec, *, client=None, workers=None, scheduler=None, progress=False, max_in_flight=None,
              processes=True) -> dict:
    """Compute all unfinished chunks of ``spec`` into ``spec.out`` on a dask.distributed cluster.

    Parameters
    ----------
    client : dask.distributed.Client, optional
        Use this client.  Otherwise ``scheduler`` (address of an existing cluster) or a
        LocalCluster with ``workers`` single-threaded workers (default: the number of cores).
    progress : bool
        Show a rich progress bar on stderr (chunks done, fixed points found, ETA).

    Returns
    -------
    dict  ``{"chunks", "computed", "skipped", "fixed_points", "seconds"}``
    """
    from dask.distributed import Client, LocalCluster, as_completed  # noqa: PLC0415

    out = Path(spec.out)
    _prepare(spec, out)
    todo = [c for c in chunk_ids(spec) if not _marker(out, c).exists()]
    n_all = len(chunk_ids(spec))
    stats = {"chunks": n_all, "computed": 0, "skipped": n_all - len(todo), "fixed_points": 0, "errors": 0,
             "seconds": 0.0}
    for c in chunk_ids(spec):
        mk = _marker(out, c)
        if mk.exists():
            done = json.loads(mk.read_text())
            stats["fixed_points"] += done["fixed_points"]
            stats["errors"] += done.get("errors", 0)
    if not todo:
        return stats
    own = []
    t0 = time.perf_counter()
    try:
        if client is None:
            if scheduler is not None:
                try:
                    client = Client(scheduler, timeout="10s")
                except (OSError, TimeoutError, ValueError) as exc:
                    raise InvalidParameter("--scheduler", scheduler, f"the address of a running dask scheduler "
                                           f"(tcp://HOST:PORT); could not connect: {exc}") from None
                own.append(client)
            else:
                nw = (os.cpu_count() or 1) if workers is None else workers
                cluster = LocalCluster(n_workers=nw, threads_per_worker=1, processes=processes,
                                       dashboard_address=None, silence_logs=40)
                own.append(cluster)
                client = Client(cluster)
                own.insert(0, client)
        nthreads = max(1, sum(client.nthreads().values()) or 1)
        window = max_in_flight or 2 * nthreads + 2
        pending = list(todo)
        ac = as_completed()

        def submit_next():
            if pending:
                c = pending.pop(0)
                ac.add(client.submit(compute_chunk, spec, c, key=f"symfactor-chunk-{_chunk_name(c)}-{id(spec)}",
                                     pure=False, retries=2))

        for _ in range(min(window, len(pending))):
            submit_next()
        bar = _Progress(n_all, stats["skipped"], stats["fixed_points"]) if progress else None
        try:
            for fut in ac:
                try:
                    info = fut.result()
                except SymfactorError:
                    raise
                except Exception as exc:  # a task failed on every retry: one line, with the chunk
                    raise SweepFailed(str(fut.key), exc) from exc
                fut.release()
                stats["computed" if not info.get("skipped") else "skipped"] += 1
                if not info.get("skipped"):
                    stats["fixed_points"] += info["fixed_points"]
                    stats["errors"] += info.get("errors", 0)
                if bar:
                    bar.advance(info["fixed_points"] if not info.get("skipped") else 0)
                submit_next()
        finally:
            if bar:
                bar.close()
    finally:
        for obj in own:
            obj.close()
    stats["seconds"] = time.perf_counter() - t0
    return stats


class SweepFailed(SymfactorError, RuntimeError):
    """A chunk task failed on every retry (the message names the task and the error)."""

    def __init__(self, key: str, exc: BaseException):
        self.key = key
        self.error = exc
        super().__init__(f"sweep task {key} failed: {type(exc).__name__}: {exc}")


class _Progress:
    """rich progress bar on stderr: chunks done / total, fixed points found, ETA."""

    def __init__(self, total, done, found):
        from rich.console import Console  # noqa: PLC0415
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn  # noqa: PLC0415

        self.found = found
        self.p = Progress(TextColumn("chunks"), BarColumn(), MofNCompleteColumn(),
                          TextColumn("{task.fields[found]} fixed points"), TextColumn("ETA"), TimeRemainingColumn(),
                          console=Console(stderr=True), transient=False)
        self.p.start()
        self.task = self.p.add_task("sweep", total=total, completed=done, found=found)

    def advance(self, found):
        self.found += found
        self.p.update(self.task, advance=1, found=self.found)

    def close(self):
        self.p.stop()


def open_atlas(out):
    """Open ``DIR/atlas.zarr`` (lazily) as an :class:`xarray.Dataset`."""
    import xarray as xr  # noqa: PLC0415

    path = Path(out) / ATLAS
    if not path.exists():
        raise InvalidParameter("atlas", str(out), f"a directory holding {ATLAS} (made by symfactor sweep)")
    try:
        ds = xr.open_zarr(path, consolidated=True)
    except Exception as exc:  # noqa: BLE001 -- zarr/xarray raise many types for a corrupt store
        raise InvalidParameter("atlas", str(out), f"a directory holding a readable {ATLAS} made by symfactor sweep "
                               f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})") from None
    missing = [v for v in ("n_fixed_points", "stability", "converged", "abs_det") if v not in ds.variables]
    if missing:
        raise InvalidParameter("atlas", str(out), f"an {ATLAS} made by symfactor sweep (no variables {missing})")
    return ds


def sweep(model, policy: Policy | None, grid, *, arith: str | None = None, dps: int = 30, chunks=None,
          max_branches: int = 6, out=None, workers=None, scheduler=None, client=None, progress: bool = False,
          processes: bool = True, scan_every: int = 1, section: str | None = None, source: str | None = None):
    """Stability atlas of ``model`` and ``policy`` over ``grid`` (issue 11).

    Parameters
    ----------
    model : SlipModel, HybridModel or str
        A SLIP model, or any HybridModel: a built-in one (``lls``), a model file path, or a
        HybridModel object (e.g. built in Python: pickled by value to the workers; with
        ``source=PATH`` naming its model file the workers rebuild it from there instead).
    policy : Policy or None
        SLIP: parameters not on the grid must have values (``policy.params``).  HybridModel:
        ``None`` (a model's control law is part of the model).
    section : str, optional
        HybridModel: the section (default the model's first).
    grid : list of GridAxis or ``"NAME=START:STOP:N"`` strings, or dict ``NAME -> (START, STOP, N)``
    arith : {"float64", "mpfr"}, optional
        Default ``float64`` for a SLIP model, ``mpfr`` (the only one) for a HybridModel.
    dps : int
        MPFR working precision (``arith="mpfr"``); recorded in the attrs.
    chunks : int or tuple, optional
        Chunk lengths along the grid axes.
    max_branches : int
        Length of the ``branch`` dimension.
    scan_every : int
        Run the structural scan at every ``scan_every``-th grid point of a chunk (C order) and
        wherever no neighbour is known; elsewhere only warm-started Newton from the neighbours,
        followed by a backward pass that continues branches found by a later scan.  ``1`` (the
        default) scans everywhere: the most complete, the slowest.
    out : path, optional
        Directory for ``atlas.zarr`` (resumable); without it a temporary directory is used and
        the dataset is loaded into memory.
    workers, scheduler, client, processes
        Engine; see :func:`run_sweep`.

    Returns
    -------
    xarray.Dataset
        Dims ``(*grid, branch, coordinate, eigen)``; variables ``x``, ``eigenvalues``,
        ``abs_det``, ``stability`` (eigenvalue class), ``singular`` (``|det| <= tol``),
        ``symmetric`` (int8: 1, 0, -1 = not tested; :data:`SYMMETRIC_FLAGS`), ``residual``,
        ``converged``, ``n_fixed_points``, ``n_errors`` (solver errors per grid point); attrs ``model``, ``policy``, ``fixed_params``, ``dps``,
        ``arith``, ``version``.  Lazy (dask) when ``out`` is given.

    Examples
    --------
    >>> from symfactor.symbolic.models import slip2d
    >>> from symfactor.symbolic.policy import rhex
    >>> import sympy as sp
    >>> ds = sweep(slip2d(), rhex(14, None, sp.pi), ["k=0.5:1.5:3"], workers=1)  # doctest: +SKIP
    """
    tmp = None
    if out is None:
        tmp = tempfile.mkdtemp(prefix="symfactor-atlas-")
        out = tmp
    spec = sweep_spec(model, policy, grid, arith=arith, dps=dps, chunks=chunks, max_branches=max_branches,
                      out=str(Path(out).resolve()), scan_every=scan_every, section=section, source=source)
    try:
        run_sweep(spec, client=client, workers=workers, scheduler=scheduler, progress=progress, processes=processes)
        ds = open_atlas(out)
        if tmp is not None:
            ds = ds.load()
        return ds
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
