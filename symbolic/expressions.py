"""Whitelist parser for user expressions (policies, potentials, parameter values).

Expressions are parsed with :mod:`ast` and translated node by node into SymPy; nothing is
ever passed to ``eval``, ``sympify`` or ``parse_expr``.  Allowed are numbers, the names the
caller declares, ``pi`` and ``E``, the operators ``+ - * / ** ^`` (``^`` means power), unary
signs, parentheses and calls of the functions in :data:`FUNCTIONS`.  Anything else (attribute
access, subscripts, lambdas, comprehensions, keyword arguments, strings, ``__import__``...) is
refused with :class:`~symfactor.symbolic.errors.InvalidExpression`.

Decimal literals are kept exact: ``3.3`` becomes ``33/10``.

Limits (each refusal is one :class:`InvalidExpression` naming the offending part):

* at most :data:`MAX_LENGTH` characters, ASCII only (a look-alike letter such as the Cyrillic
  ``о`` is named with its Unicode name instead of silently splitting an identifier);
* nesting depth at most :data:`MAX_DEPTH` -- parentheses, calls and powers count one level each,
  while a chain of ``+``/``-``, of ``*``/``/`` or of unary signs counts once however long, so
  ``t+t+...+t`` or ``-----t`` is fine and is translated without recursion;
* every constant sub-expression is finite and defined (``log(0)``, ``0**-1``, ``tan(pi/2)`` are
  refused as "infinite or undefined constant") and, unless zero, has a magnitude within
  ``10**-MAX_LOG10 .. 10**MAX_LOG10``.  The magnitude is estimated before a power or exponential
  is built (``log10|a**b| = Re(b log a)/log 10`` from low-precision estimates of ``a`` and
  ``b``), so an exponent tower ``((9**64)**64)**64`` is refused at once instead of being
  expanded into millions of digits;
* a constant power is an exact root of order (exponent denominator) at most :data:`MAX_ROOT`
  (SymPy's exact root extraction explodes in memory beyond);
* a power of a non-constant base has an exponent of modulus at most :data:`MAX_POWER`, also
  after SymPy merges nested powers (``(t**64)**64 = t**4096``), and at most :data:`MAX_TOWER`
  powers with a non-constant exponent are nested (``t**t**t**t**t**t``, five, is refused).

The depth and tower limits are set by cost, not by taste: each level multiplies the size of the
derivatives every command takes (see the constants for the measured times).

:func:`check_real` refuses an expression that is complex or infinite as a whole
(``sqrt(-1)``, ``2**(100*sqrt(-1))``, ``acos(2)``), for callers that need a real function.
"""

from __future__ import annotations

import ast
import math
import unicodedata
from collections.abc import Mapping

import mpmath
import sympy as sp

from .errors import InvalidExpression, InvalidParameter

__all__ = ["FUNCTIONS", "CONSTANTS", "parse_expression", "parse_constant", "parse_params", "exact_number",
           "safe_sympify", "expression_names", "check_real", "MAX_LENGTH", "MAX_DEPTH", "MAX_TOWER", "MAX_POWER",
           "MAX_LOG10", "MAX_ROOT"]

#: Functions a user expression may call, by name.
FUNCTIONS: dict[str, sp.Function] = {
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "asin": sp.asin,
    "acos": sp.acos,
    "atan": sp.atan,
    "sqrt": sp.sqrt,
    "exp": sp.exp,
    "log": sp.log,
}
#: Constants every expression may use.
CONSTANTS: dict[str, sp.Expr] = {"pi": sp.pi, "E": sp.E}

#: Longest accepted expression (characters).
MAX_LENGTH = 2000
#: Deepest accepted nesting (parentheses, calls, powers; a chain of + -, * / or signs counts once).
#: Real policies nest 3-9 levels (Raibert's (45): 9).  ``derive det`` of ``sin(sin(...(t)))``
#: took 0.6 s at depth 8, 1.5 s at 16 and 30 s at 31, so 16 keeps every command within seconds
#: (and SymPy's recursive algorithms far from Python's recursion limit).
MAX_DEPTH = 16
#: Most nested powers with a non-constant exponent (``t**t**t**t`` is 3): each level multiplies
#: the size of the derivatives; ``derive det`` took ~1 s for 5 levels, 3 s for 6, 15 s for 8.
MAX_TOWER = 4
#: Largest modulus of a numeric exponent of a non-constant base.
MAX_POWER = 64
#: Largest denominator of the rational exponent of a constant power (an exact root of that order):
#: SymPy extracts roots of a constant by factoring it and raising the factors to the exponent's
#: residues, which for ``(975326.47/270842.20)**(975326.47/270842.20)`` (denominator ~1e15) took
#: over 3 GB of memory before failing.
MAX_ROOT = 1000
#: Nonzero constant sub-expressions have ``10**-MAX_LOG10 <= |value| <= 10**MAX_LOG10`` (the
#: range of the double-precision paths, which must be able to hold every constant).
MAX_LOG10 = 300

_INFINITE = (sp.zoo, sp.nan, sp.oo, -sp.oo)
_LN_LIMIT = MAX_LOG10 * math.log(10)  # |Re| of an exponent (or |Im| of a sine argument) giving 10**MAX_LOG10
_EST_DPS = 20  # precision of the magnitude estimates


def _shown(text: str) -> str:
    """``text`` for a one-line message: a long input is shown by its head and tail."""
    return text if len(text) <= 160 else f"{text[:100]}...({len(text)} characters)...{text[-40:]}"


def _number(value, text: str) -> sp.Expr:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidExpression(_shown(text), f"literal {value!r} is not a number")
    if isinstance(value, int):
        if abs(value) > 10**MAX_LOG10:
            raise InvalidExpression(_shown(text), f"integer literal with {len(str(value))} digits is too large "
                                          f"(at most 10**{MAX_LOG10})")
        return sp.Integer(value)
    if value != value or value in (float("inf"), float("-inf")):
        raise InvalidExpression(_shown(text), f"literal {value!r} is not a finite number")
    return sp.Rational(repr(value))  # exact decimal: 3.3 -> 33/10


def _check_characters(text: str, what: str) -> None:
    """Refuse non-ASCII and control characters, naming the first one and its Unicode name."""
    for i, ch in enumerate(text):
        if " " <= ch <= "~" or ch in "\t\n\r":
            continue
        name = unicodedata.name(ch, "")
        code = f"U+{ord(ch):04X}" + (f" {name}" if name else "")
        kind = "non-ASCII character" if ord(ch) > 127 else "control character"
        hint = (" (a look-alike letter from another alphabet is not the Latin one)"
                if unicodedata.category(ch).startswith("L") else "")
        raise InvalidExpression(_shown(text), f"{kind} {ch!r} ({code}) at position {i} of the {what}; names, numbers "
                                              f"and operators must be plain ASCII{hint}")


def _family(node: ast.AST) -> str | None:
    """Chains of these node families are flattened (they do not count as nesting)."""
    if isinstance(node, ast.BinOp):
        if isinstance(node.op, (ast.Add, ast.Sub)):
            return "add"
        if isinstance(node.op, (ast.Mult, ast.Div)):
            return "mul"
        return None
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.UAdd, ast.USub)):
        return "sign"
    return None


def _children(node: ast.AST) -> list[ast.AST]:
    return [c for c in ast.iter_child_nodes(node) if isinstance(c, (ast.expr, ast.keyword))]


def _depth(tree: ast.Expression) -> int:
    """Nesting depth of ``tree`` (computed without recursion; chains count once)."""
    worst = 0
    stack = [(tree.body, 1)]
    while stack:
        node, d = stack.pop()
        worst = max(worst, d)
        fam = _family(node)
        for child in _children(node):
            stack.append((child, d if fam is not None and _family(child) == fam else d + 1))
    return worst


def _parse_tree(text, what: str) -> tuple[ast.Expression, str]:
    """Check length, characters, syntax and nesting; return the ``ast`` tree and its source."""
    if not isinstance(text, str):
        raise InvalidExpression(repr(text), f"{what} must be a string, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise InvalidExpression(text[:40] + "...", f"{what} longer than {MAX_LENGTH} characters")
    _check_characters(text, what)
    source = text.strip().replace("^", "**")
    if not source:
        raise InvalidExpression(_shown(text), f"empty {what}")
    try:
        tree = ast.parse(source, mode="eval")
    except SyntaxError as exc:
        raise InvalidExpression(_shown(text), f"syntax error in {what} ({exc.msg})") from None
    except (RecursionError, MemoryError, ValueError):
        raise InvalidExpression(_shown(text), f"{what} is nested too deeply (at most {MAX_DEPTH} levels)") from None
    depth = _depth(tree)
    if depth > MAX_DEPTH:
        raise InvalidExpression(_shown(text), f"{what} is nested {depth} levels deep; at most {MAX_DEPTH} levels of "
                                              "parentheses, function calls and powers are accepted (a chain of + -, "
                                              "of * / or of signs counts once)")
    return tree, source


def expression_names(text: str, what: str = "expression") -> set[str]:
    """The identifiers used in ``text`` (variables, parameters, functions, constants).

    The text is checked like :func:`parse_expression` checks it before translation (length,
    ASCII, syntax, nesting), so a caller that only needs the names -- e.g. to tell which
    ``--param`` a policy uses -- reports the same first problem.

    Raises
    ------
    InvalidExpression
    """
    tree, _ = _parse_tree(text, what)
    return {node.id for node in ast.walk(tree) if isinstance(node, ast.Name)}


def _log10_rational(q: sp.Rational) -> float:
    return math.log10(abs(int(q.p))) - math.log10(int(q.q))


class _Translator:
    """Bottom-up translation of a checked ``ast`` tree into SymPy, with magnitude estimates."""

    def __init__(self, text: str, source: str, names: Mapping[str, sp.Expr], what: str):
        self.text, self.source, self.names, self.what = text, source, names, what
        self._est: dict = {}

    # ------------------------------------------------------------ errors and estimates
    def fail(self, reason: str) -> InvalidExpression:
        return InvalidExpression(_shown(self.text), reason)

    def seg(self, node: ast.AST) -> str:
        s = ast.get_source_segment(self.source, node)
        return "?" if s is None else _shown(s)

    def estimate(self, value: sp.Expr) -> mpmath.mpc:
        """Low-precision value of a constant (an mpc), built from its arguments' estimates."""
        hit = self._est.get(value)
        if hit is not None:
            return hit
        with mpmath.workdps(_EST_DPS):
            est = self._estimate(value)
        self._est[value] = est
        return est

    def _estimate(self, v: sp.Expr) -> mpmath.mpc:
        try:
            if v.is_Rational:
                return mpmath.mpc(mpmath.mpf(int(v.p)) / int(v.q))
            if v is sp.pi:
                return mpmath.mpc(mpmath.pi)
            if v is sp.E:
                return mpmath.mpc(mpmath.e)
            if v is sp.I:
                return mpmath.mpc(0, 1)
            args = [self.estimate(a) for a in v.args]
            if isinstance(v, sp.Add):
                est = mpmath.fsum(args)
            elif isinstance(v, sp.Mul):
                est = mpmath.fprod(args)
            elif isinstance(v, sp.Pow):
                est = mpmath.power(args[0], args[1])
            elif isinstance(v, sp.Function) and len(args) == 1 and hasattr(mpmath, v.func.__name__):
                est = getattr(mpmath, v.func.__name__)(args[0])
            else:
                est = None
            est = None if est is None else mpmath.mpc(est)
        except (ArithmeticError, ValueError, TypeError):
            est = None
        if est is None or not mpmath.isfinite(est) or (est == 0 and v != 0):
            # unknown head, a pole of the estimate or a cancellation: SymPy's adaptive evalf
            re_part, im_part = v.evalf(_EST_DPS).as_real_imag()
            est = mpmath.mpc(mpmath.mpf(sp.Float(re_part, _EST_DPS)._mpf_), mpmath.mpf(sp.Float(im_part, _EST_DPS)._mpf_))
        return est

    def log10_abs(self, value: sp.Expr):
        """``log10|value|`` of a constant, or None for zero."""
        if value.is_Rational:
            return None if value == 0 else _log10_rational(value)
        est = self.estimate(value)
        if est == 0:
            return None
        with mpmath.workdps(_EST_DPS):
            return float(mpmath.log10(abs(est)))

    def checked(self, value, node: ast.AST, label: str | None = None):
        """Refuse an infinite, undefined or out-of-range constant result of ``node``."""
        if not isinstance(value, sp.Expr):
            raise self.fail(f"{self.seg(node)} is not a scalar expression")
        if not value.free_symbols:
            label = label or f"constant {self.seg(node)}"
            if value.has(*_INFINITE):
                raise self.fail(
                    f"infinite or undefined {label} = {value}; expected finite constants "
                    "(log(0), 0**-1, tan(pi/2) and the like are undefined)")
            lg = self.build(lambda: self.log10_abs(value), node)
            if lg is not None and abs(lg) > MAX_LOG10:
                raise self.fail(
                    f"{label} has magnitude about 10^{lg:.4g}; expected constants of modulus "
                    f"between 1e-{MAX_LOG10} and 1e{MAX_LOG10} (or zero)")
        return value

    def build(self, make, node: ast.AST):
        """Run one SymPy construction; SymPy's own failures on a constant it cannot decide become an
        :class:`InvalidExpression` naming the sub-expression (e.g. ``acos(cos(10**300))``: SymPy cannot
        decide ``10**300 - k*pi > pi`` and fails with an AttributeError in its cache)."""
        try:
            return make()
        except (TypeError, AttributeError, ValueError, ArithmeticError, RecursionError) as exc:
            raise self.fail(f"SymPy cannot evaluate {self.seg(node)} ({type(exc).__name__}); expected constants it "
                            "can decide (e.g. no trigonometric function of a huge argument inside an inverse one)"
                            ) from None

    # ------------------------------------------------------------ translation
    def visit(self, node: ast.AST) -> sp.Expr:
        if isinstance(node, ast.Constant):
            return self.checked(_number(node.value, self.text), node)
        if isinstance(node, ast.Name):
            if node.id not in self.names:
                allowed = ", ".join(sorted(set(self.names) | set(FUNCTIONS)))
                raise self.fail(f"unknown name {node.id!r} in the {self.what}; allowed: {allowed}")
            return self.names[node.id]
        fam = _family(node)
        if fam == "sign":
            negative = False
            while _family(node) == "sign":
                negative ^= isinstance(node.op, ast.USub)
                node = node.operand
            operand = self.visit(node)
            return -operand if negative else operand
        if fam in ("add", "mul"):
            return self.chain(node, fam)
        if isinstance(node, ast.BinOp):
            if isinstance(node.op, ast.Pow):
                return self.power(node)
            raise self.fail(f"operator {type(node.op).__name__} is not allowed")
        if isinstance(node, ast.Call):
            return self.call(node)
        raise self.fail(f"{type(node).__name__} is not allowed in the {self.what}")

    def chain(self, node: ast.BinOp, fam: str) -> sp.Expr:
        """A chain of ``+ -`` (or ``* /``) of any length, flattened without recursion."""
        leaves: list[tuple[int, ast.AST]] = []
        stack = [(node, 1)]
        while stack:
            n, s = stack.pop()
            if _family(n) == fam:
                inverse = isinstance(n.op, (ast.Sub, ast.Div))
                stack.append((n.right, -s if inverse else s))
                stack.append((n.left, s))
            else:
                leaves.append((s, n))
        values = []
        for s, leaf in leaves:
            v = self.visit(leaf)
            if fam == "mul" and s < 0:
                if v == 0:
                    raise self.fail(f"division by zero ({self.seg(leaf)} = 0)")
                v = self.build(lambda: 1 / v, leaf)
            elif fam == "add" and s < 0:
                v = -v
            values.append(v)
        constants = [v for v in values if not v.free_symbols]
        combine = sp.Add if fam == "add" else sp.Mul
        if len(constants) > 1 and len(constants) < len(values):
            part = "terms" if fam == "add" else "factors"
            self.checked(self.build(lambda: combine(*constants), node), node, label=f"product of the constant {part} of {self.seg(node)}"
                         if fam == "mul" else f"sum of the constant {part} of {self.seg(node)}")
        return self.checked(self.build(lambda: combine(*values), node), node)

    def power(self, node: ast.BinOp) -> sp.Expr:
        base, exp = self.visit(node.left), self.visit(node.right)
        if not exp.free_symbols:
            e = self.estimate(exp)
            if base.free_symbols:
                if abs(e) > MAX_POWER:
                    raise self.fail(f"exponent {self.seg(node.right)} = {exp} exceeds {MAX_POWER} in modulus")
            elif base != 0:
                self.check_root(base, exp, node)
                b = self.estimate(base)
                with mpmath.workdps(_EST_DPS):
                    lg = (e.real * mpmath.log(abs(b)) - e.imag * mpmath.arg(b)) / mpmath.log(10)
                if abs(lg) > MAX_LOG10:
                    raise self.fail(
                        f"constant {self.seg(node)} would have magnitude about 10^{mpmath.nstr(lg, 4)}; expected "
                        f"constants of modulus between 1e-{MAX_LOG10} and 1e{MAX_LOG10} (or zero)")
        value = self.build(lambda: base**exp, node)
        if isinstance(value, sp.Pow) and value.base.free_symbols and not value.exp.free_symbols:
            if abs(self.estimate(value.exp)) > MAX_POWER:
                raise self.fail(f"{self.seg(node)} = {value.base}**({value.exp}) after combining powers: the "
                                f"exponent exceeds {MAX_POWER} in modulus")
        return self.checked(value, node)

    def check_root(self, base: sp.Expr, exp: sp.Expr, node: ast.AST) -> None:
        """Refuse a constant power whose exact root order (exponent denominator) exceeds MAX_ROOT."""
        if not exp.is_Rational or exp.is_Integer:
            return
        orders = [exp.q] + [(pw.exp * exp).q for pw in base.atoms(sp.Pow) if pw.exp.is_Rational]
        if max(orders) > MAX_ROOT:
            raise self.fail(
                f"constant power {self.seg(node)} is an exact root of order {max(orders)}; at most {MAX_ROOT} "
                "(give the exponent as a simpler fraction or fewer decimals)")

    def call(self, node: ast.Call) -> sp.Expr:
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            fname = node.func.id if isinstance(node.func, ast.Name) else self.seg(node.func)[:30]
            raise self.fail(f"call of {fname!r} is not allowed; allowed: {', '.join(FUNCTIONS)}")
        name = node.func.id
        if node.keywords or len(node.args) != 1 or isinstance(node.args[0], ast.Starred):
            raise self.fail(f"{name}() takes exactly one argument")
        arg = self.visit(node.args[0])
        if not arg.free_symbols and name in ("exp", "sin", "cos"):
            a = self.estimate(arg)
            part = a.real if name == "exp" else abs(a.imag)
            if abs(part) > _LN_LIMIT:
                raise self.fail(
                    f"constant {self.seg(node)} would have magnitude about 10^{mpmath.nstr(part / mpmath.log(10), 4)}"
                    f"; expected constants of modulus between 1e-{MAX_LOG10} and 1e{MAX_LOG10} (or zero)")
        return self.checked(self.build(lambda: FUNCTIONS[name](arg), node), node)


def parse_expression(
    text: str,
    variables: Mapping[str, sp.Expr] | None = None,
    params: Mapping[str, sp.Expr] | None = None,
    *,
    what: str = "expression",
) -> sp.Expr:
    """Parse ``text`` into a SymPy expression using only whitelisted constructs.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"omega*t + k*acos(z0) + alpha"``.
    variables : mapping of str to sympy.Expr, optional
        Names the expression may use and what they stand for (usually symbols).
    params : mapping of str to sympy.Expr, optional
        Named parameters; a parameter with the same name as a variable replaces it.
    what : str
        Name used in error messages ("policy", "potential"...).

    Returns
    -------
    sympy.Expr

    Raises
    ------
    InvalidExpression
        If the text is not a valid expression of the whitelisted language, or breaks one of
        the limits of the module docstring (length, ASCII, nesting, finite and bounded
        constants, exponents).

    Examples
    --------
    >>> import sympy as sp
    >>> t = sp.Symbol("t")
    >>> parse_expression("2*t^2 + sin(pi/2)", {"t": t})
    2*t**2 + 1
    """
    tree, source = _parse_tree(text, what)
    names: dict[str, sp.Expr] = dict(CONSTANTS)
    names.update(variables or {})
    names.update(params or {})
    tr = _Translator(text, source, names, what)
    expr = tr.visit(tree.body)
    if not isinstance(expr, sp.Expr):
        raise InvalidExpression(_shown(text), f"{what} is not a scalar expression")
    if expr.has(*_INFINITE):
        raise InvalidExpression(_shown(text), f"{what} contains an infinite or undefined constant ({expr})")
    height = _tower_height(expr)
    if height > MAX_TOWER:
        raise InvalidExpression(_shown(text), f"{what} nests {height} powers with a non-constant exponent (a power "
                                              f"tower such as t**t**t); at most {MAX_TOWER} are accepted")
    for q in expr.atoms(sp.Rational):
        if q != 0 and abs(_log10_rational(q)) > MAX_LOG10:
            raise InvalidExpression(_shown(text), f"the {what} combines its constants into a number of magnitude "
                                                  f"about 10^{_log10_rational(q):.4g}; expected numbers between "
                                                  f"1e-{MAX_LOG10} and 1e{MAX_LOG10}")
    return expr


def _tower_height(expr: sp.Expr) -> int:
    """Most nested ``Pow`` nodes with a non-constant exponent on a path of ``expr`` (no recursion)."""
    height: dict = {}
    stack = [(expr, False)]
    while stack:
        node, done = stack.pop()
        if node in height:
            continue
        if not done:
            stack.append((node, True))
            stack.extend((a, False) for a in node.args if a not in height)
            continue
        h = max((height[a] for a in node.args), default=0)
        if isinstance(node, sp.Pow) and node.exp.free_symbols:
            h += 1
        height[node] = h
    return height[expr]


def _not_real_reason(expr: sp.Expr) -> str | None:
    if expr.has(*_INFINITE):
        return "it contains an infinite or undefined constant (zoo, nan or oo)"
    if expr.has(sp.I):
        return ("it contains the imaginary unit I (from the square root or logarithm of a negative number, "
                "or a complex power)")
    stack = [expr]
    while stack:
        node = stack.pop()
        if node.free_symbols:
            stack.extend(a for a in node.args if isinstance(a, sp.Expr))
            continue
        if node.is_extended_real is True:
            continue
        with mpmath.workdps(_EST_DPS):
            re_part, im_part = node.evalf(_EST_DPS).as_real_imag()
        if im_part != 0 and abs(im_part) > sp.Float("1e-15") * max(1, abs(re_part)):
            return f"its constant {node} = {sp.N(node, 6)} is not real"
    return None


def check_real(expr: sp.Expr, text: str | None = None, what: str = "expression") -> sp.Expr:
    """Refuse ``expr`` unless it is real: no ``I``, no infinities, every constant part real.

    ``acos(z0)`` passes (real on its domain ``|z0| <= 1``); ``t + sqrt(-1)``,
    ``t*2**(100*sqrt(-1))``, ``t + acos(2)`` and ``t*log(0) + z0`` do not.

    Raises
    ------
    InvalidExpression
        Naming ``text`` (or the expression) and why it is not real.
    """
    reason = _not_real_reason(expr)
    if reason is not None:
        raise InvalidExpression(_shown(text if text is not None else sp.sstr(expr)),
                                f"{what} is not real-valued: {reason}; expected a real function")
    return expr


def parse_constant(text: str, name: str = "value") -> sp.Expr:
    """Parse a constant expression (``"1/6"``, ``"pi"``, ``"3*pi/2"``, ``"0.5"``), kept exact.

    Raises
    ------
    InvalidParameter
        If the text is not a real constant.
    """
    try:
        value = parse_expression(text, what=f"value of {name}")
    except InvalidExpression as exc:
        raise InvalidParameter(name, text, f"a real constant expression ({exc.reason})") from None
    if not (value.is_number and value.is_real):
        raise InvalidParameter(name, text, "a real constant expression such as 1/6, pi or 3*pi/2")
    return value


def parse_params(items, allowed: set[str] | None = None) -> dict[str, sp.Expr]:
    """Parse ``["k=1/6", "omega=14"]`` (CLI ``--param``) into ``{"k": 1/6, "omega": 14}``.

    Raises
    ------
    InvalidParameter
        For an item without ``=``, a bad name, a name not in ``allowed``, or a bad value.
    """
    out: dict[str, sp.Expr] = {}
    for item in items or ():
        if not isinstance(item, str) or "=" not in item:
            raise InvalidParameter("--param", item, "NAME=VALUE, e.g. k=1/6")
        try:
            _check_characters(item, "--param")
        except InvalidExpression as exc:
            raise InvalidParameter("--param", item, f"NAME=VALUE in plain ASCII ({exc.reason})") from None
        name, value = (s.strip() for s in item.split("=", 1))
        if not name.isidentifier() or name.startswith("_") or name in FUNCTIONS or name in CONSTANTS:
            raise InvalidParameter("--param", item, "a plain identifier as NAME (not a function or constant)")
        if allowed is not None and name not in allowed:
            raise InvalidParameter(name, value, f"one of the known parameters {sorted(allowed)}")
        out[name] = parse_constant(value, name)
    return out


def exact_number(value, name: str = "value") -> sp.Expr:
    """A user-supplied real constant as an exact SymPy number, never via ``sympify`` of a string.

    ``str`` goes through :func:`parse_constant` (``"3.3"`` -> ``33/10``, ``"pi"``, ``"1/6"``);
    ``int`` -> ``Integer``; ``float`` -> the Rational of its shortest decimal repr (``0.1`` ->
    ``1/10``); ``Fraction`` -> ``Rational``; ``mpf`` -> its exact binary value; real SymPy numbers
    pass unchanged.

    Raises
    ------
    InvalidParameter
        Anything else (``bool``, NaN/inf, complex or symbolic values, other types).
    """
    from fractions import Fraction

    import mpmath

    if isinstance(value, bool):
        raise InvalidParameter(name, value, "a real number (int, float, exact string such as '1/6' or 'pi')")
    if isinstance(value, str):
        return parse_constant(value, name)
    if isinstance(value, int):
        return sp.Integer(value)
    if isinstance(value, float):
        if value != value or value in (float("inf"), float("-inf")):
            raise InvalidParameter(name, value, "a finite real number")
        return sp.Rational(repr(value))
    if isinstance(value, Fraction):
        return sp.Rational(value.numerator, value.denominator)
    if isinstance(value, mpmath.mpf):
        if not mpmath.isfinite(value):
            raise InvalidParameter(name, value, "a finite real number")
        sign, man, exp, _bc = value._mpf_  # mpf.man_exp drops the sign: -0.5 -> (1, -1)
        return (-1) ** sign * sp.Integer(man) * sp.Integer(2) ** exp
    if isinstance(value, sp.Basic):
        if value.is_number and value.is_real and value.is_finite:
            return value
        raise InvalidParameter(name, value, "a finite real SymPy number (no free symbols)")
    raise InvalidParameter(name, repr(value), "a real number (int, float, exact string such as '1/6' or 'pi', SymPy number)")


def safe_sympify(value, name: str = "value"):
    """``sympify`` for non-string values only; a string is refused (use :func:`parse_expression`)."""
    if isinstance(value, str):
        raise InvalidExpression(value, f"{name}: strings must be parsed with the whitelist parser, not sympified")
    return sp.sympify(value)
