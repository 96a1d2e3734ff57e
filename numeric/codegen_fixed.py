"""Python code for an ODE Taylor tape in scaled fixed point (GMP integers), for MPFR-precision runs.

Same recurrences as :mod:`.codegen_mpfr` (the operation table of :mod:`.tape`), another
arithmetic for the orders ``k >= 1``.  Order 0 is evaluated in ``mpfr`` exactly as there; then
every coefficient is an integer ``V`` standing for ``V 2^-F`` in *scaled time* ``s = t / H``,
``H = 2^sg`` (the coefficient ``k`` of a node is ``v_k H^k``).  The recurrences are homogeneous
in that scaling, so only the ODE rows change, ``X_{k+1} = H F_k / (k + 1)``.  A convolution is an
exact integer sum of exact integer products, shifted once (one rounding of ``2^-F`` absolute),
which costs about 60 % of an ``mpfr`` product collected by ``fsum`` (measured with gmpy2 2.3 at
191 bits: 54 vs 88 ns per product).

Precision.  ``F = prec + GUARD_BITS - min(0, e_min)`` with ``e_min`` the smallest binary exponent
of the nonzero order-0 values of all nodes, so that every order-0 value (the state included) is
represented exactly and keeps at least ``prec + GUARD_BITS`` significant bits; an integer is
never truncated above its top bit.  The higher coefficients are held to ``2^-F`` absolute in
scaled time: on a step ``|h| <= H`` the Taylor polynomial ``sum_k x_k h^k = sum_k X_k (h/H)^k``
then carries an absolute error of order ``order * 2^-F`` (relative to ``max(1, |x|)``, the error
measure of the step-size control), with ``GUARD_BITS`` bits to spare over ``prec``.  The caller
must therefore take steps no longer than ``H`` (see :meth:`~symfactor.numeric.tape.Tape.series_aux`).

Two code shapes, as for the ``mpfr`` code: :func:`emit_fixed` unrolls one order (every
coefficient a local variable), :func:`emit_fixed_loop` loops over the orders on coefficient lists
for the tapes too large to unroll (:data:`~symfactor.numeric.codegen_mpfr.UNROLL_MAX_PRODUCTS`,
e.g. the 3DoF variational tape); both compute the same integers (same recurrences, groups,
bounds and roundings), so their results are identical.

Only the kinds in :data:`KINDS` are generated; a tape with any other kind keeps the ``mpfr``
code.  A non-finite order-0 value (a singular field) returns None, and a zero divisor raises
:class:`ZeroDivisionError`; the caller then runs the ``mpfr`` code, whose non-finite numbers the
integrators report.
"""

from __future__ import annotations

import gmpy2

from .codegen_mpfr import _order0, needed

__all__ = ["KINDS", "GUARD_BITS", "SLACK_BITS", "SPAN", "MIN_PRODUCTS", "Spill", "supports", "emit_fixed", "emit_fixed_loop",
           "namespace", "generator_hash"]

_HASH: list = []


def generator_hash() -> str:
    """SHA-256 of this module's source: part of the key of cached generated code."""
    if not _HASH:
        import hashlib
        import inspect
        import sys

        _HASH.append(hashlib.sha256(inspect.getsource(sys.modules[__name__]).encode()).hexdigest()[:16])
    return _HASH[0]

#: Operation kinds the fixed-point generator handles (the others fall back to mpfr code).
KINDS = frozenset(("const", "add", "sub", "neg", "cadd", "cmul", "mul", "recip", "div", "sqrt", "atan", "asin"))

#: Bits kept below the working precision by the fixed-point coefficients.
GUARD_BITS = 32

#: Widest exponent span, in multiples of the working precision, of the order-0 values that the
#: fixed-point code takes: a value below ``2^-(SPAN prec)`` or above ``2^(SPAN prec)`` returns None
#: (the mpfr code runs).  ``F`` grows with the smallest exponent, so a state component of ``1e-10000``
#: made every product a 33000-bit one (1.6 s instead of 0.09 s for a stance) and ``1e-1000000`` one of
#: 3.3 million bits (no answer in 5 minutes); rounding residues of the section (``~2^-prec``) and their
#: squares stay inside.
SPAN = 3

#: Growth allowed to a packed or shared coefficient over the largest order-0 value (bits).
SLACK_BITS = 16

#: Fewest estimated products (:func:`~symfactor.numeric.codegen_mpfr.estimate_products`) for which
#: the fixed-point code is used: below, its fixed costs (conversions, shifts) outweigh the cheaper
#: products.  Measured on the SLIP stance tape: mpfr 0.21 vs fixed 0.21 ms at order 29 (~1960
#: products), 0.44 vs 0.36 ms at order 41 (~3900); the variational tape gains from order 23 (~8100).
MIN_PRODUCTS = 3000


def supports(ops, mode: str, aux) -> bool:
    """True for an ODE tape with auxiliary outputs made only of :data:`KINDS`."""
    return mode == "ode" and bool(aux) and all(op.kind in KINDS for op in ops)


def _fix_exp(vals):
    """``(min(0, e_min), max(0, e_max))`` of the binary exponents of the nonzero values, or None
    if a value is not finite."""
    lo = hi = 0
    get_exp, is_finite = gmpy2.get_exp, gmpy2.is_finite
    for v in vals:
        if v:
            if not is_finite(v):
                return None
            g = get_exp(v)
            if g < lo:
                lo = g
            elif g > hi:
                hi = g
    return lo, hi


class Spill(ArithmeticError):
    """A packed or shared coefficient outgrew its bound (the fields could overlap): use mpfr code."""


def _spill():
    raise Spill("fixed-point coefficient beyond its packing bound")


def _fields(S, m, W, MW, HW, TW, F):
    """The ``m`` signed ``W``-bit fields of ``S`` (lowest first), each shifted down by ``F``."""
    out = []
    for _ in range(m - 1):
        f = S & MW
        if f >= HW:
            f -= TW
        out.append(f >> F)
        S = (S - f) >> W
    out.append(S >> F)
    return out


def _back(vals, F, sg):
    """The integers ``vals`` (coefficients ``1..`` in scaled fixed point) as ``mpfr`` coefficients ``1..``.

    ``V * 2^-(F + sg k)`` is one correctly rounded ``mpz x mpfr`` product by an exact power of two
    (the ``mpfr(V)`` constructor costs four times as much).
    """
    mul_2exp, one = gmpy2.mul_2exp, gmpy2.mpfr(1)
    return [v * mul_2exp(one, -(F + sg * k)) for k, v in enumerate(vals, 1)]


def _fix(v, F):
    """The integer ``v 2^F`` (exact: ``F`` is chosen so that it is an integer; see module docstring).

    Through the mantissa: ``mpz(mul_2exp(v, F))`` costs six times as much with gmpy2 2.3.
    """
    m, e = v.as_mantissa_exp()
    return m << (e + F)


def _scales(F, sg, order):
    """``2^-(F + sg k)`` for ``k = 0..order`` (exact ``mpfr`` powers of two).

    A chain of products by ``2^-sg`` (each exact): ``gmpy2.mul_2exp`` costs about 1 us a call with
    gmpy2 2.3, 65 us for the 65 scales of an order-64 step against 7 us for the products.
    """
    one = gmpy2.mpfr(1)
    s, q = gmpy2.mul_2exp(one, -F), gmpy2.mul_2exp(one, -sg)
    out = [s]
    for _ in range(order):
        s = s * q
        out.append(s)
    return out


def namespace() -> dict:
    """Functions the generated code calls (besides :func:`symfactor.numeric.numbers.namespace`)."""
    return {"fix_exp": _fix_exp, "back": _back, "mpz": gmpy2.mpz, "mul_2exp": gmpy2.mul_2exp,
            "get_prec": lambda: gmpy2.get_context().precision, "GUARD": GUARD_BITS, "SLACK": SLACK_BITS, "SPAN": SPAN,
            "fields": _fields, "spill": _spill, "scales": _scales,
            "fix": _fix}


def _head(b, n_in, kinds, consts) -> list:
    """The generated function's head, shared by both generators: order 0 in ``mpfr``, the
    exponent span (None, i.e. the mpfr code, outside ``2^(+-SPAN prec)``) and ``F``."""
    lines = ["def run(x, order, K, sg):"]
    lines += [f"    K{ci} = K[{ci}]" for ci in range(len(b.constants))]
    if any(op.kind == "asin" and op.param == -1 for op in b.ops):
        lines.append("    K_halfpi = K[-1]")
    lines += [f"    v{i}_0 = x[{i}]" for i in range(n_in)]
    for op in b.ops:
        v0, _extra = _order0(op, lambda j: f"v{op.args[j]}_0", f"v{op.out}_0")
        lines.append(f"    v{op.out}_0 = {v0}")
    every = [f"v{i}_0" for i in range(b.n) if i < n_in or i in kinds] + [f"K{c}" for c in sorted(set(consts.values()))]
    lines.append("    e_ = fix_exp((" + ", ".join(every) + ",))")
    lines.append("    if e_ is None or -e_[0] > SPAN * get_prec() or e_[1] > SPAN * get_prec():")
    lines.append("        return None")
    lines.append("    F = get_prec() + GUARD - e_[0]")
    return lines


def _schedule(ops, n_in, kinds, member_of, groups, aux_keep, with_outputs, skip_const):
    """The order of one order's code: ``[(kind, what, deps, gives)]``, single ops (``"op"``) or, at
    orders with outputs, a whole product group (``"group"``) once all its operands exist.  Without
    outputs only the ops feeding the aux outputs (``aux_keep``); ``skip_const`` leaves constants out
    (the unrolled code, where they vanish for ``k >= 1``).  Shared by both generators."""
    items, seen = [], set()
    for op in ops:
        if (skip_const and op.kind == "const") or (not with_outputs and op.out not in aux_keep):
            continue
        g = member_of.get(op.out) if with_outputs else None
        if g is None:
            items.append(("op", op, set(op.args), {op.out}))
        elif g not in seen:
            seen.add(g)
            s, members = groups[g]
            items.append(("group", g, {s} | {o for _m, o in members}, {m for m, _o in members}))
    made = set(range(n_in)) | {i for i, kd in kinds.items() if kd == "const"}
    out = []
    while items:
        for idx, (_kind, _what, deps, _gives) in enumerate(items):
            if deps <= made:
                break
        else:  # pragma: no cover - the tape is in dependency order
            raise AssertionError("cyclic tape")
        it = items.pop(idx)
        out.append(it)
        made |= it[3]
    return out


def _groups(ops, kinds):
    """Products sharing an operand: ``[(shared, [(out, other), ...]), ...]``, each with >= 2 members.

    Greedy: the node shared by most still-unassigned products first.  Squares and constants
    are left out.
    """
    cand = [op for op in ops if op.kind == "mul" and op.args[0] != op.args[1]
            and kinds.get(op.args[0]) != "const" and kinds.get(op.args[1]) != "const"]
    free = {op.out: op for op in cand}
    groups = []
    while True:
        count: dict = {}
        for op in free.values():
            for a in op.args:
                count[a] = count.get(a, 0) + 1
        best = max(count.items(), key=lambda kv: (kv[1], -kv[0]), default=(None, 0))
        if best[1] < 2:
            return groups
        shared = best[0]
        members = [(op.out, op.args[1] if op.args[0] == shared else op.args[0])
                   for op in sorted(free.values(), key=lambda o: o.out) if shared in op.args]
        for out, _other in members:
            del free[out]
        groups.append((shared, members))


def _schedulable(ops, groups):
    """``groups`` without those that cannot be evaluated as one step (a member's output feeding,
    directly or through other groups, a partner's coefficient of the same order): dissolved one
    at a time, first blocked first, until every order can be scheduled."""
    groups = list(groups)
    while True:
        member_of = {out: g for g, (_s, members) in enumerate(groups) for out, _o in members}
        items, seen = [], set()
        for op in ops:
            g = member_of.get(op.out)
            if g is None:
                items.append((None, set(op.args), {op.out}))
            elif g not in seen:
                seen.add(g)
                sh, members = groups[g]
                items.append((g, {sh} | {o for _m, o in members}, {m for m, _o in members}))
        made = {i for op in ops for i in op.args} - {op.out for op in ops}  # inputs
        blocked = None
        while items:
            idx = next((i for i, (_g, deps, _gv) in enumerate(items) if deps <= made), None)
            if idx is None:
                blocked = next(g for g, _d, _gv in items if g is not None)
                break
            made |= items.pop(idx)[2]
        if blocked is None:
            return groups
        del groups[blocked]


def emit_fixed(b, outputs, aux, order: int, raw: bool = False) -> str:
    """Source of ``run(x, order, K, sg)`` for an ODE tape (see module docstring).

    Returns ``(states, aux)`` coefficient lists like the ``mpfr`` code, or None when an order-0
    value is not finite (``raw``: ``(F, states, aux)``, every coefficient ``k = 0..order`` left as
    the integer ``V`` standing for ``V 2^-(F + sg k)``).  Products sharing an operand ``s`` (:func:`_groups`, e.g. a Hessian entry
    times the four entries of a row of ``Phi``) are computed together: the other operands'
    coefficients ``j`` are packed into one integer ``PK_j = sum_c b_{c,j} 2^(W c)`` and
    ``sum_j s_j PK_{k-j}`` is one integer product per term, whose ``W``-bit fields are the
    convolutions.  ``W`` exceeds twice the bit bound ``B`` of every packed or shared coefficient
    (checked as each is made; beyond it :class:`Spill` is raised and the caller runs the mpfr code).
    """
    n_in = len(b.inputs)
    kinds = {op.out: op.kind for op in b.ops}
    consts = {op.out: op.const for op in b.ops if op.kind == "cmul"}
    groups = _schedulable(b.ops, _groups(b.ops, kinds))
    member_of = {out: g for g, (_s, members) in enumerate(groups) for out, _o in members}
    bounded = sorted({s for s, _m in groups} | {o for _s, m in groups for _out, o in m})
    V = lambda i, j: f"V{i}_{j}"  # noqa: E731

    def zero(i, j):
        return kinds.get(i) == "const" and j >= 1

    def conv(a, c, lo, hi, k):
        return [f"{V(a, j)} * {V(c, k - j)}" for j in range(lo, hi + 1) if not (zero(a, j) or zero(c, k - j))]

    def total(items):
        return " + ".join(items) if items else "0"

    lines = _head(b, n_in, kinds, consts)
    for i in range(b.n):
        if i < n_in or i in kinds:
            lines.append(f"    {V(i, 0)} = fix(v{i}_0, F)")
    for i, c in consts.items():
        lines.append(f"    KF{i} = fix(K{c}, F)")
    for op in b.ops:
        if op.kind == "sqrt":
            lines.append(f"    TV{op.out} = {V(op.out, 0)} << 1")
        elif op.kind in ("atan", "asin"):
            lines.append(f"    W{op.out}_0 = 0")  # w_j = j v_j
    lines.append("    up = sg if sg > 0 else 0")
    lines.append("    dn = -sg if sg < 0 else 0")
    if groups:
        # bound B on the packed and shared coefficients, field width W > 2 B + log2(order + 1) + 1
        lines.append("    LIM = mpz(1) << (F + e_[1] + SLACK)")
        lines.append(f"    W = 2 * (F + e_[1] + SLACK) + {(order + 1).bit_length() + 2}")
        lines.append("    TW = mpz(1) << W; MW = TW - 1; HW = TW >> 1")

    def check(i, k):
        return [f"if not -LIM < {V(i, k)} < LIM: spill()"] if i in bounded else []

    def pack(g, k):
        _s, members = groups[g]
        parts = [V(o, k) if c == 0 else f"({V(o, k)} << {c} * W)" if c > 1 else f"({V(o, k)} << W)"
                 for c, (_out, o) in enumerate(members)]
        return f"PK{g}_{k} = " + " + ".join(parts)

    if groups:
        for i in bounded:
            lines += ["    " + t for t in check(i, 0)]
        for g in range(len(groups)):
            lines.append("    " + pack(g, 0))
    for j, oi in enumerate(outputs):
        lines.append(f"    {V(j, 1)} = ({V(oi, 0)} << up) >> dn")
        lines += ["    " + t for t in check(j, 1)]

    aux_keep = needed(b, aux)

    def op_text(op, k):
        i, kd = op.out, op.kind
        a = op.args[0] if op.args else None
        h = (k + 1) >> 1
        if kd in ("add", "sub"):
            c = op.args[1]
            A = None if zero(a, k) else V(a, k)
            B = None if zero(c, k) else V(c, k)
            if A is None and B is None:
                return "0"
            if B is None:
                return A
            if A is None:
                return B if kd == "add" else f"-{B}"
            return f"{A} {'+' if kd == 'add' else '-'} {B}"
        if kd == "neg":
            return "0" if zero(a, k) else f"-{V(a, k)}"
        if kd == "cadd":
            return "0" if zero(a, k) else V(a, k)
        if kd == "cmul":
            return "0" if zero(a, k) else f"({V(a, k)} * KF{i}) >> F"
        if kd == "mul" and op.args[0] == op.args[1]:
            s = conv(a, a, 0, h - 1, k)
            parts = [f"(({total(s)}) << 1)"] if s else []
            if not k & 1 and not zero(a, h):
                parts.append(f"{V(a, h)} * {V(a, h)}")
            return f"({total(parts)}) >> F"
        if kd == "mul":
            return f"({total(conv(a, op.args[1], 0, k, k))}) >> F"
        if kd == "recip":
            return f"(-({total(conv(a, i, 1, k, k))})) // {V(a, 0)}"
        if kd == "div":
            c = op.args[1]
            num = "0" if zero(a, k) else f"({V(a, k)} << F)"
            return f"({num} - ({total(conv(c, i, 1, k, k))})) // {V(c, 0)}"
        if kd == "sqrt":
            s = conv(i, i, 1, h - 1, k)
            parts = [f"(({total(s)}) << 1)"] if s else []
            if not k & 1:
                parts.append(f"{V(i, h)} * {V(i, h)}")
            num = "0" if zero(a, k) else f"({V(a, k)} << F)"
            return f"({num} - ({total(parts)})) // TV{i}"
        if kd in ("atan", "asin"):
            # v_k = (+-k a_k - sum_{j=1}^{k-1} w_j d_{k-j}) / (k d_0), w_j = j v_j (d = 1 + a^2 or sqrt(1 - a^2))
            d = op.args[1]
            s = [f"W{i}_{j} * {V(d, k - j)}" for j in range(1, k) if not zero(d, k - j)]
            num = "0" if zero(a, k) else f"({'-' if op.param == -1 else ''}{k} * {V(a, k)} << F)"
            return f"({num} - ({total(s)})) // ({k} * {V(d, 0)})"
        raise AssertionError(kd)  # pragma: no cover - supports() admits only KINDS

    def group_lines(g, k):
        s, members = groups[g]
        out = [pack(g, k)]
        terms = [f"{V(s, j)} * PK{g}_{k - j}" for j in range(k + 1)]
        out.append(f"S_ = {' + '.join(terms)}")
        names = ", ".join(V(m, k) for m, _o in members)
        out.append(f"{names}{',' if len(members) == 1 else ''} = fields(S_, {len(members)}, W, MW, HW, TW, F)")
        for m, _o in members:
            out += check(m, k)
        return out

    def body(k, with_outputs):
        # constants vanish for k >= 1; the last order only feeds the aux outputs
        out = []
        for kind, what, _deps, _gives in _schedule(b.ops, n_in, kinds, member_of, groups, aux_keep,
                                                   with_outputs, skip_const=True):
            if kind == "op":
                out.append(f"{V(what.out, k)} = {op_text(what, k)}")
                if what.kind in ("atan", "asin"):
                    out.append(f"W{what.out}_{k} = {k} * {V(what.out, k)}")
                out += check(what.out, k)
            else:
                out += group_lines(what, k)
        if with_outputs:
            out.append(f"d_ = {k + 1} << dn")
            for j, oi in enumerate(outputs):
                src = "0" if zero(oi, k) else f"({V(oi, k)} << up) // d_"
                out.append(f"{V(j, k + 1)} = {src}")
                out += check(j, k + 1)
        return out

    for k in range(1, order):
        lines += ["    " + t for t in body(k, True)]
    lines += ["    " + t for t in body(order, False)]
    if raw:
        def raw_list(a):
            if kinds.get(a) == "const":
                return f"[{V(a, 0)}" + ", 0" * order + "]"
            return "[" + ", ".join(V(a, j) for j in range(order + 1)) + "]"
        lines.append("    return F, (" + ", ".join(raw_list(i) for i in range(n_in)) + ",), ("
                     + ", ".join(raw_list(a) for a in aux) + ",)")
        return "\n".join(lines) + "\n"
    lines.append("    P_ = scales(F, sg, order)")
    states = "(" + ", ".join("[x[%d], " % i + ", ".join(f"{V(i, j)} * P_[{j}]" for j in range(1, order + 1)) + "]"
                             for i in range(n_in)) + ",)"

    def aux_list(a):
        if kinds.get(a) == "const":
            return f"[v{a}_0" + ", zero" * order + "]"
        return f"[v{a}_0, " + ", ".join(f"{V(a, j)} * P_[{j}]" for j in range(1, order + 1)) + "]"
    lines.append(f"    return {states}, (" + ", ".join(aux_list(a) for a in aux) + ",)")
    return "\n".join(lines) + "\n"


def _list_nodes(b, aux, groups):
    """Nodes whose coefficient list the loop code keeps (read at orders other than ``k``, or returned)."""
    member_of = {out for _s, members in groups for out, _o in members}
    last = needed(b, aux)  # the last order computes these one by one (no groups)
    keep = set(range(len(b.inputs))) | set(aux)
    for op in b.ops:
        kd = op.kind
        if kd == "mul" and op.out in member_of and op.out not in last:
            continue  # its operands: the shared one is added with the group, the other is packed
        if kd == "mul":
            keep.update(op.args)
        elif kd == "recip":
            keep.update((op.args[0], op.out))
        elif kd == "div":
            keep.update((op.args[1], op.out))
        elif kd == "sqrt":
            keep.add(op.out)
        elif kd in ("atan", "asin"):
            keep.add(op.args[1])
    keep.update(s for s, _m in groups)
    return keep


def emit_fixed_loop(b, outputs, aux) -> str:
    """Source of ``run(x, order, K, sg)`` like :func:`emit_fixed`, as a loop over the orders.

    For tapes too large to unroll (:data:`~symfactor.numeric.codegen_mpfr.UNROLL_MAX_PRODUCTS`, e.g.
    the variational tape of the 3DoF SLIP): the same integer recurrences, the same product
    groups and packing bound, the same rounding (each stored coefficient one floor shift or one
    floor division), so the results are bit-identical to :func:`emit_fixed`'s at every order.
    Coefficient lists hold the integers ``V_0..V_k``; a node read only at the current order is a
    local variable; a group's packed operands are one list per distinct tuple of other operands
    (rows of ``Phi`` shared by several Jacobian entries are packed once per order).
    """
    n_in = len(b.inputs)
    kinds = {op.out: op.kind for op in b.ops}
    consts = {op.out: op.const for op in b.ops if op.kind == "cmul"}
    groups = _schedulable(b.ops, _groups(b.ops, kinds))
    member_of = {out: g for g, (_s, members) in enumerate(groups) for out, _o in members}
    bounded = sorted({s for s, _m in groups} | {o for _s, m in groups for _out, o in m})
    lists = _list_nodes(b, aux, groups)
    packs: dict = {}  # tuple of other operands -> pack index
    for _s, members in groups:
        packs.setdefault(tuple(o for _m, o in members), len(packs))
    pack_of = [packs[tuple(o for _m, o in members)] for _s, members in groups]
    C = lambda i: f"c{i}"  # noqa: E731  the current coefficient
    L = lambda i: f"v{i}"  # noqa: E731  the list

    lines = _head(b, n_in, kinds, consts)
    nodes = [i for i in range(b.n) if i < n_in or i in kinds]
    for i in nodes:
        lines.append(f"    {C(i)} = fix(v{i}_0, F)")
        if i in lists:
            lines.append(f"    {L(i)} = [{C(i)}]; a{i} = {L(i)}.append")
    for i, c in consts.items():
        lines.append(f"    KF{i} = fix(K{c}, F)")
    for op in b.ops:
        if op.kind == "sqrt":
            lines.append(f"    TV{op.out} = {C(op.out)} << 1")
        elif op.kind in ("atan", "asin"):
            lines.append(f"    w{op.out} = [0]; aw{op.out} = w{op.out}.append")
    lines.append("    up = sg if sg > 0 else 0")
    lines.append("    dn = -sg if sg < 0 else 0")
    if groups:
        lines.append("    LIM = mpz(1) << (F + e_[1] + SLACK)")
        lines.append("    W = 2 * (F + e_[1] + SLACK) + (order + 1).bit_length() + 2")
        lines.append("    TW = mpz(1) << W; MW = TW - 1; HW = TW >> 1")
        lines.append("    W2 = 2 * W")

    def check(i):
        return [f"if not -LIM < {C(i)} < LIM: spill()"] if i in bounded else []

    def pack_text(others):
        parts = [C(o) if c == 0 else f"({C(o)} << W)" if c == 1 else f"({C(o)} << W2)" if c == 2
                 else f"({C(o)} << {c} * W)" for c, o in enumerate(others)]
        return " + ".join(parts)

    if groups:
        for i in bounded:
            lines += ["    " + t for t in check(i)]
        for others, p in packs.items():
            lines.append(f"    PK{p} = [{pack_text(others)}]; aPK{p} = PK{p}.append")
    # x_1 = H f_0 (all right-hand sides first: an output may be a state's coefficient)
    lines.append("    " + ", ".join(f"o{j}_" for j in range(len(outputs))) + ", = "
                 + ", ".join(f"({C(oi)} << up) >> dn" for oi in outputs) + ",")
    for j in range(len(outputs)):
        lines.append(f"    {C(j)} = o{j}_")
        lines += ["    " + t for t in check(j)]
        lines.append(f"    a{j}({C(j)})")

    aux_keep = needed(b, aux)

    def conv(a, c):  # sum_{j=0}^{k} a_j c_{k-j} (both lists hold 0..k)
        return f"sum(map(mul, {L(a)}, reversed({L(c)})))"

    def op_text(op, odd):
        i, kd = op.out, op.kind
        a = op.args[0] if op.args else None
        if kd == "const":
            return "0"
        if kd in ("add", "sub"):
            return f"{C(a)} {'+' if kd == 'add' else '-'} {C(op.args[1])}"
        if kd == "neg":
            return f"-{C(a)}"
        if kd == "cadd":
            return C(a)
        if kd == "cmul":
            return f"({C(a)} * KF{i}) >> F"
        if kd == "mul" and a == op.args[1]:
            A = L(a)
            s = f"(sum(map(mul, {A}, {A}[k:k - h_:-1])) << 1)"
            return f"({s}) >> F" if odd else f"({s} + {A}[h_] * {A}[h_]) >> F"
        if kd == "mul":
            return f"{conv(a, op.args[1])} >> F"
        if kd == "recip":
            return f"-sum(map(mul, {L(a)}[1:], reversed({L(i)}))) // {L(a)}[0]"
        if kd == "div":
            c = op.args[1]
            return f"(({C(a)} << F) - sum(map(mul, {L(c)}[1:], reversed({L(i)})))) // {L(c)}[0]"
        if kd == "sqrt":
            o = L(i)
            s = f"(sum(map(mul, {o}[1:h_], {o}[k - 1:k - h_:-1])) << 1)"
            if not odd:
                s = f"({s} + {o}[h_] * {o}[h_])"
            return f"(({C(a)} << F) - {s}) // TV{i}"
        if kd in ("atan", "asin"):
            d = op.args[1]
            sign = "-" if op.param == -1 else ""
            return (f"(({sign}k * {C(a)} << F) - sum(map(mul, w{i}[1:], reversed({L(d)}[1:k])))) "
                    f"// (k * {L(d)}[0])")
        raise AssertionError(kd)  # pragma: no cover - supports() admits only KINDS

    def schedule(with_outputs):
        return _schedule(b.ops, n_in, kinds, member_of, groups, aux_keep, with_outputs, skip_const=False)

    def body(odd, with_outputs):
        out = []
        packed = set()
        for kind, what, _deps, _gives in schedule(with_outputs):
            if kind == "op":
                i = what.out
                out.append(f"{C(i)} = {op_text(what, odd)}")
                if what.kind in ("atan", "asin"):
                    out.append(f"aw{i}(k * {C(i)})")
                out += check(i)
                if i in lists:
                    out.append(f"a{i}({C(i)})")
            else:
                s, members = groups[what]
                p = pack_of[what]
                if p not in packed:
                    packed.add(p)
                    out.append(f"aPK{p}({pack_text([o for _m, o in members])})")
                names = ", ".join(C(m) for m, _o in members)
                out.append(f"{names}{',' if len(members) == 1 else ''} = fields(sum(map(mul, {L(s)}, reversed(PK{p}))), "
                           f"{len(members)}, W, MW, HW, TW, F)")
                for m, _o in members:
                    out += check(m)
                    if m in lists:
                        out.append(f"a{m}({C(m)})")
        if with_outputs:
            out.append("d_ = (k + 1) << dn")
            out.append(", ".join(f"o{j}_" for j in range(len(outputs))) + ", = "
                       + ", ".join(f"({C(oi)} << up) // d_" for oi in outputs) + ",")
            for j in range(len(outputs)):
                out.append(f"{C(j)} = o{j}_")
                out += check(j)
                out.append(f"a{j}({C(j)})")
        return out

    def parity(pad, with_outputs):
        res = [pad + "h_ = (k + 1) >> 1", pad + "if k & 1:"]
        res += [pad + "    " + t for t in body(True, with_outputs)] or [pad + "    pass"]
        res.append(pad + "else:")
        res += [pad + "    " + t for t in body(False, with_outputs)] or [pad + "    pass"]
        return res

    lines.append("    for k in range(1, order):")
    lines += parity(" " * 8, True)
    lines.append("    k = order")
    lines += parity(" " * 4, False)
    lines.append("    P_ = scales(F, sg, order)")
    states = "(" + ", ".join(f"[x[{i}], *map(mul, {L(i)}[1:], P_[1:])]" for i in range(n_in)) + ",)"

    def aux_list(a):
        if kinds.get(a) == "const":
            return f"[v{a}_0" + " ] + [zero] * order"
        return f"[v{a}_0, *map(mul, {L(a)}[1:], P_[1:])]"
    lines.append(f"    return {states}, (" + ", ".join(aux_list(a) for a in aux) + ",)")
    return "\n".join(lines) + "\n"
