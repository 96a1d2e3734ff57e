"""Atlas throughput: fixed points with eigenvalues per second per worker, three methods in one run.

Workload (the benchmark's INPUT): policy (49) ``omega t + k acos(z0) + pi`` at ``omega = 14``,
``E0 = 2.1``, ``gamma = 13``; ``--points`` values of ``k`` in ``[0.6, 1.4]`` walked in order, each
fixed point found by Newton warm-started from the previous one (the continuation step of an
atlas), with the eigenvalues of ``D_xR``.  One process = one worker.

Methods:

* ``float64 core``: the sweep's continuation step -- Newton on today's
  :meth:`symfactor.numeric.fast.FastReturnMap.R` (exact Jacobian) from the warm start, the
  eigenvalues and the symmetry check (:mod:`symfactor.numeric.sweep`);
* ``FastReturnMap.fixed_point``: the same map's own Newton (line search, ``R1`` eigenvalues);
* ``atlas point (scan + continuation)``: the sweep's own per-grid-point solver (structural scan
  of all symmetric fixed points plus warm starts), counted in fixed points per second;
* ``pre-session fast path``: ``numeric/fast.py`` of commit 367908c (numpy DOP853), loaded from
  git history, the same continuation loop;
* ``naive scipy``: written here -- ``solve_ivp(DOP853, rtol=1e-12, atol=1e-14)`` stance with a
  liftoff event, closed-form flight with a first-touchdown search (grid + ``brentq``),
  ``scipy.optimize.fsolve`` on ``R(x) - x`` and a central-difference Jacobian for the eigenvalues.

"digits" compares each method's fixed points with the MPFR route
(:func:`symfactor.numeric.fixed_point.find_fixed_point`, 30 digits) at three ``k``.

``--atlas N`` also times an ``N x N`` atlas of (49) over ``k in [0, 3.5] x omega in [8, 20]``
(``E0 = 2.1``, ``gamma = 13``) on a LocalCluster of ``--workers`` workers (no refinement), with
the structural scan at every grid point (``--scan-every 1``, the default), and prints its
fixed-point count beside a ``--compare M`` x ``M`` atlas (default 50) computed twice: with the
full scan and with the sparse ``--scan-every 100`` (the count the sparse scan loses).  Wall and
CPU seconds (this process and its worker processes, user + system) are reported.

``--versus REV`` (slow: serial) solves the ``M x M`` grid in this process with the per-point
solver of this tree and with the one of git revision ``REV`` (``numeric/sweep.py`` loaded from
history), and compares the two sets of fixed points (matched within 1e-8) and the CPU time per
grid point.

    python3 benchmarks/sweep.py [--points 40] [--slow-points 6] [--atlas 200 [--scan-every N] [--compare 50]]
                                [--versus REV] [--workers 2] [--json]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, fsolve

from symfactor.numeric.fixed_point import find_fixed_point
from symfactor.symbolic.models import slip2d
from symfactor.symbolic.policy import rhex

OMEGA, E0, GAMMA = 14.0, 2.1, 13.0
ROOT = Path(__file__).resolve().parent.parent


def _ks(n):
    return [sp.Rational(3, 5) + sp.Rational(4, 5) * sp.Rational(i, max(n - 1, 1)) for i in range(n)]


def _start(k):
    """The complex-eigenvalue branch at k (MPFR scan; the continuation starts here)."""
    fp = find_fixed_point(slip2d(), rhex(14, k, sp.pi), dps=20)
    return np.array([float(v) for v in fp.x])


# ----------------------------------------------------------------------------- methods
def _continuation(fixed_point, ks, x0):
    """Warm-started Newton along ks; returns (seconds, [(k, x, eigenvalues)])."""
    out = []
    x = x0
    t0 = time.perf_counter()
    for k in ks:
        x, ev = fixed_point(k, x)
        out.append((k, x, ev))
    return time.perf_counter() - t0, out


def _numeric_policy(module):
    """Policy (49) at omega = 14 as the module's NumericPolicy, lambdified once with k free."""
    from symfactor.symbolic.models import t as t_sym, z0, zd0  # noqa: PLC0415

    kk = sp.Symbol("k", real=True)
    expr = OMEGA * t_sym + kk * sp.acos(z0) + sp.pi
    f = sp.lambdify((t_sym, z0, zd0, kk), expr, "numpy")
    fx = sp.lambdify((t_sym, z0, zd0, kk), [sp.diff(expr, z0), sp.diff(expr, zd0)], "numpy")

    def make(k):
        k = float(k)
        return module.NumericPolicy(
            lambda tt, x0: np.broadcast_to(np.asarray(f(np.asarray(tt, float), *x0, k), float), np.shape(tt)),
            lambda tt, x0: np.full(np.shape(tt), OMEGA),
            lambda tt, x0: np.array([float(v) for v in fx(float(tt), *x0, k)]), "liftoff", "(49)")

    return make


def _fast_method(module):
    """``FastReturnMap.fixed_point`` warm-started (a NumericPolicy per k: no SymPy work per point)."""
    make = _numeric_policy(module)
    model = slip2d()

    def fp(k, guess):
        r = module.FastReturnMap(model, make(k)).fixed_point(guess)
        return np.asarray(r.x, float), np.asarray(r.eigenvalues, complex)

    return fp


def _core_method():
    """The sweep's float64 core: its Newton on ``FastReturnMap.R`` from the warm start, eigenvalues."""
    from symfactor.numeric.sweep import SweepSpec, _solver  # noqa: PLC0415

    spec = SweepSpec.build(slip2d(), rhex(14, None, sp.pi), ["k=0.6:1.4:2"], out="/nonexistent")
    solver = _solver(spec)

    def fp(k, guess):
        pts = solver.solve({"k": k}, [guess], scan=False)
        if not pts:
            raise ArithmeticError(f"continuation lost the branch at k = {k}")
        return pts[0]["x"], pts[0]["eigenvalues"]

    return fp


def _old_fast_module():
    src = subprocess.run(["git", "-C", str(ROOT), "show", "367908c:numeric/fast.py"], capture_output=True,
                         text=True, check=True).stdout
    path = Path(tempfile.mkdtemp(prefix="symfactor-bench-")) / "fast_367908c.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location("fast_367908c", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["fast_367908c"] = mod
    spec.loader.exec_module(mod)
    return mod


def _liftoff(_t, s):
    """Liftoff event: the leg back at rest length, lengthening."""
    return s[0] ** 2 + s[1] ** 2 - 1.0


_liftoff.terminal = True
_liftoff.direction = 1


class _NaiveScipy:
    """R(x) by solve_ivp + closed-form flight; fixed points by fsolve (written for this benchmark)."""

    def __init__(self, k):
        self.k = float(k)

    @staticmethod
    def _field(_t, s):
        y, z, yd, zd = s
        zeta = math.hypot(y, z)
        f = -GAMMA * (zeta - 1.0) / zeta  # -dV/dzeta / zeta, V = gamma/2 (zeta - 1)^2
        return [yd, zd, f * y, f * z - 1.0]

    def R(self, x):
        z, zd = float(x[0]), float(x[1])
        yd2 = 2.0 * (E0 - z) - zd * zd
        s0 = [-math.sqrt(1.0 - z * z), z, math.sqrt(yd2), zd]
        sol = solve_ivp(self._field, (0.0, 10.0), s0, method="DOP853", rtol=1e-12, atol=1e-14,
                        events=_liftoff)
        if not sol.t_events[0].size:
            raise ArithmeticError("no liftoff")
        _, z0, _, zd0 = sol.y_events[0][0]
        phi0 = self.k * math.acos(z0) + math.pi

        def h2(t):
            return z0 + zd0 * t - 0.5 * t * t - math.cos(OMEGA * t + phi0)

        t, dt = 1e-9, 0.005
        while h2(t + dt) > 0.0:
            t += dt
            if t > 20.0:
                raise ArithmeticError("no touchdown")
        ttd = brentq(h2, t, t + dt, xtol=1e-15)
        return np.array([z0 + zd0 * ttd - 0.5 * ttd * ttd, zd0 - ttd])

    def fixed_point(self, guess):
        x = fsolve(lambda v: self.R(v) - v, guess, xtol=1e-13)
        h = 1e-6
        J = np.column_stack([(self.R(x + h * e) - self.R(x - h * e)) / (2 * h) for e in np.eye(2)])
        return x, np.linalg.eigvals(J)


def _naive(k, guess):
    return _NaiveScipy(k).fixed_point(guess)


def _atlas_point_rate(ks):
    """The sweep's per-point solver (scan + warm starts): fixed points per second."""
    from symfactor.numeric.sweep import SweepSpec, _solver  # noqa: PLC0415

    spec = SweepSpec.build(slip2d(), rhex(14, None, sp.pi), ["k=0.6:1.4:2"], out="/nonexistent")
    solver = _solver(spec)
    solver.solve({"k": ks[0]}, [])  # compile / warm up
    n, warm = 0, []
    t0 = time.perf_counter()
    for k in ks:
        pts = solver.solve({"k": k}, warm)
        warm = [p["x"] for p in pts]
        n += len(pts)
    return time.perf_counter() - t0, n, len(ks)


def _digits(results, reference):
    worst = 0.0
    for k, x, _ in results:
        if k in reference:
            worst = max(worst, float(np.max(np.abs(x - reference[k]))))
    return round(-math.log10(worst), 1) if worst > 0 else 16.0


def _children_cpu() -> float:
    """User + system CPU seconds of this process's finished children and of its live descendants."""
    import os  # noqa: PLC0415

    import psutil  # noqa: PLC0415 -- a dask[distributed] dependency

    t = os.times()
    total = t.children_user + t.children_system
    for child in psutil.Process().children(recursive=True):
        try:
            c = child.cpu_times()
            total += c.user + c.system
        except psutil.Error:
            pass
    return total


def _atlas(n, workers, scan_every):
    """An ``n x n`` atlas of (49): ``(wall seconds, CPU seconds of the workers, fixed points)``."""
    from dask.distributed import Client, LocalCluster  # noqa: PLC0415

    from symfactor.numeric.sweep import sweep  # noqa: PLC0415

    with tempfile.TemporaryDirectory(prefix="symfactor-atlas-bench-") as d:
        t0, cpu0 = time.perf_counter(), _children_cpu()
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=40)
        client = Client(cluster)
        try:
            ds = sweep(slip2d(), rhex(None, None, sp.pi), [f"k=0:7/2:{n}", f"omega=8:20:{n}"], out=d, client=client,
                       chunks=(max(1, n // 10), max(1, n // 10)), scan_every=scan_every)
            seconds = time.perf_counter() - t0
            cpu = _children_cpu() - cpu0
        finally:
            client.close()
            cluster.close()
        found = int(ds["n_fixed_points"].sum().compute())
    return seconds, cpu, found


def _load_sweep(rev):
    """``numeric/sweep.py`` of git revision ``rev`` as a module of the installed package."""
    src = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:numeric/sweep.py"], capture_output=True, text=True,
                         check=True).stdout
    name = f"symfactor.numeric._sweep_{rev.replace('~', '_').replace('^', '_')}"
    path = Path(tempfile.mkdtemp(prefix="symfactor-bench-")) / "sweep_rev.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def _serial_points(module, n):
    """All fixed points of the ``n x n`` atlas grid by ``module``'s solver in this process (the
    chunks of :func:`_atlas`, in order): ``(CPU seconds per grid point, {(i, j): [x, ...]})``."""
    spec = module.SweepSpec.build(slip2d(), rhex(None, None, sp.pi), [f"k=0:7/2:{n}", f"omega=8:20:{n}"],
                                  out="/nonexistent", chunks=(max(1, n // 10), max(1, n // 10)), max_branches=64)
    module._solve_block(spec, module._chunk_slices(spec, module.chunk_ids(spec)[0]))  # compile, build caches
    points = {}
    t0 = time.process_time()
    for cid in module.chunk_ids(spec):
        sl = module._chunk_slices(spec, cid)
        blk, _ = module._solve_block(spec, sl)
        for loc in np.ndindex(*blk["n_fixed_points"].shape):
            g = tuple(s.start + i for s, i in zip(sl, loc))
            points[g] = [blk["x"][loc + (b,)] for b in range(int(blk["n_fixed_points"][loc]))]
    return (time.process_time() - t0) / (n * n), points


def _versus(rev, n):
    """This tree's atlas solver against revision ``rev``'s on the ``n x n`` grid (serial)."""
    here = importlib.import_module("symfactor.numeric.sweep")
    t_new, new = _serial_points(here, n)
    t_old, old = _serial_points(_load_sweep(rev), n)

    def unmatched(a, b):
        return sum(1 for g, xs in a.items() for x in xs
                   if not any(np.max(np.abs(x - y)) <= 1e-8 for y in b.get(g, [])))

    return {"grid": f"{n} x {n}", "revision": rev, "fixed_points": sum(map(len, new.values())),
            "fixed_points_revision": sum(map(len, old.values())), "lost": unmatched(old, new),
            "new": unmatched(new, old), "ms_per_point": 1e3 * t_new, "ms_per_point_revision": 1e3 * t_old}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=40, help="continuation steps for the float64 methods")
    ap.add_argument("--slow-points", type=int, default=6, help="continuation steps for the naive scipy loop")
    ap.add_argument("--atlas", type=int, default=0, help="also time an N x N atlas of (49) (0: skip)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--scan-every", type=int, default=1, help="atlas: structural scan at every N-th point of a chunk")
    ap.add_argument("--compare", type=int, default=50, help="atlas: also an MxM atlas, full vs sparse scan (0: skip)")
    ap.add_argument("--versus", default=None, metavar="REV",
                    help="serial: this tree's atlas solver vs git revision REV's on the --compare grid")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    ks = _ks(args.points)
    ks_slow = ks[: args.slow_points]
    x0 = _start(ks[0])
    ref_k = [ks[0], ks[len(ks) // 2], ks[-1]]
    import symfactor.numeric.fast as fast  # noqa: PLC0415

    core = _core_method()
    core(ks[0], x0)  # compile / warm up
    rows = []
    sec, res = _continuation(core, ks, x0)
    # reference on the continued branch: MPFR Newton (30 digits) started from the core's point
    reference = {k: np.array([float(v) for v in find_fixed_point(slip2d(), rhex(14, k, sp.pi),
                                                                   guess=[repr(float(v)) for v in x], dps=30).x])
                 for k, x, _ in res if k in set(ref_k) | {ks_slow[-1]}}
    rows.append({"method": "float64 core (sweep Newton on FastReturnMap.R)", "fixed_points": len(res),
                 "seconds": sec, "per_second_per_worker": len(res) / sec, "digits": _digits(res, reference)})
    fpm = _fast_method(fast)
    fpm(ks[0], x0)
    sec, res = _continuation(fpm, ks, x0)
    rows.append({"method": "FastReturnMap.fixed_point (warm start)", "fixed_points": len(res), "seconds": sec,
                 "per_second_per_worker": len(res) / sec, "digits": _digits(res, reference)})
    sec_a, n_a, pts = _atlas_point_rate(ks)
    rows.append({"method": f"atlas point: scan + continuation ({pts} grid points)", "fixed_points": n_a,
                 "seconds": sec_a, "per_second_per_worker": n_a / sec_a, "digits": None})
    old = _fast_method(_old_fast_module())
    old(ks[0], x0)
    sec, res = _continuation(old, ks, x0)
    rows.append({"method": "pre-session fast path (367908c, numpy DOP853)", "fixed_points": len(res),
                 "seconds": sec, "per_second_per_worker": len(res) / sec, "digits": _digits(res, reference)})
    sec, res = _continuation(_naive, ks_slow, x0)
    rows.append({"method": "naive scipy solve_ivp + fsolve", "fixed_points": len(res), "seconds": sec,
                 "per_second_per_worker": len(res) / sec, "digits": _digits(res, reference)})
    report = {"workload": f"policy (49), omega={OMEGA}, E0={E0}, gamma={GAMMA}, k in [0.6, 1.4]", "rows": rows}
    if args.atlas:
        sec, cpu, found = _atlas(args.atlas, args.workers, args.scan_every)
        report["atlas"] = {"grid": f"{args.atlas} x {args.atlas}", "workers": args.workers, "seconds": sec,
                           "cpu_seconds": cpu, "fixed_points": found, "scan_every": args.scan_every}
        if args.compare:
            m = args.compare
            full, sparse = (_atlas(m, args.workers, every) for every in (1, 100))
            report["compare"] = {"grid": f"{m} x {m}", "full_scan": {"seconds": full[0], "fixed_points": full[2]},
                                 "scan_every_100": {"seconds": sparse[0], "fixed_points": sparse[2]}}
    if args.versus:
        report["versus"] = _versus(args.versus, args.compare or 50)
    if args.json:
        json.dump(report, sys.stdout, indent=2)
        print()
        return 0
    print(report["workload"])
    print(f"{'method':<58} {'fixed pts':>9} {'seconds':>9} {'per s/worker':>13} {'digits':>7}")
    for r in rows:
        d = "" if r["digits"] is None else f"{r['digits']:.1f}"
        print(f"{r['method']:<58} {r['fixed_points']:>9} {r['seconds']:>9.3f} {r['per_second_per_worker']:>13.1f} {d:>7}")
    if args.atlas:
        a = report["atlas"]
        print(f"atlas {a['grid']} of (49) on {a['workers']} workers (scan every {a['scan_every']}): "
              f"{a['seconds']:.1f} s wall, {a['cpu_seconds']:.1f} s CPU, {a['fixed_points']} fixed points")
        if "compare" in report:
            c = report["compare"]
            print(f"atlas {c['grid']}: full scan {c['full_scan']['fixed_points']} fixed points "
                  f"({c['full_scan']['seconds']:.1f} s), scan every 100 {c['scan_every_100']['fixed_points']} "
                  f"({c['scan_every_100']['seconds']:.1f} s)")
    if "versus" in report:
        v = report["versus"]
        print(f"serial {v['grid']}: this tree {v['fixed_points']} fixed points, {v['ms_per_point']:.2f} ms CPU per "
              f"grid point; revision {v['revision']} {v['fixed_points_revision']}, {v['ms_per_point_revision']:.2f} ms; "
              f"lost {v['lost']}, new {v['new']} (matched within 1e-8)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
