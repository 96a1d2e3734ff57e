"""symfactor.symbolic: SymPy derivations of the paper's symbolic claims.

Models (Section 2.4), policies (eqs. (44)-(53)), the whitelist expression parser and the
derivations: time-reversal symmetries, the flight-map Jacobian determinant, the characteristic
PDE of globally singular policies, involution conditions (Lemma 2), the body-frame result
(Section 3.4), Appendix B, and their LaTeX export.
"""

from .errors import *  # noqa: F401,F403
from .expressions import parse_constant, parse_expression, parse_params  # noqa: F401
from .models import SlipModel, model_from_cli, slip2d, slip3d  # noqa: F401
from .policy import Policy  # noqa: F401
