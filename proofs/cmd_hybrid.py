"""``fixed-point`` for models other than the SLIP: built-in HybridModels (``--model lls``) and user
model files (``--model PATH.toml`` / ``PATH.py``), called by :mod:`symfactor.proofs.cmd_numeric`.

Model parameters come through ``--param NAME=VALUE`` (validated against each parameter's range);
SLIP-only options (``--policy``, ``--E0``, ``--gamma``, ``--I``, ``--potential``, SI options) are
refused in one line.  Output: the ``fixed-point`` contract (``x``, ``coordinates``, ``residual``,
``iterations``, ``eigenvalues``, ``det``, ``stability``, ``symmetric``, ``dps``) plus
``singular``, ``moduli``, ``times``, ``model``, ``section``; with ``--all`` a list.
"""

from __future__ import annotations

from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.expressions import parse_params
from symfactor.symbolic.models import BUILTIN_NAMES, builtin_model

from .cli_common import check_dps, emit_json, parse_vector

__all__ = ["is_hybrid", "load_model", "run_fixed_point", "SLIP_NAMES"]

SLIP_NAMES = ("slip2d", "slip3d")
_SLIP_ONLY = ("policy", "E0", "gamma", "I", "potential", "angle_of_attack")


def is_hybrid(args) -> bool:
    """True when ``--model`` names a non-SLIP built-in or a model file."""
    return getattr(args, "model", "slip2d") not in SLIP_NAMES


def load_model(name: str, param_items=()):
    """The HybridModel of ``--model NAME|PATH`` with ``--param`` values applied."""
    if name in BUILTIN_NAMES:
        model = builtin_model(name)
    elif name.endswith((".toml", ".py")):
        from symfactor.symbolic.models.model_file import load_model_file

        model = load_model_file(name)
    else:
        raise InvalidParameter("--model", name, f"one of {list(BUILTIN_NAMES)} or a model file PATH (.toml or .py)")
    params = parse_params(param_items, allowed={p.name for p in model.parameters})
    return model.with_params(**params) if params else model


def run_fixed_point(args) -> int:
    for opt in _SLIP_ONLY:
        if getattr(args, opt, None) is not None:
            raise InvalidParameter(f"--{opt.replace('_', '-')}", getattr(args, opt),
                                   f"no such option for --model {args.model} (a SLIP option; model parameters go "
                                   "through --param NAME=VALUE)")
    if getattr(args, "units", "model") not in (None, "model"):
        raise InvalidParameter("--units", args.units, f"nothing for --model {args.model} (its parameters carry units)")
    from symfactor.numeric.hybrid_fixed_point import fixed_points

    model = load_model(args.model, getattr(args, "param", []))
    if not model.runnable:
        raise InvalidParameter("--model", args.model, f"a runnable model; {model.name} has unbound policy variables "
                               f"{list(model.policy)} (run it through its own engine)")
    dps = check_dps(args.dps)
    section = model.section()
    guess = parse_vector(args.guess, "--guess", len(section.coordinates)) if args.guess is not None else None
    if args.all and guess is not None:
        raise InvalidParameter("--all", "with --guess", "--all (scan for every fixed point) or --guess, not both")
    points = min(max(int(getattr(args, "scan_points", 9)), 3), 12)
    fps = fixed_points(model, dps=dps, guess=guess, points=points)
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
        print(f"  symmetric   {obj['symmetric']}")
    return 0
