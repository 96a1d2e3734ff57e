"""Symmetric fixed points of the 2DoF example of Section 3.3.2 (policy (49)) and their timing.

Prints, for k in {1/6, 0.5, 1, 2, 3.3} at the requested precisions: the fixed point, its
eigenvalues, |det DR(x_bar)| from the Jacobian, eq. (50) evaluated from the symbolic layer's
derivation at the same x_bar, their difference, and the wall time of ``find_fixed_point`` with
the structural scan (no guess) and from the previous k's fixed point (continuation guess).

    python3 benchmarks/fixed_point.py [--dps 30 50] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import mpmath
import sympy as sp

from symfactor.numeric.fixed_point import find_fixed_point
from symfactor.symbolic.models import slip2d, t, z0, zd0
from symfactor.symbolic.policy import rhex

KS = ["1/6", "0.5", "1", "2", "3.3"]


def det_DF2_at_symmetric_fixed_point(model, policy):
    """det D F2(G x_bar) by implicit differentiation of (19), derived here in SymPy.

    ``F2(x0) = f2^{t(x0)}(x0)``, ``grad t = -grad_x0 h2 / d_t h2``; at a symmetric fixed point
    ``t = 2 zd0`` and ``sin(phi) = -sqrt(1 - z0^2)`` (touchdown behind the toe).  Returned as a
    function of the touchdown fixed point ``(z_bar, zd_bar)`` (``z0 = z_bar``, ``zd0 = -zd_bar``).
    """
    phi = policy.bound(model)
    S = sp.Symbol("S")  # stands for sin(phi) at touchdown
    zt = z0 + zd0 * t - t**2 / 2
    # dh2 = d z(t) + sin(phi) d phi  (h2 = z(t) - cos(phi))
    ht = sp.diff(zt, t) + S * sp.diff(phi, t)
    hz = [sp.diff(zt, v) + S * sp.diff(phi, v) for v in (z0, zd0)]
    grad = [-h / ht for h in hz]
    flow = sp.Matrix([zt, zd0 - t])
    DF = flow.jacobian(sp.Matrix([z0, zd0])) + sp.diff(flow, t) * sp.Matrix([grad])
    det = sp.simplify(DF.det().subs({S: -sp.sqrt(1 - z0**2)}).subs(t, 2 * zd0))
    zb, zdb = sp.symbols("z_bar zd_bar", real=True)
    return sp.lambdify((zb, zdb), det.subs({z0: zb, zd0: -zdb}, simultaneous=True), modules="mpmath"), det


def run(dps_list, repeats=3):
    model = slip2d()
    rows = []
    for dps in dps_list:
        prev = None
        for k in KS:
            kk = sp.Rational(k) if "/" in k else sp.nsimplify(k)
            pol = rhex(14, kk, sp.pi)
            times, cpus = [], []
            for _ in range(repeats):
                t0, c0 = time.perf_counter(), time.process_time()
                fp = find_fixed_point(model, pol, dps=dps)
                times.append(time.perf_counter() - t0)
                cpus.append(time.process_time() - c0)
            tg = None
            if prev is not None:
                t0 = time.perf_counter()
                find_fixed_point(model, pol, guess=prev, dps=dps)
                tg = time.perf_counter() - t0
            prev = fp.x
            f50, _ = det_DF2_at_symmetric_fixed_point(model, pol)
            with mpmath.workdps(dps):
                e50 = f50(fp.x[0], fp.x[1])
                diff = abs(abs(fp.det) - abs(e50))
                rel = diff / abs(e50)
                rows.append({
                    "dps": dps, "k": k,
                    "x": [mpmath.nstr(v, dps) for v in fp.x],
                    "eigenvalues": [[mpmath.nstr(mpmath.re(v), dps), mpmath.nstr(mpmath.im(v), dps)] for v in fp.eigenvalues],
                    "abs_eig": mpmath.nstr(abs(fp.eigenvalues[0]), dps),
                    "det": mpmath.nstr(fp.det, dps), "eq50": mpmath.nstr(e50, dps),
                    "abs_difference": mpmath.nstr(diff, 5), "digits": mpmath.nstr(-mpmath.log10(rel) if rel else mpmath.inf, 4),
                    "stability": fp.stability, "symmetric": fp.symmetric,
                    "R1_eigenvalues": [mpmath.nstr(mpmath.re(v), 10) for v in fp.R1_eigenvalues],
                    "residual": mpmath.nstr(fp.residual, 3), "iterations": fp.iterations,
                    "seconds_scan": statistics.median(times), "cpu_seconds_scan": statistics.median(cpus),
                    "seconds_guess": tg,
                })
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dps", type=int, nargs="+", default=[30, 50])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    rows = run(a.dps, a.repeats)
    if a.json:
        print(json.dumps({"runs": rows}, indent=2))
        return
    for r in rows:
        print(f"dps {r['dps']} k={r['k']:>4}  x=({r['x'][0]}, {r['x'][1]})")
        print(f"    lambda = {r['eigenvalues'][0][0]} +- {r['eigenvalues'][0][1].lstrip('-')} i   |lambda| = {r['abs_eig']}")
        print(f"    det DR = {r['det']}   eq.(50) = {r['eq50']}   |diff| = {r['abs_difference']} ({r['digits']} digits)")
        print(f"    {r['stability']}, symmetric={r['symmetric']}, R1 eigenvalues {r['R1_eigenvalues']}, "
              f"residual {r['residual']} in {r['iterations']} it; time {r['seconds_scan']:.3f} s wall / "
              f"{r['cpu_seconds_scan']:.3f} s CPU (scan)"
              + (f", {r['seconds_guess']:.3f} s (from previous k)" if r['seconds_guess'] else ""))


if __name__ == "__main__":
    main()
