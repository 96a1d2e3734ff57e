"""``fixed-point`` for models other than the SLIP: built-in HybridModels (``--model lls``) and user
model files (``--model PATH.toml`` / ``PATH.py``), called by :mod:`symfactor.proofs.cmd_numeric`.

Model parameters come through ``--param NAME=VALUE`` (validated against each parameter's range);
SLIP-only options (``--E0``, ``--gamma``, ``--I``, ``--potential``, SI options) are refused in one
line.  ``--policy EXPR`` binds the model's policy variable in ``fixed-point`` and ``orbit``
(:func:`symfactor.proofs.cmd_derive.hybrid_model_and_policy`; ``--param`` then also sets the
policy's parameters); a model without a policy variable, and the other commands, refuse it.  Output: the ``fixed-point`` contract (``x``, ``coordinates``, ``residual``,
``iterations``, ``eigenvalues``, ``det``, ``stability``, ``symmetric``, ``dps``) plus
``singular``, ``moduli``, ``times``, ``model``, ``section``; with ``--all`` a list.
"""

from __future__ import annotations

from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models import BUILTIN_NAMES, builtin_model

from .cli_common import DPS_RANGE, check_dps, emit_json, parse_vector

__all__ = ["by_kind", "is_hybrid", "load_model", "model_kind", "run_fixed_point", "SLIP_NAMES"]

SLIP_NAMES = ("slip2d", "slip3d")
_SLIP_ONLY = ("policy", "E0", "gamma", "I", "potential", "angle_of_attack")


def refuse_slip_options(args, *, policy: bool = False) -> None:
    """Refuse the SLIP-only options (``--policy``, ``--E0`` ...) for a non-SLIP ``--model``, one line each.

    ``policy=True``: the command binds a model's policy variable with ``--policy``
    (:func:`symfactor.proofs.cmd_derive.hybrid_model_and_policy`), so ``--policy`` is not refused here.
    """
    if getattr(args, "policy", None) is not None and not policy:
        raise InvalidParameter("--policy", args.policy, f"no --policy for `symfactor {getattr(args, 'command', '')}` "
                               f"with --model {args.model} (a model's policy variable is bound by derive, fixed-point "
                               "and orbit; a SLIP policy needs --model slip2d|slip3d)")
    for opt in _SLIP_ONLY:
        if opt != "policy" and getattr(args, opt, None) is not None:
            raise InvalidParameter(f"--{opt.replace('_', '-')}", getattr(args, opt),
                                   f"no such option for --model {args.model} (a SLIP option; model parameters go "
                                   "through --param NAME=VALUE)")


#: The model kind of ``--model NAME``: the one place a name picks a kind.  The SLIP names run on the
#: SLIP engine; any other name (a built-in HybridModel) or a model file PATH is a HybridModel.
_KINDS = dict.fromkeys(SLIP_NAMES, "slip")


def model_kind(args) -> str:
    """``"slip"`` (``--model slip2d|slip3d``, the default) or ``"hybrid"`` (any other name or a PATH)."""
    return _KINDS.get(getattr(args, "model", "slip2d"), "hybrid")


def by_kind(args, *, slip, hybrid):
    """The callable registered for ``--model``'s kind (:func:`model_kind`): each command passes one
    runner per kind, so no command branches on which kind of model it runs."""
    return {"slip": slip, "hybrid": hybrid}[model_kind(args)]


def is_hybrid(args) -> bool:
    """True when ``--model`` names a non-SLIP built-in or a model file."""
    return model_kind(args) == "hybrid"


def load_model(name: str, param_items=()):
    """The HybridModel of ``--model NAME|PATH`` with ``--param`` values applied."""
    if name in BUILTIN_NAMES:
        model = builtin_model(name)
    elif name.endswith((".toml", ".py")):
        from symfactor.symbolic.models.model_file import load_model_file

        model = load_model_file(name)
    else:
        raise InvalidParameter("--model", name, f"one of {list(BUILTIN_NAMES)} or a model file PATH (.toml or .py)")
    params = _params(param_items, model)
    return model.with_params(**params) if params else model


def _params(items, model) -> dict:
    """``--param NAME=VALUE`` for a model: NAME one of its parameters (which may be called like a
    constant of the expression language, e.g. the LLS energy ``E``), VALUE a constant expression."""
    from symfactor.symbolic.expressions import parse_constant

    names = [p.name for p in model.parameters]
    out = {}
    for item in items or ():
        if "=" not in item:
            raise InvalidParameter("--param", item, "NAME=VALUE, e.g. d=-0.001")
        name, value = (t.strip() for t in item.split("=", 1))
        if name not in names:
            raise InvalidParameter("--param", item, f"NAME one of the parameters of {model.name}: {names}")
        if name in out:
            raise InvalidParameter(name, item, "each --param NAME given once")
        out[name] = parse_constant(value, name)
    return out


def run_fixed_point(args) -> int:
    refuse_slip_options(args, policy=True)
    if getattr(args, "units", "model") not in (None, "model"):
        raise InvalidParameter("--units", args.units, f"nothing for --model {args.model} (its parameters carry units)")
    from symfactor.numeric.hybrid_fixed_point import fixed_points

    from .cmd_derive import hybrid_model_and_policy

    model, policy = hybrid_model_and_policy(args)  # --policy binds the model's policy variable, if it has one
    dps = check_dps(args.dps)
    section = model.section()
    guess = parse_vector(args.guess, "--guess", len(section.coordinates)) if args.guess is not None else None
    if args.all and guess is not None:
        raise InvalidParameter("--all", "with --guess", "--all (scan for every fixed point) or --guess, not both")
    points = min(max(int(getattr(args, "scan_points", 9)), 3), 12)
    fps = fixed_points(model, dps=dps, guess=guess, points=points, policy=policy)
    objs = [fp.to_dict() for fp in fps]
    if args.json:
        emit_json(objs if args.all else objs[0])
        return 0
    print(f"fixed point{'s' if args.all else ''} of P on section {section.name!r} of {model!r}")
    for i, obj in enumerate(objs if args.all else objs[:1]):
        if args.all:
            print(f"fixed point {i + 1} of {len(objs)}")
        for name, v in zip(obj["coordinates"], obj["x"]):
            print(f"  {name:<10}  {v}")
        print(f"  residual    {obj['residual']}  after {obj['iterations']} Newton iterations (dps {dps})")
        for (re, im), mod in zip(obj["eigenvalues"], obj["moduli"]):
            print(f"  eigenvalue  {re} {'+' if not im.startswith('-') else '-'} {im.lstrip('-')} i   |.| = {mod}")
        print(f"  det DP      {obj['det']}")
        print(f"  stability   {obj['stability']}" + ("  (singular)" if obj["singular"] else ""))
        sym = "not tested (the section declares no symmetry test)" if obj["symmetric"] is None else obj["symmetric"]
        print(f"  symmetric   {sym}")
    return 0


# ----------------------------------------------------------------------------- continuation
def _vary(text: str):
    """``NAME=LO:HI:N`` -> (name, [values as exact strings])."""
    import sympy as sp

    from symfactor.symbolic.expressions import parse_constant

    if not text or "=" not in text or text.count(":") != 2:
        raise InvalidParameter("--vary", text, "NAME=LO:HI:N, e.g. d=-0.005:0.005:21")
    name, rng = (s.strip() for s in text.split("=", 1))
    lo, hi, n = (s.strip() for s in rng.split(":"))
    if not n.isdigit() or not 2 <= int(n) <= 401:
        raise InvalidParameter("--vary", text, "a point count N between 2 and 401")
    a, b = parse_constant(lo, "--vary LO"), parse_constant(hi, "--vary HI")
    if not a < b:
        raise InvalidParameter("--vary", text, "LO < HI")
    n = int(n)
    return name, [a + (b - a) * sp.Rational(i, n - 1) for i in range(n)]


def continuation_json(model, name, values, branches, changes) -> dict:
    """The ``continuation`` JSON object."""
    import sympy as sp

    unit = next((p.unit for p in model.parameters if p.name == name), "")
    return {
        "model": model.name, "param": name, "unit": unit, "values": [sp.sstr(v) for v in values],
        "branches": [{"points": [dict(fp.to_dict(), value=str(sp.N(v, 20))) for v, fp in br]} for br in branches],
        "changes": [c.to_dict() for c in changes],
    }


def run_continuation(args) -> int:
    import json

    from symfactor.numeric.hybrid_continuation import branch, crossings, stability_change
    from symfactor.numeric.hybrid_fixed_point import fixed_points

    from .output import OutputDir

    model = load_model(args.model, args.param)
    name, values = _vary(args.vary)
    if name not in {p.name for p in model.parameters}:
        raise InvalidParameter("--vary", name, f"a parameter of {model.name}: {[p.name for p in model.parameters]}")
    dps = check_dps(args.dps)
    out = OutputDir(args.out, force=args.force, command="continuation").check() if args.out else None
    start = model.with_params(**{name: values[0]})
    n = len(start.section().coordinates)
    guess = parse_vector(args.guess, "--guess", n) if args.guess is not None else None
    seeds = [fp.x for fp in fixed_points(start, dps=dps, guess=guess)]
    branches, changes = [], []
    for seed in seeds:
        br = branch(model, name, values, seed, dps=dps)
        branches.append(br)
        for i, j in crossings(br):
            (v0, f0), (v1, _f1) = br[i], br[j]
            changes.append(stability_change(model, name, v0, v1, f0.x, dps=dps))
    obj = continuation_json(model, name, values, branches, changes)
    if out is not None:
        from .stability_plot import plot_moduli

        with out:
            out.write_text("continuation.json", json.dumps(obj, indent=2) + "\n")
            plot_moduli(obj, out.path_for("eigenvalue_moduli.png"))
    if args.json:
        emit_json(obj)
        return 0
    for b, br in enumerate(branches):
        print(f"branch {b + 1}: {len(br)} points")
        for v, fp in br:
            d = fp.to_dict()
            print(f"  {name} = {float(v): .6g}  x = {d['x']}  |lambda| = {[m[:10] for m in d['moduli']]}  {d['stability']}")
    for c in changes:
        d = c.to_dict()
        print(f"eigenvalue crossing |lambda| = 1: {name} = {d['value']} (+- {d['tol']}), {d['kind']}, eigenvalue "
              f"{d['eigenvalue'][0]}; asymptotically stable: {d['stable_side']}")
    return 0


def add_parser(subparsers) -> None:
    """Add the ``continuation`` subcommand."""
    p = subparsers.add_parser("continuation", help="fixed-point branches of a model along one parameter, "
                              "stability changes and a figure of the eigenvalue moduli")
    p.add_argument("--model", required=True, help="a built-in (symfactor models) or a model file PATH")
    p.add_argument("--vary", required=True, metavar="NAME=LO:HI:N", help="parameter, range and point count")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE", help="other model parameters")
    p.add_argument("--guess", default=None, help="start of one branch at LO (default: every fixed point the scan finds)")
    p.add_argument("--dps", type=int, default=20, help=f"working precision (default 20) ({DPS_RANGE[0]}..{DPS_RANGE[1]} digits on the command line)")
    p.add_argument("--out", default=None, metavar="DIR", help="write continuation.json and eigenvalue_moduli.png")
    p.add_argument("--force", action="store_true", help="with --out: replace files symfactor did not write")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(run=run_continuation)


# ----------------------------------------------------------------------------- orbit
def run_orbit(args) -> int:
    """``orbit --model NAME|PATH --x0 ... --strides N``: iterate ``P`` (contract ``points``, ``status``, ``message``)."""
    import json
    import sys

    import mpmath

    from symfactor.numeric.hybrid_map import HybridMap
    from symfactor.symbolic.errors import SymfactorError

    from .cli_common import check_count

    from .cmd_derive import hybrid_model_and_policy

    refuse_slip_options(args, policy=True)
    model, policy = hybrid_model_and_policy(args)  # --policy binds the model's policy variable, if it has one
    dps = check_dps(args.dps)
    P = HybridMap(model, dps=dps, policy=policy)
    check_count(args.strides, "--strides", 0, 100_000)
    x = parse_vector(args.x0, "--x0", P.n)
    if getattr(args, "json", False) and getattr(args, "jsonl", False):
        raise InvalidParameter("--jsonl", True, "either --json (one object at the end) or --jsonl (streamed lines)")
    with mpmath.mp.workdps(dps):
        pts = [[mpmath.mpf(v) for v in x]]
        status, message = "ok", ""
        for k in range(args.strides):
            try:
                pts.append(list(P(pts[-1]).x))
            except SymfactorError as exc:
                status, message = "fell", f"stride {k + 1}: {exc}"
                break
            if getattr(args, "jsonl", False):
                sys.stdout.write(json.dumps({"stride": k + 1, "x": [mpmath.nstr(v, dps) for v in pts[-1]]}) + "\n")
        obj = {"points": [[mpmath.nstr(v, dps) for v in p] for p in pts], "status": status, "message": message}
    if getattr(args, "jsonl", False):
        return 0
    if args.json:
        emit_json(obj)
        return 0
    print("  ".join(f"{c:>{dps + 4}}" for c in P.coordinates))
    for p in obj["points"]:
        print("  ".join(f"{v:>{dps + 4}}" for v in p))
    print(f"status: {status}" + (f" ({message})" if message else ""))
    return 0
