"""Python code generation for a Taylor tape: MPFR (gmpy2) and Python ``float`` arithmetic.

Turns the operation table of a :class:`~symfactor.numeric.tape.Tape` into straight-line Python
source that is ``exec``-compiled once.  Two code shapes (same recurrences, same results up to
rounding in the last bits): for a given order, if the tape is small enough
(:data:`UNROLL_MAX_PRODUCTS`), fully unrolled code with every coefficient a local variable and
every convolution written out (:func:`emit_unrolled`); otherwise a loop over the orders on
coefficient lists (:func:`emit_source`).  In both, nodes used once elementwise (sums, negations,
constant shifts, products feeding a sum) are not stored but fused into their consumer, so that
each stored coefficient is one correctly rounded ``fsum`` of all its products (e.g. a
variational row ``-(a b + c d)``); the last order of an ODE tape computes only what the
auxiliary outputs need.  The functions the code calls come from
:func:`symfactor.numeric.numbers.namespace`.

The float64 machine-code generator for the same tapes is :mod:`symfactor.numeric.codegen_float`;
:mod:`symfactor.numeric.codegen_fixed` generates the orders ``k >= 1`` of an ODE tape in scaled
fixed point (GMP integers), in the same two shapes, used by the stance integrator at MPFR precision.
"""

from __future__ import annotations

__all__ = ["UNROLL_MAX_PRODUCTS", "estimate_products", "emit_source", "emit_unrolled", "use_counts", "needed",
           "generator_hash"]

_HASH: list = []


def generator_hash() -> str:
    """SHA-256 of this module's source: part of the key of cached generated code."""
    if not _HASH:
        import hashlib
        import inspect
        import sys

        _HASH.append(hashlib.sha256(inspect.getsource(sys.modules[__name__]).encode()).hexdigest()[:16])
    return _HASH[0]


def _use_counts(b, outputs, mode: str, aux):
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


def _neg_terms(terms):
    return [(-s, kd, t) for s, kd, t in terms]


def _place(i, terms, inline, forms, store):
    """Node ``i``'s coefficient: inlined into its consumer (``forms``) or materialised by ``store``."""
    if inline:
        forms[i] = terms
    else:
        store(i, terms)


def _fuse_linear(op, forms, inline, elem, lst, store) -> bool:
    """Order ``k >= 1`` of an ``add``, ``sub``, ``neg`` or ``cadd`` node (both generators).

    The node's terms are its arguments' (negated where it subtracts; a constant shifts only
    coefficient 0); they are placed by :func:`_place`.  Returns False for any other kind.
    """
    i, k = op.out, op.kind
    a = op.args[0] if op.args else None
    if k in ("add", "sub"):
        t = forms[a] + (forms[op.args[1]] if k == "add" else _neg_terms(forms[op.args[1]]))
    elif k == "neg":
        t = _neg_terms(forms[a])
    elif k == "cadd":
        t = list(forms[a])
        inline = lst[i] == 0 and (elem[i] == 1 or len(t) == 1 and t[0][1] == "val")
    else:
        return False
    _place(i, t, inline, forms, store)
    return True


def _order0(op, arg, out):
    """``(value, extra)`` of node ``op.out`` at order 0 (both generators; ``sincos`` is theirs).

    ``arg(j)`` is the text of argument ``j``'s order-0 coefficient and ``out`` that of the node's
    own; ``extra`` (or None) precomputes the scale of the node's orders ``k >= 1`` and its negated
    twin (``c``/``nc`` for a constant factor, ``r``/``nr`` for a reciprocal).
    """
    k, i = op.kind, op.out
    a = arg(0) if op.args else None
    b = arg(1) if len(op.args) > 1 else None
    K = f"K{op.const}"
    if k == "const":
        return K, None
    if k in ("add", "sub", "mul", "div"):
        value = f"{a} {dict(add='+', sub='-', mul='*', div='/')[k]} {b}"
        return value, (f"r{i} = 1 / {b}; nr{i} = -r{i}" if k == "div" else None)
    if k == "neg":
        return f"-{a}", None
    if k == "cadd":
        return f"{a} + {K}", None
    if k == "cmul":
        return f"{a} * {K}", f"c{i} = {K}; nc{i} = -{K}"
    if k == "recip":
        return f"1 / {a}", f"r{i} = {out}; nr{i} = -r{i}"
    if k == "sqrt":
        return f"sqrt({a})", f"r{i} = 1 / (2 * {out}); nr{i} = -r{i}"
    if k == "pow":
        return f"{a} ** {K}", None
    if k == "dlist":
        return "zero", None
    if k in ("exp", "log", "atan"):
        return f"{k}({a})", None
    if k == "asin":
        return (f"K_halfpi - asin({a})" if op.param == -1 else f"asin({a})"), None
    raise AssertionError(k)  # pragma: no cover - builder emits only these kinds and sincos


def _preamble(b, mode: str, coeff0):
    """Head of a generated ``run``: the constants unpacked, then every input's coefficient 0.

    ``coeff0(i, x)`` is the statement binding input ``i``'s coefficient 0 to the text ``x``
    (``"map"`` tapes receive series: input ``i`` is bound to ``x<i>`` first).
    """
    lines = ["def run(x, order, K):", "    N, NN = ints(order + 2)"]
    lines += [f"    K{ci} = K[{ci}]" for ci in range(len(b.constants))]
    if any(op.kind == "asin" and op.param == -1 for op in b.ops):
        lines.append("    K_halfpi = K[-1]")
    n_in = len(b.inputs)
    if mode == "ode":
        return lines + ["    " + coeff0(i, f"x[{i}]") for i in range(n_in)]
    lines += [f"    x{i} = x[{i}]" for i in range(n_in)]
    return lines + ["    " + coeff0(i, f"x{i}[0]") for i in range(n_in)]


def _emit_source(b, outputs, mode: str, aux=()) -> str:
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
    head = _preamble(b, mode, lambda i, x: f"v{i} = [{x}]")
    body0 = []
    # ---------------------------------------------------------------- order 0 (unchanged recurrences)
    for op in b.ops:
        o = V(op.out)
        if op.kind == "sincos":
            c = V(op.out + 1)
            body0.append(f"{o}, {c} = sin_cos({V(op.args[0])}[0])")
            body0.append(f"{o} = [{o}]; {c} = [{c}]")
            continue
        v0, extra = _order0(op, lambda j: f"{V(op.args[j])}[0]", f"{o}[0]")
        body0.append(f"{o} = [{v0}]")
        if extra:
            body0.append(extra)
        if op.kind in ("log", "atan", "asin"):
            body0.append(f"w{op.out} = [zero]")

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

        def store(i, terms, scale=None):
            """Materialise ``terms`` (times ``scale``, a name with a negated twin ``n<scale>``)."""
            text, neg = F.value(terms)
            if scale is None:
                expr = f"-{text}" if neg else text
            else:
                expr = f"{text} * {'n' + scale if neg else scale}"
            lines.extend(F.pre)
            F.pre.clear()
            lines.append(f"{V(i)}.append({expr})")
            forms[i] = [(1, "val", f"{V(i)}[k]")]

        for op in b.ops:
            if keep is not None and op.out not in keep:
                continue  # the last order of an ODE tape only feeds the auxiliary outputs
            i = op.out
            k = op.kind
            a = op.args[0] if op.args else None
            A = V(a) if a is not None else None
            inline = lst[i] == 0 and elem[i] == 1
            if _fuse_linear(op, forms, inline, elem, lst, store):
                continue
            if k == "const":
                lines.append(f"{V(i)}.append(zero)")
                forms[i] = [(1, "val", "zero")]
                if lst[i] == 0:
                    forms[i] = []
                    lines.pop()
            elif k == "cmul":
                t = forms[a]
                if inline and len(t) == 1 and t[0][1] == "val":
                    forms[i] = [(t[0][0], "val", f"{t[0][2]} * K{op.const}")]
                else:
                    store(i, t, scale=f"c{i}")
            elif k == "mul" and op.args[0] == op.args[1]:
                # (a^2)_k = 2 sum_{j < k/2} a_j a_{k-j} + [k even] a_{k/2}^2
                t = [(1, "gen2", f"map(mul, {A}, {A}[k:k - h_:-1])")]
                if not odd:
                    t.append((1, "val", f"{A}[h_] * {A}[h_]"))
                _place(i, t, inline, forms, store)
            elif k == "mul":
                _place(i, [(1, "gen", f"map(mul, {A}, reversed({V(op.args[1])}))")], inline, forms, store)
            elif k == "recip":
                store(i, [(-1, "gen", f"map(mul, {A}[1:], reversed({V(i)}))")], scale=f"r{i}")
            elif k == "div":
                t = forms[a] + [(-1, "gen", f"map(mul, {V(op.args[1])}[1:], reversed({V(i)}))")]
                store(i, t, scale=f"r{i}")
            elif k == "sqrt":
                # sum_{j=1}^{k-1} v_j v_{k-j} = 2 sum_{j=1}^{h-1} v_j v_{k-j} + [k even] v_h^2, h = (k+1)>>1
                o = V(i)
                t = list(forms[a]) + [(-1, "gen2", f"map(mul, {o}[1:h_], {o}[k - 1:k - h_:-1])")]
                if not odd:
                    t.append((-1, "val", f"{o}[h_] * {o}[h_]"))
                store(i, t, scale=f"r{i}")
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

    lines = _preamble(b, mode, lambda i, x: f"{C(i, 0)} = {x}")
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

        for op in b.ops:
            if keep is not None and op.out not in keep:
                continue  # the last order of an ODE tape only feeds the auxiliary outputs
            i, kd = op.out, op.kind
            a = op.args[0] if op.args else None
            inline = lst[i] == 0 and elem[i] == 1
            if _fuse_linear(op, forms, inline, elem, lst, store):
                continue
            if kd == "const":
                forms[i] = []
                if lst[i]:
                    out.append(f"{C(i, k)} = zero")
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
                _place(i, t, inline, forms, store)
            elif kd == "mul":
                _place(i, [(1, "gen", conv(a, op.args[1], 0, k, k))], inline, forms, store)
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
        i, o = op.out, C(op.out, 0)
        if op.kind == "sincos":
            s = f"{o}, {C(i + 1, 0)} = sin_cos({C(op.args[0], 0)})"
        else:
            v0, extra = _order0(op, lambda j: C(op.args[j], 0), o)
            s = f"{o} = {v0}" + (f"; {extra}" if extra else "")
        lines.append("    " + s)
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


# public names (the tape and the float64 generator use these)
use_counts = _use_counts
needed = _needed
estimate_products = _estimate_products
emit_source = _emit_source
emit_unrolled = _emit_unrolled
