"""Time per computer-assisted proof beside the MPFR fixed-point time of the same gait, in one run.

For every gait of :data:`symfactor.proofs.prove.PAPER_GAITS` (the five Fig. 3(a) gaits, the Fig. 5
3DoF gait, the det-misleading 2DoF gait) and for the LLS gaits A and B (a HybridModel:
``fixed_points(lls(), guess=...)`` and ``prove_hybrid_fixed_point(center=...)``): the wall and CPU time of the MPFR fixed-point search
(``find_fixed_point``, dps 30, structural scan + Newton) and of the ball-arithmetic proof from
that centre (``prove_fixed_point(center=...)``: R at the centre, R and DR over the box, Krawczyk,
eigenvalue enclosures, the neutral-case certificates), with the verdict and the class.

    python3 benchmarks/prove.py [--dps 30] [--only GLOB] [--json]

Acceptance (issue 12): all ball proofs together < 60 s on this machine (moonshot < 10 s).
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import time

from symfactor.numeric.ball.proof import prove_fixed_point
from symfactor.numeric.fixed_point import find_fixed_point
from symfactor.proofs.prove import PAPER_GAITS

#: HybridModel gaits: (id, model factory, MPFR Newton start (a guess only), class to prove)
HYBRID_GAITS = (("lls.A", "lls", ("-0.179346", "1.364177"), "asymptotically stable"),
                ("lls.B", "lls", ("-0.760639", "5.155379"), "unstable"))


def run(dps: int, only: str | None):
    rows = []
    for g in PAPER_GAITS:
        if only and not fnmatch.fnmatch(g.id, only):
            continue
        model, policy = g.build()
        w0, c0 = time.perf_counter(), time.process_time()
        fp = find_fixed_point(model, policy, dps=dps)
        mp_wall, mp_cpu = time.perf_counter() - w0, time.process_time() - c0
        w0, c0 = time.perf_counter(), time.process_time()
        p = prove_fixed_point(model, policy, dps=dps, center=fp.x, claim=g.claim)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        rows.append({"id": g.id, "verdict": p.verdict, "stability": p.stability, "radius": f"{float(p.radius):.3e}",
                     "mpfr_wall": round(mp_wall, 3), "mpfr_cpu": round(mp_cpu, 3),
                     "ball_wall": round(wall, 3), "ball_cpu": round(cpu, 3),
                     "krawczyk_contraction": p.details.get("krawczyk_contraction")})
    from symfactor.numeric.ball.hybrid_proof import prove_hybrid_fixed_point
    from symfactor.numeric.hybrid_fixed_point import fixed_points
    from symfactor.symbolic.models import builtin_model

    for gid, name, guess, claim in HYBRID_GAITS:
        if only and not fnmatch.fnmatch(gid, only):
            continue
        model = builtin_model(name)
        w0, c0 = time.perf_counter(), time.process_time()
        (fp,) = fixed_points(model, dps=dps, guess=list(guess))
        mp_wall, mp_cpu = time.perf_counter() - w0, time.process_time() - c0
        w0, c0 = time.perf_counter(), time.process_time()
        p = prove_hybrid_fixed_point(model, dps=dps, center=fp.x, claim=claim)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        rows.append({"id": gid, "verdict": p.verdict, "stability": p.stability, "radius": f"{float(p.radius):.3e}",
                     "mpfr_wall": round(mp_wall, 3), "mpfr_cpu": round(mp_cpu, 3),
                     "ball_wall": round(wall, 3), "ball_cpu": round(cpu, 3),
                     "krawczyk_contraction": p.details.get("krawczyk_contraction")})
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dps", type=int, default=30)
    ap.add_argument("--only", default=None)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    rows = run(a.dps, a.only)
    total = {k: round(sum(r[k] for r in rows), 3) for k in ("mpfr_wall", "mpfr_cpu", "ball_wall", "ball_cpu")}
    if a.json:
        print(json.dumps({"dps": a.dps, "rows": rows, "total": total}, indent=2))
        return
    print(f"{'gait':<20} {'verdict':<11} {'class':<28} {'radius':<10} {'MPFR wall/cpu s':>16} {'ball wall/cpu s':>16}")
    for r in rows:
        print(f"{r['id']:<20} {r['verdict']:<11} {r['stability']:<28} {r['radius']:<10} "
              f"{r['mpfr_wall']:>7.2f}/{r['mpfr_cpu']:<7.2f}  {r['ball_wall']:>7.2f}/{r['ball_cpu']:<7.2f}")
    print(f"{'total':<71} {total['mpfr_wall']:>7.2f}/{total['mpfr_cpu']:<7.2f}  "
          f"{total['ball_wall']:>7.2f}/{total['ball_cpu']:<7.2f}")


if __name__ == "__main__":
    main()
