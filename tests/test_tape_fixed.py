"""The scaled fixed-point arithmetic of ODE tapes (numeric/codegen_fixed.py).

Routes compared: SymPy's series of closed-form solutions (independent), the tape's own mpfr code
(the other arithmetic, same recurrences), and mpmath.odefun for the stance integration that
uses it.  Errors are measured as the module promises: ``|x_k - ref_k| 2^(sg k)`` (absolute, in
the scaled time ``t / 2^sg``, relative to the scaled coefficient where that exceeds 1).
"""

import gmpy2
import mpmath
import pytest
import sympy as sp

from symfactor.numeric import codegen_fixed
from symfactor.numeric.taylor import compile_tape, mpfr_context, prec_bits, to_mpfr

x, w, t = sp.symbols("x w t", real=True)


@pytest.fixture(autouse=True)
def _fixed_point_for_small_tapes(monkeypatch):
    """These tapes are small: lift the size threshold so that the fixed-point code runs on them
    (and afterwards forget the evaluators the process-wide cached tapes made meanwhile)."""
    from symfactor.numeric import tape as tape_module

    monkeypatch.setattr(codegen_fixed, "MIN_PRODUCTS", 0)
    yield
    for cached in tape_module._CACHE.values():
        for key in [k for k in (cached._fn or {}) if isinstance(k, tuple) and k[0] == "fixed" or k == "fixed-loop"]:
            del cached._fn[key]


@pytest.fixture
def loop_code(monkeypatch):
    """Every tape above 0 products counts as too large to unroll: the fixed-point *loop* code
    (:func:`codegen_fixed.emit_fixed_loop`) runs, against the mpfr loop code; afterwards the
    cached tapes forget every evaluator made meanwhile."""
    from symfactor.numeric import codegen_mpfr
    from symfactor.numeric import tape as tape_module

    monkeypatch.setattr(codegen_mpfr, "UNROLL_MAX_PRODUCTS", 0)
    yield
    for cached in tape_module._CACHE.values():
        (cached._fn or {}).clear()


@pytest.fixture(params=["unrolled", "loop"])
def shape(request):
    """Both code shapes of the fixed-point generator."""
    if request.param == "loop":
        request.getfixturevalue("loop_code")
    return request.param


def _loop_function(tape):
    """The fixed-point loop code of ``tape``, built directly (whatever the tape's size)."""
    from operator import mul

    ns = dict(tape._namespace("mpfr"))
    ns.update(codegen_fixed.namespace())
    ns["mul"] = mul
    exec(codegen_fixed.emit_fixed_loop(tape._builder_view(), tape.outputs, tape.aux), ns)  # noqa: S102
    return ns["run"]


def _unrolled_function(tape, order):
    ns = dict(tape._namespace("mpfr"))
    ns.update(codegen_fixed.namespace())
    exec(codegen_fixed.emit_fixed(tape._builder_view(), tape.outputs, tape.aux, order), ns)  # noqa: S102
    return ns["run"]
PREC = 200
ORDER = 24


def _scaled_error(got, ref, sg):
    """Largest ``|g_k - r_k| H^k / max(1, |r_k| H^k)``, ``H = 2^sg``."""
    out = gmpy2.mpfr(0)
    for k, (g, r) in enumerate(zip(got, ref)):
        scale = gmpy2.mpfr(2) ** (sg * k)
        out = max(out, abs(gmpy2.mpfr(g) - gmpy2.mpfr(r)) * scale / max(1, abs(gmpy2.mpfr(r)) * scale))
    return out


def _sympy_solution_coeffs(sol, x0, order):
    ser = sp.series(sol, t, 0, order + 1).removeO()
    return [gmpy2.mpfr(str(sp.N(ser.coeff(t, k), 80))) for k in range(order + 1)]


# (right-hand side f(x), closed-form solution with x(0) = x0 as a function of t and x0)
CASES = [
    (x**2, lambda a: a / (1 - a * t)),                       # mul (square)
    (1 / x, lambda a: sp.sqrt(a**2 + 2 * t)),                 # recip
    (sp.sqrt(x), lambda a: (sp.sqrt(a) + t / 2) ** 2),        # sqrt
    (3 * x / (1 + x), None),                                  # div, cadd, cmul: against the mpfr code only
    (sp.atan(x) + sp.asin(x / 2) - sp.acos(x / 3), None),     # atan, asin, acos (pi/2 - asin)
]


@pytest.mark.parametrize("rhs, solution", CASES, ids=[str(c[0]) for c in CASES])
@pytest.mark.parametrize("sg", [-3, -1])
def test_fixed_point_coefficients_match_closed_form_solutions(rhs, solution, sg, shape):
    x0 = sp.Rational(7, 10)
    tape = compile_tape([rhs], [x], aux=[x**3 - 1])
    assert tape._fixed_function(ORDER) is not None
    with mpfr_context(PREC):
        s0 = [to_mpfr(x0)]
        (fixed,), (gfixed,) = tape.series_aux(s0, ORDER, step_bound_log2=sg)
        (plain,), (gplain,) = tape.series_aux(s0, ORDER)
        bound = gmpy2.mpfr(2) ** -(PREC - 8)
        assert _scaled_error(fixed, plain, sg) < bound
        assert _scaled_error(gfixed, gplain, sg) < bound
        if solution is not None:
            ref = _sympy_solution_coeffs(solution(x0), x0, ORDER)
            assert _scaled_error(fixed, ref, sg) < bound
            assert _scaled_error(plain, ref, sg) < bound


def test_fixed_point_slip_stance_and_variational_tapes_agree_with_mpfr(shape):
    """Both SLIP stance tapes (the variational one with packed products sharing an operand:
    Hessian entries times the rows of Phi) agree with the mpfr code to 2^-(prec - 8) scaled."""
    from symfactor.numeric.stance import _compiled, _var_tape, taylor_order
    from symfactor.symbolic.models import slip2d

    model = slip2d()
    comp = _compiled(model)
    tapes = (comp.stance, _var_tape(model, comp))
    groups = codegen_fixed._groups(tapes[1].ops, {op.out: op.kind for op in tapes[1].ops})
    assert max(len(m) for _s, m in groups) >= 4  # the packing is exercised
    dps = 40
    order = taylor_order(dps)
    with mpfr_context(prec_bits(dps)):
        state = [to_mpfr(v) for v in ("-0.31", "0.93", "1.7", "0.2")]
        for tape, st in ((tapes[0], state), (tapes[1], state + [gmpy2.mpfr(k % 3 - 1) / 7 for k in range(16)])):
            assert tape._fixed_function(order) is not None
            for sg in (-2, -4):
                fs, fa = tape.series_aux(st, order, step_bound_log2=sg)
                ms, ma = tape.series_aux(st, order)
                worst = max(_scaled_error(a, b, sg) for a, b in zip(fs + fa, ms + ma))
                assert worst < gmpy2.mpfr(2) ** -(gmpy2.get_context().precision - 8)


def test_fallbacks_give_the_mpfr_result(shape):
    """A coefficient beyond the packing bound (a step bound far above the radius of convergence),
    a singular start and an unsupported operation all return exactly the mpfr code's series."""
    with mpfr_context(PREC):
        packed = compile_tape([w * x, w * (x + 1)], [x, w], aux=[x * w])
        assert codegen_fixed._groups(packed.ops, {op.out: op.kind for op in packed.ops})
        s0 = [gmpy2.mpfr("0.5"), gmpy2.mpfr("-0.25")]
        assert packed.series_aux(s0, ORDER, step_bound_log2=12) == packed.series_aux(s0, ORDER)
        assert packed.series_aux(s0, ORDER, step_bound_log2=-3) != packed.series_aux(s0, ORDER)  # fixed point ran
        singular = compile_tape([1 / x], [x], aux=[x])
        fs = singular.series_aux([gmpy2.mpfr(0)], 6, step_bound_log2=-2)
        assert not gmpy2.is_finite(fs[0][0][1])
        trig = compile_tape([sp.sin(x)], [x], aux=[x])
        assert trig._fixed_function(6) is None
        assert trig.series_aux([gmpy2.mpfr("0.3")], 6, step_bound_log2=-2) == trig.series_aux([gmpy2.mpfr("0.3")], 6)


@pytest.mark.parametrize("tiny", ["1e-10000", "-1e-1000000", "1e100000"])
def test_values_far_outside_the_precision_span_run_the_mpfr_code(shape, tiny):
    """An order-0 value below 2^-(SPAN prec) or above 2^(SPAN prec) makes the fixed point
    ``F`` (and every integer) enormous: such a start runs the mpfr code, exactly.  (Before the span
    check a stance with a component 1e-1000000 gave no answer in 5 minutes.)"""
    with mpfr_context(PREC):
        tape = compile_tape([w * x, w * (x + 1)], [x, w], aux=[x * w])
        s0 = [gmpy2.mpfr(tiny), gmpy2.mpfr("-0.25")]
        assert tape.series_aux(s0, ORDER, step_bound_log2=-3) == tape.series_aux(s0, ORDER)
        inside = [gmpy2.mpfr(2) ** -(2 * PREC), gmpy2.mpfr("-0.25")]  # the square of a rounding residue
        assert tape.series_aux(inside, ORDER, step_bound_log2=-3) != tape.series_aux(inside, ORDER)  # fixed point ran


def test_stance_with_a_component_of_1e_minus_a_million_is_the_stance_from_zero():
    """A touchdown state whose zd is -1e-1000000 lifts off as the one with zd = 0 (to working
    precision), and in the time of an ordinary stance (the mpfr code runs its steps)."""
    import signal

    from symfactor.numeric.stance import integrate_stance
    from symfactor.symbolic.models import slip2d

    def hang(*_):
        raise TimeoutError("no answer within 60 s")

    previous = signal.signal(signal.SIGALRM, hang)
    signal.alarm(60)
    try:
        with mpmath.mp.workdps(30):
            z = mpmath.mpf("0.8772")
            y, yd = -mpmath.sqrt(1 - z ** 2), mpmath.sqrt(2 * (mpmath.mpf("2.1") - z))
            a = integrate_stance(slip2d(), [y, z, yd, -mpmath.mpf("1e-1000000")], dps=30, jacobian=True)
            b = integrate_stance(slip2d(), [y, z, yd, mpmath.mpf(0)], dps=30, jacobian=True)
            assert abs(a.t - b.t) < mpmath.mpf(10) ** -28
            assert max(abs(u - v) for u, v in zip(a.x, b.x)) < mpmath.mpf(10) ** -28
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def test_inverse_trigonometric_aux_series_match_sympy(shape):
    """x' = 1, so atan(x), asin(x/2), acos(x/3) along the solution are the Taylor series of those
    functions at x0 (reference: mpmath.taylor at 130 digits)."""
    funcs = [sp.atan(x), sp.asin(x / 2), sp.acos(x / 3)]
    refs = [mpmath.atan, lambda u: mpmath.asin(u / 2), lambda u: mpmath.acos(u / 3)]
    tape = compile_tape([sp.Integer(1)], [x], aux=funcs)
    assert tape._fixed_function(ORDER) is not None
    with mpfr_context(PREC):
        _states, aux = tape.series_aux([gmpy2.mpfr("0.3")], ORDER, step_bound_log2=-1)
        for f, got in zip(refs, aux):
            with mpmath.workdps(130):
                ref = [str(c) for c in mpmath.taylor(f, mpmath.mpf("0.3"), ORDER)]
            assert _scaled_error(got, ref, -1) < gmpy2.mpfr(2) ** -(PREC - 8)


def test_constant_output_and_constant_aux(shape):
    """x' = 1 (a constant rate), y' = x y, aux = a constant: y = y0 exp(t^2/2)."""
    y = sp.Symbol("y", real=True)
    tape = compile_tape([sp.Integer(1), x * y], [x, y], aux=[sp.Integer(2), y])
    assert tape._fixed_function(ORDER) is not None
    with mpfr_context(PREC):
        (xs, ys), (c, ya) = tape.series_aux([gmpy2.mpfr(0), gmpy2.mpfr(3)], ORDER, step_bound_log2=-1)
        ref = _sympy_solution_coeffs(3 * sp.exp(t**2 / 2), 0, ORDER)
        assert _scaled_error(ys, ref, -1) < gmpy2.mpfr(2) ** -(PREC - 8)
        assert ya == ys
        assert xs[:3] == [0, 1, 0] and all(v == 0 for v in xs[3:])
        assert c[0] == 2 and all(v == 0 for v in c[1:])


def odefun_liftoff(x0, t_guess):
    """The independent reference: the paper's 2DoF stance (gamma = 13) by mpmath.odefun, the
    liftoff ``y^2 + z^2 = 1`` by findroot from ``t_guess``; ``(t, x)`` at the current precision."""
    def field(_t, s):
        yy, zz, yd, zd = s
        zeta = mpmath.sqrt(yy * yy + zz * zz)
        c = 13 * (zeta - 1) / zeta
        return [yd, zd, -c * yy, -1 - c * zz]
    sol = mpmath.odefun(field, 0, x0)
    te = mpmath.findroot(lambda tt: (lambda s: s[0] ** 2 + s[1] ** 2 - 1)(sol(tt)), t_guess)
    return te, sol(te)


def test_stance_with_fixed_point_steps_matches_mpmath_odefun():
    """integrate_stance (fixed-point orders on every step) vs mpmath.odefun + findroot."""
    from symfactor.numeric.stance import clear_cache, integrate_stance
    from symfactor.symbolic.models import slip2d

    dps = 25
    with mpmath.workdps(dps + 10):
        z0, zd0 = mpmath.mpf("0.8772"), mpmath.mpf("-0.0764")
        x0 = [-mpmath.sqrt(1 - z0**2), z0, mpmath.sqrt(2 * (mpmath.mpf("2.1") - z0) - zd0**2), zd0]
    clear_cache()
    r = integrate_stance(slip2d(), x0, dps=dps)
    assert r.steps > 2
    with mpmath.workdps(dps + 5):
        te, xe = odefun_liftoff(x0, r.t)
        assert abs(te - r.t) < mpmath.mpf(10) ** -(dps - 2)
        assert max(abs(a - b) for a, b in zip(xe, r.x)) < mpmath.mpf(10) ** -(dps - 2)


def test_products_whose_partner_depends_on_another_member_are_not_packed(shape):
    """w x and w sqrt(w x + 2) share w, but the second partner needs the first product's
    coefficient of the same order: that group is dissolved, and the code still agrees."""
    tape = compile_tape([w * x, w * sp.sqrt(w * x + 2)], [x, w], aux=[x])
    kinds = {op.out: op.kind for op in tape.ops}
    assert codegen_fixed._groups(tape.ops, kinds) and not codegen_fixed._schedulable(tape.ops, codegen_fixed._groups(tape.ops, kinds))
    assert tape._fixed_function(ORDER) is not None
    with mpfr_context(PREC):
        s0 = [gmpy2.mpfr("0.4"), gmpy2.mpfr("0.7")]
        fs, fa = tape.series_aux(s0, ORDER, step_bound_log2=-3)
        ms, ma = tape.series_aux(s0, ORDER)
        assert max(_scaled_error(a, b, -3) for a, b in zip(fs + fa, ms + ma)) < gmpy2.mpfr(2) ** -(PREC - 8)


def _same(a, b):
    """Bit-identical ``(states, aux)`` coefficient lists (or both None)."""
    if a is None or b is None:
        return a is b
    return all(len(p) == len(q) and all(u == v for u, v in zip(p, q)) for p, q in zip(a[0] + a[1], b[0] + b[1]))


@pytest.mark.parametrize("name", ["slip2d", "slip3d"])
def test_loop_code_is_bit_identical_to_the_unrolled_code(name):
    """Both SLIP variational tapes (product groups, shared packed rows of Phi, atan in 3DoF) and the
    small cases: the loop code returns exactly the unrolled code's integers' images, at several
    orders and step bounds, spilling where the unrolled code spills."""
    from symfactor.numeric.stance import _compiled, _var_tape
    from symfactor.symbolic import models

    model = getattr(models, name)()
    var = _var_tape(model, _compiled(model))
    n = len(model.state)
    start = {4: ("-0.31", "0.93", "1.7", "0.2"), 6: ("-0.4", "0.9165", "0.05", "1.9", "-0.3", "0.1")}[n]
    with mpfr_context(PREC):
        st = [to_mpfr(v) for v in start] + [gmpy2.mpfr(k % 3 - 1) / 7 for k in range(n * n)]
        cases = [(var, st)] + [(compile_tape([rhs], [x], aux=[x**3 - 1]), [gmpy2.mpfr("0.7")]) for rhs, _s in CASES]
        spilled = ran = 0
        for tape, s0 in cases:
            loop = _loop_function(tape)
            K = tape._constants("mpfr")
            for order in (1, 2, 7, 16):
                unrolled = _unrolled_function(tape, order)
                for sg in (-4, -2, 1):
                    got = []
                    for fn in (loop, unrolled):
                        try:
                            got.append(fn(s0, order, K, sg))
                        except codegen_fixed.Spill:
                            got.append("spill")
                    if got[0] == "spill" or got[1] == "spill":
                        assert got[0] == got[1] == "spill"
                        spilled += 1
                    else:
                        assert _same(*got)
                        ran += 1
        assert ran > 20 and spilled >= 1


def test_large_variational_tape_runs_the_loop_code_and_agrees_with_mpfr():
    """The 3DoF variational tape at the stance order of dps 50 is beyond the unrolling limit: the
    fixed-point loop code runs (no monkeypatching) and agrees with the mpfr loop code to
    2^-(prec - 8) in the scaled time."""
    from symfactor.numeric import codegen_mpfr
    from symfactor.numeric.stance import _compiled, _var_tape, taylor_order
    from symfactor.symbolic.models import slip3d

    model = slip3d()
    var = _var_tape(model, _compiled(model))
    dps = 50
    order = taylor_order(dps)
    assert codegen_mpfr.estimate_products(var.ops, order) > codegen_mpfr.UNROLL_MAX_PRODUCTS
    with mpfr_context(prec_bits(dps)):
        st = [to_mpfr(v) for v in ("-0.4", "0.9165", "0.05", "1.9", "-0.3", "0.1")]
        st += [gmpy2.mpfr(1 if i == j else 0) for i in range(6) for j in range(6)]
        assert var.uses_fixed_point(order) and "fixed-loop" in var._fn
        for sg in (-3, -5):
            fs, fa = var.series_aux(st, order, step_bound_log2=sg)
            ms, ma = var.series_aux(st, order)
            assert fs != ms  # the fixed-point code ran (the mpfr code differs in the last bits)
            worst = max(_scaled_error(a, b, sg) for a, b in zip(fs + fa, ms + ma))
            assert worst < gmpy2.mpfr(2) ** -(gmpy2.get_context().precision - 8)


def test_stance_jacobian_with_fixed_point_loop_steps_matches_mpmath_odefun(loop_code):
    """integrate_stance(jacobian=True) of the 2DoF SLIP with every tape in loop form (so the
    variational steps are fixed-point loop code) vs mpmath.odefun of the state and the variational
    equations Phi' = Df Phi written here by hand, at the liftoff time found by findroot."""
    from symfactor.numeric.stance import _compiled, _var_tape, clear_cache, integrate_stance, taylor_order
    from symfactor.symbolic.models import slip2d

    dps = 25
    model = slip2d()
    with mpmath.workdps(dps + 10):
        z0, zd0 = mpmath.mpf("0.8772"), mpmath.mpf("-0.0764")
        x0 = [-mpmath.sqrt(1 - z0**2), z0, mpmath.sqrt(2 * (mpmath.mpf("2.1") - z0) - zd0**2), zd0]
    clear_cache()
    r = integrate_stance(model, x0, dps=dps, jacobian=True)
    clear_cache()
    var = _var_tape(model, _compiled(model))
    assert "fixed-loop" in var._fn and var._fn[("fixed", taylor_order(dps))] is not None
    with mpmath.workdps(dps + 5):
        def field(_t, s):
            yy, zz, yd, zd = s[:4]
            zeta = mpmath.sqrt(yy * yy + zz * zz)
            c = 13 * (zeta - 1) / zeta
            # d/dq of -c q: c' = 13 / zeta^2 * (q / zeta)
            dc = [13 * yy / zeta**3, 13 * zz / zeta**3]
            A = [[0, 0, 1, 0], [0, 0, 0, 1],
                 [-c - dc[0] * yy, -dc[1] * yy, 0, 0],
                 [-dc[0] * zz, -c - dc[1] * zz, 0, 0]]
            P = [s[4 + 4 * i: 8 + 4 * i] for i in range(4)]
            dP = [sum(A[i][k] * P[k][j] for k in range(4)) for i in range(4) for j in range(4)]
            return [yd, zd, -c * yy, -1 - c * zz] + dP
        sol = mpmath.odefun(field, 0, x0 + [1 if i == j else 0 for i in range(4) for j in range(4)])
        te = mpmath.findroot(lambda tt: (lambda s: s[0] ** 2 + s[1] ** 2 - 1)(sol(tt)), r.t)
        assert abs(te - r.t) < mpmath.mpf(10) ** -(dps - 2)
        end = sol(te)
        stm = [[end[4 + 4 * i + j] for j in range(4)] for i in range(4)]
        assert max(abs(r.stm[i, j] - stm[i][j]) for i in range(4) for j in range(4)) < mpmath.mpf(10) ** -(dps - 3)


@pytest.mark.parametrize("first", ["1e-1000000", "1e-10", "-1e300000"])
def test_descartes_shift_by_one_signs_against_fractions_at_any_exponent_span(first):
    """stance._shift_by_one: the signs of Q(u + 1) equal the exact rational ones, also when one
    coefficient is 1e-1000000 beside 1 (exact integers would have millions of bits: the mpfr route)."""
    from fractions import Fraction
    from math import comb

    from symfactor.numeric.stance import _shift_by_one

    with mpfr_context(PREC):
        q = [gmpy2.mpfr(first), gmpy2.mpfr(-3), gmpy2.mpfr(2), gmpy2.mpfr("0.5")]
        got = [(v > 0) - (v < 0) for v in _shift_by_one(q)]
        c = [Fraction(*(int(u) for u in v.as_integer_ratio())) for v in q]
    ref = [sum(c[k] * comb(k, j) for k in range(j, len(c))) for j in range(len(c))]
    assert got == [(v > 0) - (v < 0) for v in ref]
