"""The Taylor tape: SymPy expressions compiled into a table of elementary operations.

A list of SymPy expressions in some input symbols is compiled (after :func:`sympy.cse`) into a
flat *tape* of elementary operations, each carrying the recurrence for its Taylor coefficients
(Moore 1966; Jorba & Zou 2005, Section 2).  This module owns the compiler and the operation
table (:data:`OP_KINDS`); the code generators read the same table: :mod:`.codegen_mpfr` emits
Python code run on ``mpfr`` / ``float`` (used by :meth:`Tape.series`), :mod:`.codegen_float`
emits float64 code compiled to machine code by numba (:mod:`.jit`).

Two modes:

* ``"ode"``: the expressions are the right-hand side ``f`` of ``x' = f(x)``; given ``x(0)`` the
  compiled function returns the Taylor coefficients ``x_0 .. x_p`` of the solution, using
  ``x_{k+1} = (f(x))_k / (k + 1)``.
* ``"map"``: the expressions are functions ``g(x)``; given the Taylor coefficients of ``x`` it
  returns those of ``g(x(t))`` (used for event functions and for plain evaluation, order 0).

Numbers: the same tape runs on gmpy2 ``mpfr`` (inside a local gmpy2 context at the requested
precision in bits, see :func:`symfactor.numeric.numbers.mpfr_context`) and on Python ``float``;
float64 machine code is generated from the same tape by :mod:`.codegen_float`.

Recurrences used (``a, b`` inputs, ``v`` the output, ``D_j = j a_j``):

.. math::

    (ab)_k &= \\sum_{j=0}^k a_j b_{k-j}, \\qquad
    (a/b)_k = \\Big(a_k - \\sum_{j=1}^k b_j v_{k-j}\\Big)/b_0, \\\\
    (\\sqrt a)_k &= \\Big(a_k - \\sum_{j=1}^{k-1} v_j v_{k-j}\\Big)/(2 v_0), \\qquad
    (a^r)_k = \\frac{1}{k a_0}\\sum_{j=1}^k (r j - k + j)\\, a_j v_{k-j}, \\\\
    (e^a)_k &= \\frac1k \\sum_{j=1}^k D_j v_{k-j}, \\quad
    (\\sin a)_k = \\frac1k \\sum_{j=1}^k D_j (\\cos a)_{k-j}, \\quad
    (\\cos a)_k = -\\frac1k \\sum_{j=1}^k D_j (\\sin a)_{k-j}, \\\\
    (\\log a)_k &= \\Big(a_k - \\frac1k\\sum_{j=1}^{k-1} j v_j a_{k-j}\\Big)/a_0, \\qquad
    (\\arctan a)_k = \\Big(k a_k - \\sum_{j=1}^{k-1} j v_j d_{k-j}\\Big)/(k d_0),\\ d = 1 + a^2,

and ``arcsin`` like ``arctan`` with ``d = sqrt(1 - a^2)``.  Integer powers are expanded into
products (so ``y**2`` at ``y = 0`` is fine); half-integer powers use ``sqrt``.

References
----------
A. Jorba, M. Zou, "A software package for the numerical integration of ODEs by means of
high-order Taylor methods", Experimental Mathematics 14 (2005) 99-117.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from operator import mul

import gmpy2
import sympy as sp

from symfactor.symbolic.errors import InvalidExpression, InvalidParameter

from . import codegen_fixed, codegen_mpfr
from .jit import cached_code
from .numbers import KINDS as _KINDS
from .numbers import namespace, to_mpfr

__all__ = ["Op", "Tape", "OP_KINDS", "compile_tape", "cached_tape"]

#: The operation table shared by every code generator (:mod:`.codegen_mpfr`, :mod:`.codegen_float`):
#: each kind's Taylor recurrence is listed in the module docstring.
OP_KINDS = ("const", "add", "sub", "neg", "cadd", "cmul", "mul", "recip", "div", "sqrt", "pow", "dlist",
            "exp", "sincos", "log", "atan", "asin")


@dataclass(frozen=True)
class Op:
    """One tape operation: ``out = kind(args)``; ``const`` indexes the constant table."""

    kind: str
    out: int
    args: tuple = ()
    const: int | None = None
    param: object = None


@dataclass(frozen=True)
class Tape:
    """A compiled list of expressions.

    Attributes
    ----------
    inputs : tuple of str
        Names of the input symbols (node ``i`` is input ``i``).
    ops : tuple of Op
        Operations in evaluation order.
    outputs : tuple of int
        Node index of each compiled expression.
    constants : tuple of sympy.Expr
        Exact constants (converted per precision when run).
    mode : {"ode", "map"}
    source : str
        The generated Python source of the loop form (for inspection; the unrolled form for an
        order is generated on first use, see :meth:`_function`).
    """

    inputs: tuple
    ops: tuple
    outputs: tuple
    constants: tuple
    mode: str
    n_nodes: int
    aux: tuple = ()
    source: str = field(repr=False, default="")
    _fn: object = field(repr=False, compare=False, default=None)
    _kconst: dict = field(repr=False, compare=False, default_factory=dict)

    def __post_init__(self):
        if self.mode not in ("ode", "map"):
            raise InvalidParameter("mode", self.mode, "'ode' or 'map'")
        if self.mode == "ode" and len(self.outputs) != len(self.inputs):
            raise InvalidParameter("exprs", len(self.outputs), f"{len(self.inputs)} right-hand sides (one per state variable)")

    # -------------------------------------------------------------- constants per precision
    def _constants(self, kind: str):
        if kind == "float":
            key = ("float",)
        else:
            key = ("mpfr", gmpy2.get_context().precision)
        vals = self._kconst.get(key)
        if vals is None:
            if kind == "float":
                vals = tuple(float(sp.N(c, 20)) for c in self.constants)
            else:
                vals = tuple(to_mpfr(c) for c in self.constants)
            self._kconst[key] = vals
        return vals

    def _namespace(self, kind: str):
        return namespace(kind)

    def series(self, x, order: int, kind: str = "mpfr"):
        """Taylor coefficients.

        Parameters
        ----------
        x : sequence
            ``"ode"`` mode: the initial values (one number per input);
            ``"map"`` mode: for each input the list of its coefficients ``0..order``.
        order : int
            Highest coefficient returned.
        kind : {"mpfr", "float"}
            Number type; for ``"mpfr"`` call inside :func:`mpfr_context`.

        Returns
        -------
        tuple of lists
            ``"ode"``: coefficients ``0..order`` of each state variable;
            ``"map"``: coefficients ``0..order`` of each output.
        """
        if kind not in _KINDS:
            raise InvalidParameter("kind", kind, "'mpfr' or 'float'")
        if len(x) != len(self.inputs):
            raise InvalidParameter("x", len(x), f"{len(self.inputs)} inputs {self.inputs}")
        fn = self._function(kind, order)
        out = fn(x, order, self._constants(kind))
        return out if self.mode == "map" or not self.aux else out[0]

    def series_aux(self, x, order: int, kind: str = "mpfr", step_bound_log2: int | None = None):
        """``"ode"`` mode with auxiliary outputs: ``(state coefficients, aux coefficients)``.

        The auxiliary expressions (e.g. an event function) share the tape's subexpressions;
        their coefficients ``0..order`` cost one extra order of the tape.

        ``step_bound_log2`` (``mpfr`` only): the caller promises to use the coefficients only on
        steps ``|h| <= 2^step_bound_log2``; the orders ``k >= 1`` are then computed in scaled fixed
        point (:mod:`.codegen_fixed`, same recurrences, errors ``2^-(prec + 32)`` absolute in the
        scaled time ``t / 2^step_bound_log2``; unrolled or, beyond ``UNROLL_MAX_PRODUCTS``, in loop
        form) when the tape's operations allow, else as without it.
        """
        if self.mode != "ode" or not self.aux:
            raise InvalidParameter("tape", self.mode, "an 'ode' tape compiled with aux expressions")
        if len(x) != len(self.inputs):
            raise InvalidParameter("x", len(x), f"{len(self.inputs)} inputs {self.inputs}")
        if step_bound_log2 is not None and kind == "mpfr":
            fn = self._fixed_function(order)
            if fn is not None:
                try:
                    out = fn(x, order, self._constants(kind), int(step_bound_log2))
                except ArithmeticError:
                    out = None  # a zero divisor (the mpfr code reports the non-finite series) or a Spill
                if out is not None:
                    return out
        return self._function(kind, order)(x, order, self._constants(kind))

    def series_aux_fixed(self, x, order: int, step_bound_log2: int):
        """:meth:`series_aux` in scaled fixed point, the coefficients left as integers, or None.

        Returns ``(F, states, aux)``: coefficient ``k`` of every list is the integer ``V`` standing
        for ``V 2^-(F + step_bound_log2 k)`` (:func:`.codegen_fixed.emit_fixed` with ``raw``; the
        same numbers :meth:`series_aux` converts to ``mpfr``), for steps
        ``|h| <= 2^step_bound_log2``.  None where there is no unrolled fixed-point code at this
        order (the loop form has no integer variant: call :meth:`series_aux`), or for a non-finite
        order 0, a zero divisor or a spill.
        """
        if self.mode != "ode" or not self.aux:
            raise InvalidParameter("tape", self.mode, "an 'ode' tape compiled with aux expressions")
        if len(x) != len(self.inputs):
            raise InvalidParameter("x", len(x), f"{len(self.inputs)} inputs {self.inputs}")
        fn = self._fixed_function(order, raw=True)
        if fn is None:
            return None
        try:
            return fn(x, order, self._constants("mpfr"), int(step_bound_log2))
        except ArithmeticError:
            return None

    def uses_fixed_point(self, order: int) -> bool:
        """True if :meth:`series_aux` with a ``step_bound_log2`` runs fixed-point code at ``order``."""
        return self._fixed_function(order) is not None

    def _fixed_function(self, order: int, raw: bool = False):
        """The scaled fixed-point evaluator of this ``order`` (:mod:`.codegen_fixed`), or None: the
        unrolled code of the order, or for a tape too large to unroll the loop code (one function
        for every order, cached under ``"fixed-loop"``).  ``raw``: the unrolled variant returning
        the integer coefficients (:meth:`series_aux_fixed`; None for the loop form)."""
        if self._fn is None:
            object.__setattr__(self, "_fn", {})
        key = ("fixed", order, "raw") if raw else ("fixed", order)
        if key in self._fn:
            return self._fn[key]
        fn = None
        products = codegen_mpfr.estimate_products(self.ops, order)
        if not (order >= 1 and codegen_fixed.supports(self.ops, self.mode, self.aux)
                and codegen_fixed.MIN_PRODUCTS <= products):
            pass
        elif products > codegen_mpfr.UNROLL_MAX_PRODUCTS and raw:
            pass  # no integer-returning loop form (series_aux_fixed's callers then use series_aux)
        elif products > codegen_mpfr.UNROLL_MAX_PRODUCTS:
            # too large to unroll: the loop form, one function for every order
            fn = self._fn.get("fixed-loop")
            if fn is None:
                code = cached_code(f"{codegen_mpfr.generator_hash()}|{codegen_fixed.generator_hash()}|fixed-loop|"
                                   f"{self.source}",
                                   lambda: codegen_fixed.emit_fixed_loop(self._builder_view(), self.outputs, self.aux),
                                   "<taylor tape fixed loop>")
                ns = dict(self._namespace("mpfr"))
                ns.update(codegen_fixed.namespace())
                ns["mul"] = mul
                exec(code, ns)  # noqa: S102 - our own generated code
                fn = ns["run"]
                self._fn["fixed-loop"] = fn
        else:
            tag = "fixed-raw" if raw else "fixed"
            code = cached_code(f"{codegen_mpfr.generator_hash()}|{codegen_fixed.generator_hash()}|{tag}|{order}|"
                               f"{self.source}",
                               lambda: codegen_fixed.emit_fixed(self._builder_view(), self.outputs, self.aux, order,
                                                                raw=raw),
                               f"<taylor tape {tag} order {order}>")
            ns = dict(self._namespace("mpfr"))
            ns.update(codegen_fixed.namespace())
            exec(code, ns)  # noqa: S102 - our own generated code
            fn = ns["run"]
        if len(self._fn) > 64:
            self._fn.clear()
        self._fn[key] = fn
        return fn

    def _function(self, kind: str, order: int):
        """The compiled evaluator: unrolled for this ``order`` if small enough, else the loop code."""
        if self._fn is None:
            object.__setattr__(self, "_fn", {})
        fn = self._fn.get((kind, order))
        if fn is not None:
            return fn
        if kind not in _KINDS:
            raise InvalidParameter("kind", kind, "'mpfr' or 'float'")
        ns = dict(self._namespace(kind))
        ns["mul"] = mul
        if order >= 1 and codegen_mpfr.estimate_products(self.ops, order) <= codegen_mpfr.UNROLL_MAX_PRODUCTS:
            # the unrolled code of an order: generated and compiled once per machine (marshal cache)
            code = cached_code(f"{codegen_mpfr.generator_hash()}|unrolled|{order}|{self.source}",
                               lambda: codegen_mpfr.emit_unrolled(self._builder_view(), self.outputs, self.mode,
                                                                  self.aux, order),
                               f"<taylor tape order {order}>")
            exec(code, ns)  # noqa: S102 - our own generated code
            fn = ns["run"]
        else:
            fn = self._fn.get(kind)
            if fn is None:
                exec(compile(self.source, f"<taylor tape {kind}>", "exec"), ns)  # noqa: S102 - our own generated code
                fn = ns["run"]
                self._fn[kind] = fn
        if len(self._fn) > 64:
            self._fn.clear()
        self._fn[(kind, order)] = fn
        return fn

    def _builder_view(self):
        from types import SimpleNamespace

        return SimpleNamespace(ops=self.ops, n=self.n_nodes, inputs=self.inputs, constants=self.constants)

    def __call__(self, x, kind: str = "mpfr"):
        """Evaluate the expressions at a point (order 0)."""
        if self.mode == "ode":
            return tuple(c[1] for c in self.series(x, 1, kind))
        return tuple(c[0] for c in self.series([[v] for v in x], 0, kind))


class _Builder:
    def __init__(self, inputs):
        self.inputs = list(inputs)
        self.ops: list[Op] = []
        self.constants: list[sp.Expr] = []
        self.const_index: dict = {}
        self.memo: dict = {s: i for i, s in enumerate(self.inputs)}
        self.n = len(self.inputs)
        self.cse_syms: set = set()
        self.live = set(self.inputs)

    def const(self, value) -> int:
        value = sp.nsimplify(value) if isinstance(value, float) else sp.sympify(value)
        if value not in self.const_index:
            self.const_index[value] = len(self.constants)
            self.constants.append(value)
        return self.const_index[value]

    def emit(self, kind, args=(), const=None, param=None, key=None) -> int:
        if key is not None and key in self.memo:
            return self.memo[key]
        out = self.n
        self.n += 1
        self.ops.append(Op(kind, out, tuple(args), const, param))
        if key is not None:
            self.memo[key] = out
        return out

    # ---------------------------------------------------------------------- conversion
    def node(self, e) -> int:
        e = sp.sympify(e)
        if e in self.memo:
            return self.memo[e]
        if not (e.free_symbols & self.live):
            if e.free_symbols:
                raise InvalidExpression(str(e), f"unknown symbols {sorted(map(str, e.free_symbols))}; expected only {[str(s) for s in self.inputs]}")
            if not e.is_real and e.is_real is not None:
                raise InvalidExpression(str(e), "a constant that is not real")
            return self.emit("const", const=self.const(e), key=e)
        if isinstance(e, sp.Symbol):
            raise InvalidExpression(str(e), f"unknown symbol; expected one of {[str(s) for s in self.inputs]}")
        if isinstance(e, sp.Add):
            return self._add(e)
        if isinstance(e, sp.Mul):
            return self._mul(e)
        if isinstance(e, sp.Pow):
            return self._pow(e)
        fn = type(e)
        if fn in (sp.exp, sp.log, sp.sin, sp.cos, sp.tan, sp.atan, sp.asin, sp.acos):
            a = self.node(e.args[0])
            if fn is sp.exp:
                d = self.emit("dlist", (a,), key=("dlist", a))
                return self.emit("exp", (a, d), key=e)
            if fn is sp.log:
                return self.emit("log", (a,), key=e)
            if fn in (sp.sin, sp.cos, sp.tan):
                d = self.emit("dlist", (a,), key=("dlist", a))
                s = self.emit("sincos", (a, d), key=("sincos", a))
                c = s + 1  # the pair occupies two consecutive nodes
                if ("sincos_c", a) not in self.memo:
                    self.n += 1
                    self.memo[("sincos_c", a)] = c
                c = self.memo[("sincos_c", a)]
                if fn is sp.sin:
                    self.memo[e] = s
                    return s
                if fn is sp.cos:
                    self.memo[e] = c
                    return c
                return self.emit("div", (s, c), key=e)
            if fn is sp.atan:
                sq = self.emit("mul", (a, a), key=("mul", a, a))
                d = self.emit("cadd", (sq,), const=self.const(1), key=("cadd1", sq))
                return self.emit("atan", (a, d), param=1, key=e)
            # asin, acos: u' = +- a' / sqrt(1 - a^2)
            sq = self.emit("mul", (a, a), key=("mul", a, a))
            neg = self.emit("cmul", (sq,), const=self.const(-1), key=("cmul-1", sq))
            om = self.emit("cadd", (neg,), const=self.const(1), key=("cadd1", neg))
            d = self.emit("sqrt", (om,), key=("sqrt", om))
            if fn is sp.asin:
                return self.emit("asin", (a, d), param=1, key=e)
            return self.emit("asin", (a, d), param=-1, key=e)
        raise InvalidExpression(str(e), f"function {fn.__name__} is not supported by the Taylor compiler "
                                "(supported: + - * / powers sqrt exp log sin cos tan atan asin acos)")

    def _add(self, e) -> int:
        const_part = sp.Integer(0)
        terms = []
        for term in e.args:
            if not (term.free_symbols & self.live):
                const_part += term
            else:
                terms.append(term)
        acc = None
        for term in terms:
            negative = term.could_extract_minus_sign()
            n = self.node(-term if negative else term)
            if acc is None:
                acc = self.emit("neg", (n,), key=("neg", n)) if negative else n
            else:
                acc = self.emit("sub" if negative else "add", (acc, n), key=("sub" if negative else "add", acc, n))
        if const_part != 0:
            acc = self.emit("cadd", (acc,), const=self.const(const_part), key=("cadd", acc, const_part))
        self.memo[e] = acc
        return acc

    def _mul(self, e) -> int:
        coeff = sp.Integer(1)
        num, den = [], []
        for f in e.args:
            if not (f.free_symbols & self.live):
                coeff *= f
            elif isinstance(f, sp.Pow) and f.exp.is_number and f.exp.is_negative:
                den.append(sp.Pow(f.base, -f.exp))
            else:
                num.append(f)
        acc = None
        for f in num:
            n = self.node(f)
            acc = n if acc is None else self.emit("mul", (acc, n), key=("mul", acc, n))
        dacc = None
        for f in den:
            n = self.node(f)
            dacc = n if dacc is None else self.emit("mul", (dacc, n), key=("mul", dacc, n))
        if dacc is not None:
            if acc is None:
                acc = self.emit("recip", (dacc,), key=("recip", dacc))
            else:
                acc = self.emit("div", (acc, dacc), key=("div", acc, dacc))
        if coeff == -1:
            acc = self.emit("neg", (acc,), key=("neg", acc))
        elif coeff != 1:
            acc = self.emit("cmul", (acc,), const=self.const(coeff), key=("cmul", acc, coeff))
        self.memo[e] = acc
        return acc

    def _ipow(self, a: int, n: int) -> int:
        if n == 1:
            return a
        half = self._ipow(a, n // 2)
        sq = self.emit("mul", (half, half), key=("mul", half, half))
        if n % 2:
            return self.emit("mul", (sq, a), key=("mul", sq, a))
        return sq

    def _pow(self, e) -> int:
        base, ex = e.base, e.exp
        if not (ex.free_symbols & self.live) and ex.is_Rational:
            a = self.node(base)
            p, q = int(ex.p), int(ex.q)
            if q == 1:
                out = self._ipow(a, abs(p))
                if p < 0:
                    out = self.emit("recip", (out,), key=("recip", out))
            elif q == 2:
                # a^(p/2) = a^((p-1)/2) sqrt(a): one product on top of a's integer power (which the
                # tape usually has already), instead of powering the square root
                s = self.emit("sqrt", (a,), key=("sqrt", a))
                if abs(p) == 1:
                    out = s
                else:
                    w = self._ipow(a, abs(p) // 2)
                    out = self.emit("mul", (w, s), key=("mul", w, s))
                if p < 0:
                    out = self.emit("recip", (out,), key=("recip", out))
            else:
                out = self.emit("pow", (a,), const=self.const(ex), key=("pow", a, ex))
            self.memo[e] = out
            return out
        # general power: exp(ex * log(base))
        return self.node(sp.exp(ex * sp.log(base)))


def _as_expr(e, name: str):
    """A SymPy expression (or a plain number); text is refused, never sympified (no ``eval``)."""
    if isinstance(e, sp.Basic):
        return e
    if isinstance(e, (int, float)) and not isinstance(e, bool):
        return sp.nsimplify(e) if isinstance(e, float) else sp.Integer(e)
    raise InvalidParameter(name, e, "a SymPy expression (parse user text with "
                           "symfactor.symbolic.expressions.parse_expression first)")


def compile_tape(exprs, inputs, mode: str = "ode", aux=()) -> Tape:
    """Compile SymPy expressions into a :class:`Tape`.

    Parameters
    ----------
    exprs : sequence of sympy.Expr
        Right-hand sides (``mode="ode"``, one per input, in input order) or functions
        (``mode="map"``).
    inputs : sequence of sympy.Symbol
        The state symbols.
    mode : {"ode", "map"}
    aux : sequence of sympy.Expr
        ``"ode"`` mode only: further functions of the state whose coefficients
        :meth:`Tape.series_aux` returns along with the solution's (sharing subexpressions).

    Raises
    ------
    InvalidExpression
        For a function outside the supported set or a symbol not among ``inputs``.
    """
    if mode not in ("ode", "map"):
        raise InvalidParameter("mode", mode, "'ode' or 'map'")
    inputs = tuple(inputs)
    exprs = [_as_expr(e, "exprs") for e in exprs]
    aux = [_as_expr(e, "aux") for e in aux]
    if aux and mode != "ode":
        raise InvalidParameter("aux", aux, "auxiliary outputs only in 'ode' mode")
    n_main = len(exprs)
    exprs = exprs + aux
    unknown = set().union(*(e.free_symbols for e in exprs)) - set(inputs) if exprs else set()
    if unknown:
        raise InvalidExpression(", ".join(map(str, exprs)),
                                f"unknown symbols {sorted(map(str, unknown))}; expected only {[str(s) for s in inputs]}")
    reps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("_cse"))
    b = _Builder(inputs)
    for sym, sub in reps:
        b.live.add(sym)
    for sym, sub in reps:
        b.memo[sym] = b.node(sub)
    nodes = tuple(b.node(e) for e in reduced)
    outputs, aux_nodes = nodes[:n_main], nodes[n_main:]
    if any(op.kind == "asin" and op.param == -1 for op in b.ops):
        b.constants.append(sp.pi / 2)
    source = codegen_mpfr.emit_source(b, outputs, mode, aux_nodes)
    return Tape(inputs=tuple(str(s) for s in inputs), ops=tuple(b.ops), outputs=outputs,
                constants=tuple(b.constants), mode=mode, n_nodes=b.n, aux=aux_nodes, source=source, _fn={})


_CACHE: dict = {}


def cached_tape(key, build):
    """Return the tape cached under ``key`` (e.g. ``(repr(model), "stance+var")``), building it once."""
    tape = _CACHE.get(key)
    if tape is None:
        tape = build()
        _CACHE[key] = tape
    return tape
