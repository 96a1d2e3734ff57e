"""Options and helpers shared by the ``symfactor`` subcommands.

The same expression language and ``--param`` rules serve every command: policies use
``t, z0, zd0, theta0, thetad0`` (liftoff state), named parameters and the whitelisted functions;
``--param NAME=VALUE`` takes a number or a constant expression (``1/6``, ``pi``, ``3*pi/2``),
kept exact.
"""

from __future__ import annotations

import argparse
import json
import sys

from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.expressions import parse_params
from symfactor.symbolic.models import SlipModel, model_from_cli
from symfactor.symbolic.policy import Policy

__all__ = ["add_model_options", "add_policy_options", "model_from_args", "policy_from_args", "emit_json", "parse_vector"]


def add_model_options(p: argparse.ArgumentParser, *, potential: bool = True) -> None:
    p.add_argument("--model", choices=["slip2d", "slip3d"], default="slip2d", help="SLIP model (default slip2d)")
    p.add_argument("--E0", default=None, help="total energy (default 2.1)")
    p.add_argument("--gamma", default=None, help="leg stiffness (default 13 for slip2d, 13.25 for slip3d)")
    p.add_argument("--I", dest="I", default=None, help="moment of inertia (slip3d; default 0.489)")
    if potential:
        p.add_argument("--potential", default=None,
                       help="potential V in y, z, theta, zeta, psi and named parameters (must satisfy P2, P3)")


def add_policy_options(p: argparse.ArgumentParser, *, required: bool = True) -> None:
    p.add_argument("--policy", required=required, help="leg angle phi(t, z0, zd0, theta0, thetad0)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="value of a named parameter (number or constant expression); repeatable")
    p.add_argument("--active-after", choices=["liftoff", "apex"], default="liftoff",
                   help="instant from which the policy holds (apex: toe held clear before t_A = zd0)")


def model_from_args(args) -> SlipModel:
    params = parse_params(getattr(args, "param", []) or [])
    model_params = {k: v for k, v in params.items() if k in {"c_tt", "c_tp", "c_pp"} or
                    (getattr(args, "potential", None) and k in _names_in(args.potential))}
    return model_from_cli(args.model, args.E0, args.gamma, args.I, getattr(args, "potential", None), model_params)


def _names_in(text: str) -> set[str]:
    import re
    return set(re.findall(r"[A-Za-z_][A-Za-z_0-9]*", text or ""))


def policy_from_args(args) -> Policy:
    params = parse_params(args.param)
    return Policy.from_string(args.policy, params, args.active_after)


def parse_vector(text: str, name: str, n: int) -> list[str]:
    """Split ``"a,b[,c,d]"`` into ``n`` decimal strings (validated later at working precision)."""
    parts = [s.strip() for s in text.split(",")] if text else []
    if len(parts) != n or not all(parts):
        raise InvalidParameter(name, text, f"{n} comma-separated numbers")
    return parts


def emit_json(obj) -> None:
    json.dump(obj, sys.stdout, indent=2)
    sys.stdout.write("\n")
