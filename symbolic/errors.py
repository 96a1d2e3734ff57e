"""Exceptions of symfactor.

One root, :class:`SymfactorError`, carrying data; subclasses also inherit the built-in
exception a caller would expect (``ValueError`` for bad input, ``ArithmeticError`` for a
computation that does not converge), so ``except ValueError`` keeps working.

Every message names the parameter, what was received, what was expected and, where there is
one, a way out.  The command-line interface turns any :class:`SymfactorError` into one line on
stderr and exit status 2.
"""

from __future__ import annotations

__all__ = [
    "SymfactorError",
    "InvalidExpression",
    "InvalidParameter",
    "InvalidModel",
    "InvalidPolicy",
    "InvalidState",
    "EnergyTooLow",
    "NoLiftoff",
    "NoTouchdown",
    "NoConvergence",
    "TimeLimitExceeded",
    "NotApplicable",
    "NotReal",
]


class SymfactorError(Exception):
    """Root of all symfactor errors."""


class InvalidExpression(SymfactorError, ValueError):
    """A user expression is malformed, unsafe, or uses names outside the whitelist."""

    def __init__(self, text: str, reason: str):
        self.text = text
        self.reason = reason
        super().__init__(f"invalid expression {text!r}: {reason}")


class InvalidParameter(SymfactorError, ValueError):
    """A named parameter has a value outside what is expected."""

    def __init__(self, name: str, received, expected: str):
        self.name = name
        self.received = received
        self.expected = expected
        super().__init__(f"parameter {name!r}: received {received!r}, expected {expected}")


class InvalidModel(SymfactorError, ValueError):
    """A model violates one of the modelling assumptions P1-P3 (Section 2.4.1)."""

    def __init__(self, condition: str, detail: str):
        self.condition = condition
        self.detail = detail
        super().__init__(f"model violates {condition}: {detail}")


class InvalidPolicy(SymfactorError, ValueError):
    """A leg-angle policy phi(t, x0) is not usable (bad variables, toe below ground...)."""


class InvalidState(SymfactorError, ValueError):
    """A state is outside the domain of a map (e.g. off the Poincare section)."""


class EnergyTooLow(InvalidState):
    """The total energy E0 is too low for the given state: ydot^2 would be negative."""

    def __init__(self, E0, state, ydot_squared):
        self.E0 = E0
        self.state = state
        self.ydot_squared = ydot_squared
        super().__init__(
            f"energy E0={E0} too low for the touchdown state {state}: "
            f"ydot^2 = 2(E0 - z - V) - zdot^2 - I*thetadot^2 = {ydot_squared} < 0; "
            "raise E0 or choose a lower or slower state"
        )


class NoLiftoff(SymfactorError, ArithmeticError):
    """The stance phase did not end (leg length did not return to 1) within ``t_max``."""

    def __init__(self, t_max, last_state, reason: str = ""):
        self.t_max = t_max
        self.last_state = last_state
        msg = f"no liftoff within t_max={t_max}: the leg did not return to rest length"
        if reason:
            msg += f" ({reason})"
        msg += f"; last state {last_state}"
        super().__init__(msg)


class NoTouchdown(SymfactorError, ArithmeticError):
    """The leg of a flight-phase policy never reaches the ground (or starts below it)."""

    def __init__(self, detail: str, t_max=None, state=None):
        self.t_max = t_max
        self.state = state
        super().__init__(detail)


class NoConvergence(SymfactorError, ArithmeticError):
    """An iterative method (Newton, root finder) did not reach its tolerance."""

    def __init__(self, what: str, residual, tol, iterations: int | None = None, hint: str = ""):
        self.what = what
        self.residual = residual
        self.tol = tol
        self.iterations = iterations
        msg = f"{what} did not converge: residual {residual} > tolerance {tol}"
        if iterations is not None:
            msg += f" after {iterations} iterations"
        msg += "; " + (hint or "try another starting point")
        super().__init__(msg)


class TimeLimitExceeded(SymfactorError, TimeoutError):
    """A computation ran past the time limit the caller set (e.g. ``derive --time-limit``)."""

    def __init__(self, what: str, seconds: float, option: str = "--time-limit"):
        self.what = what
        self.seconds = seconds
        self.option = option
        super().__init__(f"{what} did not finish within {seconds:g} s ({option}); expected a policy SymPy can "
                         f"differentiate and simplify within the limit: simplify it, or raise {option}")


class NotApplicable(SymfactorError, ValueError):
    """A computation the model's structure does not allow (e.g. a flight-map derivation for a model
    without a closed-form flight flow); the message says why in one line."""

    def __init__(self, model: str, reason: str):
        self.model = model
        self.reason = reason
        super().__init__(f"model {model!r} {reason}")


class NotReal(SymfactorError, ValueError):
    """A function of time that must be real (a guard, a threshold) is complex at an instant, e.g.
    ``acos`` of a number beyond ``[-1, 1]`` (raised by the first-root service, numeric/first_root.py)."""

    def __init__(self, t, value):
        self.t = t
        self.value = value
        super().__init__(f"h(t) is not real at t={t}: received {value}, expected a real value on the whole "
                         "search window")
