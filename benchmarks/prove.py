"""Time per computer-assisted proof beside the MPFR fixed-point time of the same gait, in one run.

For every gait of :data:`symfactor.proofs.prove.PAPER_GAITS` (the five Fig. 3(a) gaits, the Fig. 5
3DoF gait, the det-misleading 2DoF gait) and for the LLS gaits A and B (a HybridModel:
``fixed_points(lls(), guess=...)`` and ``prove_hybrid_fixed_point(center=...)``): the wall and CPU time of the MPFR fixed-point search
(``find_fixed_point``, dps 30, structural scan + Newton) and of the ball-arithmetic proof from
that centre (``prove_fixed_point(center=...)``: R at the centre, R and DR over the box, Krawczyk,
eigenvalue enclosures, the neutral-case certificates), with the verdict and the class.

    python3 benchmarks/prove.py [--dps 30] [--only GLOB] [--repeat N] [--json]

With ``--repeat N`` every timing is the median of N runs (the fixed-point search and the proof are
both repeated; the verdict and class must be the same in every run).

Acceptance (issue 12): all ball proofs together < 60 s on this machine (moonshot < 10 s).
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import statistics
import time

from symfactor.numeric.ball.proof import prove_fixed_point
from symfactor.numeric.fixed_point import find_fixed_point
from symfactor.proofs.prove import PAPER_GAITS

#: HybridModel gaits: (id, model factory, MPFR Newton start (a guess only), class to prove)
HYBRID_GAITS = (("lls.A", "lls", ("-0.179346", "1.364177"), "asymptotically stable"),
                ("lls.B", "lls", ("-0.760639", "5.155379"), "unstable"))


def _timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def _only(found):
    (fp,) = found  # the Newton start finds exactly one fixed point
    return fp


def _row(gid, search, prove, repeat: int) -> dict:
    """Median wall/CPU seconds of ``repeat`` runs of the MPFR search and of the proof from its centre."""
    t = {k: [] for k in ("mpfr_wall", "mpfr_cpu", "ball_wall", "ball_cpu")}
    outcomes = set()
    for _ in range(repeat):
        fp, w, c = _timed(search)
        t["mpfr_wall"].append(w)
        t["mpfr_cpu"].append(c)
        p, w, c = _timed(lambda: prove(fp))
        t["ball_wall"].append(w)
        t["ball_cpu"].append(c)
        outcomes.add((p.verdict, p.stability, f"{float(p.radius):.3e}"))
    if len(outcomes) != 1:
        raise RuntimeError(f"{gid}: the repeated proofs disagree: {sorted(outcomes)}")
    return {"id": gid, "verdict": p.verdict, "stability": p.stability, "radius": f"{float(p.radius):.3e}",
            **{k: round(statistics.median(v), 3) for k, v in t.items()},
            "krawczyk_contraction": p.details.get("krawczyk_contraction"), "repeat": repeat}


def run(dps: int, only: str | None, repeat: int = 1):
    rows = []
    for g in PAPER_GAITS:
        if only and not fnmatch.fnmatch(g.id, only):
            continue
        model, policy = g.build()
        rows.append(_row(g.id, lambda: find_fixed_point(model, policy, dps=dps),
                         lambda fp: prove_fixed_point(model, policy, dps=dps, center=fp.x, claim=g.claim), repeat))
    from symfactor.numeric.ball.hybrid_proof import prove_hybrid_fixed_point
    from symfactor.numeric.hybrid_fixed_point import fixed_points
    from symfactor.symbolic.models import builtin_model

    for gid, name, guess, claim in HYBRID_GAITS:
        if only and not fnmatch.fnmatch(gid, only):
            continue
        model = builtin_model(name)
        rows.append(_row(gid, lambda: _only(fixed_points(model, dps=dps, guess=list(guess))),
                         lambda fp: prove_hybrid_fixed_point(model, dps=dps, center=fp.x, claim=claim), repeat))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dps", type=int, default=30)
    ap.add_argument("--only", default=None)
    ap.add_argument("--repeat", type=int, default=1, help="median of this many runs (default 1)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    if a.repeat < 1:
        ap.error(f"--repeat: received {a.repeat}, expected an integer >= 1")
    rows = run(a.dps, a.only, a.repeat)
    total = {k: round(sum(r[k] for r in rows), 3) for k in ("mpfr_wall", "mpfr_cpu", "ball_wall", "ball_cpu")}
    if a.json:
        print(json.dumps({"dps": a.dps, "repeat": a.repeat, "rows": rows, "total": total}, indent=2))
        return
    print(f"{'gait':<20} {'verdict':<11} {'class':<28} {'radius':<10} {'MPFR wall/cpu s':>16} {'ball wall/cpu s':>16}")
    for r in rows:
        print(f"{r['id']:<20} {r['verdict']:<11} {r['stability']:<28} {r['radius']:<10} "
              f"{r['mpfr_wall']:>7.2f}/{r['mpfr_cpu']:<7.2f}  {r['ball_wall']:>7.2f}/{r['ball_cpu']:<7.2f}")
    print(f"{'total':<71} {total['mpfr_wall']:>7.2f}/{total['mpfr_cpu']:<7.2f}  "
          f"{total['ball_wall']:>7.2f}/{total['ball_cpu']:<7.2f}")


if __name__ == "__main__":
    main()
