"""Models: one file each.

``slip`` holds the 2DoF and 3DoF SLIP of Section 2.4 (:class:`SlipModel`, :func:`slip2d`,
:func:`slip3d`).  Everything public is re-exported here, so
``from symfactor.symbolic.models import slip2d`` keeps working.
"""

from .slip import *  # noqa: F401,F403
from .slip import __all__ as _slip_all
from .slip import _is_zero, _random_rational  # noqa: F401  (shared helpers used by symbolic modules)

__all__ = list(_slip_all)
