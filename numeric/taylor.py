"""Taylor-mode automatic differentiation compiled from SymPy expressions.

A list of SymPy expressions in some input symbols is compiled (after :func:`sympy.cse`) into a
flat *tape* of elementary operations, each carrying the recurrence for its Taylor coefficients
(Moore 1966; Jorba & Zou 2005, Section 2).  The tape is then turned into straight-line Python
source and ``exec``-compiled once, so that evaluating a series costs no per-step SymPy and no
interpretive dispatch.  Two code shapes are generated (same recurrences, same results up to
rounding in the last bits): for a given order, if the tape is small enough
(:data:`UNROLL_MAX_PRODUCTS`), fully unrolled code with every coefficient a local variable and
every convolution written out; otherwise a loop over the orders on coefficient lists.  In both,
nodes used once elementwise (sums, negations, constant shifts, products feeding a sum) are not
stored but fused into their consumer, so that each stored coefficient is one correctly rounded
``fsum`` of all its products (e.g. a variational row ``-(a b + c d)``); the last order of an ODE
tape computes only what the auxiliary outputs need.

Two modes:

* ``"ode"``: the expressions are the right-hand side ``f`` of ``x' = f(x)``; given ``x(0)`` the
  compiled function returns the Taylor coefficients ``x_0 .. x_p`` of the solution, using
  ``x_{k+1} = (f(x))_k / (k + 1)``.
* ``"map"``: the expressions are functions ``g(x)``; given the Taylor coefficients of ``x`` it
  returns those of ``g(x(t))`` (used for event functions and for plain evaluation, order 0).

Numbers: the same tape runs on gmpy2 ``mpfr`` (inside a local gmpy2 context at the requested
precision in bits, see :func:`mpfr_context`) and on Python ``float``.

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

import math
from dataclasses import dataclass, field
from operator import mul

import gmpy2
import sympy as sp

from symfactor.symbolic.errors import InvalidExpression, InvalidParameter

__all__ = [
    "Op",
    "Tape",
    "compile_tape",
    "cached_tape",
    "mpfr_context",
    "prec_bits",
    "to_mpfr",
    "to_mpf",
    "horner",
]

_KINDS = ("mpfr", "float")


def prec_bits(dps: int, guard: int = 24) -> int:
    """Working precision in bits for ``dps`` decimal digits plus ``guard`` guard bits."""
    if isinstance(dps, bool) or not isinstance(dps, int) or dps < 5:
        raise InvalidParameter("dps", dps, "an integer number of decimal digits >= 5")
    return int(math.ceil(dps * math.log2(10))) + guard


def mpfr_context(prec: int):
    """A local gmpy2 context at ``prec`` bits (nothing leaks to the caller's context)."""
    return gmpy2.context(gmpy2.get_context(), precision=prec)


def to_mpfr(value, name: str = "value"):
    """Convert mpf / str / int / float / mpfr / SymPy number to ``mpfr`` at the current context.

    mpmath ``mpf`` is converted exactly through its mantissa and exponent (then rounded to the
    current gmpy2 precision); strings are read by MPFR at the current precision.
    """
    import mpmath

    if isinstance(value, bool):
        raise InvalidParameter(name, value, "a real number (mpf, str, int, float or mpfr)")
    if isinstance(value, gmpy2.mpfr().__class__):
        return +value
    if isinstance(value, mpmath.mpf):
        sign, man, exp, _bc = value._mpf_
        if not man:
            if exp == 0 or value == 0:
                return gmpy2.mpfr(0)
            raise InvalidParameter(name, value, "a finite real number")
        m = gmpy2.mpz(-man if sign else man)
        return gmpy2.mul_2exp(gmpy2.mpfr(m, max(gmpy2.get_context().precision, int(m.bit_length()))), exp) * 1
    if isinstance(value, (int, gmpy2.mpz().__class__)):
        return gmpy2.mpfr(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise InvalidParameter(name, value, "a finite real number")
        return gmpy2.mpfr(value)
    if isinstance(value, str):
        try:
            out = gmpy2.mpfr(value.strip())
        except (ValueError, TypeError):
            raise InvalidParameter(name, value, "a decimal number string such as '0.8772'") from None
        if not gmpy2.is_finite(out):
            raise InvalidParameter(name, value, "a finite real number")
        return out
    if isinstance(value, sp.Basic):
        if not (value.is_number and value.is_real):
            raise InvalidParameter(name, value, "a real number")
        digits = int(gmpy2.get_context().precision * 0.30103) + 10
        return gmpy2.mpfr(str(sp.N(value, digits)))
    if isinstance(value, mpmath.mpc):
        raise InvalidParameter(name, value, "a real number, not complex")
    import numbers

    if isinstance(value, numbers.Integral):  # numpy integers
        return gmpy2.mpfr(int(value))
    if isinstance(value, numbers.Real):  # numpy floating scalars
        return to_mpfr(float(value), name)
    raise InvalidParameter(name, value, "a real number (mpf, str, int, float or mpfr)")


def to_mpf(value):
    """Convert an ``mpfr`` (or float) to an mpmath ``mpf`` at the current mpmath precision."""
    import mpmath
    from mpmath.libmp import from_man_exp

    if isinstance(value, float):
        return mpmath.mpf(value)
    if not gmpy2.is_finite(value):
        raise InvalidParameter("value", value, "a finite number (computation overflowed)")
    if value == 0:
        return mpmath.mpf(0)
    man, exp = value.as_mantissa_exp()
    return mpmath.mpf(from_man_exp(int(man), int(exp), mpmath.mp.prec, "n"))


def horner(coeffs, tau):
    """Evaluate ``sum_k coeffs[k] tau^k``."""
    acc = coeffs[-1] * 1
    for c in reversed(coeffs[:-1]):
        acc = acc * tau + c
    return acc


_INTS: dict = {}


def _mpfr_ints(n: int):
    """``(N, NN)`` with ``N[k] = k`` and ``NN[k] = -k`` as exact 64-bit ``mpfr`` (``k < n``).

    Dividing by an ``mpfr`` holding the integer exactly rounds like dividing by the Python int
    (one correctly rounded operation at the context precision) but avoids the int conversion.
    """
    hit = _INTS.get(("mpfr", n))
    if hit is None:
        hit = (tuple(gmpy2.mpfr(k, 64) for k in range(n)), tuple(gmpy2.mpfr(-k, 64) for k in range(n)))
        _INTS[("mpfr", n)] = hit
    return hit


def _float_ints(n: int):
    hit = _INTS.get(("float", n))
    if hit is None:
        hit = (tuple(float(k) for k in range(n)), tuple(float(-k) for k in range(n)))
        _INTS[("float", n)] = hit
    return hit


# ----------------------------------------------------------------------------------- the tape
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
        if kind == "mpfr":
            return {"sqrt": gmpy2.sqrt, "exp": gmpy2.exp, "log": gmpy2.log, "sin_cos": gmpy2.sin_cos,
                    "atan": gmpy2.atan, "asin": gmpy2.asin, "fsum": gmpy2.fsum, "zero": gmpy2.mpfr(0),
                    "ints": _mpfr_ints}
        return {"sqrt": math.sqrt, "exp": math.exp, "log": math.log,
                "sin_cos": lambda a: (math.sin(a), math.cos(a)), "atan": math.atan, "asin": math.asin,
                "fsum": math.fsum, "zero": 0.0, "ints": _float_ints}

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

    def series_aux(self, x, order: int, kind: str = "mpfr"):
        """``"ode"`` mode with auxiliary outputs: ``(state coefficients, aux coefficients)``.

        The auxiliary expressions (e.g. an event function) share the tape's subexpressions;
        their coefficients ``0..order`` cost one extra order of the tape.
        """
        if self.mode != "ode" or not self.aux:
            raise InvalidParameter("tape", self.mode, "an 'ode' tape compiled with aux expressions")
        if len(x) != len(self.inputs):
            raise InvalidParameter("x", len(x), f"{len(self.inputs)} inputs {self.inputs}")
        return self._function(kind, order)(x, order, self._constants(kind))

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
        if order >= 1 and _estimate_products(self.ops, order) <= UNROLL_MAX_PRODUCTS:
            src = _emit_unrolled(self._builder_view(), self.outputs, self.mode, self.aux, order)
            exec(compile(src, f"<taylor tape {kind} order {order}>", "exec"), ns)  # noqa: S102 - our own generated code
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


def _use_counts(b: _Builder, outputs, mode: str, aux):
    """Per node: (elementwise uses, list uses).

    An *elementwise* use reads only coefficient ``k`` of the operand at order ``k`` (the operands
    of add/sub/neg/cadd/cmul, the numerator of div, the radicand of sqrt, an ODE right-hand
    side); a *list* use reads earlier coefficients too (convolutions, the inputs of the
    transcendental recurrences) or returns the list, so the node's coefficient list must exist.
    """
    elem = [0] * b.n
    lst = [0] * b.n
    for op in b.ops:
        k = op.kind
        if k in ("add", "sub"):
            elem[op.args[0]] += 1
            elem[op.args[1]] += 1
        elif k in ("neg", "cadd", "cmul", "sqrt"):
            elem[op.args[0]] += 1
        elif k == "div":
            elem[op.args[0]] += 1
            lst[op.args[1]] += 1
        else:
            for a in op.args:
                lst[a] += 1
    if mode == "ode":
        for oi in outputs:
            elem[oi] += 1
    else:
        for oi in outputs:
            lst[oi] += 1
    for oi in aux:
        lst[oi] += 1
    for i in range(len(b.inputs)):
        lst[i] += 1
    return elem, lst


def _needed(b, roots):
    """Nodes the ``roots`` depend on (through the ops' arguments; a sin/cos pair is one op)."""
    by_out = {}
    for op in b.ops:
        by_out[op.out] = op
        if op.kind == "sincos":
            by_out[op.out + 1] = op
    seen, stack = set(), list(roots)
    while stack:
        i = stack.pop()
        if i in seen:
            continue
        seen.add(i)
        op = by_out.get(i)
        if op is not None:
            stack.extend(op.args)
            if op.kind == "sincos":
                stack.extend((op.out, op.out + 1))
    return seen


class _Forms:
    """Order-``k`` coefficient of a node as a signed sum of terms, for fused code generation.

    A term is ``(sign, kind, text)``: kind ``"val"`` is a scalar expression, ``"gen"`` an
    iterable of products (a convolution, summed by one ``fsum`` with the other terms), ``"gen2"``
    an iterable of products counted twice (half of a symmetric convolution).
    """

    def __init__(self):
        self.pre = []  # statements to emit before the current line
        self.tmp = 0

    def value(self, terms):
        """``(text, negated)``: an expression whose value is the sum (``-`` of it if negated)."""
        terms = list(terms)
        if not terms:
            return "zero", False
        g2 = [t for t in terms if t[1] == "gen2"]
        if g2:
            terms = [t for t in terms if t[1] != "gen2"]
            for s in (1, -1):
                part = [t[2] for t in g2 if t[0] == s]
                if part:
                    name = f"t{self.tmp}_"
                    self.tmp += 1
                    self.pre.append(f"{name} = fsum([" + ", ".join("*" + p for p in part) + "])")
                    terms.append((s, "val", f"({name} + {name})"))
        gens = [t for t in terms if t[1] == "gen"]
        vals = [t for t in terms if t[1] == "val"]
        if not gens:
            if all(t[0] < 0 for t in vals):
                return self._chain([(1, v[1], v[2]) for v in vals]), True
            vals.sort(key=lambda t: -t[0])  # a positive term first
            return self._chain(vals), False
        signs = {t[0] for t in gens}
        if len(signs) == 1:
            s = signs.pop()
            items = ["*" + t[2] for t in gens] + [(v[2] if v[0] == s else f"-{v[2]}") for v in vals]
            return "fsum([" + ", ".join(items) + "])", s < 0
        pos = ["*" + t[2] for t in gens if t[0] > 0] + [v[2] for v in vals if v[0] > 0]
        neg = ["*" + t[2] for t in gens if t[0] < 0] + [v[2] for v in vals if v[0] < 0]
        return "(fsum([" + ", ".join(pos) + "]) - fsum([" + ", ".join(neg) + "]))", False

    @staticmethod
    def _chain(vals):
        text = vals[0][2] if vals[0][0] > 0 else f"-{vals[0][2]}"
        for s, _k, t in vals[1:]:
            text += (" + " if s > 0 else " - ") + t
        return text if len(vals) == 1 else f"({text})"


def _emit_source(b: _Builder, outputs, mode: str, aux=()) -> str:
    """Straight-line Python source for the tape (see module docstring for the recurrences).

    Order 0 evaluates every node.  For orders ``k >= 1`` each node's coefficient is built as a
    signed sum of terms (:class:`_Forms`): a node whose coefficient list is never needed as a
    whole (used once, elementwise: sums, negations, constant shifts, products feeding a sum) is
    not stored but inlined into its consumer, so that e.g. a row ``-(a b + c d)`` of the
    variational equations is one ``fsum`` over both convolutions.  The loop body is emitted twice
    (odd and even ``k``) so that symmetric convolutions (squares, ``sqrt``) need no runtime test.
    Division by the integer ``k`` uses precomputed exact numbers ``N[k]`` (``NN[k] = -k``).
    """
    V = lambda i: f"v{i}"  # noqa: E731
    n_in = len(b.inputs)
    elem, lst = _use_counts(b, outputs, mode, aux)
    head = ["def run(x, order, K):", "    N, NN = ints(order + 2)"]
    for ci in range(len(b.constants)):
        head.append(f"    K{ci} = K[{ci}]")
    if any(op.kind == "asin" and op.param == -1 for op in b.ops):
        head.append("    K_halfpi = K[-1]")
    body0 = []
    if mode == "ode":
        for i in range(n_in):
            head.append(f"    v{i} = [x[{i}]]")
    else:
        for i in range(n_in):
            head.append(f"    x{i} = x[{i}]")
            head.append(f"    v{i} = [x{i}[0]]")
    # ---------------------------------------------------------------- order 0 (unchanged recurrences)
    for op in b.ops:
        o = V(op.out)
        a = V(op.args[0]) if op.args else None
        bb = V(op.args[1]) if len(op.args) > 1 else None
        k = op.kind
        if k == "const":
            body0.append(f"{o} = [K{op.const}]")
        elif k == "add":
            body0.append(f"{o} = [{a}[0] + {bb}[0]]")
        elif k == "sub":
            body0.append(f"{o} = [{a}[0] - {bb}[0]]")
        elif k == "neg":
            body0.append(f"{o} = [-{a}[0]]")
        elif k == "cadd":
            body0.append(f"{o} = [{a}[0] + K{op.const}]")
        elif k == "cmul":
            body0.append(f"{o} = [{a}[0] * K{op.const}]")
            body0.append(f"c{op.out} = K{op.const}; nc{op.out} = -K{op.const}")
        elif k == "mul":
            body0.append(f"{o} = [{a}[0] * {bb}[0]]")
        elif k == "recip":
            body0.append(f"{o} = [1 / {a}[0]]")
            body0.append(f"r{op.out} = {o}[0]; nr{op.out} = -r{op.out}")
        elif k == "div":
            body0.append(f"{o} = [{a}[0] / {bb}[0]]")
            body0.append(f"r{op.out} = 1 / {bb}[0]; nr{op.out} = -r{op.out}")
        elif k == "sqrt":
            body0.append(f"{o} = [sqrt({a}[0])]")
            body0.append(f"r{op.out} = 1 / (2 * {o}[0]); nr{op.out} = -r{op.out}")
        elif k == "pow":
            body0.append(f"{o} = [{a}[0] ** K{op.const}]")
        elif k == "dlist":
            body0.append(f"{o} = [zero]")
        elif k == "exp":
            body0.append(f"{o} = [exp({a}[0])]")
        elif k == "sincos":
            c = V(op.out + 1)
            body0.append(f"{o}, {c} = sin_cos({a}[0])")
            body0.append(f"{o} = [{o}]; {c} = [{c}]")
        elif k == "log":
            body0.append(f"{o} = [log({a}[0])]")
            body0.append(f"w{op.out} = [zero]")
        elif k in ("atan", "asin"):
            fn = "atan" if k == "atan" else "asin"
            if k == "asin" and op.param == -1:
                body0.append(f"{o} = [K_halfpi - asin({a}[0])]")
            else:
                body0.append(f"{o} = [{fn}({a}[0])]")
            body0.append(f"w{op.out} = [zero]")
        else:  # pragma: no cover - builder emits only the kinds above
            raise AssertionError(k)

    # ---------------------------------------------------------------- orders k >= 1
    aux_keep = _needed(b, aux) if mode == "ode" else None

    def body_k(odd: bool, with_outputs: bool):
        keep = None if with_outputs or mode != "ode" else aux_keep
        F = _Forms()
        forms = {i: [(1, "val", f"v{i}[k]")] for i in range(n_in)}
        lines = []
        if mode == "map":
            for i in range(n_in):
                lines.append(f"v{i}.append(x{i}[k])")

        def store(op, terms, scale=None):
            """Materialise ``terms`` (times ``scale``, a name with a negated twin ``n<scale>``)."""
            text, neg = F.value(terms)
            if scale is None:
                expr = f"-{text}" if neg else text
            else:
                expr = f"{text} * {'n' + scale if neg else scale}"
            lines.extend(F.pre)
            F.pre.clear()
            lines.append(f"{V(op.out)}.append({expr})")
            forms[op.out] = [(1, "val", f"{V(op.out)}[k]")]

        def neg_terms(terms):
            return [(-s, kd, t) for s, kd, t in terms]

        for op in b.ops:
            if keep is not None and op.out not in keep:
                continue  # the last order of an ODE tape only feeds the auxiliary outputs
            i = op.out
            k = op.kind
            a = op.args[0] if op.args else None
            A = V(a) if a is not None else None
            inline = lst[i] == 0 and elem[i] == 1
            if k == "const":
                lines.append(f"{V(i)}.append(zero)")
                forms[i] = [(1, "val", "zero")]
                if lst[i] == 0:
                    forms[i] = []
                    lines.pop()
            elif k in ("add", "sub"):
                t = forms[a] + (forms[op.args[1]] if k == "add" else neg_terms(forms[op.args[1]]))
                if inline:
                    forms[i] = t
                else:
                    store(op, t)
            elif k == "neg":
                t = neg_terms(forms[a])
                if inline:
                    forms[i] = t
                else:
                    store(op, t)
            elif k == "cadd":  # the constant only shifts coefficient 0
                t = list(forms[a])
                if lst[i] == 0 and (elem[i] == 1 or all(kd == "val" for _s, kd, _t in t) and len(t) == 1):
                    forms[i] = t
                else:
                    store(op, t)
            elif k == "cmul":
                t = forms[a]
                if inline and len(t) == 1 and t[0][1] == "val":
                    forms[i] = [(t[0][0], "val", f"{t[0][2]} * K{op.const}")]
                else:
                    store(op, t, scale=f"c{i}")
            elif k == "mul" and op.args[0] == op.args[1]:
                # (a^2)_k = 2 sum_{j < k/2} a_j a_{k-j} + [k even] a_{k/2}^2
                t = [(1, "gen2", f"map(mul, {A}, {A}[k:k - h_:-1])")]
                if not odd:
                    t.append((1, "val", f"{A}[h_] * {A}[h_]"))
                if inline:
                    forms[i] = t
                else:
                    store(op, t)
            elif k == "mul":
                t = [(1, "gen", f"map(mul, {A}, reversed({V(op.args[1])}))")]
                if inline:
                    forms[i] = t
                else:
                    store(op, t)
            elif k == "recip":
                store(op, [(-1, "gen", f"map(mul, {A}[1:], reversed({V(i)}))")], scale=f"r{i}")
            elif k == "div":
                t = forms[a] + [(-1, "gen", f"map(mul, {V(op.args[1])}[1:], reversed({V(i)}))")]
                store(op, t, scale=f"r{i}")
            elif k == "sqrt":
                # sum_{j=1}^{k-1} v_j v_{k-j} = 2 sum_{j=1}^{h-1} v_j v_{k-j} + [k even] v_h^2, h = (k+1)>>1
                o = V(i)
                t = list(forms[a]) + [(-1, "gen2", f"map(mul, {o}[1:h_], {o}[k - 1:k - h_:-1])")]
                if not odd:
                    t.append((-1, "val", f"{o}[h_] * {o}[h_]"))
                store(op, t, scale=f"r{i}")
            elif k == "pow":
                o = V(i)
                lines.append(f"{o}.append(fsum([(K{op.const} * j - k + j) * {A}[j] * {o}[k - j] for j in range(1, k + 1)]) / (N[k] * {A}[0]))")
                forms[i] = [(1, "val", f"{o}[k]")]
            elif k == "dlist":
                lines.append(f"{V(i)}.append(N[k] * {A}[k])")
                forms[i] = [(1, "val", f"{V(i)}[k]")]
            elif k == "exp":
                o, d = V(i), V(op.args[1])
                lines.append(f"{o}.append(fsum([*map(mul, {d}[1:], reversed({o}))]) / N[k])")
                forms[i] = [(1, "val", f"{o}[k]")]
            elif k == "sincos":
                o, c, d = V(i), V(i + 1), V(op.args[1])
                lines.append(f"t_ = {d}[1:]")
                lines.append(f"s_ = fsum([*map(mul, t_, reversed({c}))]) / N[k]")
                lines.append(f"{c}.append(fsum([*map(mul, t_, reversed({o}))]) / NN[k])")
                lines.append(f"{o}.append(s_)")
                forms[i] = [(1, "val", f"{o}[k]")]
                forms[i + 1] = [(1, "val", f"{c}[k]")]
            elif k == "log":
                o = V(i)
                lines.append(f"u_ = ({A}[k] - fsum([*map(mul, w{i}[1:], reversed({A}[1:k]))]) / N[k]) / {A}[0]")
                lines.append(f"{o}.append(u_)")
                lines.append(f"w{i}.append(N[k] * u_)")
                forms[i] = [(1, "val", f"{o}[k]")]
            elif k in ("atan", "asin"):
                o, d = V(i), V(op.args[1])
                sign = "" if op.param == 1 else "-"
                # D_j = j u_j of the output kept alongside, so the sum is one C-level fsum
                lines.append(f"u_ = ({sign}N[k] * {A}[k] - fsum([*map(mul, w{i}[1:], reversed({d}[1:k]))])) / (N[k] * {d}[0])")
                lines.append(f"{o}.append(u_)")
                lines.append(f"w{i}.append(N[k] * u_)")
                forms[i] = [(1, "val", f"{o}[k]")]
            else:  # pragma: no cover
                raise AssertionError(k)
        if with_outputs:
            # all right-hand sides first (they may read the state lists), then x_{k+1} = f_k/(k+1)
            for j, oi in enumerate(outputs):
                text, neg = F.value(forms[oi])
                lines.extend(F.pre)
                F.pre.clear()
                lines.append(f"o{j}_ = {text} / {'NN' if neg else 'N'}[k + 1]")
            for j in range(len(outputs)):
                lines.append(f"v{j}.append(o{j}_)")
        return lines

    def parity_block(indent, with_outputs):
        pad = " " * indent
        out = [pad + "h_ = (k + 1) >> 1", pad + "if k & 1:"]
        out += [pad + "    " + s for s in body_k(True, with_outputs)] or [pad + "    pass"]
        out.append(pad + "else:")
        out += [pad + "    " + s for s in body_k(False, with_outputs)] or [pad + "    pass"]
        return out

    lines = list(head)
    lines += ["    " + s for s in body0]
    if mode == "ode":
        for i, oi in enumerate(outputs):
            lines.append(f"    v{i}.append(v{oi}[0])")
        lines.append("    for k in range(1, order):")
        lines += parity_block(8, True)
        states = "(" + ", ".join(f"v{i}" for i in range(n_in)) + ",)"
        if aux:
            lines.append("    k = order")
            lines += parity_block(4, False)
            lines.append(f"    return {states}, (" + ", ".join(f"v{oi}" for oi in aux) + ",)")
        else:
            lines.append(f"    return {states}")
    else:
        lines.append("    for k in range(1, order + 1):")
        lines += parity_block(8, False)
        lines.append("    return (" + ", ".join(f"v{oi}" for oi in outputs) + ",)")
    return "\n".join(lines) + "\n"


#: Largest estimated number of products for which a tape is unrolled at a fixed order (beyond
#: that the generic loop code is used: compiling the unrolled source would cost more than it saves).
UNROLL_MAX_PRODUCTS = 70000


def _estimate_products(ops, order: int) -> int:
    conv = {"mul": 1.0, "recip": 1.0, "div": 1.0, "sqrt": 0.5, "pow": 1.0, "exp": 1.0, "sincos": 2.0,
            "log": 1.0, "atan": 1.0, "asin": 1.0}
    per = sum(conv.get(op.kind, 0.0) * (0.5 if op.kind == "mul" and op.args[0] == op.args[1] else 1.0) for op in ops)
    return int(per * order * (order + 1) / 2)


def _emit_unrolled(b, outputs, mode: str, aux, order: int) -> str:
    """Straight-line source specialised to one ``order``: every coefficient is a local variable.

    Same recurrences and the same fusion as :func:`_emit_source`, but the convolutions are
    written out (``fsum([a0*b3, a1*b2, ...])`` on locals), which removes the list appends,
    slices and iterator set-up of the loop code; products with coefficients known to vanish
    (those of constants for ``k >= 1``, ``D_0 = 0``) are left out.
    """
    n_in = len(b.inputs)
    elem, lst = _use_counts(b, outputs, mode, aux)
    kinds = {op.out: op.kind for op in b.ops}
    C = lambda i, j: f"v{i}_{j}"  # noqa: E731

    def zero(i, j):
        kd = kinds.get(i)
        return (kd == "const" and j >= 1) or (kd == "dlist" and j == 0)

    def conv(a, c, lo, hi, k):
        return [f"{C(a, j)} * {C(c, k - j)}" for j in range(lo, hi + 1) if not (zero(a, j) or zero(c, k - j))]

    def S(items):
        if not items:
            return "zero"
        if len(items) == 1:
            return items[0]
        return "fsum([" + ", ".join(items) + "])"

    lines = ["def run(x, order, K):", "    N, NN = ints(order + 2)"]
    for ci in range(len(b.constants)):
        lines.append(f"    K{ci} = K[{ci}]")
    if any(op.kind == "asin" and op.param == -1 for op in b.ops):
        lines.append("    K_halfpi = K[-1]")
    if mode == "ode":
        for i in range(n_in):
            lines.append(f"    {C(i, 0)} = x[{i}]")
    else:
        for i in range(n_in):
            lines.append(f"    x{i} = x[{i}]")
    tmp = [0]

    def value(terms, pre):
        """``(text, negated)`` for a signed sum of terms (see :class:`_Forms`)."""
        items = []
        for s, kd, t in terms:
            if kd == "gen2":
                continue
            if kd == "gen":
                items += [(s, p) for p in t]
            else:
                items.append((s, t))
        for s in (1, -1):
            part = [p for sg, kd, t in terms if kd == "gen2" and sg == s for p in t]
            if part:
                pre.append(f"t{tmp[0]}_ = {S(part)}")
                items.append((s, f"t{tmp[0]}_ + t{tmp[0]}_"))
                tmp[0] += 1
        if not items:
            return "zero", False
        neg = sum(1 for s, _ in items if s < 0) > len(items) / 2
        if neg:
            items = [(-s, t) for s, t in items]
        pos = [t for s, t in items if s > 0]
        ngs = [t for s, t in items if s < 0]
        if len(items) <= 3:
            order_items = [(1, t) for t in pos] + [(-1, t) for t in ngs]
            text = order_items[0][1] if order_items[0][0] > 0 else f"-({order_items[0][1]})"
            for s, t in order_items[1:]:
                text += (" + " if s > 0 else " - ") + (f"({t})" if s < 0 and ("+" in t or "-" in t) else t)
            return f"({text})", neg
        if len(ngs) <= 2:
            return "fsum([" + ", ".join(pos + [f"-({t})" for t in ngs]) + "])", neg
        return f"({S(pos)} - {S(ngs)})", neg

    aux_keep = _needed(b, aux) if mode == "ode" else None

    def body(k, with_outputs):
        keep = None if with_outputs or mode != "ode" else aux_keep
        out = []
        forms = {i: [(1, "val", C(i, k))] for i in range(n_in)}
        if mode == "map":
            for i in range(n_in):
                out.append(f"{C(i, k)} = x{i}[{k}]")
        h = (k + 1) >> 1
        odd = bool(k & 1)

        def store(i, terms, scale=None):
            pre = []
            text, neg = value(terms, pre)
            if scale is None:
                expr = f"-{text}" if neg else text
            else:
                expr = f"{text} * {'n' + scale if neg else scale}"
            out.extend(pre)
            out.append(f"{C(i, k)} = {expr}")
            forms[i] = [(1, "val", C(i, k))]

        def negt(terms):
            return [(-s, kd, t) for s, kd, t in terms]

        for op in b.ops:
            if keep is not None and op.out not in keep:
                continue  # the last order of an ODE tape only feeds the auxiliary outputs
            i, kd = op.out, op.kind
            a = op.args[0] if op.args else None
            inline = lst[i] == 0 and elem[i] == 1
            if kd == "const":
                forms[i] = []
                if lst[i]:
                    out.append(f"{C(i, k)} = zero")
            elif kd in ("add", "sub"):
                t = forms[a] + (forms[op.args[1]] if kd == "add" else negt(forms[op.args[1]]))
                if inline:
                    forms[i] = t
                else:
                    store(i, t)
            elif kd == "neg":
                t = negt(forms[a])
                if inline:
                    forms[i] = t
                else:
                    store(i, t)
            elif kd == "cadd":
                t = list(forms[a])
                if lst[i] == 0 and (elem[i] == 1 or len(t) == 1 and t[0][1] == "val"):
                    forms[i] = t
                else:
                    store(i, t)
            elif kd == "cmul":
                t = forms[a]
                if inline and len(t) == 1 and t[0][1] == "val":
                    forms[i] = [(t[0][0], "val", f"{t[0][2]} * K{op.const}")]
                elif not t:
                    forms[i] = []
                    if lst[i] or not inline:
                        out.append(f"{C(i, k)} = zero")
                        forms[i] = [(1, "val", C(i, k))]
                else:
                    store(i, t, scale=f"c{i}")
            elif kd == "mul" and op.args[0] == op.args[1]:
                t = [(1, "gen2", conv(a, a, 0, h - 1, k))]
                if not odd and not zero(a, h):
                    t.append((1, "val", f"{C(a, h)} * {C(a, h)}"))
                if inline:
                    forms[i] = t
                else:
                    store(i, t)
            elif kd == "mul":
                t = [(1, "gen", conv(a, op.args[1], 0, k, k))]
                if inline:
                    forms[i] = t
                else:
                    store(i, t)
            elif kd == "recip":
                store(i, [(-1, "gen", conv(a, i, 1, k, k))], scale=f"r{i}")
            elif kd == "div":
                store(i, forms[a] + [(-1, "gen", conv(op.args[1], i, 1, k, k))], scale=f"r{i}")
            elif kd == "sqrt":
                t = list(forms[a]) + [(-1, "gen2", conv(i, i, 1, h - 1, k))]
                if not odd:
                    t.append((-1, "val", f"{C(i, h)} * {C(i, h)}"))
                store(i, t, scale=f"r{i}")
            elif kd == "pow":
                terms = [f"(K{op.const} * {j} - {k - j}) * {C(a, j)} * {C(i, k - j)}" for j in range(1, k + 1)]
                out.append(f"{C(i, k)} = {S(terms)} / (N[{k}] * {C(a, 0)})")
                forms[i] = [(1, "val", C(i, k))]
            elif kd == "dlist":
                out.append(f"{C(i, k)} = N[{k}] * {C(a, k)}")
                forms[i] = [(1, "val", C(i, k))]
            elif kd == "exp":
                d = op.args[1]
                out.append(f"{C(i, k)} = {S(conv(d, i, 1, k, k))} / N[{k}]")
                forms[i] = [(1, "val", C(i, k))]
            elif kd == "sincos":
                d = op.args[1]
                out.append(f"{C(i, k)}, {C(i + 1, k)} = {S(conv(d, i + 1, 1, k, k))} / N[{k}], {S(conv(d, i, 1, k, k))} / NN[{k}]")
                forms[i] = [(1, "val", C(i, k))]
                forms[i + 1] = [(1, "val", C(i + 1, k))]
            elif kd == "log":
                w = [f"w{i}_{j} * {C(a, k - j)}" for j in range(1, k)]
                out.append(f"{C(i, k)} = ({C(a, k)} - {S(w)} / N[{k}]) / {C(a, 0)}")
                out.append(f"w{i}_{k} = N[{k}] * {C(i, k)}")
                forms[i] = [(1, "val", C(i, k))]
            elif kd in ("atan", "asin"):
                d = op.args[1]
                sign = "" if op.param == 1 else "-"
                w = [f"w{i}_{j} * {C(d, k - j)}" for j in range(1, k)]
                out.append(f"{C(i, k)} = ({sign}N[{k}] * {C(a, k)} - {S(w)}) / (N[{k}] * {C(d, 0)})")
                out.append(f"w{i}_{k} = N[{k}] * {C(i, k)}")
                forms[i] = [(1, "val", C(i, k))]
            else:  # pragma: no cover
                raise AssertionError(kd)
        if with_outputs:
            for j, oi in enumerate(outputs):
                pre = []
                text, neg = value(forms[oi], pre)
                out.extend(pre)
                out.append(f"{C(j, k + 1)} = {text} / {'NN' if neg else 'N'}[{k + 1}]")
        return out

    # order 0
    for op in b.ops:
        i, kd = op.out, op.kind
        o = C(i, 0)
        a = C(op.args[0], 0) if op.args else None
        bb = C(op.args[1], 0) if len(op.args) > 1 else None
        if kd == "const":
            s = f"{o} = K{op.const}"
        elif kd == "add":
            s = f"{o} = {a} + {bb}"
        elif kd == "sub":
            s = f"{o} = {a} - {bb}"
        elif kd == "neg":
            s = f"{o} = -{a}"
        elif kd == "cadd":
            s = f"{o} = {a} + K{op.const}"
        elif kd == "cmul":
            s = f"{o} = {a} * K{op.const}; c{i} = K{op.const}; nc{i} = -K{op.const}"
        elif kd == "mul":
            s = f"{o} = {a} * {bb}"
        elif kd == "recip":
            s = f"{o} = 1 / {a}; r{i} = {o}; nr{i} = -{o}"
        elif kd == "div":
            s = f"{o} = {a} / {bb}; r{i} = 1 / {bb}; nr{i} = -r{i}"
        elif kd == "sqrt":
            s = f"{o} = sqrt({a}); r{i} = 1 / (2 * {o}); nr{i} = -r{i}"
        elif kd == "pow":
            s = f"{o} = {a} ** K{op.const}"
        elif kd == "dlist":
            s = f"{o} = zero"
        elif kd == "exp":
            s = f"{o} = exp({a})"
        elif kd == "sincos":
            s = f"{o}, {C(i + 1, 0)} = sin_cos({a})"
        elif kd == "log":
            s = f"{o} = log({a})"
        elif kd in ("atan", "asin"):
            if kd == "asin" and op.param == -1:
                s = f"{o} = K_halfpi - asin({a})"
            else:
                s = f"{o} = {'atan' if kd == 'atan' else 'asin'}({a})"
        else:  # pragma: no cover
            raise AssertionError(kd)
        lines.append("    " + s)
    if mode == "map":
        # inputs' coefficient 0 must exist before the ops: insert after the x-unpacking lines
        idx = next(j for j, ln in enumerate(lines) if ln.startswith(f"    x{n_in - 1} = ")) + 1
        lines[idx:idx] = [f"    {C(i, 0)} = x{i}[0]" for i in range(n_in)]
    if mode == "ode":
        for j, oi in enumerate(outputs):
            lines.append(f"    {C(j, 1)} = {C(oi, 0)}")
        for k in range(1, order):
            lines += ["    " + s for s in body(k, True)]
        states = "(" + ", ".join("[" + ", ".join(C(i, j) for j in range(order + 1)) + "]" for i in range(n_in)) + ",)"
        if aux:
            lines += ["    " + s for s in body(order, False)]
            lines.append(f"    return {states}, (" + ", ".join("[" + ", ".join(C(a, j) for j in range(order + 1)) + "]" for a in aux) + ",)")
        else:
            lines.append(f"    return {states}")
    else:
        for k in range(1, order + 1):
            lines += ["    " + s for s in body(k, False)]
        lines.append("    return (" + ", ".join("[" + ", ".join(C(o, j) for j in range(order + 1)) + "]" for o in outputs) + ",)")
    return "\n".join(lines) + "\n"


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
    source = _emit_source(b, outputs, mode, aux_nodes)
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
