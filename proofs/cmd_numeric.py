"""``symfactor fixed-point`` and ``symfactor orbit``: the numeric engine from the command line.

Contract (issue 3)::

    symfactor fixed-point --model {slip2d,slip3d} --policy EXPR [--param NAME=VALUE ...]
        [--active-after liftoff|apex] [--E0 X] [--gamma X] [--I X] [--potential EXPR]
        [--guess a,b[,c,d]] [--dps N] --json
    -> {"x", "coordinates", "residual", "iterations", "eigenvalues": [["re","im"],...], "det",
        "stability", "symmetric", "dps"}

    symfactor orbit ... --x0 a,b[,c,d] --strides N [--dps N] --json
    -> {"points": [[...], ...], "status": "ok"|"fell", "message": "..."}

Numbers are decimal strings at the working precision (``mpmath.nstr(v, dps)``).  Every failure
is a :class:`~symfactor.symbolic.errors.SymfactorError` (exit status 2, one line).
"""

from __future__ import annotations

import mpmath

from symfactor.numeric.fixed_point import find_fixed_point
from symfactor.numeric.orbit import orbit

from .cli_common import (add_model_options, add_policy_options, check_count, check_dps, emit_json, model_from_args,
                         parse_vector, policy_from_args)

#: Upper bound of ``orbit --strides`` (each stride is a stance integration at working precision).
MAX_STRIDES = 100_000

__all__ = ["add_parser", "run_fixed_point", "run_orbit", "fixed_point_json", "orbit_json"]


def _num(v, dps: int) -> str:
    return mpmath.nstr(v, dps)


def fixed_point_json(fp) -> dict:
    """The JSON object of the ``fixed-point`` contract for a :class:`FixedPoint`."""
    d = fp.dps
    return {
        "x": [_num(v, d) for v in fp.x],
        "coordinates": list(fp.coordinates),
        "residual": _num(fp.residual, d),
        "iterations": int(fp.iterations),
        "eigenvalues": [[_num(mpmath.re(v), d), _num(mpmath.im(v), d)] for v in fp.eigenvalues],
        "det": _num(fp.det, d),
        "stability": fp.stability,
        "symmetric": bool(fp.symmetric),
        "dps": d,
    }


def orbit_json(orb) -> dict:
    """The JSON object of the ``orbit`` contract for an :class:`Orbit`."""
    return {
        "points": [[_num(v, orb.dps) for v in p] for p in orb.points],
        "status": orb.status,
        "message": orb.message,
    }


def _dps(args) -> int:
    return check_dps(args.dps)


def run_fixed_point(args) -> int:
    model = model_from_args(args)
    policy = policy_from_args(args)
    dps = _dps(args)
    n = len(model.reduced)
    guess = parse_vector(args.guess, "--guess", n) if args.guess is not None else None
    fp = find_fixed_point(model, policy, guess=guess, dps=dps)
    obj = fixed_point_json(fp)
    if args.json:
        emit_json(obj)
        return 0
    print(f"fixed point of R = R2 o R1 for {model!r}")
    print(f"  policy      {policy!r}")
    for name, v in zip(obj["coordinates"], obj["x"]):
        print(f"  {name:<10}  {v}")
    print(f"  residual    {obj['residual']}  after {obj['iterations']} Newton iterations (dps {dps})")
    for re, im in obj["eigenvalues"]:
        print(f"  eigenvalue  {re} {'+' if not im.startswith('-') else '-'} {im.lstrip('-')} i")
    print(f"  det DR      {obj['det']}")
    print(f"  stability   {obj['stability']}" + (f" (eigenvalues: {fp.eigen_stability})" if fp.eigen_stability else ""))
    print(f"  symmetric   {obj['symmetric']}")
    return 0


def run_orbit(args) -> int:
    model = model_from_args(args)
    policy = policy_from_args(args)
    dps = _dps(args)
    n = len(model.reduced)
    check_count(args.strides, "--strides", 0, MAX_STRIDES)
    x0 = parse_vector(args.x0, "--x0", n)
    orb = orbit(model, policy, x0, args.strides, dps=dps)
    obj = orbit_json(orb)
    if args.json:
        emit_json(obj)
        return 0
    print("  ".join(f"{c:>{dps + 4}}" for c in model.coordinate_names))
    for p in obj["points"]:
        print("  ".join(f"{v:>{dps + 4}}" for v in p))
    print(f"status: {orb.status}" + (f" ({orb.message})" if orb.message else ""))
    return 0


def add_parser(subparsers) -> None:
    """Add the ``fixed-point`` and ``orbit`` subcommands."""
    fp = subparsers.add_parser("fixed-point", help="symmetric fixed point of R = R2 o R1, eigenvalues, stability")
    add_model_options(fp)
    add_policy_options(fp)
    fp.add_argument("--guess", default=None, metavar="a,b[,c,d]", help="starting touchdown state for Newton")
    fp.add_argument("--dps", type=int, default=30, help="working precision in decimal digits (default 30)")
    fp.add_argument("--json", action="store_true", help="print JSON")
    fp.set_defaults(run=run_fixed_point)

    ob = subparsers.add_parser("orbit", help="iterate the return map R for N strides")
    add_model_options(ob)
    add_policy_options(ob)
    ob.add_argument("--x0", required=True, metavar="a,b[,c,d]", help="starting touchdown state")
    ob.add_argument("--strides", type=int, required=True, help="number of strides")
    ob.add_argument("--dps", type=int, default=30, help="working precision in decimal digits (default 30)")
    ob.add_argument("--json", action="store_true", help="print JSON")
    ob.set_defaults(run=run_orbit)
