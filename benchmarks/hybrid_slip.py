"""One evaluation of the SLIP return map R by its own engine and by the general engine, in user CPU.

The SLIP engine is :class:`symfactor.numeric.return_map.ReturnMap` (stance integrator, flight map
of ``numeric/flight.py``); the general engine is :class:`symfactor.numeric.hybrid_map.HybridMap`
on :func:`symfactor.symbolic.models.slip_view.slip_hybrid_view` with the same policy (stance by
``events.flow_to_guard``, flight by the view's closed-form flow and ``numeric/first_root``).
Both maps are built and evaluated once before timing (tapes, policy compilation); each row is the
median user CPU (``time.process_time``) of ``--repeats`` evaluations, with and without the
Jacobian, each at a fresh point (``z + i 10^-7``: the stance integrator memoises its results, a
repeated point would time a dictionary look-up), and the largest difference of the two engines'
``R`` over those points.

    python3 benchmarks/hybrid_slip.py [--dps 30 50] [--repeats 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import mpmath
import sympy as sp

from symfactor.numeric.hybrid_map import HybridMap
from symfactor.numeric.return_map import ReturnMap
from symfactor.symbolic.models import slip2d, slip3d
from symfactor.symbolic.models.slip_view import slip_hybrid_view
from symfactor.symbolic.policy import body_constant, rhex

CASES = (
    ("slip2d", "(49) k=1", slip2d, lambda: rhex(14, 1, sp.pi), ("0.8772", "-0.0764")),
    ("slip3d", "(52)", slip3d, lambda: body_constant(sp.pi / 2 - sp.Rational(10562, 10000)),
     ("0.8717363", "-0.0025350", "-0.1327134", "-0.0191010")),
)


def _cpu(f, points) -> tuple:
    """Median user CPU seconds of ``f(x)`` over ``points``, and the values."""
    out, vals = [], []
    for x in points:
        t0 = time.process_time()
        vals.append(f(x))
        out.append(time.process_time() - t0)
    return statistics.median(out), vals


def _points(x, repeats: int, salt: int) -> list:
    with mpmath.workdps(40):
        return [[mpmath.mpf(x[0]) + mpmath.mpf(10) ** -7 * (salt * repeats + i + 1)] + [mpmath.mpf(v) for v in x[1:]]
                for i in range(repeats)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dps", type=int, nargs="+", default=[30, 50])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    rows = []
    for name, label, make, policy, x in CASES:
        model = make()
        view = slip_hybrid_view(model)
        for dps in a.dps:
            pol = policy()
            slip = ReturnMap(model, pol, dps=dps)
            gen = HybridMap(view, dps=dps, policy=pol)
            slip.R(x, jacobian=True), gen(x, jacobian=True)  # warm both (tapes, compiled policy)
            for salt, jac in enumerate((False, True)):
                pts = _points(x, a.repeats, salt + 2 * a.dps.index(dps))
                ts, rs = _cpu(lambda p: slip.R(p, jacobian=jac), pts)
                tg, es = _cpu(lambda p: gen(p, jacobian=jac), pts)
                with mpmath.workdps(dps):
                    diff = max(abs(u - v) for r, e in zip(rs, es) for u, v in zip(r.x, e.x))
                rows.append({"model": name, "policy": label, "dps": dps, "jacobian": jac,
                             "return_map_ms": round(1e3 * ts, 2), "hybrid_map_ms": round(1e3 * tg, 2),
                             "ratio_hybrid_over_return_map": round(tg / ts, 3), "max_diff_R": mpmath.nstr(diff, 3)})
    if a.json:
        print(json.dumps({"runs": rows}, indent=2))
        return
    print(f"{'model':8} {'policy':9} {'dps':>4} {'jac':>5} {'ReturnMap ms':>13} {'HybridMap ms':>13} {'ratio':>6}  |dR|")
    for r in rows:
        print(f"{r['model']:8} {r['policy']:9} {r['dps']:>4} {str(r['jacobian']):>5} {r['return_map_ms']:>13} "
              f"{r['hybrid_map_ms']:>13} {r['ratio_hybrid_over_return_map']:>6}  {r['max_diff_R']}")


if __name__ == "__main__":
    main()
