"""Benchmark: the whole ``symfactor check`` (target: under 10 s at dps 30 on a 2-core machine).

Each precision runs in a fresh process, exactly as a user runs ``symfactor check --dps N``
(the on-disk code caches of :mod:`symfactor.numeric.jit` are used as a user's second run would;
``--cold`` points them at an empty folder).  Printed per run: the wall and CPU (user + system)
time of the process, the checker's own ``elapsed_s``, the verdict summary and the ratio to the
target.  In the same run, a fixed reference workload is timed so that numbers from machines or
moments of different speed can be compared: one stance liftoff of the paper's 2DoF example
(touchdown ``(z, zdot) = (0.8772, -0.0764)``, ``E0 = 2.1``, ``gamma = 13``) by ``mpmath.odefun``
at dps 30 with ``findroot`` on ``zeta^2 - 1`` (median of 3, in this process).

``--jobs N`` is passed to ``symfactor check`` (default: its own, the number of usable cores).

    python3 benchmarks/check.py [--dps 30 50] [--jobs N] [--cold] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import mpmath

TARGET_S = 10.0


def reference_workload(repeats: int = 3) -> float:
    """Median seconds of one mpmath.odefun stance liftoff at dps 30 (see module docstring)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        with mpmath.mp.workdps(30):
            z0, zd0, E0, g = mpmath.mpf("0.8772"), mpmath.mpf("-0.0764"), mpmath.mpf("2.1"), mpmath.mpf(13)
            x0 = [-mpmath.sqrt(1 - z0**2), z0, mpmath.sqrt(2 * (E0 - z0) - zd0**2), zd0]

            def F(_t, x):
                y, z, yd, zd = x
                zeta = mpmath.sqrt(y * y + z * z)
                c = g * (zeta - 1) / zeta
                return [yd, zd, -c * y, -1 - c * z]

            sol = mpmath.odefun(F, 0, x0)

            def G(t):
                s = sol(t)
                return s[0] ** 2 + s[1] ** 2 - 1

            d = mpmath.mpf("0.05")
            a = d
            while G(a) < 0:
                a += d
            te = mpmath.findroot(G, (a - d, a), solver="anderson")
        times.append(time.perf_counter() - start)
        if not abs(te - mpmath.mpf("0.631050446410755")) < 1e-12:
            raise SystemExit(f"reference workload: liftoff time {te}, expected 0.631050446410755...")
    return statistics.median(times)


def run(dps: int, cold: bool, jobs: int | None = None) -> dict:
    env = dict(os.environ)
    with tempfile.TemporaryDirectory() as out, tempfile.TemporaryDirectory() as cache:
        if cold:
            env["SYMFACTOR_CACHE"] = cache
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "symfactor.proofs.cli", "check", "--dps", str(dps), "--json",
                               "--out", out] + ([] if jobs is None else ["--jobs", str(jobs)]),
                              capture_output=True, text=True, env=env)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode not in (0, 1):
        raise SystemExit(f"symfactor check --dps {dps} exited {proc.returncode}: {proc.stderr[-2000:]}")
    rep = json.loads(proc.stdout)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"dps": dps, "wall_s": round(wall, 2), "cpu_s": round(cpu, 2), "elapsed_s": rep["elapsed_s"],
            "claims": len(rep["claims"]), "summary": rep["summary"], "exit_status": proc.returncode,
            "target_ratio": round(wall / TARGET_S, 3), "cold_cache": cold,
            "jobs": jobs if jobs is not None else len(os.sched_getaffinity(0))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dps", type=int, nargs="+", default=[30, 50])
    ap.add_argument("--cold", action="store_true", help="empty code caches (first run on a machine)")
    ap.add_argument("--jobs", type=int, default=None, help="symfactor check --jobs (default: its own)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    ref = reference_workload()
    runs = [run(d, args.cold, args.jobs) for d in args.dps]
    ref_after = reference_workload()
    if args.json:
        print(json.dumps({"target_s": TARGET_S, "reference_odefun_liftoff_dps30_s": round(ref, 4),
                          "reference_after_s": round(ref_after, 4), "runs": runs}, indent=2))
        return 0
    print(f"reference workload (mpmath.odefun stance liftoff, dps 30): {ref:.3f} s before, {ref_after:.3f} s after")
    print(f"{'dps':>4} {'jobs':>4} {'wall s':>8} {'cpu s':>7} {'checker s':>10} {'claims':>7} {'/ 10 s':>7} {'/ ref':>7}  summary")
    for r in runs:
        print(f"{r['dps']:>4} {r['jobs']:>4} {r['wall_s']:>8.2f} {r['cpu_s']:>7.2f} {r['elapsed_s']:>10.2f} {r['claims']:>7} "
              f"{r['target_ratio']:>7.2f} {r['wall_s'] / ref:>7.0f}  {r['summary']} exit {r['exit_status']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
