"""symfactor.numeric: arbitrary-precision hybrid return maps of SLIP models.

Taylor-series stance integration on MPFR numbers with exact event location, variational
equations, closed-form flight with touchdown by root finding, the factored return map
R = R2 o R1 (eq. (24)), symmetric fixed points by Newton, orbits, and a double-precision path.
"""

# ``symfactor.numeric.sweep(model, policy, grid, ...)`` is the atlas function (issue 11); its module
# stays importable as ``from symfactor.numeric.sweep import ...`` (found in sys.modules).
from .sweep import sweep  # noqa: E402,F401
