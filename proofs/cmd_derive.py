"""``symfactor derive``: symbolic results for any model and policy, and the LaTeX document.

Sub-subcommands (issue 2, command-line contract):

* ``derive det --model ... --policy EXPR [--param NAME=VALUE ...] [--json]`` --
  :math:`\\det D_xF_2` (eq. (31)/(33)) as a function of ``t, z0, zd0[, theta0, thetad0]`` (to be
  evaluated at ``t = t_TD``), its value at a symmetric fixed point, and LaTeX;
  JSON keys ``det``, ``det_at_symmetric_fixed_point``, ``latex``.
* ``derive singular ...`` -- is the flight map globally singular (PDE (40))?
  JSON keys ``globally_singular``, ``residual``, ``counterexample``.
* ``derive involution ...`` -- Lemma 2 for the flight factor :math:`R_2 = F_2\\circ G`;
  JSON keys ``involution``, ``condition``, ``counterexample`` (contract), plus ``proved`` and
  ``status`` (``proved`` | ``refuted`` | ``numerical evidence`` | ``undecided``; an undecided check
  has ``involution: false``), ``proof`` and ``evidence``.
* ``derive latex --out DIR [--pdf]`` -- the standalone document of all derivations.

``--model slip2d|slip3d`` (the default) runs the SLIP derivations above.  Any other ``--model``
(a built-in or a model file PATH) goes through :mod:`symfactor.symbolic.hybrid_flight_map`: the
touchdown map of the phase with a closed-form ``flow`` whose guard has a policy variable, with the
policy in ``t`` and the phase's start state ``<name>0`` (and the model's parameters); ``--param``
sets a model parameter (if it is one) or a policy parameter.  A model without such a phase
(``lls``, ``oscillator``) gets exit 2 and one line saying why.  JSON keys as above plus ``model``,
``route`` (``"generic"``), ``touchdown_map`` and ``pde``; for ``det``,
``det_at_symmetric_fixed_point`` is an object ``{branch of the guard: det}`` at the start states
with ``F(x0) = G x0`` (``null`` without a flight reversor; ``symmetric_touchdown`` gives the
touchdown time there and the remaining conditions, or why there is none).

One naming rule for both routes: ``det`` is a function of the flight's start state ``t, z0, zd0,
...`` (the names a policy uses); everything at the symmetric point (``det_at_symmetric_fixed_point``,
its branch keys, ``symmetric_touchdown``) is written in the touchdown state ``G x0`` named by the
model's declared state (``z, zd, ...``: the fixed point's own coordinates, the form of eq. (50)),
so the SLIP route's string and the generic route's toe-ahead branch are the same expression;
``symmetric_touchdown.coordinates`` lists the names.

Policy expressions are parsed by the whitelist parser; a malformed or unsafe expression is a
:class:`~symfactor.symbolic.errors.InvalidExpression` (exit status 2, one line), and so is a policy
that is not real-valued once its parameters and the model's ``E0`` are substituted
(``t + sqrt(-1)``, ``t*2**(100*sqrt(-1))``, ``t + acos(2)``, ``t + sqrt(1 - E0)``).
"""

from __future__ import annotations

import sympy as sp

from symfactor.proofs.cli_common import (add_model_options, add_output_options, add_policy_options, emit_json,
                                         model_from_args, policy_from_args)
from symfactor.proofs.time_limit import time_limit
from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.expressions import check_real

__all__ = ["add_parser", "run_det", "run_singular", "run_involution", "run_latex", "det_json", "singular_json",
           "involution_json", "hybrid_inputs", "hybrid_model_and_policy"]


def det_json(model, policy) -> dict:
    """The ``derive det`` JSON object for ``model`` and ``policy``."""
    from symfactor.symbolic.flight_map import det_at_symmetric_fixed_point, det_flight_map
    from symfactor.symbolic.latex import latex_of

    det = det_flight_map(model, policy)
    at_fp = sp.factor(sp.together(det_at_symmetric_fixed_point(model, policy)))
    return {"det": sp.sstr(det), "det_at_symmetric_fixed_point": sp.sstr(at_fp),
            "latex": r"\det D_xF_2 = " + latex_of(det) + r"\Big|_{t = t_{TD}}"}


def singular_json(model, policy) -> dict:
    """The ``derive singular`` JSON object."""
    from symfactor.symbolic.characteristics import classify_singular

    res = classify_singular(model, policy)
    out = res.to_json()
    out["proof"] = res.proof
    out["sensing"] = res.sensing
    out["apex_form"] = None if res.apex_form is None else sp.sstr(res.apex_form)
    return out


def involution_json(model, policy) -> dict:
    """The ``derive involution`` JSON object (:meth:`InvolutionResult.to_json`).

    Keys ``involution`` (true only for a proof or numerical evidence), ``condition``,
    ``counterexample`` (the contract), plus ``proved``, ``status`` (``proved``, ``refuted``,
    ``numerical evidence`` or ``undecided``), ``proof`` and ``evidence``.
    """
    from symfactor.symbolic.involution import check_flight_involution

    return check_flight_involution(model, policy).to_json()


def _print(obj: dict, args) -> int:
    if args.json:
        emit_json(obj)
    else:
        for key, value in obj.items():
            print(f"{key}: {value}")
    return 0


def _inputs(args):
    """Model and policy of the command line; a policy that is complex or infinite once its
    parameters and the model's ``E0`` are substituted is refused (exit 2) instead of yielding a
    determinant full of ``zoo`` and ``I``."""
    policy = policy_from_args(args)  # the policy first: refusing a bad one needs no model
    model = model_from_args(args)
    check_real(policy.bound(model), args.policy, "policy (with its parameters and the model's E0)")
    return model, policy


#: Default and range of ``--time-limit`` (seconds).  Every policy of the paper derives in
#: under 2 s here; the limit turns a policy that is valid but too heavy for SymPy (e.g. a sum of
#: many 16-deep nestings) into a one-line answer instead of a hang.
TIME_LIMIT_DEFAULT, TIME_LIMIT_RANGE = 60.0, (1.0, 3600.0)


_SLIP_OPTIONS = ("E0", "gamma", "I", "potential")


def hybrid_inputs(args, *, need_reversor: bool = False):
    """``(FlightPhase, policy expression)`` of ``--model M --policy EXPR --param ...`` for a model
    that is not a built-in SLIP (:func:`symfactor.symbolic.hybrid_flight_map.flight_phase`).

    ``--param NAME=VALUE`` sets the model parameter NAME if there is one, else a parameter of the
    policy; the policy uses ``t``, the start-state symbols and the model's parameters (their
    values).  SLIP options and ``--active-after apex`` are refused in one line.
    """
    from symfactor.proofs.cmd_hybrid import load_model
    from symfactor.symbolic.hybrid_flight_map import flight_phase

    for opt in _SLIP_OPTIONS:
        if getattr(args, opt, None) is not None:
            raise InvalidParameter(f"--{opt}", getattr(args, opt), f"no such option for --model {args.model} "
                                   "(a SLIP option; model parameters go through --param NAME=VALUE)")
    if getattr(args, "active_after", "liftoff") != "liftoff":
        raise InvalidParameter("--active-after", args.active_after, f"liftoff for --model {args.model} (the generic "
                               "route applies the policy from the start of the flight phase)")
    model, policy_params = _model_and_policy_params(args, load_model(args.model))
    fp = flight_phase(model, need_reversor=need_reversor)
    return fp, _parse_policy(args.policy, fp.variables, model, policy_params)


def _model_and_policy_params(args, model):
    """``(model with the model's --param values, {policy parameter: value})``: ``--param NAME=VALUE``
    sets the model parameter NAME if there is one, else a parameter of the policy."""
    from symfactor.symbolic.expressions import parse_constant

    model_params, policy_params = {}, {}
    names = {p.name for p in model.parameters}
    for item in args.param or ():
        if "=" not in item:
            raise InvalidParameter("--param", item, "NAME=VALUE, e.g. k=1/6")
        name, value = (x.strip() for x in item.split("=", 1))
        target = model_params if name in names else policy_params
        if name in model_params or name in policy_params:
            raise InvalidParameter(name, item, "each --param NAME given once")
        target[name] = parse_constant(value, name)
    return (model.with_params(**model_params) if model_params else model), policy_params


def _parse_policy(text: str, variables: dict, model, policy_params: dict):
    """The policy text parsed by the whitelist parser in ``variables`` (``t`` and the start state),
    the model's and the policy's parameter values substituted; an unused policy parameter, a name
    the parser does not know and a value that is not real are refused (one line)."""
    from symfactor.symbolic.expressions import expression_names, parse_expression

    used = expression_names(text, "policy")
    for name, value in policy_params.items():
        if name not in used:
            raise InvalidParameter(name, str(value), f"a parameter of the policy or of the model "
                                                     f"{sorted(p.name for p in model.parameters)}; check the spelling")
    values = {k: v for k, v in model.values.items() if k not in variables}
    values.update(policy_params)
    expr = parse_expression(text, variables, values, what="policy")
    check_real(expr, text, "policy (with its parameters and the model's)")
    return expr


def hybrid_model_and_policy(args):
    """``(model, policy)`` of ``--model M [--policy EXPR] [--param ...]`` for the HybridModel engine
    (``fixed-point``, ``orbit``: :class:`~symfactor.numeric.hybrid_map.HybridMap` ``policy=``).

    The policy binds the model's policy variable (a guard's ``policy``): an expression in ``t`` (time
    since the guard's phase began) and that phase's start state ``<name>0``, with ``--param`` as in
    :func:`hybrid_inputs`.  ``policy`` is ``None`` for a model without a policy variable.

    Raises
    ------
    InvalidParameter
        One line: ``--policy`` for a model without a policy variable, or missing for one with a
        policy variable; several policy variables (bound from Python only); ``--active-after apex``.
    """
    from symfactor.proofs.cmd_hybrid import load_model
    from symfactor.symbolic.models.hybrid import FLOW_TIME
    from symfactor.symbolic.policy import Policy

    model, policy_params = _model_and_policy_params(args, load_model(args.model))
    text = getattr(args, "policy", None)
    if not model.policy:
        if text is not None:
            raise InvalidParameter("--policy", text, f"no --policy for --model {args.model}: it declares no policy "
                                   "variable (its control law is part of the model)")
        if policy_params:
            name = next(iter(policy_params))
            raise InvalidParameter("--param", name, f"NAME one of the parameters of {model.name}: "
                                   f"{[p.name for p in model.parameters]}")
        return model, None
    if getattr(args, "active_after", "liftoff") != "liftoff":
        raise InvalidParameter("--active-after", args.active_after, f"liftoff for --model {args.model} (the policy "
                               "holds from the start of its guard's phase)")
    if len(model.policy) > 1:
        raise InvalidParameter("--policy", text, f"one policy variable; {model.name} has {list(model.policy)} "
                               "(bind them from Python: HybridMap(model, policy={name: Policy}))")
    (name,) = model.policy
    starts = {f"{s}0": sp.Symbol(f"{s}0", real=True) for tr in model.cycle if tr.guard.policy == name
              for s in model.phase(tr.phase).state}
    if text is None:
        raise InvalidParameter("--policy", None, f"a policy {name}(t, {', '.join(starts)}) for the policy variable "
                               f"{name!r} of {model.name}")
    expr = _parse_policy(text, {"t": FLOW_TIME, **starts}, model, policy_params)
    return model, Policy(expr, {}, "liftoff", name=text)


def hybrid_det_json(fp, expr) -> dict:
    """The ``derive det`` JSON object for a model through the generic route."""
    from symfactor.symbolic.errors import NotApplicable
    from symfactor.symbolic.hybrid_flight_map import (det_at_symmetric_touchdown, det_touchdown_map,
                                                      general_determinant, touchdown_map)
    from symfactor.symbolic.latex import latex_of

    det = det_touchdown_map(fp, expr)
    hd = general_determinant(fp)
    try:
        sym = det_at_symmetric_touchdown(fp, expr).to_dict()
        at_fp = sym.pop("det")
    except NotApplicable as exc:
        sym, at_fp = {"why_not": str(exc)}, None
    return {"det": sp.sstr(det), "det_at_symmetric_fixed_point": at_fp,
            "latex": r"\det D_xF = " + latex_of(det) + r"\Big|_{t = t_{TD}}",
            "model": fp.model, "route": "generic", "phase": fp.phase.name, "guard": fp.guard.name,
            "start": [s.name for s in fp.start], "touchdown_map": [sp.sstr(e) for e in touchdown_map(fp)],
            "pde": hd.pde(), "symmetric_touchdown": sym}


def hybrid_singular_json(fp, expr) -> dict:
    from symfactor.symbolic.hybrid_flight_map import classify_singular

    return dict(classify_singular(fp, expr).to_json(), model=fp.model, route="generic")


def hybrid_involution_json(fp, expr) -> dict:
    from symfactor.symbolic.hybrid_flight_map import check_involution

    return dict(check_involution(fp, expr).to_json(), model=fp.model, route="generic",
                reversor=fp.reversor_name)


def _limited(fn, what, generic=None, need_reversor=False):
    def run(args) -> int:
        lo, hi = TIME_LIMIT_RANGE
        seconds = args.time_limit
        if not (lo <= seconds <= hi):
            raise InvalidParameter("--time-limit", seconds, f"seconds in {lo:g}..{hi:g}")
        from symfactor.proofs.cmd_hybrid import by_kind

        def generic_route():  # not a built-in SLIP: the generic route
            fp, expr = hybrid_inputs(args, need_reversor=need_reversor)
            with time_limit(seconds, f"derive {what}"):
                return generic(fp, expr)

        def slip_route():
            model, policy = _inputs(args)
            with time_limit(seconds, f"derive {what}"):
                return fn(model, policy)

        return _print(by_kind(args, slip=slip_route, hybrid=generic_route)(), args)
    return run


run_det = _limited(det_json, "det", hybrid_det_json)
run_singular = _limited(singular_json, "singular", hybrid_singular_json)
run_involution = _limited(involution_json, "involution", hybrid_involution_json, need_reversor=True)


def run_latex(args) -> int:
    from symfactor.proofs.latex_document import write

    paths = write(args.out, pdf=args.pdf, force=args.force)
    for kind, path in paths.items():
        print(f"{kind}: {path}")
    return 0


def add_parser(subparsers) -> None:
    """Add ``derive`` with its sub-subcommands ``det``, ``singular``, ``involution``, ``latex``."""
    p = subparsers.add_parser("derive", help="symbolic results (det D_xF_2, singularity, involution, LaTeX)")
    sub = p.add_subparsers(dest="derive_command", required=True, parser_class=type(p))
    for name, fn, text in (("det", run_det, "det D_xF_2 for a policy (eqs. (31), (33)) and at a symmetric fixed point"),
                           ("singular", run_singular, "is the flight map globally singular (PDE (40))?"),
                           ("involution", run_involution, "Lemma 2 for R2 = F2 o G (Appendix A)")):
        q = sub.add_parser(name, help=text)
        add_model_options(q)
        add_policy_options(q)
        q.add_argument("--json", action="store_true", help="print JSON")
        q.add_argument("--time-limit", type=float, default=TIME_LIMIT_DEFAULT, metavar="SECONDS",
                       help=f"give up (exit 2, one line) after this many seconds; default {TIME_LIMIT_DEFAULT:g}, "
                            f"range {TIME_LIMIT_RANGE[0]:g}..{TIME_LIMIT_RANGE[1]:g}")
        q.set_defaults(run=fn)
    q = sub.add_parser("latex", help="write the standalone LaTeX document of all derivations")
    add_output_options(q, None)
    q.add_argument("--pdf", action="store_true", help="also compile it with pdflatex")
    q.set_defaults(run=run_latex)
