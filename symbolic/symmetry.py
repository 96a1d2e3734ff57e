"""Time-reversal symmetries of vector fields (Definition 2, eqs. (7), (8); (14), (18); Theorem 3).

A vector field :math:`f` admits the time-reversal symmetry :math:`G` (an involution,
:math:`G\\circ G = \\mathrm{id}`) when

.. math:: D_xG \\cdot f = -f\\circ G \\qquad (7)

or equivalently :math:`G\\circ f^t = f^{-t}\\circ G` (8).  :func:`check_time_reversal` decides
(7) for any SymPy vector field and any involution (linear: a matrix; nonlinear: a vector of
expressions) and returns a :class:`SymmetryCheck` carrying the simplified residual and, when the
check fails, a concrete rational counterexample point.  Undefined functions (a *generic*
potential) are allowed: the symbolic residual must simplify to zero with the function left
undefined, and it is also evaluated at random rational points after replacing every undefined
function by random concrete polynomials (an independent route guarding against a wrong
simplification).

:func:`diagonal_time_reversals` solves (7) over all ``2**n`` diagonal sign matrices; the
registered derivations return the solution sets for the stance (13) and flight (16) fields
(compared with the paper's (14), (18) by :mod:`symfactor.proofs.findings_symmetry`).
"""

from __future__ import annotations

import functools
import itertools
import random
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import mpmath
import sympy as sp

from .derivation import Derivation, Equation, identity_holds, register
from .errors import InvalidParameter
from .models import (SlipModel, generic_slip, p2_configuration, slip2d, slip3d, slip_of_dof, t, theta, thetad, y, yd,
                     z, zd)
from .zero import simplify_residual

__all__ = [
    "SymmetryCheck",
    "diag_latex",
    "check_time_reversal",
    "check_flow_symmetry",
    "diagonal_time_reversals",
    "generic_p2_potential",
    "generic_stance_model",
    "instantiate_functions",
    "involution_jacobian_det",
]

_U = sp.Function("U")


# ----------------------------------------------------------------------------- helpers
def _undefined_functions(expr) -> set:
    expr = sp.sympify(expr)
    return {f.func for f in expr.atoms(sp.core.function.AppliedUndef)}


def instantiate_functions(expr, seed: int = 7, functions: Mapping | None = None):
    """Replace every undefined function in ``expr`` by a concrete random polynomial.

    Used for the numeric half of an identity check with a *generic* function: a random
    quadratic-plus-cubic polynomial of the function's arity with rational coefficients (seeded,
    reproducible).  ``functions`` may map a function to a :class:`sympy.Lambda` to use instead.

    Returns
    -------
    sympy.Expr or Matrix
        ``expr`` with the functions replaced and derivatives/substitutions evaluated.
    """
    expr = sp.sympify(expr)
    rng = random.Random(seed)
    repl = dict(functions or {})
    for app in sorted(expr.atoms(sp.core.function.AppliedUndef), key=str):
        f = app.func
        if f in repl:
            continue
        n = len(app.args)
        a = sp.symbols(f"a0:{n}", real=True)
        poly = sp.Rational(rng.randint(-9, 9), 7)
        for i in range(n):
            poly += sp.Rational(rng.randint(-9, 9), 5) * a[i]
            poly += sp.Rational(rng.randint(-9, 9), 11) * a[i] ** 3
            for j in range(i, n):
                poly += sp.Rational(rng.randint(-9, 9), 13) * a[i] * a[j]
        repl[f] = sp.Lambda(a, poly)
    out = expr
    for f, lam in repl.items():
        out = out.replace(f, lam)
    return out.doit()


def _as_map(G, state: Sequence[sp.Symbol]) -> sp.Matrix:
    """Column vector ``G(x)`` in the state symbols; ``G`` a square matrix or a column."""
    n = len(state)
    G = sp.Matrix(G)
    X = sp.Matrix(list(state))
    if G.shape == (n, n) and not (G.free_symbols & set(state)):
        return G * X
    if G.shape == (n, 1):
        return G
    if G.shape == (1, n):
        return G.T
    raise InvalidParameter("G", f"shape {G.shape}", f"an {n}x{n} matrix (linear) or an {n}-vector of expressions in {list(state)}")


def _simplify_all(M: sp.Matrix) -> sp.Matrix:
    return M.applyfunc(lambda e: simplify_residual(sp.sympify(e).doit()))


def _rational_point(rng, state, ranges):
    return {s: sp.Rational(rng.randint(int(lo * 1000), int(hi * 1000)), 1000) for s, (lo, hi) in zip(state, ranges)}


def _compiled(M, state):
    """``point -> list of complex`` (or None): ``M`` compiled once by ``lambdify`` to mpmath,
    evaluated at 45 digits (rounding far below the tolerance of :func:`_numeric_zero`); None when
    it cannot be compiled."""
    exprs = list(M)
    if not set().union(*(sp.sympify(e).free_symbols for e in exprs)) <= set(state):
        return None
    try:
        fn = sp.lambdify(list(state), exprs, modules="mpmath")
    except Exception:  # an object lambdify cannot print
        return None

    def value(pt):
        try:
            with mpmath.workdps(45):
                return [complex(mpmath.mpc(v)) for v in fn(*[mpmath.mpf(pt[s].p) / pt[s].q for s in state])]
        except Exception:  # a pole or branch the compiled form does not handle: SymPy decides
            return None

    return value


def _numeric_zero(M: sp.Matrix, state, ranges, *, points=6, seed=2004, tol=1e-25):
    """``(True, None)`` if ``M`` vanishes at random rational points, else ``(False, point)``.

    Each point is evaluated by the compiled form first; a point it does not show to vanish is
    decided (and reported) by SymPy's exact substitution and 30-digit ``N``."""
    M = instantiate_functions(M)
    fast = _compiled(M, tuple(state))
    rng = random.Random(seed)
    for _ in range(points):
        pt = _rational_point(rng, state, ranges)
        if fast is not None:
            quick = fast(pt)
            if quick is not None and all(abs(v) <= tol for v in quick):
                continue
        vals = [sp.N(e.subs(pt), 30) for e in M]
        if any((not v.is_number) or abs(complex(v)) > tol for v in vals):
            return False, (pt, vals)
    return True, None


# ----------------------------------------------------------------------------- result
@dataclass(frozen=True)
class SymmetryCheck:
    """Outcome of the time-reversal check (7) for a vector field and an involution.

    Attributes
    ----------
    holds : bool
        ``D_xG f + f o G == 0`` identically (symbolically *and* at random rational points).
    involution : bool
        ``G o G == id`` identically.
    residual : sympy.Matrix
        The simplified residual ``D_xG(x) f(x) + f(G(x))`` of eq. (7).
    involution_residual : sympy.Matrix
        ``G(G(x)) - x``.
    counterexample : dict or None
        When ``holds`` is False: ``{"point": {symbol name: rational str}, "residual": [decimal
        str, ...]}`` (undefined functions replaced by concrete random polynomials, recorded in
        ``"functions"``).
    """

    holds: bool
    involution: bool
    residual: sp.Matrix
    involution_residual: sp.Matrix
    counterexample: dict | None = None

    def __bool__(self) -> bool:
        return self.holds and self.involution


def check_time_reversal(field, state: Sequence[sp.Symbol], G, *, ranges=None,
                        simplify_failing: bool = True) -> SymmetryCheck:
    """Check eq. (7), :math:`D_xG\\cdot f = -f\\circ G`, and :math:`G\\circ G = \\mathrm{id}`.

    Parameters
    ----------
    field : sympy.Matrix
        The vector field :math:`f(x)` as a column in the symbols ``state``; may contain
        undefined functions (a generic potential).
    state : sequence of Symbol
        Coordinates :math:`x`.
    G : sympy.Matrix
        A linear involution (``n x n`` constant matrix) or a nonlinear map (column of ``n``
        expressions in ``state``).
    ranges : sequence of (lo, hi), optional
        Boxes for the random rational evaluation points (default ``(-0.9, 0.9)``).
    simplify_failing : bool
        ``False``: when a rational point refutes (7), the residual is returned as ``expand`` left
        it, not ``simplify``'d (for a caller that uses only ``holds``; the verdict is the same).

    Returns
    -------
    SymmetryCheck

    References
    ----------
    Definition 2, eq. (7) of the paper.
    """
    state = tuple(state)
    f = sp.Matrix(field)
    if f.shape != (len(state), 1):
        raise InvalidParameter("field", f"shape {f.shape}", f"a column of {len(state)} components")
    ranges = ranges or [(-0.9, 0.9)] * len(state)
    Gx = _as_map(G, state)
    DG = Gx.jacobian(state)
    fG = f.subs(dict(zip(state, Gx)), simultaneous=True)
    num_ok, bad = _numeric_zero(DG * f + fG, state, ranges)
    if num_ok or simplify_failing:
        residual = _simplify_all(DG * f + fG)
    else:  # refuted at a rational point: the exact residual is not needed in its simplest form
        residual = (DG * f + fG).applyfunc(lambda e: sp.expand(sp.sympify(e).doit()))
    GG = Gx.subs(dict(zip(state, Gx)), simultaneous=True)
    inv_res = _simplify_all(GG - sp.Matrix(state))
    inv_ok = all(e == 0 for e in inv_res) and _numeric_zero(GG - sp.Matrix(state), state, ranges)[0]
    sym_ok = all(e == 0 for e in residual)
    counter = None
    if not num_ok:
        pt, vals = bad
        counter = {"point": {str(k): str(v) for k, v in pt.items()},
                   "residual": [sp.sstr(sp.N(v, 20)) for v in vals]}
        if _undefined_functions(f):
            counter["functions"] = {str(fn): "random polynomial (instantiate_functions, seed 7)"
                                    for fn in _undefined_functions(f)}
    return SymmetryCheck(sym_ok and num_ok, inv_ok, residual, inv_res, counter)


def check_flow_symmetry(flow, state: Sequence[sp.Symbol], G, time: sp.Symbol = t, *, ranges=None) -> bool:
    """Check eq. (8), :math:`G\\circ f^t = f^{-t}\\circ G`, for a flow given in closed form.

    Parameters
    ----------
    flow : sympy.Matrix
        :math:`f^t(x)` as a column in ``state`` and ``time``.
    G : sympy.Matrix
        Linear involution or nonlinear map (see :func:`check_time_reversal`).

    Returns
    -------
    bool
        Whether the identity holds (simplification *and* random rational points).
    """
    state = tuple(state)
    Gx = _as_map(G, state)
    lhs = Gx.subs(dict(zip(state, flow)), simultaneous=True)
    rhs = sp.Matrix(flow).subs({**dict(zip(state, Gx)), time: -time}, simultaneous=True)
    return identity_holds(lhs, rhs, list(state) + [time], (ranges or [(-0.9, 0.9)] * len(state)) + [(-2, 2)])


def diagonal_time_reversals(field, state: Sequence[sp.Symbol], *, ranges=None) -> list[tuple[int, ...]]:
    """All diagonal sign matrices :math:`\\mathrm{diag}(s_1..s_n)`, :math:`s_i=\\pm1`, solving (7).

    Every diagonal sign matrix is an involution; each of the ``2**n`` candidates is first
    screened at two random rational points (undefined functions instantiated), and survivors are
    confirmed with :func:`check_time_reversal`.

    Returns
    -------
    list of tuple of int
        The sign vectors ``(s_1, ..., s_n)`` for which (7) holds identically.
    """
    state = tuple(state)
    f = sp.Matrix(field)
    ranges = ranges or [(-0.9, 0.9)] * len(state)
    f_num = sp.lambdify(state, list(instantiate_functions(f)), modules="mpmath")
    rng = random.Random(11)
    pts = [[mpmath.mpf(v.p) / v.q for v in _rational_point(rng, state, ranges).values()] for _ in range(2)]
    found = []
    with mpmath.workdps(30):
        base = [f_num(*p) for p in pts]
        for signs in itertools.product((1, -1), repeat=len(state)):
            bad = False
            for p, fp in zip(pts, base):
                fg = f_num(*[si * v for si, v in zip(signs, p)])
                if any(abs(si * a + b) > mpmath.mpf(10) ** -20 for si, a, b in zip(signs, fp, fg)):
                    bad = True
                    break
            if bad:
                continue
            if check_time_reversal(f, state, sp.diag(*signs), ranges=ranges):
                found.append(signs)
    return found


def involution_jacobian_det(G, state: Sequence[sp.Symbol]):
    """Theorem 3, eqs. (9)-(10): ``(D G(G(x)) D G(x), det D G(x), fixed-point set)``.

    Returns the product matrix of (9) (identity for an involution), the Jacobian determinant as
    a function of ``x`` and SymPy's solution of ``G(x) = x``.
    """
    state = tuple(state)
    Gx = _as_map(G, state)
    DG = Gx.jacobian(state)
    prod = _simplify_all(DG.subs(dict(zip(state, Gx)), simultaneous=True) * DG)
    fixed = sp.solve(list(Gx - sp.Matrix(state)), list(state), dict=True)
    return prod, sp.simplify(DG.det()), fixed


# ----------------------------------------------------------------------------- generic models
def generic_p2_potential(dof: int = 3, U: sp.Function = _U) -> sp.Expr:
    """A generic P2-symmetric potential :math:`V = U(y,z,\\theta) + U(-y,z,-\\theta)`, U undefined.

    Every P2 potential has this form (take ``U = V/2``), so a proof with ``U`` undefined covers
    all of them.
    """
    q, mirrored = p2_configuration(dof)
    return U(*q) + U(*mirrored)


def generic_stance_model(dof: int = 3, V: sp.Expr | None = None) -> SlipModel:
    """A :class:`SlipModel` with a symbolic (possibly undefined-function) potential, unchecked.

    Used to apply the model's own eq. (13) to a generic potential; P1-P3 validation is skipped
    (``check=False``) because validation needs a concrete potential.
    """
    return generic_slip(dof, generic_p2_potential(dof) if V is None else V)


_RANGES3 = [(-0.7, 0.7), (0.5, 1.2), (-0.5, 0.5), (-1, 1), (-1, 1), (-1, 1)]
_RANGES2 = [(-0.7, 0.7), (0.5, 1.2), (-1, 1), (-1, 1)]
#: The sample box of each stance coordinate (``_RANGES3``/``_RANGES2`` by symbol).
_RANGE_OF = dict(zip((y, z, theta, yd, zd, thetad), _RANGES3))


@functools.lru_cache(maxsize=None)
def generic_stance_reversal(dof: int) -> SymmetryCheck:
    """(7) for the stance field (13) with a generic P2 potential and the model's :math:`\\hat G`.

    Computed once per process and shared by the derivations of (14) and (28) (the returned
    check is shared: do not modify its matrices).
    """
    m = generic_stance_model(dof)
    return check_time_reversal(m.stance_field(), m.state, m.G_hat, ranges=[_RANGE_OF[c] for c in m.state])


@functools.lru_cache(maxsize=None)
def flight_time_reversals(dof: int) -> tuple[tuple[int, ...], ...]:
    """:func:`diagonal_time_reversals` of the flight field (16) of the ``dof`` model (computed once
    per process; shared by the derivations of (18) and (8))."""
    m = slip_of_dof(dof)
    return tuple(diagonal_time_reversals(m.flight_field(), m.state))


def diag_latex(signs) -> str:
    """``\\mathrm{diag}(1, -1, ...)`` for a tuple of signs."""
    return r"\mathrm{diag}(" + ", ".join("1" if s > 0 else "-1" for s in signs) + ")"


# ----------------------------------------------------------------------------- derivations
@register("time_reversal_stance")
def derive_stance_symmetry() -> Derivation:
    """Eq. (14): :math:`\\hat G_1` is a time-reversal symmetry of (13) for every P2 potential."""
    steps = []
    proved = True
    gen3 = generic_stance_model(3)
    G3 = slip3d().G_hat
    steps.append("Generic P2 potential $V = U(y,z,\\theta) + U(-y,z,-\\theta)$ with $U$ an undefined "
                 "function; stance field (13) built by the model code.")
    steps.append(Equation(r"\hat f_1", gen3.stance_field(), "(13)"))
    c3 = generic_stance_reversal(3)
    c2 = generic_stance_reversal(2)
    proved &= bool(c3) and bool(c2)
    steps.append(Equation(r"D_x\hat G_1\,\hat f_1 + \hat f_1\circ\hat G_1", c3.residual, "(7)",
                          note="residual with U undefined (3DoF); also zero for 2DoF"))
    # Negative control: break P2 with an odd term in y.
    broken = generic_stance_model(3, V=generic_p2_potential(3) + y * z)
    cb = check_time_reversal(broken.stance_field(), broken.state, G3, ranges=_RANGES3)
    proved &= not cb.holds
    steps.append(Equation(r"\text{residual for } V + yz", cb.residual, "",
                          note="a P2-violating potential: (7) fails (negative control)"))
    # The full diagonal solution set for the stance field with a generic P2 potential.
    sols3 = diagonal_time_reversals(gen3.stance_field(), gen3.state, ranges=_RANGES3)
    steps.append("All diagonal involutions solving (7) for (13) with a generic P2 potential: $"
                 + r",\ ".join(diag_latex(s) for s in sols3) + "$.")
    # P3 is not needed: a P2 potential that does not vanish on zeta = 1.
    p2_only = generic_stance_model(3, V=(y**2 + z**2) * (1 + theta**2) + z)
    p2_suffices = bool(check_time_reversal(p2_only.stance_field(), p2_only.state, G3, ranges=_RANGES3))
    proved &= p2_suffices
    p3_only = generic_stance_model(3, V=(sp.sqrt(y**2 + z**2) - 1) * (1 + y))
    p3_fails = not check_time_reversal(p3_only.stance_field(), p3_only.state, G3, ranges=_RANGES3,
                                       simplify_failing=False).holds
    proved &= p3_fails
    data = {"holds_3dof": bool(c3), "holds_2dof": bool(c2), "holds_broken": bool(cb.holds),
            "G1_diagonal": tuple(int(g) for g in G3.diagonal()), "solutions_3dof": tuple(sols3),
            "p2_suffices": p2_suffices, "p3_fails": p3_fails}
    return Derivation("time_reversal_stance", "Time-reversal symmetry of the stance field",
                      ("(7)", "(13)", "(14)"), tuple(steps), c3.residual, proved, data=data)


@register("time_reversal_flight")
def derive_flight_symmetries() -> Derivation:
    """Eq. (18): all diagonal involutive time reversals of the flight field (16)."""
    m3 = slip3d()
    f3 = m3.flight_field()
    sols3 = list(flight_time_reversals(3))
    sols2 = list(flight_time_reversals(2))
    s = sp.symbols("s1:7", real=True)
    Gs = sp.diag(*s)
    X = sp.Matrix(m3.state)
    cond = Gs * f3 + f3.subs(dict(zip(m3.state, Gs * X)), simultaneous=True)
    steps = [
        Equation(r"\hat f_2", f3, "(16)"),
        "Condition (7) for $G = \\mathrm{diag}(s_1,\\dots,s_6)$, $s_i^2 = 1$:",
        Equation(r"D_xG\,\hat f_2 + \hat f_2\circ G", cond, "(7)"),
        "Hence $s_4 = -s_1$, $s_5 = -1$ (so $s_2 = 1$), $s_6 = -s_3$, with the pairs "
        "$(s_1, s_4)$ and $(s_3, s_6)$ chosen independently. Enumerating all 64 sign matrices:",
        "$" + r",\ ".join(diag_latex(v) for v in sols3) + "$ (3DoF); $"
        + r",\ ".join(diag_latex(v) for v in sols2) + "$ (2DoF).",
    ]
    # the pattern read off the condition (7) above: s4 = -s1, s2 = 1, s5 = -1, s6 = -s3
    pattern = {(a, 1, b, -a, -1, -b) for a in (1, -1) for b in (1, -1)}
    proved = set(sols3) == pattern and set(sols2) == {(1, 1, -1, -1), (-1, 1, 1, -1)}
    return Derivation("time_reversal_flight", "Time-reversal symmetries of the flight field",
                      ("(7)", "(16)", "(18)"), tuple(steps), tuple(sols3), proved)


@register("flight_flow_symmetry")
def derive_flight_flow_symmetry() -> Derivation:
    """Eq. (8) for the closed-form flight flow (17): :math:`\\hat G\\circ f^t = f^{-t}\\circ\\hat G`."""
    steps, ok = [], True
    for m in (slip3d(), slip2d()):
        flow = m.flight_flow()
        ok &= check_flow_symmetry(flow, m.state, m.G_hat)
        for signs in flight_time_reversals(m.dof):
            ok &= check_flow_symmetry(flow, m.state, sp.diag(*signs))
    m = slip3d()
    steps.append(Equation(r"\hat f_2^t(\hat x_0)", m.flight_flow(), "(17)"))
    lhs = m.G_hat * m.flight_flow()
    steps.append(Equation(r"\hat G\circ \hat f_2^t = \hat f_2^{-t}\circ \hat G", lhs, "(8)",
                          note="holds identically for every solution of (7) found above (2DoF and 3DoF)"))
    return Derivation("flight_flow_symmetry", "Flow form (8) of the flight time reversal",
                      ("(8)", "(17)"), tuple(steps), lhs, ok)


@register("involution_jacobian")
def derive_theorem3() -> Derivation:
    """Theorem 3, eqs. (9)-(10), on a nonlinear involution whose Jacobian is not constant."""
    u, v = sp.symbols("u v", real=True)
    G = sp.Matrix([u * sp.exp(2 * v), -v])
    prod, det, fixed = involution_jacobian_det(G, (u, v))
    GG = G.subs({u: G[0], v: G[1]}, simultaneous=True)
    inv = identity_holds(GG, sp.Matrix([u, v]), [u, v])
    det_fix = [sp.simplify(det.subs(p)) for p in fixed]
    ok = inv and prod == sp.eye(2) and all(d**2 == 1 for d in det_fix) and sp.simplify(det**2 - 1) != 0
    steps = [
        "Example: $G(u, v) = (u e^{2v}, -v)$, an involution conjugate to $\\mathrm{diag}(1,-1)$.",
        Equation(r"D_xG(G(x))\,D_xG(x)", prod, "(9)"),
        Equation(r"\det D_xG(x)", det, "", note="not of modulus one away from the fixed set"),
        Equation(r"\mathrm{Fix}\,G", sp.Matrix([[sp.Symbol('u'), 0]]), ""),
        Equation(r"\det{}^2 D_xG(\bar x)", sp.Integer(1), "(10)"),
    ]
    return Derivation("involution_jacobian", "Involutions preserve volume at their fixed points",
                      ("Theorem 3", "(9)", "(10)"), tuple(steps), det, ok)
