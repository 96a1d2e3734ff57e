"""One stance phase (touchdown -> liftoff) of the paper's 2DoF example, symfactor vs peers.

Input (hard-coded, as the benchmark's INPUT, not a result): the touchdown state near the k = 1
fixed point of Appendix C, ``(z, zdot) = (0.8772, -0.0764)`` on the touchdown section, lifted to
the full state by Sigma (23) at the run's precision (``y = -sqrt(1 - z^2)``,
``ydot = sqrt(2 (E0 - z) - zdot^2)``), ``E0 = 2.1``, ``gamma = 13``, ``V = gamma/2 (zeta - 1)^2``.

Methods (all integrate eq. (13) to the first upward crossing of ``y^2 + z^2 = 1`` at ``t > 0``):

* ``symfactor`` / ``symfactor+jacobian``: :func:`symfactor.numeric.stance.integrate_stance`
  (tapes compiled once, as in use);
* ``mpmath.odefun``: mpmath's Taylor ODE solver + ``findroot`` (Anderson) on ``zeta^2 - 1``,
  the bracket found by stepping the dense solution by 0.05;
* ``scipy.DOP853``: ``solve_ivp`` with rtol = atol = 1e-13 and a terminal event (dps 15 only);
* ``symfactor.float64`` (dps 15 only):
  :func:`symfactor.numeric.fast.stance_float64`, the float64 Taylor integrator compiled by numba
  from the same tapes (compiled / loaded from the cache once, outside the timing);
* ``heyoka.f64`` (dps 15 only): heyoka.py ``taylor_adaptive`` in double precision (its default
  tolerance, machine epsilon) with the same terminal ``t_event`` as below;
* ``heyoka`` / ``heyoka+var``: heyoka.py ``taylor_adaptive`` with ``fp_type=heyoka.real`` at
  the same bit precision as symfactor, a terminal ``t_event`` with
  ``direction=event_direction.positive`` on ``y^2 + z^2 - 1``; ``+var`` integrates the first-order
  variational system (``var_ode_sys``).  JIT compilation is done once, outside the timing.

"seconds" is the median wall-clock time over ``--repeats`` runs (at least 200 for the float64 rows) and
"cpu_seconds" the median CPU time of the same runs (``time.process_time``: all threads of this process;
on a shared machine the wall clock also counts other processes' time slices, so the ratios are taken on
CPU).  The four MPFR methods of a dps (symfactor, symfactor+jacobian, heyoka, heyoka+var) are measured
interleaved, one run of each per round, so that a slow phase of the machine hits all of them; "digits" is the number of correct digits
(``-log10`` of the largest error of ``t`` and the liftoff state, and of the state-transition
matrix for the ``+jacobian``/``+var`` methods) against a reference computed by symfactor itself at
dps + 20.  The dps-50 reference is also cross-checked once against ``mpmath.odefun`` at dps 70.

    python3 benchmarks/stance.py [--dps 15 30 50 100] [--repeats 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import tempfile
import time

import mpmath

from symfactor.numeric.stance import clear_cache, integrate_stance
from symfactor.numeric.taylor import prec_bits
from symfactor.symbolic.models import slip2d

MODEL = slip2d()
Z0, ZD0, E0, GAMMA = "0.8772", "-0.0764", "2.1", 13


def touchdown(dps):
    with mpmath.mp.workdps(dps):
        z0, zd0 = mpmath.mpf(Z0), mpmath.mpf(ZD0)
        return [-mpmath.sqrt(1 - z0**2), z0, mpmath.sqrt(2 * (mpmath.mpf(E0) - z0) - zd0**2), zd0]


def digits(got, ref, cap):
    """Correct digits of the flat list ``got`` against ``ref``: -log10(max |err| / max(1, |ref|))."""
    with mpmath.mp.workdps(cap + 30):
        err = max(abs(mpmath.mpf(g) - r) / max(1, abs(r)) for g, r in zip(got, ref))
        if err == 0:
            return cap
        return max(0.0, min(float(cap), float(-mpmath.log10(err))))


def flat(t, x, stm=None):
    out = [t] + list(x)
    if stm is not None:
        out += [stm[i][j] for i in range(len(stm)) for j in range(len(stm[0]))]
    return out


def timed(fn, repeats):
    """``(median wall seconds, median CPU seconds, last result)`` of ``repeats`` calls of ``fn``."""
    return interleaved({None: fn}, repeats)[None]


def interleaved(fns, repeats):
    """:func:`timed` for several methods at once, one call of each per round (in dict order).

    Returns ``{name: (median wall seconds, median CPU seconds, last result)}``.
    """
    wall = {k: [] for k in fns}
    cpu = {k: [] for k in fns}
    out = {}
    for _ in range(repeats):
        for k, fn in fns.items():
            c0, t0 = time.process_time(), time.perf_counter()
            out[k] = fn()
            t1, c1 = time.perf_counter(), time.process_time()
            wall[k].append(t1 - t0)
            cpu[k].append(c1 - c0)
    return {k: (statistics.median(wall[k]), statistics.median(cpu[k]), out[k]) for k in fns}


# ------------------------------------------------------------------------------ methods
def symfactor_case(dps, jacobian):
    """``(once, result)``: one timed liftoff, and its flat values from what ``once`` returned."""
    x0 = touchdown(dps + 10)
    integrate_stance(MODEL, x0, dps=dps, jacobian=jacobian)  # compile the tape once

    def once():
        clear_cache()  # time the integration, not the memo of repeated stances
        return integrate_stance(MODEL, x0, dps=dps, jacobian=jacobian)

    def result(r):
        stm = [[r.stm[i, j] for j in range(4)] for i in range(4)] if jacobian else None
        return flat(r.t, r.x, stm)
    return once, result


def _mp_field(dps):
    g = mpmath.mpf(GAMMA)

    def F(t, x):
        y, z, yd, zd = x
        zeta = mpmath.sqrt(y * y + z * z)
        c = g * (zeta - 1) / zeta
        return [yd, zd, -c * y, -1 - c * z]
    return F


def run_odefun(dps, repeats):
    def once():
        with mpmath.mp.workdps(dps):
            x0 = touchdown(dps)
            sol = mpmath.odefun(_mp_field(dps), 0, x0)
            G = lambda t: (lambda s: s[0] ** 2 + s[1] ** 2 - 1)(sol(t))  # noqa: E731
            d = mpmath.mpf("0.05")
            a = d
            while G(a) < 0:
                a += d
            te = mpmath.findroot(G, (a - d, a), solver="anderson")
            return flat(te, sol(te))
    return timed(once, repeats)


def run_dop853(repeats):
    from scipy.integrate import solve_ivp

    def f(t, x):
        y, z, yd, zd = x
        zeta = math.hypot(y, z)
        c = GAMMA * (zeta - 1) / zeta
        return [yd, zd, -c * y, -1 - c * z]

    def ev(t, x):
        return x[0] ** 2 + x[1] ** 2 - 1
    ev.terminal, ev.direction = True, 1
    x0 = [float(v) for v in touchdown(30)]

    def once():
        s = solve_ivp(f, (0, 10), x0, method="DOP853", rtol=1e-13, atol=1e-13, events=ev)
        return flat(s.t_events[0][-1], s.y_events[0][-1])
    return timed(once, repeats)


def run_float64(repeats):
    import numpy as np

    from symfactor.numeric.fast import stance_float64

    x0 = np.array([float(v) for v in touchdown(30)])
    stance_float64(MODEL, x0)  # compile or load the kernels once
    sec, cpu, (t, x, _DF) = timed(lambda: stance_float64(MODEL, x0), max(repeats, 200))
    return sec, cpu, flat(t, x)


def run_heyoka_f64(repeats):
    import heyoka as hy
    import numpy as np

    y, z, yd, zd = hy.make_vars("y", "z", "yd", "zd")
    zeta = hy.sqrt(y * y + z * z)
    c = float(GAMMA) * (zeta - 1.0) / zeta
    sys_ = [(y, yd), (z, zd), (yd, -c * y), (zd, -1.0 - c * z)]
    ev = hy.t_event(y * y + z * z - 1.0, direction=hy.event_direction.positive)
    x0 = np.array([float(v) for v in touchdown(30)])
    ta = hy.taylor_adaptive(sys_, x0, t_events=[ev])

    def once():
        ta.time = 0.0
        ta.state[:] = x0
        oc = ta.propagate_until(10.0)
        if ta.time >= 10.0:
            raise RuntimeError(f"heyoka f64: no liftoff event ({oc[0]})")
        return flat(ta.time, list(ta.state))

    once()
    return timed(once, max(repeats, 200))


def heyoka_available():
    try:
        import heyoka  # noqa: F401
        return True
    except ImportError:
        return False


def heyoka_case(dps, var):
    """``(once, result)`` of heyoka's MPFR integrator (JIT-compiled here, outside the timing)."""
    import heyoka as hy
    import numpy as np

    prec = prec_bits(dps)
    y, z, yd, zd = hy.make_vars("y", "z", "yd", "zd")
    zeta = hy.sqrt(y * y + z * z)
    c = float(GAMMA) * (zeta - 1.0) / zeta
    sys_ = [(y, yd), (z, zd), (yd, -c * y), (zd, -1.0 - c * z)]
    if var:
        sys_ = hy.var_ode_sys(sys_, hy.var_args.vars, order=1)
    ev = hy.t_event(y * y + z * z - 1.0, direction=hy.event_direction.positive, fp_type=hy.real)
    with mpmath.mp.workdps(dps + 10):
        x0 = [hy.real(mpmath.nstr(v, dps + 8, strip_zeros=False), prec) for v in touchdown(dps + 10)]
    n_extra = 16 if var else 0
    init = np.array(x0 + [hy.real(0, prec)] * n_extra)
    if var:
        for i in range(4):
            init[4 + i * 4 + i] = hy.real(1, prec)
    ta = hy.taylor_adaptive(sys_, init, t_events=[ev], fp_type=hy.real, prec=prec)
    t_end = hy.real(10, prec)

    def once():
        ta.time = hy.real(0, prec)
        ta.state[:] = init
        oc = ta.propagate_until(t_end)
        if "event" not in str(oc[0]) and "terminal" not in str(oc[0]) and ta.time >= t_end:
            raise RuntimeError(f"heyoka: no liftoff event ({oc[0]})")
        return ta.time, [ta.state[i] for i in range(4 + n_extra)]

    def result(out):
        te, st = out
        with mpmath.mp.workdps(dps + 10):
            conv = lambda v: mpmath.mpf(str(v))  # noqa: E731 - heyoka.real prints all its digits
            stm = [[conv(st[4 + i * 4 + j]) for j in range(4)] for i in range(4)] if var else None
            return flat(conv(te), [conv(v) for v in st[:4]], stm)
    return once, result


# ------------------------------------------------------------------------------ driver
def reference(dps, jacobian):
    r = integrate_stance(MODEL, touchdown(dps + 40), dps=dps + 20, jacobian=jacobian)
    stm = [[r.stm[i, j] for j in range(4)] for i in range(4)] if jacobian else None
    return flat(r.t, r.x, stm)


def cross_check_reference():
    """The dps-70 symfactor reference vs mpmath.odefun at dps 70: digits of agreement."""
    ref = reference(50, False)
    _sec, _cpu, od = run_odefun(70, 1)
    return digits(od, ref, 70)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dps", type=int, nargs="+", default=[15, 30, 50, 100])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--slow-repeats", type=int, default=3, help="repeats for mpmath.odefun")
    ap.add_argument("--no-cross-check", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    tmp = tempfile.mkdtemp(prefix="symfactor-bench-")
    os.environ.setdefault("XDG_CACHE_HOME", tmp)  # heyoka keeps its JIT cache in memory; nothing on disk
    runs = []
    for dps in args.dps:
        refs = {False: reference(dps, False), True: reference(dps, True)}
        cap = dps + 20

        def add(method, sec, cpu, vals, jac=False):
            runs.append({"dps": dps, "method": method, "seconds": sec, "cpu_seconds": cpu,
                         "digits": round(digits(vals, refs[jac], cap), 1)})

        cases = {"symfactor": symfactor_case(dps, False), "symfactor+jacobian": symfactor_case(dps, True)}
        if heyoka_available():
            cases["heyoka"] = heyoka_case(dps, False)
            cases["heyoka+var"] = heyoka_case(dps, True)
        mpfr = interleaved({k: once for k, (once, _result) in cases.items()}, args.repeats)
        for k in ("symfactor", "symfactor+jacobian"):
            sec, cpu, out = mpfr[k]
            add(k, sec, cpu, cases[k][1](out), jac=k.endswith("jacobian"))
        add("mpmath.odefun", *run_odefun(dps, args.slow_repeats))
        if dps == 15:
            add("scipy.DOP853", *run_dop853(args.repeats))
            add("symfactor.float64", *run_float64(args.repeats))
            if heyoka_available():
                add("heyoka.f64", *run_heyoka_f64(args.repeats))
        for k in ("heyoka", "heyoka+var"):
            if k in mpfr:
                sec, cpu, out = mpfr[k]
                add(k, sec, cpu, cases[k][1](out), jac=k.endswith("var"))
    check = None if args.no_cross_check else cross_check_reference()
    if args.json:
        out = {"runs": runs}
        if check is not None:
            out["reference_vs_odefun_digits"] = round(check, 1)
        print(json.dumps(out, indent=1))
        return 0
    print(f"stance liftoff from (z, zdot) = ({Z0}, {ZD0}), E0 = {E0}, gamma = {GAMMA}; median of {args.repeats} "
          f"(odefun {args.slow_repeats})")
    print(f"{'dps':>4} {'method':<20} {'seconds':>10} {'cpu s':>10} {'digits':>7}  ratios of CPU time (peer / symfactor)")
    for dps in args.dps:
        rows = [r for r in runs if r["dps"] == dps]
        by = {r["method"]: r["cpu_seconds"] for r in rows}
        base = {False: by["symfactor"], True: by["symfactor+jacobian"]}
        for r in rows:
            jac = r["method"] in ("symfactor+jacobian", "heyoka+var")
            ratio = r["cpu_seconds"] / base[jac]
            note = "" if r["method"].startswith("symfactor") else f"  {ratio:8.2f}x vs {'symfactor+jacobian' if jac else 'symfactor'}"
            print(f"{dps:>4} {r['method']:<20} {r['seconds']:>10.3e} {r['cpu_seconds']:>10.3e} {r['digits']:>7.1f}{note}")
        if "heyoka" in by:
            print(f"{dps:>4} MPFR, CPU: symfactor / heyoka = {by['symfactor'] / by['heyoka']:.2f}, "
                  f"symfactor+jacobian / heyoka+var = {by['symfactor+jacobian'] / by['heyoka+var']:.2f}")
    f64 = {r["method"]: r["cpu_seconds"] for r in runs if r["dps"] == 15}
    if "symfactor.float64" in f64 and "heyoka.f64" in f64:
        print(f"float64 liftoff (CPU): symfactor.float64 / heyoka.f64 = {f64['symfactor.float64'] / f64['heyoka.f64']:.2f}, "
              f"scipy.DOP853 / symfactor.float64 = {f64['scipy.DOP853'] / f64['symfactor.float64']:.1f}")
    if check is not None:
        print(f"reference (symfactor, dps 70) vs mpmath.odefun at dps 70: {check:.1f} digits agree")
    return 0


if __name__ == "__main__":
    sys.exit(main())
