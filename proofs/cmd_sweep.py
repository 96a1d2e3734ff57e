"""``symfactor sweep`` and ``symfactor atlas plot``: stability atlases from the command line (issue 11).

::

    symfactor sweep --model M [--policy P] --grid NAME=START:STOP:N [--grid ...] [--param ...]
        [--arith float64|mpfr] [--dps N] [--workers N | --scheduler tcp://HOST:PORT]
        [--chunks N[,N...]] [--max-branches N] [--scan-every N] [--no-refine | --refine-axis NAME] [--no-plot] [--progress/--no-progress] [--force] --out DIR
    -> DIR/atlas.zarr, DIR/bifurcations.json, DIR/stability.png, DIR/stability.pdf

    symfactor atlas plot DIR [--force]

``--model`` is slip2d/slip3d (``--policy`` required) or any HybridModel: a built-in (``lls``) or a
model file PATH; its parameters go through ``--param`` and ``--grid``, the engine is
:mod:`symfactor.numeric.hybrid_fixed_point` (``--arith mpfr``) and the ``coordinate`` dimension
is named by the section's coordinates.

Rerunning ``sweep`` with the same options and ``--out`` resumes (finished chunks are skipped; when
no chunk was left, the bifurcations of the earlier run with the same refinement options are kept);
a directory of another sweep is refused (exit 2).  Every option, the ``--scheduler`` address
form and its connection are checked before ``--out`` is created.  A non-empty ``--out`` that is not
a sweep directory (``sweep.json`` with ``atlas.zarr`` and ``chunks/``) holding only files symfactor
wrote (its output manifest, :mod:`symfactor.proofs.output`) is refused (exit 2) unless
``--force``; ``bifurcations.json`` and the figures are written through ``OutputDir``, and
``atlas plot`` refuses to replace a ``stability.png``/``.pdf`` symfactor did not write.
"""

from __future__ import annotations

import functools
import json
import os
import re
import sys
from pathlib import Path

from symfactor.numeric.bifurcation import BIFURCATIONS, bifurcations
from symfactor.numeric.sweep import ATLAS, MARKERS, SPEC, HybridSweepSpec, SweepSpec, parse_grid, run_sweep
from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.expressions import parse_params
from symfactor.symbolic.models import BUILTIN_NAMES, SlipModel
from symfactor.symbolic.models.hybrid import HybridModel
from symfactor.symbolic.policy import Policy

from .atlas_plot import plot_atlas
from .cli_common import DPS_RANGE, add_model_options, add_policy_options, check_count, check_dps, model_from_args
from .cmd_hybrid import by_kind, load_model, refuse_slip_options
from .output import OutputDir

__all__ = ["add_parser", "run_sweep_command", "run_atlas_plot"]


def _policy(args, grid_names) -> Policy:
    """The policy with grid parameters left free (placeholder values dropped by SweepSpec)."""
    params = parse_params(args.param or [])
    free = {g: 0 for g in grid_names if g not in params}
    pol = Policy.from_string(args.policy, {**params, **free}, args.active_after)
    used = {s.name for s in pol.parameter_symbols}
    return Policy(pol.expr, {k: v for k, v in pol.params.items() if k in used}, pol.active_after, pol.name)


def _check_out(path, force: bool) -> Path:
    """``--out`` checked without creating it: missing, empty, or a sweep directory symfactor made.

    A sweep directory is recognised by its ``sweep.json`` (then ``atlas.zarr`` and ``chunks/`` are
    the sweep's own); every other entry must be listed, unchanged, in symfactor's output manifest
    (``bifurcations.json`` and the figures are written through OutputDir).  Which sweep it holds
    is checked later against ``sweep.json`` (a different sweep is refused, exit 2).
    """
    od = OutputDir(path)
    OutputDir(path, force=True).check()  # only: a directory, writable, or creatable (foreign files: below)
    out = Path(path)
    if out.is_dir() and not force:
        foreign = od.foreign_files()
        if (out / SPEC).is_file():
            foreign = [f for f in foreign if f not in (SPEC, ATLAS, MARKERS)]
        if foreign:
            shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
            raise InvalidParameter("--out", str(path), f"a new or empty directory, or one symfactor sweep made (found "
                                   f"{len(foreign)} file(s) it did not write: {shown}); choose another --out or "
                                   "pass --force")
    return out


_SCHEDULER = re.compile(r"^tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.\-]+):(\d{1,5})$")


def _check_scheduler(addr: str) -> None:
    """``--scheduler`` must be ``tcp://HOST:PORT`` (PORT 1..65535)."""
    m = _SCHEDULER.match(addr or "")
    if m is None or not 0 < int(m.group(2)) < 65536:
        raise InvalidParameter("--scheduler", addr, "a dask scheduler address tcp://HOST:PORT")


def _out_dir(path) -> Path:
    """``--out``: created if missing (after :func:`_check_out` and the engine checks)."""
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InvalidParameter("--out", str(path), f"a directory that can be created ({exc.strerror or exc})") from None
    if not out.is_dir() or not os.access(out, os.W_OK):
        raise InvalidParameter("--out", str(path), "a writable directory")
    return out


def _previous_bifurcations(out: Path, options: dict):
    """``bifurcations.json`` of an earlier run over the same, unchanged atlas with the same options."""
    try:
        obj = json.loads((out / BIFURCATIONS).read_text())
    except (OSError, ValueError):
        return None
    return obj if isinstance(obj, dict) and obj.get("options") == options else None


def _chunks(text, n_axes):
    if text is None:
        return None
    try:
        vals = [int(v) for v in text.split(",")]
    except ValueError:
        raise InvalidParameter("--chunks", text, "N or N,N,... positive integers") from None
    if len(vals) == 1:
        vals = vals * n_axes
    if len(vals) != n_axes or any(v < 1 for v in vals):
        raise InvalidParameter("--chunks", text, f"one positive length, or {n_axes} comma-separated")
    return tuple(vals)


def _slip_model(args) -> SlipModel:
    """The SlipModel of ``--model slip2d|slip3d`` and the SLIP options (``--policy`` required)."""
    if args.policy is None:
        raise InvalidParameter("--policy", None, f"a leg-angle policy for --model {args.model} (e.g. --policy "
                               "'pi/2 - k*t')")
    return model_from_args(args)


def _hybrid_model(args) -> HybridModel:
    """The HybridModel of ``--model lls|PATH``: ``--param`` sets its fixed parameters, SLIP options refused."""
    refuse_slip_options(args)
    if args.active_after != "liftoff":
        raise InvalidParameter("--active-after", args.active_after, f"nothing for --model {args.model} (a SLIP option)")
    return load_model(args.model, args.param)


def _model(args):
    """The model of ``--model``: its kind's loader (:func:`~.cmd_hybrid.by_kind`); from the model on,
    :func:`_spec` dispatches on its type."""
    return by_kind(args, slip=_slip_model, hybrid=_hybrid_model)(args)


@functools.singledispatch
def _spec(model, args, grid, dps, out):
    """The sweep specification of the loaded ``--model``: one builder registered per model kind."""
    raise InvalidParameter("--model", args.model, "slip2d, slip3d, a built-in HybridModel or a model file PATH")


@_spec.register(SlipModel)
def _slip_spec(model: SlipModel, args, grid, dps, out) -> SweepSpec:
    """The :class:`SweepSpec` of a SLIP: ``--policy`` with the grid parameters left free, float64 default."""
    policy = _policy(args, [g.name for g in grid])
    return SweepSpec.build(model, policy, grid, arith=args.arith or "float64", dps=dps,
                           chunks=_chunks(args.chunks, len(grid)), max_branches=args.max_branches,
                           out=str(out.resolve()), scan_every=args.scan_every)


@_spec.register(HybridModel)
def _hybrid_spec(model: HybridModel, args, grid, dps, out) -> HybridSweepSpec:
    """The :class:`HybridSweepSpec` of ``--model lls|PATH`` (its ``source`` the name or the resolved path)."""
    source = args.model if args.model in BUILTIN_NAMES else str(Path(args.model).resolve())
    given = {item.split("=", 1)[0].strip() for item in args.param or []}
    for g in grid:
        if g.name in given:
            raise InvalidParameter("--param", g.name, "a parameter not on the grid (it is swept by --grid)")
    return HybridSweepSpec.build(model, grid, source=source, arith=args.arith or "mpfr", dps=dps,
                                 chunks=_chunks(args.chunks, len(grid)), max_branches=args.max_branches,
                                 out=str(out.resolve()), scan_every=args.scan_every, scan_points=args.scan_points)


def run_sweep_command(args) -> int:
    grid = [parse_grid(g) for g in args.grid]
    names = [g.name for g in grid]
    for a in args.refine_axis or []:
        if a not in names:
            raise InvalidParameter("--refine-axis", a, f"a grid parameter {names}")
    dps = check_dps(args.dps)
    if args.workers is not None:
        check_count(args.workers, "--workers", 1, 1024)
    check_count(args.max_branches, "--max-branches", 1, 64)
    check_count(args.scan_every, "--scan-every", 1, 10**6)
    check_count(args.scan_points, "--scan-points", 3, 12)
    if args.scheduler is not None:
        _check_scheduler(args.scheduler)
    out = _check_out(args.out, args.force)
    spec = _spec(_model(args), args, grid, dps, out)
    from dask.distributed import Client, LocalCluster  # noqa: PLC0415

    if args.scheduler:
        try:
            client = Client(args.scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InvalidParameter("--scheduler", args.scheduler,
                                   f"the address of a running dask scheduler (tcp://HOST:PORT): {exc}") from None
        cluster = None
    else:
        cluster = LocalCluster(n_workers=args.workers or os.cpu_count() or 1, threads_per_worker=1,
                               dashboard_address=None, silence_logs=40)
        client = Client(cluster)
    try:
        _out_dir(args.out)
        progress = sys.stderr.isatty() if args.progress is None else args.progress
        stats = run_sweep(spec, client=client, progress=progress)
        options = {"refine": not args.no_refine, "refine_axes": args.refine_axis}
        obj = _previous_bifurcations(out, options) if stats["computed"] == 0 else None
        if obj is None:
            obj = bifurcations(spec, client=client, refine_all=not args.no_refine, refine_axes=args.refine_axis)
            obj["options"] = options
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    with OutputDir(out, force=True, command="sweep", prune=False) as od:  # --out checked by _check_out
        od.write_text(BIFURCATIONS, json.dumps(obj, indent=2) + "\n")
    path = od.final(BIFURCATIONS)
    figs = [] if args.no_plot else plot_atlas(out, force=args.force)
    print(f"atlas      {out / 'atlas.zarr'}  ({stats['chunks']} chunks: {stats['computed']} computed, "
          f"{stats['skipped']} already done; {stats['fixed_points']} fixed points; {stats['seconds']:.1f} s)")
    if stats.get("errors"):
        print(f"  {stats['errors']} solver errors (raised, not counted as 'no fixed point'; n_errors per grid point "
              f"in the atlas, first messages in {out / 'chunks'}/*.json)")
    counts = ", ".join(f"{k} {v}" for k, v in obj["summary"]["counts"].items())
    print(f"bifurcations {path}  ({counts}; {obj['summary']['refined']} refined to {obj['dps']} digits)")
    s = obj["summary"]
    if s["counts"]["abs-det-one"]:
        print(f"  |det| = 1 crossings: {s['abs_det_one_with_eigenvalue_boundary']} on the eigenvalue boundary, "
              f"{s['abs_det_one_without_eigenvalue_boundary']} off it (|det| < 1 does not imply stability there)")
    for f in figs:
        print(f"figure     {f}")
    return 0


def run_atlas_plot(args) -> int:
    for f in plot_atlas(args.dir, force=args.force):
        print(f"figure     {f}")
    return 0


def add_parser(subparsers) -> None:
    """Add the ``sweep`` and ``atlas`` subcommands."""
    sw = subparsers.add_parser("sweep", help="stability atlas over a parameter grid (Zarr, bifurcations, figure)")
    add_model_options(sw)
    sw.set_defaults(model="slip2d")
    for a in sw._actions:
        if a.dest == "model":
            a.help = ("slip2d (default), slip3d (--policy required), or any HybridModel: a built-in (symfactor "
                      "models, e.g. lls) or a model file PATH (.toml/.py; parameters via --param and --grid)")
    add_policy_options(sw, required=False)
    sw.add_argument("--grid", action="append", required=True, metavar="NAME=START:STOP:N",
                    help="grid parameter (policy or model parameter); repeatable")
    sw.add_argument("--arith", choices=["float64", "mpfr"], default=None,
                    help="fixed-point arithmetic (default float64 for SLIP; a HybridModel runs in mpfr only)")
    sw.add_argument("--scan-points", type=int, default=9, metavar="N",
                    help="HybridModel: scan grid points per section coordinate (3..12, default 9)")
    sw.add_argument("--dps", type=int, default=30, help=f"MPFR digits (mpfr sweep, bifurcation refinement) ({DPS_RANGE[0]}..{DPS_RANGE[1]} digits on the command line)")
    eng = sw.add_mutually_exclusive_group()
    eng.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: the cores)")
    eng.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="existing dask scheduler")
    sw.add_argument("--chunks", default=None, metavar="N[,N...]", help="chunk lengths along the grid axes")
    sw.add_argument("--max-branches", type=int, default=6, help="fixed points stored per grid point (default 6)")
    sw.add_argument("--scan-every", type=int, default=1, metavar="N",
                    help="structural scan at every N-th grid point of a chunk, warm-started Newton elsewhere "
                         "(default 1: scan everywhere)")
    sw.add_argument("--no-refine", action="store_true", help="detect bifurcations but do not refine them in MPFR")
    sw.add_argument("--refine-axis", action="append", default=None, metavar="NAME",
                    help="refine only the crossings found along this grid parameter (repeatable; default all)")
    sw.add_argument("--no-plot", action="store_true", help="do not draw the stability diagram")
    sw.add_argument("--progress", action="store_true", default=None,
                    help="progress bar on stderr (default: when stderr is a terminal)")
    sw.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    sw.add_argument("--out", required=True, help="output directory (resumable)")
    sw.add_argument("--force", action="store_true",
                    help="write into --out even if it holds files symfactor did not write (replacing "
                         "bifurcations.json and the figures)")
    sw.set_defaults(run=run_sweep_command)

    at = subparsers.add_parser("atlas", help="atlas tools: 'atlas plot DIR' redraws the stability diagram")
    sub = at.add_subparsers(dest="atlas_command", required=True, parser_class=type(at))
    pl = sub.add_parser("plot", help="redraw DIR/stability.png and .pdf from DIR/atlas.zarr")
    pl.add_argument("dir", help="directory made by symfactor sweep")
    pl.add_argument("--force", action="store_true",
                    help="replace stability.png/.pdf even if symfactor did not write them")
    pl.set_defaults(run=run_atlas_plot)

