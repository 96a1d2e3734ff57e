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
           "involution_json"]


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


def _limited(fn, what):
    def run(args) -> int:
        lo, hi = TIME_LIMIT_RANGE
        seconds = args.time_limit
        if not (lo <= seconds <= hi):
            raise InvalidParameter("--time-limit", seconds, f"seconds in {lo:g}..{hi:g}")
        model, policy = _inputs(args)
        with time_limit(seconds, f"derive {what}"):
            obj = fn(model, policy)
        return _print(obj, args)
    return run


run_det = _limited(det_json, "det")
run_singular = _limited(singular_json, "singular")
run_involution = _limited(involution_json, "involution")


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
