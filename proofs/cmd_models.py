"""``symfactor models [--json] [--model NAME|PATH]``: the built-in models (or one model file) described.

For each model: its parameters (default, range, unit), phases (state, derived from a Lagrangian
or given as a field, invariants), the cycle of guards (function, direction), sections
(coordinates) and reversors, each decided by the symmetry check for the default parameters.
"""

from __future__ import annotations

from symfactor.symbolic.models import BUILTIN_NAMES

from .cli_common import emit_json
from .cmd_hybrid import load_model

__all__ = ["add_parser", "run"]


def _describe(d: dict) -> list[str]:
    out = [f"{d['name']}: {d['doc']}"]
    for p in d["parameters"]:
        rng = f"[{p['lo'] if p['lo'] is not None else '-inf'}, {p['hi'] if p['hi'] is not None else 'inf'}]"
        out.append(f"  parameter  {p['name']:<8} = {p['value']:<14} range {rng:<22} {p['unit']}  {p['doc']}")
    for ph in d["phases"]:
        out.append(f"  phase      {ph['name']}: state {ph['state']} (from {ph['derived_from']}); "
                   f"invariants {ph['invariants']}")
    for tr in d["cycle"]:
        out.append(f"  guard      {tr['guard']}: {tr['function']} crossed {'upwards' if tr['direction'] > 0 else 'downwards'}")
    for s in d["sections"]:
        out.append(f"  section    {s['name']}: coordinates {s['coordinates']}  {s['doc']}")
    for r in d["reversors"]:
        out.append(f"  reversor   {r['name']} ({r['kind']}, {r['phase']}): {r['map']} holds={r['holds']}")
    if d["policy"]:
        out.append(f"  policy     {d['policy']} (bound by a control law)")
    return out


def run(args) -> int:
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
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(run=run)
