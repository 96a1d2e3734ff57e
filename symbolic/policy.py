"""Leg-angle policies phi(t, x0) (eq. (19)) and the paper's catalogue (44)-(49), (52), (53).

A policy is the inertial leg angle as a function of the time since liftoff ``t`` and of the
liftoff state ``x0 = (z0, theta0, zd0, thetad0)`` (``(z0, zd0)`` for 2DoF).  The toe touches
the ground when ``h2 = z(t) - cos(phi(t, x0)) = 0`` (eq. (19)).

Policies that the paper defines only after apex (eqs. (44), (46), (47): ``: t > t_A``) carry
``active_after="apex"``: before the apex time ``t_A = zd0`` the toe is held clear of the ground.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import sympy as sp

from .errors import InvalidParameter, InvalidPolicy
from .expressions import exact_number, parse_expression, safe_sympify
from .models import t, theta0, thetad0, z0, zd0

__all__ = [
    "Policy",
    "POLICY_VARIABLES",
    "constant_angle",
    "raibert",
    "leg_retraction",
    "apex_clock",
    "rhex",
    "body_constant",
    "rhex_family",
    "alpha",
]

#: Names a policy expression may use, and their symbols.
POLICY_VARIABLES: Mapping[str, sp.Symbol] = MappingProxyType(
    {"t": t, "z0": z0, "zd0": zd0, "theta0": theta0, "thetad0": thetad0}
)
#: An arbitrary analytic function of time (eqs. (47), (53)).
alpha = sp.Function("alpha", real=True)

_ACTIVE = ("liftoff", "apex")


@dataclass(frozen=True)
class Policy:
    """A leg-angle policy :math:`\\phi(t, x_0)`.

    Parameters
    ----------
    expr : sympy.Expr
        The angle, in ``t, z0, zd0, theta0, thetad0`` and parameter symbols.
    params : mapping of str to sympy.Expr
        Exact values of the parameters appearing in ``expr`` (may be partial: unbound
        parameters stay symbolic for derivations).
    active_after : {"liftoff", "apex"}
        Instant from which the formula holds; before ``"apex"`` (``t < zd0``) the toe is held
        clear of the ground, as the paper assumes for (44), (46), (47).
    name : str
        Label, e.g. ``"(49) RHex-like"``.
    """

    expr: sp.Expr
    params: Mapping[str, sp.Expr] = field(default_factory=dict)
    active_after: str = "liftoff"
    name: str = ""

    def __post_init__(self):
        if self.active_after not in _ACTIVE:
            raise InvalidParameter("active_after", self.active_after, "'liftoff' or 'apex'")
        object.__setattr__(self, "expr", safe_sympify(self.expr, "Policy.expr"))
        object.__setattr__(self, "params", MappingProxyType({k: exact_number(v, k) for k, v in self.params.items()}))

    @classmethod
    def from_string(cls, text: str, params: Mapping[str, sp.Expr] | None = None,
                    active_after: str = "liftoff", name: str = "") -> "Policy":
        """Parse a policy expression with the whitelist parser.

        Names other than the policy variables, ``pi`` and ``E`` must be given in ``params``
        (CLI ``--param NAME=VALUE``); ``E0`` may be left for the model to supply.

        Raises
        ------
        InvalidExpression
            For unsafe or malformed text or unknown names.
        """
        params = dict(params or {})
        symbols = {k: sp.Symbol(k, real=True) for k in params}
        symbols.setdefault("E0", sp.Symbol("E0", real=True))
        expr = parse_expression(text, {**POLICY_VARIABLES, **symbols}, what="policy")
        return cls(expr, params, active_after, name or text)

    # ------------------------------------------------------------------
    @property
    def parameter_symbols(self) -> set[sp.Symbol]:
        """Free symbols of ``expr`` that are not policy variables."""
        return {s for s in self.expr.free_symbols if s not in set(POLICY_VARIABLES.values())}

    def bound(self, model=None, variables=()) -> sp.Expr:
        """``expr`` with parameter values (and the model's ``E0``) substituted.

        ``variables``: further symbols that are variables, not parameters (the start state of a
        phase of a :class:`~symfactor.symbolic.models.hybrid.HybridModel` other than the SLIP's,
        e.g. ``q0`` for a state ``q``); they stay in the result.

        Raises
        ------
        InvalidPolicy
            If a parameter has no value, or a 3DoF variable is used with a 2DoF model.
        """
        values = dict(self.params)
        if model is not None:
            values.setdefault("E0", model.E0)
        free = set(variables)
        subs = {s: values[s.name] for s in self.parameter_symbols if s.name in values and s not in free}
        expr = self.expr.subs(subs)
        missing = sorted(s.name for s in expr.free_symbols if s not in set(POLICY_VARIABLES.values()) | free)
        if missing:
            raise InvalidPolicy(
                f"policy {self.name or self.expr}: no value for parameter(s) {missing}; "
                "give them with --param NAME=VALUE"
            )
        absent = set() if model is None else set(POLICY_VARIABLES.values()) - {t, *model.liftoff}
        if expr.free_symbols & absent:
            raise InvalidPolicy(f"policy {self.name or self.expr} uses {'/'.join(sorted(map(str, absent)))} but the "
                                f"{model.dof}DoF model has no pitch")
        return expr

    def with_params(self, **values) -> "Policy":
        """A copy with some parameter values replaced or added."""
        p = dict(self.params)
        p.update({k: exact_number(v, k) for k, v in values.items()})
        return Policy(self.expr, p, self.active_after, self.name)

    def __repr__(self) -> str:
        p = ", ".join(f"{k}={v}" for k, v in self.params.items())
        return f"Policy({self.name!r}: phi = {sp.sstr(self.expr)}; {p}; active after {self.active_after})"


def _sym(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


def _params(**kw) -> dict:
    return {k: exact_number(v, k) for k, v in kw.items() if v is not None}


# ---------------------------------------------------------------------------- catalogue
def constant_angle(beta=None) -> Policy:
    """Eq. (44): ``phi = 2 pi - beta`` for ``t > t_A`` (constant touchdown angle)."""
    return Policy(2 * sp.pi - _sym("beta"), _params(beta=beta), "apex", "(44) constant touchdown angle")


def raibert(t_s=None, k_y=None, yd_star=None) -> Policy:
    """Eq. (45) with ``ydot0 = sqrt(2 (E0 - z_A))``, ``z_A = z0 + zd0^2 / 2``.

    ``phi = 2 pi - asin(ydot0 t_s / 2 + k_y (ydot0 - ydot*))``.
    """
    z_A = z0 + zd0**2 / 2
    yd0 = sp.sqrt(2 * (_sym("E0") - z_A))
    expr = 2 * sp.pi - sp.asin(yd0 * _sym("t_s") / 2 + _sym("k_y") * (yd0 - _sym("yd_star")))
    return Policy(expr, _params(t_s=t_s, k_y=k_y, yd_star=yd_star), "liftoff", "(45) Raibert")


def leg_retraction(alpha_A=None, omega=None) -> Policy:
    """Eq. (46): ``phi = alpha_A + omega (t - t_A)`` for ``t > t_A``, ``t_A = zd0``."""
    expr = _sym("alpha_A") + _sym("omega") * (t - zd0)
    return Policy(expr, _params(alpha_A=alpha_A, omega=omega), "apex", "(46) leg retraction")


def apex_clock(profile: sp.Expr | None = None) -> Policy:
    """Eq. (47): ``phi = alpha(t - t_A)`` for ``t > t_A`` with a profile fixed over strides.

    Without ``profile`` the undefined function :data:`alpha` is used (symbolic work); a concrete
    profile is an expression in ``t`` that is evaluated at ``t - zd0``.
    """
    expr = alpha(t - zd0) if profile is None else sp.sympify(profile).subs(t, t - zd0)
    return Policy(expr, {}, "apex", "(47) two-step deadbeat")


def rhex(omega=None, k=None, alpha_A=None) -> Policy:
    """Eq. (49): ``phi = omega t + k acos(z0) + alpha_A`` (RHex-like clock, 2DoF)."""
    expr = _sym("omega") * t + _sym("k") * sp.acos(z0) + _sym("alpha_A")
    return Policy(expr, _params(omega=omega, k=k, alpha_A=alpha_A), "liftoff", "(49) RHex-like")


def body_constant(beta=None) -> Policy:
    """Eq. (52): ``phi = 2 pi - beta - theta(t)`` with ``theta(t) = theta0 + thetad0 t`` (3DoF)."""
    expr = 2 * sp.pi - _sym("beta") - (theta0 + thetad0 * t)
    return Policy(expr, _params(beta=beta), "liftoff", "(52) body-frame constant angle")


def rhex_family(k=None, profile: sp.Expr | None = None) -> Policy:
    """Eq. (53): ``phi = alpha(t) + k (acos(z0) + theta0) - theta0 - thetad0 t`` (3DoF)."""
    a = alpha(t) if profile is None else sp.sympify(profile)
    expr = a + _sym("k") * (sp.acos(z0) + theta0) - theta0 - thetad0 * t
    return Policy(expr, _params(k=k), "liftoff", "(53) RHex-like family")
