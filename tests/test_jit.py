"""Tests of the float64 machine-code path: the code generator (numeric/codegen_float.py), the
numba loader and its cache (numeric/jit.py) and the float64 stance kernels (numeric/float_stance.py).

Independent routes: the MPFR tape at 60 digits (same recurrences, other code generator and
arithmetic), the MPFR stance integrator at dps 30, scipy's DOP853, and the cache checked in fresh
processes through numba's own cache statistics.
"""

import ctypes
import math
import os
import subprocess
import sys
import textwrap

import mpmath
import numpy as np
import pytest
import sympy as sp

from symfactor.numeric import codegen_float, jit
from symfactor.numeric.fast import FastReturnMap, float_stance_model
from symfactor.numeric.stance import integrate_stance
from symfactor.numeric.taylor import compile_tape, mpfr_context, prec_bits, to_mpf, to_mpfr
from symfactor.symbolic.errors import InvalidState
from symfactor.symbolic.models import slip2d, slip3d
from symfactor.symbolic.policy import body_constant, rhex

a, b = sp.symbols("a b", real=True)


def _ptr(arr):
    return arr.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def test_float_code_of_every_operation_matches_the_mpfr_tape():
    """All operation kinds: float64 callback coefficients vs the MPFR tape at 60 digits."""
    rhs = [sp.exp(-a) * sp.sin(b) + sp.log(2 + a**2) - sp.Rational(1, 3) * a,
           sp.cos(a) / (1 + b**2) + sp.atan(a * b) + sp.asin(b / 3) + sp.acos(a / 4) + (2 + a) ** sp.Rational(1, 3)
           + sp.sqrt(3 + b) - 1 / (2 + sp.tan(a))]
    tape = compile_tape(rhs, [a, b], mode="ode", aux=[a * b - 1])
    kinds = {op.kind for op in tape.ops}
    assert {"exp", "sincos", "log", "atan", "asin", "pow", "sqrt", "div", "recip", "cmul", "cadd"} <= kinds
    cb = jit.callbacks([("s", codegen_float.emit_ode_series(tape, "s"), codegen_float.ODE_SIGNATURE)], "test")
    order = 16
    x = np.array([0.3, -0.7])
    c = np.zeros((tape.n_nodes, order + 1))
    K = np.array(codegen_float.float_constants(tape))
    cb["s"][1].ctypes(_ptr(x), order, _ptr(c), _ptr(K))
    with mpfr_context(prec_bits(60)):
        state, aux = tape.series_aux([to_mpfr(0.3), to_mpfr(-0.7)], order)
        ref = [[float(to_mpf(v)) for v in row] for row in (*state, *aux)]
    got = [list(c[0]), list(c[1]), list(c[tape.aux[0]])]
    for rg, rr in zip(got, ref):  # float64 recurrences: cancellation costs a few digits per row
        scale = max(1.0, max(abs(v) for v in rr))
        assert max(abs(u - v) for u, v in zip(rg, rr)) <= 1e-12 * scale


def test_map_code_matches_sympy_evaluation():
    exprs = [sp.sqrt(a**2 + b**2) - 1, a * sp.exp(b) / (1 + a**2)]
    tape = compile_tape(exprs, [a, b], mode="map")
    cb = jit.callbacks([("g", codegen_float.emit_map_eval(tape, "g"), codegen_float.MAP_SIGNATURE)], "test")
    x, out = np.array([0.25, 1.5]), np.zeros(2)
    cb["g"][1].ctypes(_ptr(x), _ptr(out), _ptr(np.array(codegen_float.float_constants(tape))))
    ref = [float(e.subs({a: sp.Rational(1, 4), b: sp.Rational(3, 2)}).evalf(30)) for e in exprs]
    assert np.max(np.abs(out - ref)) < 1e-15


def _mp_touchdown(model, red):
    """Sigma (23) at 40 digits (exact section), as mpf."""
    with mpmath.workdps(40):
        if model.dof == 2:
            zz, zd = (mpmath.mpf(v) for v in red)
            return [-mpmath.sqrt(1 - zz**2), zz, mpmath.sqrt(2 * (model_E0(model) - zz) - zd**2), zd]
        zz, th, zd, thd = (mpmath.mpf(v) for v in red)
        I = mpmath.mpf(str(sp.N(model.I, 40)))
        return [-mpmath.sqrt(1 - zz**2), zz, th, mpmath.sqrt(2 * (model_E0(model) - zz) - zd**2 - I * thd**2), zd, thd]


def model_E0(model):
    return mpmath.mpf(str(sp.N(model.E0, 40)))


@pytest.mark.parametrize("model, policy, red", [
    (slip2d(), rhex(14, 1, sp.pi), ("0.8772", "-0.0764")),
    (slip2d(), rhex(14, 1, sp.pi), ("0.93", "-0.45")),
    (slip3d(), body_constant(sp.pi / 2 - sp.Rational(10562, 10000)), ("0.8717363", "-0.002535", "-0.1327134", "-0.019101")),
])
def test_float64_stance_agrees_with_mpfr_stance(model, policy, red):
    """The float64 Taylor stance (with Jacobian) vs the MPFR Taylor stance at dps 30: ~1e-13."""
    fm = FastReturnMap(model, policy)
    x0 = _mp_touchdown(model, red)
    t, xe, DF = fm.stance(np.array([float(v) for v in x0]), jacobian=True)
    hp = integrate_stance(model, x0, dps=30, jacobian=True)
    assert abs(t - float(hp.t)) < 2e-14
    assert np.max(np.abs(xe - np.array([float(v) for v in hp.x]))) < 2e-14
    J = np.array(hp.jacobian.tolist(), dtype=float)
    assert np.max(np.abs(DF - J)) < 1e-13 * max(1.0, np.max(np.abs(J)))


def test_float64_stance_agrees_with_scipy_dop853_from_mid_stance():
    """A start inside the section (y = 0, zd = 0, zeta < 1): no t = 0 root; vs scipy DOP853."""
    from scipy.integrate import solve_ivp

    fm = FastReturnMap(slip2d(), rhex(14, 1, sp.pi))
    x0 = np.array([0.0, 0.85, 1.52, 0.0])

    def f(_t, u):
        r = math.hypot(u[0], u[1])
        return [u[2], u[3], -13 * (r - 1) * u[0] / r, -13 * (r - 1) * u[1] / r - 1]

    def ev(_t, u):
        return u[0] ** 2 + u[1] ** 2 - 1

    ev.terminal, ev.direction = True, 1
    sol = solve_ivp(f, (0, 5), x0, method="DOP853", rtol=1e-13, atol=1e-14, events=ev)
    t, xe, _ = fm.stance(x0)
    assert abs(t - sol.t_events[0][0]) < 1e-11
    assert np.max(np.abs(xe - sol.y_events[0][0])) < 1e-11


def test_batch_rows_fail_alone_and_bad_starts_are_refused():
    fm = FastReturnMap(slip2d(), rhex(14, 1, sp.pi))
    good = fm.Sigma([0.8772, -0.0764])
    not_compressing = good.copy()
    not_compressing[2] = -good[2]  # moving backwards: d(zeta^2)/dt = 2(y yd + z zd) > 0 here
    assert 2 * (good[0] * not_compressing[2] + good[1] * good[3]) > 0
    outside = np.array([0.0, 1.2, 1.0, 0.0])  # zeta > 1
    t, xs, _DF, status = fm.stance_batch(np.array([good, not_compressing, outside, good]))
    assert status[0] == "ok" and status[3] == "ok"
    assert isinstance(status[1], InvalidState) and "not compressed" in str(status[1])
    assert isinstance(status[2], InvalidState) and "longer than rest length" in str(status[2])
    assert np.isnan(xs[1]).all() and np.isnan(xs[2]).all() and np.isnan(t[1:3]).all()
    assert np.array_equal(xs[0], xs[3])
    with pytest.raises(InvalidState, match="not compressed"):
        fm.stance(not_compressing)


def test_model_data_is_cached_per_model_and_code_shared_by_parameter_values():
    assert float_stance_model(slip2d()) is float_stance_model(slip2d())
    a, b = float_stance_model(slip2d()), float_stance_model(slip2d(gamma=sp.Rational(53, 4)))
    assert a[0][:4].tolist() == b[0][:4].tolist()  # same compiled callbacks (constants are data)
    assert not np.array_equal(a[1], b[1])  # other constants


def test_a_parameter_family_runs_with_its_own_constants():
    """gamma = 53/4 through the shared code vs the MPFR path of that model."""
    m = slip2d(gamma=sp.Rational(53, 4))
    x0 = _mp_touchdown(m, ("0.8772", "-0.0764"))
    t, xe, _ = FastReturnMap(m, rhex(14, 1, sp.pi)).stance(np.array([float(v) for v in x0]))
    hp = integrate_stance(m, x0, dps=30)
    assert abs(t - float(hp.t)) < 2e-14 and np.max(np.abs(xe - np.array([float(v) for v in hp.x]))) < 2e-14


def test_cache_dir_honours_env_and_falls_back(tmp_path, monkeypatch):
    monkeypatch.setattr(jit, "_DIR", [])
    monkeypatch.setenv("SYMFACTOR_CACHE", str(tmp_path / "c"))
    assert jit.cache_dir() == tmp_path / "c"
    assert (tmp_path / "c").is_dir() and oct((tmp_path / "c").stat().st_mode & 0o777) == "0o700"
    blocker = tmp_path / "file"
    blocker.write_text("x")
    monkeypatch.setattr(jit, "_DIR", [])
    monkeypatch.setenv("SYMFACTOR_CACHE", str(blocker))  # not a folder: refused, a private fallback used
    d = jit.cache_dir()
    assert d != blocker and d.is_dir() and os.access(d, os.W_OK)
    monkeypatch.setattr(jit, "_DIR", [])


def test_numba_cache_is_reused_by_a_fresh_process(tmp_path):
    """numba cannot cache exec'd code; the content-hashed file makes ``cache=True`` work."""
    script = textwrap.dedent("""
        from symfactor.numeric import jit
        src = "from numba import njit\\n@njit(cache=True)\\ndef f(x):\\n    return 2.0 * x + 1.0\\n"
        mod = jit.load_source(src, "cachetest")
        assert mod.f(1.5) == 4.0
        assert jit.load_source(src, "cachetest") is mod
        print(sum(mod.f.stats.cache_hits.values()), mod.__file__)
    """)
    env = dict(os.environ, SYMFACTOR_CACHE=str(tmp_path))
    runs = [subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True).stdout.split()
            for _ in range(2)]
    assert runs[0][0] == "0" and runs[1][0] == "1"  # compiled once, then loaded from the cache
    assert runs[0][1] == runs[1][1] and runs[0][1].startswith(str(tmp_path))
