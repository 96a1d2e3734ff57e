"""``symfactor prove``: computer-assisted proofs of fixed points and their stability (issue 12).

Contract::

    symfactor prove [--only PATTERN] [--dps N] [--json] [--out DIR [--force]]
        -> the paper's gaits (proofs.prove.PAPER_GAITS)
    symfactor prove --model M --policy P [--param NAME=VALUE ...] [--active-after ...] [--E0 X]
        [--gamma X] [--I X] [--potential EXPR] [--guess a,b[,c,d]] [--claim CLASS] [--radius R]
        [--dps N] [--json] [--out DIR]
        -> one user gait
    symfactor prove --model lls|oscillator|PATH.toml|PATH.py [--param NAME=VALUE ...] [--section S]
        [--guess a,b] [--claim CLASS] [--radius R] [--dps N] [--json] [--out DIR]
        -> the fixed point at --guess (or every one the section's scan finds) of a HybridModel
           (numeric.ball.hybrid_proof)

Output (``--json`` on stdout, ``--out DIR`` writes ``proofs.json`` atomically)::

    {"proofs": [{"id", "model", "policy", "params", "statement", "verdict", "box", "eigenvalue_enclosures",
                 "stability", "reason", "seconds", ...}], "summary": {...}}

Exit status 0 when every requested proof is proved, 1 when some is not proved, 2 on bad input.
"""

from __future__ import annotations

import json
import time

from symfactor.numeric.ball.proof import STABILITY_CLASSES, prove_fixed_point

from .cli_common import (DPS_RANGE, add_model_options, add_policy_options, check_dps, emit_json, model_from_args, output_dir,
                         parse_vector, policy_from_args)
from .prove import prove_gaits, proofs_json

__all__ = ["add_parser", "run_prove"]


def _user(args, dps):
    model = model_from_args(args)
    policy = policy_from_args(args)
    n = len(model.reduced)
    guess = parse_vector(args.guess, "--guess", n) if args.guess is not None else None
    kw = {}
    if args.radius is not None:
        kw["radius"] = _radius(args.radius)
    t0 = time.perf_counter()
    proof = prove_fixed_point(model, policy, guess=guess, dps=dps, claim=args.claim, **kw)
    return proofs_json([proof.to_dict("user")], time.perf_counter() - t0, dps)


def _hybrid(args, dps):
    """Proofs for a HybridModel (``--model`` a non-SLIP built-in or a model file)."""
    from symfactor.numeric.ball.hybrid_proof import prove_hybrid_fixed_point, prove_hybrid_fixed_points  # noqa: PLC0415
    from symfactor.symbolic.errors import InvalidParameter  # noqa: PLC0415

    from .cmd_hybrid import load_model, refuse_slip_options  # noqa: PLC0415

    refuse_slip_options(args)
    for opt, given in (("--only", args.only is not None), ("--active-after", args.active_after != "liftoff")):
        if given:
            raise InvalidParameter(opt, getattr(args, opt[2:].replace("-", "_")),
                                   f"no such option for --model {args.model} (one HybridModel gait is proved)")
    model = load_model(args.model, args.param)
    if not model.runnable:
        raise InvalidParameter("--model", args.model, f"a runnable model; {model.name} has unbound policy variables "
                               f"{list(model.policy)}")
    names = [x.name for x in model.sections]
    if args.section is not None and args.section not in names:
        raise InvalidParameter("--section", args.section, f"a section of {model.name}: {names}")
    sec = model.section(args.section)
    kw = {"section": sec.name, "dps": dps, "claim": args.claim}
    if args.radius is not None:
        kw["radius"] = _radius(args.radius)
    t0 = time.perf_counter()
    if args.guess is not None:
        proofs = [prove_hybrid_fixed_point(model, guess=parse_vector(args.guess, "--guess", len(sec.coordinates)), **kw)]
    else:
        proofs = prove_hybrid_fixed_points(model, **kw)
    ids = [f"{model.name}.{sec.name}" + (f".{i + 1}" if len(proofs) > 1 else "") for i in range(len(proofs))]
    return proofs_json([p.to_dict(i) for p, i in zip(proofs, ids)], time.perf_counter() - t0, dps)


def _radius(text):
    from symfactor.symbolic.errors import InvalidParameter  # noqa: PLC0415
    from symfactor.symbolic.expressions import exact_number  # noqa: PLC0415

    r = exact_number(text, "--radius")
    if not r > 0:
        raise InvalidParameter("--radius", text, "a positive box radius such as 1e-20")
    return r


def _print(obj) -> None:
    for p in obj["proofs"]:
        print(f"{p['id']}: {p['verdict'].upper()}  ({p['seconds']:.2f} s ball, {p['center_seconds']:.2f} s MPFR centre)")
        print(f"  {p['statement']}")
        print(f"  stability: {p['stability']}")
        for re, im, rad in p["eigenvalue_enclosures"]:
            print(f"  eigenvalue {re} {'+' if not im.startswith('-') else '-'} {im.lstrip('-')} i  (+/- {rad})")
        print(f"  reason: {p['reason']}")
    s = obj["summary"]
    print(f"{s['proved']}/{s['total']} proved; ball arithmetic {s['ball_seconds']:.2f} s, MPFR centres "
          f"{s['center_seconds']:.2f} s (dps {s['dps']})")


def run_prove(args) -> int:
    dps = check_dps(args.dps)
    out = output_dir(args.out, force=args.force, command="prove") if args.out is not None else None
    from .cmd_hybrid import by_kind  # noqa: PLC0415

    obj = by_kind(args, slip=_slip, hybrid=_hybrid)(args, dps)
    if out is not None:
        with out as o:
            o.write_text("proofs.json", json.dumps(obj, indent=2) + "\n")
    if args.json:
        emit_json(obj)
    else:
        _print(obj)
    return 0 if obj["summary"]["not_proved"] == 0 else 1


def _slip(args, dps) -> dict:
    """``prove`` of the SLIP: the paper's gaits, or one user gait with ``--policy``."""
    if args.section is not None:
        from symfactor.symbolic.errors import InvalidParameter  # noqa: PLC0415

        raise InvalidParameter("--section", args.section, "no --section for the SLIP (a HybridModel's section name)")
    if args.policy is None:
        user_opts = [name for name, given in (
            ("--guess", args.guess is not None), ("--claim", args.claim is not None),
            ("--radius", args.radius is not None), ("--model", args.model != "slip2d"), ("--E0", args.E0 is not None),
            ("--gamma", args.gamma is not None), ("--I", args.I is not None),
            ("--potential", getattr(args, "potential", None) is not None), ("--param", bool(args.param)),
            ("--active-after", args.active_after != "liftoff")) if given]
        if user_opts:
            from symfactor.symbolic.errors import InvalidParameter  # noqa: PLC0415

            raise InvalidParameter("--policy", None, f"a policy when {', '.join(user_opts)} is given (one user gait; "
                                   "without --policy the paper's gaits are proved)")
        obj = prove_gaits(args.only, dps=dps)
    else:
        if args.only is not None:
            from symfactor.symbolic.errors import InvalidParameter  # noqa: PLC0415

            raise InvalidParameter("--only", args.only, "no --only with --policy (one user gait is proved)")
        obj = _user(args, dps)
    return obj


def add_parser(subparsers) -> None:
    """Add the ``prove`` subcommand."""
    p = subparsers.add_parser("prove", help="computer-assisted proofs (ball arithmetic): fixed point, uniqueness, "
                                            "stability class")
    p.add_argument("--only", default=None, metavar="PATTERN", help="glob over the paper gaits' ids (e.g. 'fig3a.*')")
    add_model_options(p)
    add_policy_options(p, required=False)
    p.add_argument("--guess", default=None, metavar="a,b[,c,d]", help="starting touchdown state for the MPFR centre")
    p.add_argument("--section", default=None, metavar="NAME",
                   help="section of a HybridModel --model (default its first, e.g. lls: 'energy')")
    p.add_argument("--claim", default=None, choices=list(STABILITY_CLASSES[:3]),
                   help="stability class to prove (the verdict requires it)")
    p.add_argument("--radius", default=None, help="box radius (largest power of two not above it; default 1e-(dps-10) from dps 30 on, 1e-(dps - dps//3) below)")
    p.add_argument("--dps", type=int, default=30, help=f"digits of the MPFR centre (default 30) ({DPS_RANGE[0]}..{DPS_RANGE[1]} digits on the command line)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--out", default=None, metavar="DIR", help="also write proofs.json into DIR (atomically)")
    p.add_argument("--force", action="store_true",
                   help="write even if --out holds files symfactor did not write (otherwise refused)")
    p.set_defaults(run=run_prove)
