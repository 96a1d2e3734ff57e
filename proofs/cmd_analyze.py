"""``symfactor analyze``: the whole story of one leg-angle policy.

Symbolic ``det D_xF_2`` and its value at a symmetric fixed point, global singularity and the
sensing it needs, the involution test for ``R2``, the symmetric fixed points with eigenvalues and
stability, and a phase portrait -- as a terminal summary, ``analysis.json`` and ``analysis.md``
(written together and atomically; a ``--out`` holding files symfactor did not write is refused
unless ``--force``).
"""

from __future__ import annotations


from .cli_common import (add_model_options, add_output_options, add_policy_options, check_count, check_dps, emit_json,
                         model_from_args, output_dir, parse_vector, policy_from_args)


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("analyze", help="full analysis of one policy (symbolic, fixed points, phase portrait)",
                              description=__doc__.splitlines()[0])
    add_model_options(p)
    add_policy_options(p)
    p.add_argument("--guess", default=None, help="start for Newton: z,zd (slip2d) or z,theta,zd,thetad (slip3d)")
    p.add_argument("--dps", type=int, default=30, help="working precision of the fixed points (default 30)")
    add_output_options(p, "analysis")
    p.add_argument("--strides", type=int, default=150, help="strides per orbit in the phase portrait (default 150)")
    p.add_argument("--no-portrait", action="store_true", help="skip the phase portrait")
    p.add_argument("--json", action="store_true", help="print analysis.json to stdout instead of the summary")
    p.set_defaults(run=run)


def run(args) -> int:
    from .analyze import print_summary, write_analysis

    from symfactor.numeric.flight import compile_policy

    model = model_from_args(args)
    policy = policy_from_args(args)
    compile_policy(model, policy)  # a policy the numerics cannot use (e.g. singular at t=0) is refused here
    check_dps(args.dps)
    check_count(args.strides, "--strides", 1, 100_000)
    guess = parse_vector(args.guess, "--guess", len(model.reduced)) if args.guess else None
    out = output_dir(args.out, force=args.force, command="analyze")  # every option validated first
    with out:
        result = write_analysis(out, model, policy, guess=guess, dps=args.dps, portrait=not args.no_portrait,
                                strides=args.strides)
    if args.json:
        emit_json(result)
    else:
        print_summary(result)
        print(f"wrote {args.out}/analysis.json, {args.out}/analysis.md"
              + (f", {args.out}/phase_portrait.png" if result.get("phase_portrait") else ""))
    return 0
