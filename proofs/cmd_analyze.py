"""``symfactor analyze``: the whole story of one leg-angle policy, or of any HybridModel.

``--model lls|PATH`` (a HybridModel) runs :mod:`symfactor.proofs.analyze_hybrid`: the model's
reversors decided, every fixed point with eigenvalues/stability/symmetry, the Section-2 claims
at each, and a phase portrait of the return map in the section coordinates.  For a SLIP model:

Symbolic ``det D_xF_2`` and its value at a symmetric fixed point, global singularity and the
sensing it needs, the involution test for ``R2``, the symmetric fixed points with eigenvalues and
stability, and a phase portrait -- as a terminal summary, ``analysis.json`` and ``analysis.md``
(written together and atomically; a ``--out`` holding files symfactor did not write is refused
unless ``--force``).
"""

from __future__ import annotations


from .cli_common import (DPS_RANGE, add_model_options, add_output_options, add_policy_options, check_count, check_dps, emit_json,
                         model_from_args, output_dir, parse_vector, policy_from_args)


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("analyze", help="full analysis of one policy (symbolic, fixed points, phase portrait)",
                              description=__doc__.splitlines()[0])
    add_model_options(p)
    for a in p._actions:
        if a.dest == "model":
            a.help = ("slip2d (default), slip3d (--policy required), or any HybridModel: a built-in (symfactor "
                      "models, e.g. lls) or a model file PATH (parameters via --param)")
    add_policy_options(p, required=False)
    p.add_argument("--guess", default=None, help="start for Newton: z,zd (slip2d) or z,theta,zd,thetad (slip3d); "
                   "a HybridModel: its section coordinates")
    p.add_argument("--dps", type=int, default=30, help=f"working precision of the fixed points (default 30) ({DPS_RANGE[0]}..{DPS_RANGE[1]} digits on the command line)")
    p.add_argument("--scan-points", type=int, default=9, metavar="N",
                   help="HybridModel: scan grid points per section coordinate (3..12, default 9)")
    add_output_options(p, "analysis")
    p.add_argument("--strides", type=int, default=None,
                   help="strides per orbit in the phase portrait (default 150; a HybridModel 40)")
    p.add_argument("--no-portrait", action="store_true", help="skip the phase portrait")
    p.add_argument("--json", action="store_true", help="print analysis.json to stdout instead of the summary")
    p.set_defaults(run=run)


def run_hybrid(args) -> int:
    """``analyze --model lls|PATH``: description, fixed points, generic claims, phase portrait."""
    from symfactor.symbolic.errors import InvalidParameter

    from .analyze_hybrid import print_hybrid_summary, write_hybrid_analysis
    from .cmd_hybrid import load_model, refuse_slip_options

    refuse_slip_options(args)
    if args.active_after != "liftoff":
        raise InvalidParameter("--active-after", args.active_after, f"nothing for --model {args.model} (a SLIP option)")
    model = load_model(args.model, args.param)
    if not model.runnable:
        raise InvalidParameter("--model", args.model, f"a runnable model; {model.name} has unbound policy variables "
                               f"{list(model.policy)}")
    dps = check_dps(args.dps)
    strides = check_count(40 if args.strides is None else args.strides, "--strides", 1, 100_000)
    points = check_count(args.scan_points, "--scan-points", 3, 12)
    n = len(model.section().coordinates)
    guess = parse_vector(args.guess, "--guess", n) if args.guess else None
    out = output_dir(args.out, force=args.force, command="analyze")
    with out:
        result = write_hybrid_analysis(out, model, dps=dps, guess=guess, portrait=not args.no_portrait,
                                       strides=strides, points=points)
    return _report(args, result, print_hybrid_summary)


def run(args) -> int:
    from .cmd_hybrid import by_kind

    return by_kind(args, slip=_run_slip, hybrid=run_hybrid)(args)


def _run_slip(args) -> int:
    from .analyze import print_summary, write_analysis

    from symfactor.numeric.flight import compile_policy

    if args.policy is None:
        from symfactor.symbolic.errors import InvalidParameter

        raise InvalidParameter("--policy", None, f"a leg-angle policy for --model {args.model} (e.g. --policy "
                               "'pi/2 - k*t')")
    model = model_from_args(args)
    policy = policy_from_args(args)
    compile_policy(model, policy)  # a policy the numerics cannot use (e.g. singular at t=0) is refused here
    check_dps(args.dps)
    args.strides = 150 if args.strides is None else args.strides
    check_count(args.strides, "--strides", 1, 100_000)
    guess = parse_vector(args.guess, "--guess", len(model.reduced)) if args.guess else None
    out = output_dir(args.out, force=args.force, command="analyze")  # every option validated first
    with out:
        result = write_analysis(out, model, policy, guess=guess, dps=args.dps, portrait=not args.no_portrait,
                                strides=args.strides)
    return _report(args, result, print_summary)


def _report(args, result: dict, summary) -> int:
    """``--json``: the analysis on stdout; otherwise the terminal ``summary`` and the files written."""
    if args.json:
        emit_json(result)
    else:
        summary(result)
        print(f"wrote {args.out}/analysis.json, {args.out}/analysis.md"
              + (f", {args.out}/phase_portrait.png" if result.get("phase_portrait") else ""))
    return 0
