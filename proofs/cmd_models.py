"""``symfactor models [--json] [--model NAME|PATH]``: the built-in models (or one model file) described.

For each model: its parameters (default, range, unit), phases (state, derived from a Lagrangian
or given as a field, invariants), the cycle of guards (function, direction), sections
(coordinates) and reversors, each decided by the symmetry check for the default parameters.
"""

from __future__ import annotations

from symfactor.symbolic.models import BUILTIN_NAMES

from .cli_common import DPS_RANGE, emit_json
from .cmd_hybrid import load_model

__all__ = ["add_parser", "run"]


def _describe(d: dict) -> list[str]:
    out = [f"{d['name']}: {d['doc']}"]
    for p in d["parameters"]:
        rng = f"[{p['lo'] if p['lo'] is not None else '-inf'}, {p['hi'] if p['hi'] is not None else 'inf'}]"
        out.append(f"  parameter  {p['name']:<8} = {p['value']:<14} range {rng:<22} {p['unit']}  {p['doc']}")
    for ph in d["phases"]:
        out.append(f"  phase      {ph['name']}: state {ph['state']} (from {ph['derived_from']}); "
                   f"invariants {ph['invariants']}" + ("; closed-form flow (verified)" if ph.get("flow") else ""))
    for tr in d["cycle"]:
        out.append(f"  guard      {tr['guard']}: {tr['function']} crossed {'upwards' if tr['direction'] > 0 else 'downwards'}"
                   + (f"; policy variable {tr['policy']}(t, x0)" if tr.get("policy") else ""))
    for s in d["sections"]:
        out.append(f"  section    {s['name']}: coordinates {s['coordinates']}  {s['doc']}")
    for r in d["reversors"]:
        out.append(f"  reversor   {r['name']} ({r['kind']}, {r['phase']}): {r['map']} holds={r['holds']}")
    if d["policy"]:
        out.append(f"  policy     {d['policy']} (bound by a control law)")
    return out


def _claims(args) -> int:
    from symfactor.numeric.hybrid_fixed_point import fixed_points

    from .cli_common import check_dps, parse_vector
    from .generic_claims import generic_claims

    model = load_model(args.model, args.param)
    dps = check_dps(args.dps)
    n = len(model.section().coordinates)
    guess = parse_vector(args.guess, "--guess", n) if args.guess is not None else None
    fp = fixed_points(model, dps=dps, guess=guess)[0]
    rows = [{"ref": ref, "statement": st, "verdict": r.verdict, "computed": r.computed_value, "note": r.note}
            for ref, st, r in generic_claims(model, fp)]
    if args.json:
        emit_json({"model": model.name, "fixed_point": fp.to_dict(), "claims": rows})
        return 0
    sym = "symmetry not tested" if fp.symmetric is None else f"symmetric {fp.symmetric}"
    print(f"{model.name}: fixed point {fp.to_dict()['x']} ({fp.stability}, {sym})")
    for r in rows:
        print(f"  {r['verdict']:<10} {r['ref']:<24} {r['statement']}  [{r['computed']}]")
    return 0


def run(args) -> int:
    if args.claims:
        if not args.model:
            from symfactor.symbolic.errors import InvalidParameter

            raise InvalidParameter("--claims", "without --model", "--model NAME|PATH (the model to check)")
        return _claims(args)
    names = [args.model] if args.model else list(BUILTIN_NAMES)
    descs = [load_model(n, args.param).to_dict() for n in names]
    if args.json:
        emit_json(descs if not args.model else descs[0])
        return 0
    for d in descs:
        print("\n".join(_describe(d)))
    return 0


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("models", help="list the built-in models (parameters, coordinates, reversors, sections)")
    p.add_argument("--model", default=None, help="describe one model: a built-in name or a model file PATH")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE", help="model parameter value")
    p.add_argument("--claims", action="store_true",
                   help="with --model: the Section-2 claims (Definition 2, invariants, Theorems 1-4, Lemmas 1-3) at a fixed point")
    p.add_argument("--guess", default=None, help="with --claims: start of Newton (default: the scan's first fixed point)")
    p.add_argument("--dps", type=int, default=30, help=f"with --claims: working precision (default 30) ({DPS_RANGE[0]}..{DPS_RANGE[1]} digits on the command line)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(run=run)
