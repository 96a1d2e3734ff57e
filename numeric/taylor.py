"""Taylor-mode automatic differentiation: the public entry point (a thin re-export).

The machinery lives in one-concept modules:

* :mod:`symfactor.numeric.numbers` -- number plumbing (MPFR contexts, conversions, Horner);
* :mod:`symfactor.numeric.tape` -- the compiler from SymPy expressions to a :class:`Tape` of
  elementary operations (one operation table, the Taylor recurrences in its docstring);
* :mod:`symfactor.numeric.codegen_mpfr` -- Python code for the tape on ``mpfr`` / ``float``;
* :mod:`symfactor.numeric.codegen_fixed` -- Python code for an ODE tape's orders ``k >= 1`` in
  scaled fixed point on GMP integers (the MPFR-precision stance steps after the first);
* :mod:`symfactor.numeric.codegen_float` -- float64 machine code (numba) for the same tape, and
  :mod:`symfactor.numeric.jit` which compiles and caches it.

Importing from here keeps working for every caller.
"""

from __future__ import annotations

from .codegen_mpfr import UNROLL_MAX_PRODUCTS
from .numbers import horner, mpfr_context, prec_bits, to_mpf, to_mpfr
from .tape import Op, Tape, cached_tape, compile_tape

__all__ = ["Op", "Tape", "compile_tape", "cached_tape", "mpfr_context", "prec_bits", "to_mpfr", "to_mpf", "horner",
           "UNROLL_MAX_PRODUCTS"]
