"""float64 code generation for a Taylor tape: source of numba C callbacks (compiled by :mod:`.jit`).

Reads the same operation table as :mod:`.codegen_mpfr` (:data:`symfactor.numeric.tape.OP_KINDS`,
the recurrences listed in :mod:`symfactor.numeric.tape`) and emits plain Python source in the
subset numba compiles, one C-callable function (``numba.cfunc``) per tape:

* :func:`emit_ode_series` -- ``name(x, order, c, K)`` (``float64*, int64, float64*, float64*``) fills the
  C-ordered work array ``c`` of shape ``(n_nodes, order + 1)`` with the Taylor coefficients
  ``0..order`` of every node of an ``"ode"`` tape started at ``x``: rows ``0..n-1`` are the
  solution's (``x_{k+1} = f_k / (k + 1)``), auxiliary outputs are the rows :attr:`Tape.aux`.
  Convolutions are loops over ``c[a, j] * c[b, k - j]``; plain IEEE double arithmetic (no
  ``fsum``).
* :func:`emit_map_eval` -- ``name(x, out, K)`` (``float64*, float64*, float64*``) writes the values of a
  ``"map"`` tape's expressions at the point ``x`` (order 0, straight-line code).

The kernels (:mod:`.float_stance`) call these through their addresses, so one compiled
integrator serves every model and a new model only compiles its small tape functions.  The
tape's constants are read from the array ``K`` (:func:`float_constants`: the doubles nearest to
the exact SymPy values), so that a family of models differing only in parameter values (a sweep
over ``gamma``) shares one compiled function.
"""

from __future__ import annotations

import sympy as sp

from symfactor.symbolic.errors import InvalidParameter

__all__ = ["emit_ode_series", "emit_map_eval", "float_constants", "ODE_SIGNATURE", "MAP_SIGNATURE"]

#: numba signatures of the generated functions (text, evaluated where numba is imported).
ODE_SIGNATURE = ("types.void(types.CPointer(types.float64), types.int64, types.CPointer(types.float64), "
                 "types.CPointer(types.float64))")
MAP_SIGNATURE = "types.void(types.CPointer(types.float64), types.CPointer(types.float64), types.CPointer(types.float64))"


def float_constants(tape) -> list:
    """The tape's exact constants as the nearest doubles (passed to the callbacks as the array ``K``)."""
    return [float(sp.N(c, 30)) for c in tape.constants] or [0.0]


def _K(tape) -> list:
    """References ``K[i]`` to the constants array (so the code of a model family -- the same
    expressions with other parameter values -- is one compiled function)."""
    return [f"K[{i}]" for i in range(len(tape.constants))]


def _order0(op, val, K):
    """Order-0 value of ``op`` as an expression in ``val(node)`` (the node's coefficient 0)."""
    kd = op.kind
    a = val(op.args[0]) if op.args else None
    b = val(op.args[1]) if len(op.args) > 1 else None
    table = {
        "const": lambda: K[op.const],
        "add": lambda: f"{a} + {b}",
        "sub": lambda: f"{a} - {b}",
        "neg": lambda: f"-{a}",
        "cadd": lambda: f"{a} + {K[op.const]}",
        "cmul": lambda: f"{a} * {K[op.const]}",
        "mul": lambda: f"{a} * {b}",
        "recip": lambda: f"1.0 / {a}",
        "div": lambda: f"{a} / {b}",
        "sqrt": lambda: f"math.sqrt({a})",
        "pow": lambda: f"{a} ** {K[op.const]}",
        "dlist": lambda: "0.0",
        "exp": lambda: f"math.exp({a})",
        "log": lambda: f"math.log({a})",
        "atan": lambda: f"math.atan({a})",
        "asin": lambda: f"(0.5 * math.pi - math.asin({a}))" if op.param == -1 else f"math.asin({a})",
    }
    return table[kd]()


def emit_ode_series(tape, name: str) -> str:
    """Source of the C callback ``name(x, order, c, K)`` for an ``"ode"`` tape (see module docstring)."""
    if tape.mode != "ode":
        raise InvalidParameter("tape", tape.mode, "an 'ode' tape")
    K = _K(tape)
    n_in = len(tape.inputs)
    C = lambda i, j: f"c[{i}, {j}]"  # noqa: E731
    L = [f"def {name}(xp, order, cp, kp):",
         f"    x = carray(xp, ({n_in},))",
         f"    c = carray(cp, ({tape.n_nodes}, order + 1))",
         f"    K = carray(kp, ({max(1, len(tape.constants))},))"]
    for i in range(n_in):
        L.append(f"    c[{i}, 0] = x[{i}]")
    for op in tape.ops:
        if op.kind == "sincos":
            L.append(f"    c[{op.out}, 0] = math.sin({C(op.args[0], 0)})")
            L.append(f"    c[{op.out + 1}, 0] = math.cos({C(op.args[0], 0)})")
        else:
            L.append(f"    c[{op.out}, 0] = " + _order0(op, lambda i: C(i, 0), K))
    L.append("    if order < 1:")
    L.append("        return")
    for j, oi in enumerate(tape.outputs):
        L.append(f"    c[{j}, 1] = {C(oi, 0)}")
    L.append("    for k in range(1, order + 1):")
    L.append("        fk = float(k)")
    P = "        "

    def conv(a, b, lo, hi_expr, acc="s"):
        """``acc = sum_{j=lo}^{hi} c[a, j] * c[b, k - j]``."""
        return [f"{P}{acc} = 0.0", f"{P}for j in range({lo}, {hi_expr} + 1):",
                f"{P}    {acc} += c[{a}, j] * c[{b}, k - j]"]

    for op in tape.ops:
        i, kd = op.out, op.kind
        a = op.args[0] if op.args else None
        b = op.args[1] if len(op.args) > 1 else None
        if kd == "const":
            L.append(f"{P}c[{i}, k] = 0.0")
        elif kd == "add":
            L.append(f"{P}c[{i}, k] = c[{a}, k] + c[{b}, k]")
        elif kd == "sub":
            L.append(f"{P}c[{i}, k] = c[{a}, k] - c[{b}, k]")
        elif kd == "neg":
            L.append(f"{P}c[{i}, k] = -c[{a}, k]")
        elif kd == "cadd":
            L.append(f"{P}c[{i}, k] = c[{a}, k]")
        elif kd == "cmul":
            L.append(f"{P}c[{i}, k] = c[{a}, k] * {K[op.const]}")
        elif kd == "mul":
            L += conv(a, b, 0, "k")
            L.append(f"{P}c[{i}, k] = s")
        elif kd == "recip":
            L += conv(a, i, 1, "k")
            L.append(f"{P}c[{i}, k] = -s / c[{a}, 0]")
        elif kd == "div":
            L += conv(b, i, 1, "k")
            L.append(f"{P}c[{i}, k] = (c[{a}, k] - s) / c[{b}, 0]")
        elif kd == "sqrt":
            L += conv(i, i, 1, "k - 1")
            L.append(f"{P}c[{i}, k] = (c[{a}, k] - s) / (2.0 * c[{i}, 0])")
        elif kd == "pow":
            L += [f"{P}s = 0.0", f"{P}for j in range(1, k + 1):",
                  f"{P}    s += ({K[op.const]} * j - k + j) * c[{a}, j] * c[{i}, k - j]"]
            L.append(f"{P}c[{i}, k] = s / (fk * c[{a}, 0])")
        elif kd == "dlist":
            L.append(f"{P}c[{i}, k] = fk * c[{a}, k]")
        elif kd == "exp":
            L += conv(b, i, 1, "k")
            L.append(f"{P}c[{i}, k] = s / fk")
        elif kd == "sincos":
            L += conv(b, i + 1, 1, "k", "s")
            L += conv(b, i, 1, "k", "s2")
            L.append(f"{P}c[{i}, k] = s / fk")
            L.append(f"{P}c[{i + 1}, k] = -s2 / fk")
        elif kd == "log":
            # v_k = (a_k - (1/k) sum_{j=1}^{k-1} j v_j a_{k-j}) / a_0
            L += [f"{P}s = 0.0", f"{P}for j in range(1, k):", f"{P}    s += j * c[{i}, j] * c[{a}, k - j]"]
            L.append(f"{P}c[{i}, k] = (c[{a}, k] - s / fk) / c[{a}, 0]")
        elif kd in ("atan", "asin"):
            # v_k = (+-k a_k - sum_{j=1}^{k-1} j v_j d_{k-j}) / (k d_0)
            sign = "" if op.param == 1 else "-"
            L += [f"{P}s = 0.0", f"{P}for j in range(1, k):", f"{P}    s += j * c[{i}, j] * c[{b}, k - j]"]
            L.append(f"{P}c[{i}, k] = ({sign}fk * c[{a}, k] - s) / (fk * c[{b}, 0])")
        else:  # pragma: no cover - the builder emits only the kinds above
            raise AssertionError(kd)
    L.append(f"{P}if k < order:")
    for j, oi in enumerate(tape.outputs):
        L.append(f"{P}    c[{j}, k + 1] = c[{oi}, k] / (fk + 1.0)")
    return "\n".join(L) + "\n"


def emit_map_eval(tape, name: str) -> str:
    """Source of the C callback ``name(x, out, K)`` evaluating a ``"map"`` tape at ``x`` (order 0)."""
    if tape.mode != "map":
        raise InvalidParameter("tape", tape.mode, "a 'map' tape")
    K = _K(tape)
    L = [f"def {name}(xp, outp, kp):",
         f"    x = carray(xp, ({len(tape.inputs)},))",
         f"    out = carray(outp, ({len(tape.outputs)},))",
         f"    K = carray(kp, ({max(1, len(tape.constants))},))"]
    for i in range(len(tape.inputs)):
        L.append(f"    v{i} = x[{i}]")
    for op in tape.ops:
        if op.kind == "sincos":
            L.append(f"    v{op.out} = math.sin(v{op.args[0]})")
            L.append(f"    v{op.out + 1} = math.cos(v{op.args[0]})")
        else:
            L.append(f"    v{op.out} = " + _order0(op, lambda i: f"v{i}", K))
    for j, oi in enumerate(tape.outputs):
        L.append(f"    out[{j}] = v{oi}")
    return "\n".join(L) + "\n"
