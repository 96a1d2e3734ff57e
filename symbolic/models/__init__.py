"""Models: one file each, and the registry of built-in models.

``slip`` holds the 2DoF and 3DoF SLIP of Section 2.4 (:class:`SlipModel`, :func:`slip2d`,
:func:`slip3d`); ``hybrid`` the model protocol (:class:`HybridModel`); ``lls`` the Lateral Leg
Spring; ``oscillator`` the threshold oscillator of Section 2; ``model_file`` user model files
(TOML or Python); ``slip_view`` the HybridModel view of a SlipModel.  Everything public of
``slip`` is re-exported here, so ``from symfactor.symbolic.models import slip2d`` keeps working.
"""

from .slip import *  # noqa: F401,F403
from .slip import __all__ as _slip_all
from .slip import _is_zero, _random_rational  # noqa: F401  (shared helpers used by symbolic modules)

__all__ = list(_slip_all) + ["builtin_models", "builtin_model", "BUILTIN_NAMES"]

#: Names of the built-in models (``--model NAME``).
BUILTIN_NAMES = ("slip2d", "slip3d", "lls", "oscillator")


def builtin_model(name: str, **values):
    """The built-in model ``name`` as a HybridModel (SLIP models as their descriptive view)."""
    from ..errors import InvalidParameter

    if name in ("slip2d", "slip3d"):
        from .slip_view import slip_hybrid_view

        return slip_hybrid_view((slip2d if name == "slip2d" else slip3d)(params=values or None))
    if name == "lls":
        from .lls import lls

        return lls(**values)
    if name == "oscillator":
        from .oscillator import threshold_oscillator

        return threshold_oscillator(**values)
    raise InvalidParameter("--model", name, f"one of {list(BUILTIN_NAMES)} or a model file PATH (.toml or .py)")


def builtin_models() -> dict:
    """``{name: HybridModel}`` for every built-in model (defaults)."""
    return {name: builtin_model(name) for name in BUILTIN_NAMES}
