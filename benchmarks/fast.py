"""Double-precision return map: symfactor.numeric.fast vs peers, in one run.

Input (the benchmark's INPUT, not a result): touchdown states near the k = 1 fixed point of
Appendix C (policy (49), omega = 14, alpha_A = pi, E0 = 2.1, gamma = 13).

Methods:

* ``fast.R`` / ``fast.R+jacobian``: :class:`symfactor.numeric.fast.FastReturnMap` on one state;
* ``fast.R_batch(400)/point``: the batched stance integrator on a 20 x 20 grid, time per point
  (with the Jacobian);
* ``scipy.DOP853 stance``: ``solve_ivp(method="DOP853", rtol=1e-13, atol=1e-15)`` with a
  ``direction=+1`` event on ``zeta^2 - 1`` for the stance only (the expensive part of ``R``);
* ``ReturnMap(dps=15).R``: the high-precision path at 15 digits;
* ``pre-session fast.R`` / ``pre-session fast.R+jacobian`` / ``pre-session fast stance``: the
  double-precision path as it was before the float64 Taylor integrator (hand-written batched
  DOP853, commit ``367908c``), loaded from git history (``git show 367908c:numeric/fast.py``) into
  a temporary module and timed in the same run (omitted, with a note, outside a git checkout).

"seconds" is the median of ``--repeats`` runs; "digits" is ``-log10`` of the largest error of the
image (and of the Jacobian for ``+jacobian``) against the high-precision path at dps 40.

    python3 benchmarks/fast.py [--repeats 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

from symfactor.numeric.fast import FastReturnMap
from symfactor.numeric.return_map import ReturnMap
from symfactor.numeric.stance import clear_cache
from symfactor.symbolic.models import slip2d
from symfactor.symbolic.policy import rhex

X = (0.8772, -0.0764)


def _time(fn, repeats):
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        val = fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out), val


def _digits(err):
    return round(-math.log10(max(err, 1e-17)), 1)


PRE_SESSION = "367908c"


def _pre_session_fast():
    """``numeric/fast.py`` of commit :data:`PRE_SESSION` as a module, or None outside a git checkout."""
    import importlib.util
    import os
    import subprocess
    import sys
    import tempfile

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    try:
        src = subprocess.run(["git", "-C", root, "show", f"{PRE_SESSION}:numeric/fast.py"], capture_output=True,
                             text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, f"fast_{PRE_SESSION}.py")
        with open(path, "w") as fh:
            fh.write(src)
        spec = importlib.util.spec_from_file_location(f"symfactor_fast_{PRE_SESSION}", path)
        mod = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = mod  # dataclasses look their module up
        spec.loader.exec_module(mod)
    return mod


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    model, pol = slip2d(), rhex(14, 1, sp.pi)
    fm = FastReturnMap(model, pol)
    ref = ReturnMap(model, pol, dps=40).R(X, jacobian=True)
    rx = np.array([float(v) for v in ref.x])
    rJ = np.array(ref.jacobian.tolist(), dtype=float)
    runs = []

    s, r = _time(lambda: fm.R(X), args.repeats)
    runs.append({"method": "fast.R", "seconds": s, "digits": _digits(np.max(np.abs(r.x - rx)))})
    s, r = _time(lambda: fm.R(X, jacobian=True), args.repeats)
    runs.append({"method": "fast.R+jacobian", "seconds": s,
                 "digits": _digits(max(np.max(np.abs(r.x - rx)), np.max(np.abs(r.jacobian - rJ))))})
    grid = np.array([[z, zd] for z in np.linspace(0.86, 0.9, 20) for zd in np.linspace(-0.15, -0.0, 20)])
    s, _ = _time(lambda: fm.R_batch(grid, jacobian=True), max(1, args.repeats // 2))
    runs.append({"method": "fast.R_batch(400)+jacobian/point", "seconds": s / len(grid), "digits": None})

    g = 13.0

    def f(t, u):
        y, z, yd, zd = u
        r_ = math.hypot(y, z)
        return [yd, zd, -g * (r_ - 1) * y / r_, -g * (r_ - 1) * z / r_ - 1]

    def ev(t, u):
        return u[0] ** 2 + u[1] ** 2 - 1

    ev.direction = 1
    ev.terminal = True
    full = fm.Sigma(X)

    def scipy_stance():
        return solve_ivp(f, (0, 5), full, method="DOP853", rtol=1e-13, atol=1e-15, events=ev)

    s, sol = _time(scipy_stance, args.repeats)
    t_ref, x_ref, _ = fm.stance(full)
    runs.append({"method": "scipy.DOP853 stance", "seconds": s,
                 "digits": _digits(np.max(np.abs(sol.y_events[0][0] - x_ref)))})
    s, _ = _time(lambda: fm.stance(full), args.repeats)
    runs.append({"method": "fast stance", "seconds": s, "digits": None})
    old = _pre_session_fast()
    if old is not None:
        fo = old.FastReturnMap(model, pol)
        s, r = _time(lambda: fo.R(X), args.repeats)
        runs.append({"method": "pre-session fast.R", "seconds": s, "digits": _digits(np.max(np.abs(r.x - rx)))})
        s, r = _time(lambda: fo.R(X, jacobian=True), args.repeats)
        runs.append({"method": "pre-session fast.R+jacobian", "seconds": s,
                     "digits": _digits(max(np.max(np.abs(r.x - rx)), np.max(np.abs(r.jacobian - rJ))))})
        s, _ = _time(lambda: fo.stance(full), args.repeats)
        runs.append({"method": "pre-session fast stance", "seconds": s, "digits": None})
        s, _ = _time(lambda: fo.R_batch(grid, jacobian=True), max(1, args.repeats // 2))
        runs.append({"method": "pre-session fast.R_batch(400)+jacobian/point", "seconds": s / len(grid), "digits": None})
    hp = ReturnMap(model, pol, dps=15)

    def hp_R():
        clear_cache()  # time the integration, not the memo of repeated stances
        return hp.R(X)

    s, r = _time(hp_R, max(1, args.repeats // 2))
    runs.append({"method": "ReturnMap(dps=15).R", "seconds": s,
                 "digits": _digits(np.max(np.abs(np.array([float(v) for v in r.x]) - rx)))})
    if args.json:
        print(json.dumps({"runs": runs}, indent=2))
        return 0
    base = {r["method"]: r["seconds"] for r in runs}
    print(f"{'method':36s} {'seconds':>11s} {'digits':>7s}")
    for r in runs:
        print(f"{r['method']:36s} {r['seconds']:11.3e} {str(r['digits']):>7s}")
    print(f"ratio scipy.DOP853 stance / fast stance : {base['scipy.DOP853 stance'] / base['fast stance']:.2f}")
    print(f"ratio ReturnMap(dps=15).R / fast.R      : {base['ReturnMap(dps=15).R'] / base['fast.R']:.2f}")
    print(f"ratio fast.R+jacobian / batched point   : {base['fast.R+jacobian'] / base['fast.R_batch(400)+jacobian/point']:.2f}")
    if "pre-session fast.R" in base:
        for m in ("fast.R", "fast.R+jacobian", "fast stance", "fast.R_batch(400)+jacobian/point"):
            print(f"speed-up over pre-session ({PRE_SESSION}) {m:32s}: {base['pre-session ' + m] / base[m]:.1f}x")
    else:
        print(f"pre-session fast path ({PRE_SESSION}) not available (not a git checkout): no comparison")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
