"""Options and helpers shared by the ``symfactor`` subcommands.

The same expression language and ``--param`` rules serve every command: policies use
``t, z0, zd0, theta0, thetad0`` (liftoff state), named parameters and the whitelisted functions;
``--param NAME=VALUE`` takes a number or a constant expression (``1/6``, ``pi``, ``3*pi/2``),
kept exact.  Every ``--param`` must be used: by the policy, by the potential given with
``--potential``, or (slip3d) by the default pitch potential (``c_tt``, ``c_tp``, ``c_pp``).  The
model's own constants have their own options (``--E0``, ``--gamma``, ``--I``); a policy that uses
``E0`` (e.g. Raibert's (45)) takes the model's value.
"""

from __future__ import annotations

import argparse
import json
import sys

from symfactor.numeric.precision import check_dps as _check_dps
from symfactor.symbolic.errors import InvalidParameter, SymfactorError
from symfactor.symbolic.expressions import (CONSTANTS, FUNCTIONS, MAX_DEPTH, MAX_LENGTH, MAX_LOG10, MAX_TOWER,
                                            check_real, expression_names, parse_constant, parse_expression,
                                            parse_params)
from symfactor.symbolic.models import (BUILTIN_DEFAULTS, DEFAULT_3D, MODEL_BOUNDS, MODEL_CONSTANT_BOUND, SlipModel,
                                       model_from_cli)
from symfactor.symbolic.policy import POLICY_VARIABLES, Policy

__all__ = ["add_model_options", "add_policy_options", "model_from_args", "policy_from_args", "emit_json",
           "parse_vector", "check_dps", "check_count", "output_dir", "add_output_options", "split_list", "DPS_RANGE",
           "DPS_HELP"]

#: Working precisions accepted on the command line (decimal digits).  The upper limit is what
#: still answers within seconds: a slip2d fixed point (``fixed-point``, policy (49)) took 2.8 s at
#: 30 digits, 6.3 s at 100, 21 s at 200 and 124 s at 400 (cost ~ dps^2.5; measured on 2 shared
#: cores).  Higher precision is available from the Python API (``numeric``, up to 2000 digits).
DPS_RANGE = (15, 100)
#: One sentence for the ``--help`` of every command taking ``--dps``.
DPS_HELP = (f"working precision in decimal digits, {DPS_RANGE[0]}..{DPS_RANGE[1]} (a slip2d fixed point takes "
            "~3 s at 30 digits, ~6 s at 100)")
#: Names with options of their own; ``--param`` may not set them.
_MODEL_OPTIONS = {"E0": "--E0", "gamma": "--gamma", "I": "--I"}
_PITCH_PARAMS = frozenset(k for k in DEFAULT_3D if k.startswith("c_"))


def add_model_options(p: argparse.ArgumentParser, *, potential: bool = True) -> None:
    p.add_argument("--model", default="slip2d", help="slip2d (default), slip3d, another built-in (symfactor models) or a "
                                                     "model file PATH")
    (_, e_hi), (_, g_hi), (i_lo, i_hi) = (MODEL_BOUNDS[k] for k in ("E0", "gamma", "I"))
    p.add_argument("--E0", default=None, help=f"total energy (default 2.1; 0 < E0 <= {e_hi})")
    p.add_argument("--gamma", default=None,
                   help=f"leg stiffness (default 13 for slip2d, 13.25 for slip3d; 0 < gamma <= {g_hi})")
    p.add_argument("--I", dest="I", default=None,
                   help=f"moment of inertia (slip3d; default 0.489; {float(i_lo):g} <= I <= {i_hi})")
    if potential:
        p.add_argument("--potential", default=None,
                       help="potential V in y, z, theta, zeta, psi and named parameters (must satisfy P2, P3)")


def add_policy_options(p: argparse.ArgumentParser, *, required: bool = True) -> None:
    p.add_argument("--policy", required=required,
                   help=f"leg angle phi(t, z0, zd0, theta0, thetad0), defined from liftoff t=0 (ASCII, at most "
                        f"{MAX_LENGTH} characters, nesting depth {MAX_DEPTH}, {MAX_TOWER} nested variable exponents, "
                        f"constants finite and within 1e-{MAX_LOG10}..1e{MAX_LOG10}; use --policy=-t for a leading "
                        "minus); for another --model with a policy variable (derive, fixed-point, orbit): phi(t, "
                        "<state>0 of the guard's phase), e.g. y0, z0, yd0, zd0; refused by the other commands")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="value of a named parameter (number or constant expression); repeatable; model "
                        f"constants (c_tt, c_tp, c_pp, potential parameters) within +-{MODEL_CONSTANT_BOUND}")
    p.add_argument("--active-after", choices=["liftoff", "apex"], default="liftoff",
                   help="instant from which the policy holds (apex: toe held clear before t_A = zd0)")


def _names_in(text: str | None, what: str) -> set[str]:
    """Names used by a policy or potential text, read by the whitelist parser (so a bad text
    -- non-ASCII look-alike letters, syntax, nesting -- is reported as such, never as a made-up
    parameter name)."""
    if text is None:
        return set()
    reserved = set(FUNCTIONS) | set(CONSTANTS) | {"y", "z", "theta", "zeta", "psi"}
    return expression_names(text, what) - reserved


def _all_params(args) -> dict:
    """``--param`` items parsed once, with repeated names and model constants refused."""
    cached = getattr(args, "_parsed_params", None)
    if cached is not None:
        return cached
    items = getattr(args, "param", None) or []
    seen: set[str] = set()
    for item in items:
        if "=" not in item:  # before the duplicate check: '--param k' is a missing value, not a repeat
            raise InvalidParameter("--param", item, "NAME=VALUE, e.g. k=1/6")
        name = item.split("=", 1)[0].strip()
        if name in seen:
            raise InvalidParameter(name, item, "each --param NAME given once")
        seen.add(name)
        if name in _MODEL_OPTIONS:
            raise InvalidParameter("--param", item, f"{_MODEL_OPTIONS[name]} VALUE to set the model's {name}")
    params = parse_params(items)
    setattr(args, "_parsed_params", params)
    return params


def _model_param_names(args) -> set[str]:
    names = _names_in(getattr(args, "potential", None), "potential")
    if getattr(args, "potential", None) is None:  # the default potential's constants (slip3d: the pitch's)
        names |= set(BUILTIN_DEFAULTS.get(args.model, {})) - set(_MODEL_OPTIONS)
    return names


def model_from_args(args) -> SlipModel:
    """The model of ``--model --E0 --gamma --I --potential`` and its ``--param`` constants."""
    params = _all_params(args)
    names = _model_param_names(args)
    model_params = {k: v for k, v in params.items() if k in names}
    _check_all_used(args, params)
    return model_from_cli(args.model, args.E0, args.gamma, args.I, getattr(args, "potential", None), model_params)


def policy_from_args(args) -> Policy:
    """The policy of ``--policy --param --active-after``; unused ``--param`` names are refused."""
    params = _all_params(args)
    policy = Policy.from_string(args.policy, params, args.active_after)
    used = {s.name for s in policy.parameter_symbols}
    _check_all_used(args, params, policy_names=used)
    # The parameters are symbols in ``policy.expr``, so the parser's constant limits (magnitude,
    # root order) saw them as variables: parse again with the VALUES (and the model's E0 where it is
    # known), so that e.g. 'alpha_A**294634.5**alpha_A' with alpha_A=4 is refused instead of making
    # SymPy expand 4**(7.5e21) when the values are substituted.
    values = dict(params)
    values.setdefault("E0", _cli_E0(args))
    bound = parse_expression(args.policy, dict(POLICY_VARIABLES), values, what="policy (with its parameter values)")
    check_real(bound, args.policy, "policy (with its --param values)")
    return Policy(policy.expr, {k: v for k, v in params.items() if k in used}, policy.active_after, policy.name)


def _cli_E0(args):
    """The model's E0 for the policy check: ``--E0`` if it parses (errors are the model's to report),
    else the default; a symbol when neither applies."""
    import sympy as sp

    from symfactor.symbolic.expressions import exact_number

    text = getattr(args, "E0", None)
    if text is None:
        # the built-in model's default E0, else a symbol
        return BUILTIN_DEFAULTS.get(getattr(args, "model", "slip2d"), {}).get("E0", sp.Symbol("E0", real=True))
    try:
        return exact_number(text, "--E0")
    except SymfactorError:
        return sp.Symbol("E0", real=True)


def _check_all_used(args, params, policy_names: set[str] | None = None) -> None:
    if policy_names is None:
        if getattr(args, "policy", None) is None:
            policy_names = set()
        else:
            policy_names = _names_in(args.policy, "policy") - set(POLICY_VARIABLES)
    model_names = _model_param_names(args) if hasattr(args, "model") else set()
    for name, value in params.items():
        if name not in policy_names and name not in model_names:
            raise InvalidParameter(
                name, str(value),
                f"a parameter of the policy {sorted(policy_names) or '(none)'} or of the model "
                f"{sorted(model_names) or '(none)'}; check the spelling")


def check_dps(dps, name: str = "--dps") -> int:
    """Validate a working precision from the command line: :func:`symfactor.numeric.precision.check_dps`
    with the command line's documented ``DPS_RANGE``."""
    lo, hi = DPS_RANGE
    return _check_dps(dps, name, lo=lo, hi=hi, note="the command line's limit, so that every command answers "
                                                    "within seconds; the Python API accepts more")


def check_count(value, name: str, lo: int, hi: int) -> int:
    """Validate an integer count (strides, grid points...) in ``[lo, hi]``."""
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise InvalidParameter(name, value, f"an integer between {lo} and {hi}")
    return value


def add_output_options(p: argparse.ArgumentParser, default: str | None, *, what: str = "output directory") -> None:
    """``--out DIR`` and ``--force`` (write into a directory holding files symfactor did not write)."""
    if default is None:
        p.add_argument("--out", required=True, metavar="DIR", help=f"{what}")
    else:
        p.add_argument("--out", default=default, metavar="DIR", help=f"{what} (default ./{default})")
    p.add_argument("--force", action="store_true",
                   help="write even if --out holds files symfactor did not write (they are kept unless a "
                        "file of the same name is written); without it such a directory is refused")


def output_dir(path, name: str = "--out", *, force: bool = False, command: str = "symfactor", prune: bool = True):
    """The checked :class:`~symfactor.proofs.output.OutputDir` for ``--out`` (refused at once,
    exit 2 naming ``name``, when it is a file, not writable, or holds files not written by
    symfactor and ``force`` is off).  Nothing is created until it is entered as a context."""
    from .output import OutputDir

    return OutputDir(path, force=force, command=command, name=name, prune=prune).check()


def split_list(text, name: str, choices=None) -> list[str] | None:
    """``"a,b"`` -> ``["a", "b"]``; ``None`` (option not given) -> ``None``.  A value with no
    names (``""``, ``","``) or, with ``choices``, an unknown name is refused naming ``name``."""
    if text is None:
        return None
    items = [s.strip() for s in str(text).split(",")]
    names = [s for s in items if s]
    allowed = f"comma-separated names among {', '.join(choices)}" if choices else "comma-separated names or patterns"
    if not names or len(names) != len(items):
        raise InvalidParameter(name, text, allowed + " (no empty items)")
    if choices is not None:
        bad = [s for s in names if s not in choices]
        if bad:
            raise InvalidParameter(name, ",".join(bad), allowed)
    return names


def parse_vector(text: str, name: str, n: int) -> list[str]:
    """Split ``"a,b[,c,d]"`` into ``n`` decimal strings (validated later at working precision)."""
    parts = [s.strip() for s in text.split(",")] if text else []
    if len(parts) != n or not all(parts):
        raise InvalidParameter(name, text, f"{n} comma-separated numbers")
    for part in parts:  # each entry through the whitelist parser: 1/0, log(0), towers refused here
        try:
            parse_constant(part, name)
        except SymfactorError as exc:
            why = getattr(exc, "expected", None) or getattr(exc, "reason", None) or str(exc)
            raise InvalidParameter(name, text, f"{n} comma-separated finite real numbers; entry {part!r}: {why}") from None
    return parts


def emit_json(obj) -> None:
    json.dump(obj, sys.stdout, indent=2)
    sys.stdout.write("\n")
