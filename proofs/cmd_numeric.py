"""``symfactor fixed-point`` and ``symfactor orbit``: the numeric engine from the command line.

Contract (issue 3, extended by issue 8)::

    symfactor fixed-point --model {slip2d,slip3d} (--policy EXPR | --angle-of-attack A --from vertical|horizontal)
        [--param NAME=VALUE ...] [--active-after liftoff|apex] [--E0 X] [--gamma X] [--I X]
        [--potential EXPR] [--guess a,b[,c,d]] [--all] [--scan-points N] [--refine D] [--dps N]
        [--units si --mass M --stiffness K --leg-length L [--gravity G] (--energy J | --apex-height H --speed V)]
        --json
    -> {"x", "coordinates", "residual", "iterations", "eigenvalues": [["re","im"],...], "det",
        "stability", "singular", "symmetric", "symmetry_residual", "dps", "apex": {"height", "forward_speed"}
        [, "si": {"apex_height_m", "forward_speed_m_s", "gamma", "E0", ...}]}
       (with --all: a JSON array of such objects, one per symmetric fixed point the scan finds)

    symfactor orbit ... --x0 a,b[,c,d] --strides N [--dps N] [SI options as above] (--json | --jsonl)
    -> {"points": [[...], ...], "status": "ok"|"fell", "message": "..."
        [, "points_si": [[z_m, zd_m_s], ...], "si": {...}]}
       (--jsonl: one line {"stride": k, "x": [...][, "x_si": [...]]} per point as it is computed,
        then {"status", "message", "strides"})

``stability`` is the eigenvalue class (``asymptotically stable`` / ``neutral`` / ``unstable``);
``singular`` (``det D R = 0``) is its own key.  Numbers are decimal strings at the working precision
(``mpmath.nstr(v, dps)``).  Every failure is a :class:`~symfactor.symbolic.errors.SymfactorError`
(exit status 2, one line).  The SI conversion itself lives in :mod:`symfactor.symbolic.units`.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import sys

import mpmath
import sympy as sp

from symfactor.numeric.fixed_point import (MAX_ITER_MAX, POINTS_MAX, POINTS_MIN, REFINE_MAX, find_fixed_point,
                                           find_fixed_points)
from symfactor.numeric.orbit import MAX_STRIDES, iter_orbit
from symfactor.numeric.precision import CONVERSION_GUARD_DIGITS
from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models import BUILTIN_DEFAULTS
from symfactor.symbolic.units import STANDARD_GRAVITY, SlipUnits, attack_angle_policy_angle

from .cli_common import (DPS_RANGE, add_model_options, add_policy_options, check_count, check_dps, emit_json, model_from_args,
                         parse_vector, policy_from_args)

__all__ = ["add_parser", "run_fixed_point", "run_orbit", "fixed_point_json", "orbit_json", "MAX_STRIDES"]

_SI_OPTIONS = ("mass", "stiffness", "leg_length", "gravity", "energy", "apex_height", "speed")


def _num(v, dps: int) -> str:
    return mpmath.nstr(v, dps)


def fixed_point_json(fp, units: SlipUnits | None = None, E0=None) -> dict:
    """The JSON object of the ``fixed-point`` contract (:meth:`FixedPoint.to_dict`, plus ``si``)."""
    obj = fp.to_dict()
    if units is not None:
        obj["si"] = si_json(fp, units, E0)
    return obj


def si_json(fp, units: SlipUnits, E0) -> dict:
    """The ``si`` object: the gait's apex in SI units and the dimensionless constants used."""
    d = fp.dps
    g = d + CONVERSION_GUARD_DIGITS
    with mpmath.workdps(g):
        apex = {"apex_height_m": None, "forward_speed_m_s": None} if fp.apex is None else {
            "apex_height_m": _num(units.length_si(fp.apex[0]), d), "forward_speed_m_s": _num(units.speed_si(fp.apex[1]), d)}
        z = fp.x[0]
        zd = fp.x[list(fp.coordinates).index("zd")]
        touchdown = {"height_m": _num(units.length_si(z), d), "vertical_speed_m_s": _num(units.speed_si(zd), d)}
        return {**apex, "gamma": sp.sstr(units.gamma), "E0": sp.sstr(E0),
                "gamma_decimal": _num(mpmath.mpf(str(sp.N(units.gamma, g))), d),
                "E0_decimal": _num(mpmath.mpf(str(sp.N(E0, g))), d),
                "touchdown": touchdown, "energy_J": _num(units.energy_si(mpmath.mpf(str(sp.N(E0, g)))), d),
                "units": units.to_dict()}


def orbit_json(orb) -> dict:
    """The JSON object of the ``orbit`` contract for an :class:`Orbit` (:meth:`Orbit.to_dict`)."""
    return orb.to_dict()


def _dps(args) -> int:
    return check_dps(args.dps)


# ----------------------------------------------------------------------------- SI and angle-of-attack plumbing
def _si_setup(args):
    """Apply ``--units si`` (sets ``args.E0``/``args.gamma``) and ``--angle-of-attack`` (sets the policy).

    Returns ``(units or None, E0 or None)``.
    """
    given = [o for o in _SI_OPTIONS if getattr(args, o, None) is not None]
    units = E0 = None
    if args.units == "si":
        # SI inputs give E0 and gamma; a model with further constants (slip3d: I and the pitch's) has them
        # in model units only
        others = sorted(set(BUILTIN_DEFAULTS.get(args.model, {"(not a SLIP)": 0})) - {"E0", "gamma"})
        if others:
            raise InvalidParameter("--units", "si", f"--model slip2d with --units si (the SLIP; {args.model}'s "
                                   f"constants {', '.join(others)} are given in model units)")
        for opt in ("E0", "gamma"):
            if getattr(args, opt) is not None:
                raise InvalidParameter(f"--{opt}", getattr(args, opt),
                                       "no --E0/--gamma with --units si (they are computed from the SI inputs)")
        missing = [o for o in ("mass", "stiffness", "leg_length") if getattr(args, o) is None]
        if missing:
            raise InvalidParameter("--" + missing[0].replace("_", "-"), None, "a value with --units si (SI units)")
        units = SlipUnits.from_user(args.mass, args.stiffness, args.leg_length, args.gravity)
        apex = (args.apex_height, args.speed)
        if args.energy is not None and any(v is not None for v in apex):
            raise InvalidParameter("--energy", args.energy, "either --energy or --apex-height with --speed, not both")
        if args.energy is not None:
            E0 = units.E0_from_energy(args.energy)
        elif all(v is not None for v in apex):
            E0 = units.E0_from_apex(*apex)
        else:
            which = "--apex-height" if args.apex_height is None else "--speed"
            raise InvalidParameter(which, None, "the gait's energy as --energy J or as --apex-height H with --speed V")
        args.E0, args.gamma = E0, units.gamma
    elif given:
        o = given[0]
        raise InvalidParameter("--" + o.replace("_", "-"), getattr(args, o), "--units si to give SI quantities")
    aoa = getattr(args, "angle_of_attack", None)
    if aoa is not None:
        if args.policy is not None:
            raise InvalidParameter("--angle-of-attack", aoa, "either --policy or --angle-of-attack, not both")
        phi = attack_angle_policy_angle(aoa, args.aoa_from)
        args.policy = sp.sstr(phi)
        args.active_after = "apex"
    elif args.policy is None:
        raise InvalidParameter("--policy", None, "a leg-angle policy (or --angle-of-attack A for the constant angle (44))")
    return units, E0


def _model(args, units: SlipUnits | None, E0):
    """``model_from_args``; with ``--units si`` a refused E0/gamma is reported against the SI inputs."""
    try:
        return model_from_args(args)
    except InvalidParameter as exc:
        if units is None or exc.name.lstrip("-") not in ("E0", "gamma"):
            raise
        if exc.name.lstrip("-") == "gamma":
            src, val = "--stiffness", f"gamma = k l0/(m g) = {sp.sstr(units.gamma)}"
        else:
            src = "--energy" if args.energy is not None else "--apex-height/--speed"
            val = f"E0 = E/(m g l0) = {sp.sstr(E0)}"
        raise InvalidParameter(src, val, f"SI inputs whose dimensionless {exc.name.lstrip('-')} satisfies: "
                               f"{exc.expected}") from None


def _print_si(units: SlipUnits, E0, dps: int) -> None:
    def n(v):
        return mpmath.nstr(mpmath.mpf(str(sp.N(v, dps + CONVERSION_GUARD_DIGITS))), 10)

    print("SI -> model (lengths / l0, time / sqrt(l0/g), energy / (m g l0), potential zero at the ground)")
    print(f"  gamma = k l0 / (m g)   = {sp.sstr(units.gamma)} = {n(units.gamma)}")
    print(f"  E0    = E / (m g l0)   = {sp.sstr(E0)} = {n(E0)}  (E = {n(E0 * units.energy_unit)} J)")
    print(f"  time unit sqrt(l0/g) = {n(units.time_unit)} s, speed unit sqrt(g l0) = {n(units.speed_unit)} m/s")


def _slip_setup(args):
    """``(units, E0, model, policy, dps)`` of a SLIP command, validated in this order (SI options first)."""
    units, E0 = _si_setup(args)
    model = _model(args, units, E0)
    return units, E0, model, policy_from_args(args), _dps(args)


def run_fixed_point(args) -> int:
    from .cmd_hybrid import by_kind, run_fixed_point as run_hybrid  # non-SLIP models: proofs/cmd_hybrid.py
    return by_kind(args, slip=_run_slip_fixed_point, hybrid=run_hybrid)(args)


def _run_slip_fixed_point(args) -> int:
    units, E0, model, policy, dps = _slip_setup(args)
    n = len(model.reduced)
    check_count(args.scan_points, "--scan-points", POINTS_MIN, POINTS_MAX)
    check_count(args.refine, "--refine", 0, REFINE_MAX)
    check_count(args.max_iter, "--max-iter", 1, MAX_ITER_MAX)
    guess = parse_vector(args.guess, "--guess", n) if args.guess is not None else None
    if args.all and guess is not None:
        raise InvalidParameter("--all", "with --guess", "--all (scan for every symmetric fixed point) or --guess, not both")
    E0v = E0 if E0 is not None else model.E0
    kw = dict(dps=dps, points=args.scan_points, refine=args.refine, max_iter=args.max_iter)
    with _scan_progress(guess is None) as progress:
        if args.all:
            fps, failures = find_fixed_points(model, policy, progress=progress, **kw)
        else:
            fps = [find_fixed_point(model, policy, guess=guess, progress=progress, **kw)]
            failures = []
    for f in failures:
        sys.stderr.write(f"symfactor: note: {f}\n")
    objs = [fixed_point_json(fp, units, E0v) for fp in fps]
    if args.json:
        emit_json(objs if args.all else objs[0])
        return 0
    print(f"fixed point{'s' if args.all else ''} of R = R2 o R1 for {model!r}")
    print(f"  policy      {policy!r}")
    if units is not None:
        _print_si(units, E0v, dps)
    for i, (fp, obj) in enumerate(zip(fps, objs)):
        if args.all:
            print(f"fixed point {i + 1} of {len(fps)}")
        for name, v in zip(obj["coordinates"], obj["x"]):
            print(f"  {name:<10}  {v}")
        print(f"  residual    {obj['residual']}  after {obj['iterations']} Newton iterations (dps {dps})")
        for re, im in obj["eigenvalues"]:
            print(f"  eigenvalue  {re} {'+' if not im.startswith('-') else '-'} {im.lstrip('-')} i")
        print(f"  det DR      {obj['det']}")
        print(f"  stability   {obj['stability']}")
        print(f"  singular    {obj['singular']}  (whether det DR = 0)")
        print(f"  symmetric   {obj['symmetric']}  (|R1(x) - x|, |R2(x) - x| <= {obj['symmetry_residual']})"
              + (f"; {fp.symmetry_note}" if fp.symmetry_note else ""))
        if obj["apex"] is not None:
            a = obj["apex"]
            line = f"  apex        height {a['height']}, forward speed {a['forward_speed']} (model units)"
            print(line)
            if units is not None:
                s = obj["si"]
                print(f"  apex (SI)   height {s['apex_height_m']} m, forward speed {s['forward_speed_m_s']} m/s")
    return 0


def _x_si(units: SlipUnits | None, x, dps: int):
    """``[z in m, zd in m/s]`` of a slip2d touchdown state (None without ``--units si``)."""
    if units is None:
        return None
    with mpmath.workdps(dps + CONVERSION_GUARD_DIGITS):
        return [_num(units.length_si(x[0]), dps), _num(units.speed_si(x[1]), dps)]


def _x0_from_si(units: SlipUnits, parts: list[str], dps: int) -> list[str]:
    """``--x0 Z,VZ`` in metres and m/s -> the model's ``(z, zd)`` (decimal strings)."""
    from symfactor.symbolic.expressions import exact_number  # noqa: PLC0415

    Z = exact_number(parts[0], "--x0")
    VZ = exact_number(parts[1], "--x0")
    g = dps + CONVERSION_GUARD_DIGITS
    return [str(sp.N(Z / units.leg_length, g)), str(sp.N(VZ / units.speed_unit, g))]


def run_orbit(args) -> int:
    from .cmd_hybrid import by_kind, run_orbit as run_hybrid  # non-SLIP models: proofs/cmd_hybrid.py
    return by_kind(args, slip=_run_slip_orbit, hybrid=run_hybrid)(args)


def _run_slip_orbit(args) -> int:
    units, E0, model, policy, dps = _slip_setup(args)
    n = len(model.reduced)
    check_count(args.strides, "--strides", 0, MAX_STRIDES)
    if args.json and args.jsonl:
        raise InvalidParameter("--jsonl", True, "either --json (one object at the end) or --jsonl (streamed lines)")
    x0 = parse_vector(args.x0, "--x0", n)
    if units is not None:
        x0 = _x0_from_si(units, x0, dps)
    gen = iter_orbit(model, policy, x0, args.strides, dps=dps)
    # the generator validates model, policy and x0 before its first item: take that item now, so
    # a refusal is the only output (no table header or JSON line before the one-line error)
    gen = itertools.chain([next(gen)], gen)
    if args.jsonl:
        for item in gen:
            if isinstance(item, tuple):
                k, x = item
                line = {"stride": k, "x": [_num(v, dps) for v in x]}
                if units is not None:
                    line["x_si"] = _x_si(units, x, dps)
                sys.stdout.write(json.dumps(line) + "\n")
            else:
                sys.stdout.write(json.dumps({"status": item.status, "message": item.message,
                                             "strides": item.strides}) + "\n")
            sys.stdout.flush()
        return 0
    if args.json:
        orb = _with_progress(gen, args.strides)
        obj = orbit_json(orb)
        if units is not None:
            obj["points_si"] = [_x_si(units, p, dps) for p in orb.points]
            obj["si"] = {"gamma": sp.sstr(units.gamma), "E0": sp.sstr(E0), "units": units.to_dict()}
        emit_json(obj)
        return 0
    if units is not None:
        _print_si(units, E0, dps)
    names = list(model.coordinate_names) + (["z [m]", "zd [m/s]"] if units is not None else [])
    print("  ".join(f"{c:>{dps + 4}}" for c in names), flush=True)
    orb = None
    for item in gen:  # rows appear as the strides are computed
        if isinstance(item, tuple):
            row = [_num(v, dps) for v in item[1]] + (_x_si(units, item[1], dps) or [])
            print("  ".join(f"{v:>{dps + 4}}" for v in row), flush=True)
        else:
            orb = item
    print(f"status: {orb.status}" + (f" ({orb.message})" if orb.message else ""))
    return 0


@contextlib.contextmanager
def _scan_progress(scanning: bool):
    """A ``progress(done, at_most)`` callback drawing a transient bar on a terminal's stderr (else None)."""
    if not scanning or not sys.stderr.isatty():
        yield None
        return
    from rich.console import Console  # noqa: PLC0415
    from rich.progress import BarColumn, Progress, TextColumn  # noqa: PLC0415

    with Progress(TextColumn("scan of symmetric orbits"), BarColumn(), TextColumn("{task.completed} orbits"),
                  console=Console(stderr=True), transient=True) as prog:
        task = prog.add_task("scan", total=None)

        def progress(done, at_most):
            prog.update(task, completed=done, total=at_most)

        yield progress


def _with_progress(gen, strides: int):
    """Drain ``iter_orbit``; a progress bar on stderr when it is a terminal. Returns the Orbit."""
    if not sys.stderr.isatty() or strides < 2:
        for item in gen:
            last = item
        return last
    from rich.console import Console  # noqa: PLC0415
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn  # noqa: PLC0415

    with Progress(TextColumn("orbit"), BarColumn(), TextColumn("{task.completed}/{task.total} strides"),
                  TimeRemainingColumn(), console=Console(stderr=True), transient=True) as prog:
        task = prog.add_task("orbit", total=strides)
        for item in gen:
            if isinstance(item, tuple):
                prog.update(task, completed=item[0])
            last = item
    return last


def _add_si_options(p) -> None:
    g = p.add_argument_group(
        "SI units (slip2d)",
        "With --units si the model constants are computed: gamma = k l0/(m g), E0 = E/(m g l0) (potential zero at "
        "the ground), time unit sqrt(l0/g); outputs in both unit systems. Limits: 1e-6 < mass < 1e6 kg, "
        "1e-3 < stiffness < 1e9 N/m, 1e-4 < leg length < 1e3 m, 1e-3 < gravity < 1e3 m/s^2, energy < 1e12 J, "
        "apex height < 1e4 m, 0 <= speed < 1e4 m/s; the resulting E0 and gamma must also pass the model's bounds. "
        "A --policy and its --param values stay in model units (t in units of sqrt(l0/g)); angles are radians.")
    g.add_argument("--units", choices=["model", "si"], default="model",
                   help="unit system of the inputs (default: the dimensionless model)")
    g.add_argument("--mass", default=None, metavar="M", help="body mass [kg]")
    g.add_argument("--stiffness", default=None, metavar="K", help="leg stiffness [N/m]")
    g.add_argument("--leg-length", dest="leg_length", default=None, metavar="L", help="leg rest length [m]")
    g.add_argument("--gravity", default=None, metavar="G",
                   help=f"gravity [m/s^2] (default {float(STANDARD_GRAVITY)})")
    g.add_argument("--energy", default=None, metavar="J", help="total energy of the gait [J], zero at the ground")
    g.add_argument("--apex-height", dest="apex_height", default=None, metavar="H",
                   help="apex height [m] of a state of the gait's energy (with --speed)")
    g.add_argument("--speed", default=None, metavar="V", help="forward speed [m/s] at that apex")


def _add_aoa_options(p) -> None:
    p.add_argument("--angle-of-attack", dest="angle_of_attack", default=None, metavar="A",
                   help="constant touchdown angle (44) in radians (a constant expression such as pi/5) instead of "
                        "--policy; implies --active-after apex and puts the toe ahead of the body "
                        "(0 < A < pi/2, else exit 2)")
    p.add_argument("--from", dest="aoa_from", choices=["vertical", "horizontal"], default="vertical",
                   help="reference of --angle-of-attack (default vertical)")


def add_parser(subparsers) -> None:
    """Add the ``fixed-point`` and ``orbit`` subcommands."""
    fp = subparsers.add_parser(
        "fixed-point", help="symmetric fixed point of R = R2 o R1, eigenvalues, stability",
        description="Fixed point of the return map by a scan of the symmetric stance orbits (footnote 12) and "
                    "Newton. JSON 'stability' is the eigenvalue class, 'singular' says det DR = 0, 'symmetric' is "
                    f"computed (never an error). Limits: --dps {DPS_RANGE[0]}..{DPS_RANGE[1]}, --scan-points {POINTS_MIN}..{POINTS_MAX} "
                    f"(about 10 ms per point in slip2d, 100 ms in slip3d), --refine 0..{REFINE_MAX}, "
                    f"--max-iter 1..{MAX_ITER_MAX}.")
    add_model_options(fp)
    add_policy_options(fp, required=False)
    _add_aoa_options(fp)
    fp.add_argument("--guess", default=None, metavar="a,b[,c,d]", help="starting touchdown state for Newton")
    fp.add_argument("--all", action="store_true",
                    help="every symmetric fixed point the scan finds (JSON: an array of results)")
    fp.add_argument("--scan-points", dest="scan_points", type=int, default=40, metavar="N",
                    help=f"uniform scan grid of mid-stance heights, {POINTS_MIN}..{POINTS_MAX} (default 40)")
    fp.add_argument("--refine", type=int, default=6, metavar="D",
                    help=f"adaptive scan: bisect cells where the symmetry residual h2(x0, 2 zd0) changes fast "
                         f"enough to hide two roots, up to D levels, 0..{REFINE_MAX} (default 6; 0 = uniform grid)")
    fp.add_argument("--max-iter", dest="max_iter", type=int, default=30, metavar="N",
                    help=f"Newton iteration limit, 1..{MAX_ITER_MAX} (default 30)")
    fp.add_argument("--dps", type=int, default=30, help=f"working precision in decimal digits (default 30) ({DPS_RANGE[0]}..{DPS_RANGE[1]} digits on the command line)")
    fp.add_argument("--json", action="store_true", help="print JSON")
    _add_si_options(fp)
    fp.set_defaults(run=run_fixed_point)

    ob = subparsers.add_parser(
        "orbit", help="iterate the return map R for N strides",
        description=f"Iterate R. At most {MAX_STRIDES} strides (each is a stance integration at working precision, "
                    "about 5-50 ms at 20-30 digits); rows are printed as they are computed, --jsonl streams JSON "
                    "lines, --json shows a progress bar on a terminal's stderr.")
    add_model_options(ob)
    add_policy_options(ob, required=False)
    _add_aoa_options(ob)
    ob.add_argument("--x0", required=True, metavar="a,b[,c,d]",
                    help="starting touchdown state (with --units si: height [m], vertical speed [m/s])")
    ob.add_argument("--strides", type=int, required=True, help=f"number of strides, 0..{MAX_STRIDES}")
    ob.add_argument("--dps", type=int, default=30, help=f"working precision in decimal digits (default 30) ({DPS_RANGE[0]}..{DPS_RANGE[1]} digits on the command line)")
    ob.add_argument("--json", action="store_true", help="print one JSON object at the end")
    ob.add_argument("--jsonl", action="store_true",
                    help="stream one JSON line per point as it is computed, then a status line")
    _add_si_options(ob)
    ob.set_defaults(run=run_orbit)
