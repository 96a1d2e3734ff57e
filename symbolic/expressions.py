"""Whitelist parser for user expressions (policies, potentials, parameter values).

Expressions are parsed with :mod:`ast` and translated node by node into SymPy; nothing is
ever passed to ``eval``, ``sympify`` or ``parse_expr``.  Allowed are numbers, the names the
caller declares, ``pi`` and ``E``, the operators ``+ - * / ** ^`` (``^`` means power), unary
signs, parentheses and calls of the functions in :data:`FUNCTIONS`.  Anything else (attribute
access, subscripts, lambdas, comprehensions, keyword arguments, strings, ``__import__``...) is
refused with :class:`~symfactor.symbolic.errors.InvalidExpression`.

Decimal literals are kept exact: ``3.3`` becomes ``33/10``.
"""

from __future__ import annotations

import ast
from collections.abc import Mapping

import sympy as sp

from .errors import InvalidExpression, InvalidParameter

__all__ = ["FUNCTIONS", "CONSTANTS", "parse_expression", "parse_constant", "parse_params", "exact_number",
           "safe_sympify"]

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

_MAX_LENGTH = 2000
_MAX_POWER = 64


def _number(value, text: str) -> sp.Expr:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidExpression(text, f"literal {value!r} is not a number")
    if isinstance(value, int):
        if abs(value) > 10**300:
            raise InvalidExpression(text, f"integer literal with {len(str(value))} digits is too large")
        return sp.Integer(value)
    if value != value or value in (float("inf"), float("-inf")):
        raise InvalidExpression(text, f"literal {value!r} is not a finite number")
    return sp.Rational(repr(value))  # exact decimal: 3.3 -> 33/10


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
        If the text is not a valid expression of the whitelisted language.

    Examples
    --------
    >>> import sympy as sp
    >>> t = sp.Symbol("t")
    >>> parse_expression("2*t^2 + sin(pi/2)", {"t": t})
    2*t**2 + 1
    """
    if not isinstance(text, str):
        raise InvalidExpression(repr(text), f"{what} must be a string, got {type(text).__name__}")
    if len(text) > _MAX_LENGTH:
        raise InvalidExpression(text[:40] + "...", f"{what} longer than {_MAX_LENGTH} characters")
    names: dict[str, sp.Expr] = dict(CONSTANTS)
    names.update(variables or {})
    names.update(params or {})
    try:
        tree = ast.parse(text.strip().replace("^", "**"), mode="eval")
    except SyntaxError as exc:
        raise InvalidExpression(text, f"syntax error in {what} ({exc.msg})") from None

    def visit(node: ast.AST) -> sp.Expr:
        if isinstance(node, ast.Expression):
            return visit(node.body)
        if isinstance(node, ast.Constant):
            return _number(node.value, text)
        if isinstance(node, ast.Name):
            if node.id not in names:
                allowed = ", ".join(sorted(set(names) | set(FUNCTIONS)))
                raise InvalidExpression(text, f"unknown name {node.id!r}; allowed: {allowed}")
            return names[node.id]
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.UAdd, ast.USub)):
            operand = visit(node.operand)
            return operand if isinstance(node.op, ast.UAdd) else -operand
        if isinstance(node, ast.BinOp):
            left, right = visit(node.left), visit(node.right)
            if isinstance(node.op, ast.Add):
                return left + right
            if isinstance(node.op, ast.Sub):
                return left - right
            if isinstance(node.op, ast.Mult):
                return left * right
            if isinstance(node.op, ast.Div):
                if right == 0:
                    raise InvalidExpression(text, "division by zero")
                return left / right
            if isinstance(node.op, ast.Pow):
                if right.is_number and right.is_real and abs(right) > _MAX_POWER:
                    raise InvalidExpression(text, f"exponent {right} exceeds {_MAX_POWER}")
                return left**right
            raise InvalidExpression(text, f"operator {type(node.op).__name__} is not allowed")
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
                fname = node.func.id if isinstance(node.func, ast.Name) else ast.dump(node.func)[:30]
                raise InvalidExpression(
                    text, f"call of {fname!r} is not allowed; allowed: {', '.join(FUNCTIONS)}"
                )
            if node.keywords or len(node.args) != 1:
                raise InvalidExpression(text, f"{node.func.id}() takes exactly one argument")
            return FUNCTIONS[node.func.id](visit(node.args[0]))
        raise InvalidExpression(text, f"{type(node).__name__} is not allowed in the {what}")

    expr = visit(tree)
    if not isinstance(expr, sp.Expr):
        raise InvalidExpression(text, f"{what} is not a scalar expression")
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
        if "=" not in item:
            raise InvalidParameter("--param", item, "NAME=VALUE, e.g. k=1/6")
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
