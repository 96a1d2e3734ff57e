"""float64 form of a Taylor tape: its operation table as integer and float arrays for numba.

Reads the same operation table as :mod:`.codegen_mpfr` (:data:`symfactor.numeric.tape.OP_KINDS`,
the recurrences listed in :mod:`symfactor.numeric.tape`) and encodes it as data for the compiled
float64 evaluator :func:`symfactor.numeric.float_stance.series` (a loop over the table with the
same recurrences on IEEE doubles).  One machine-code evaluator then serves every tape, so a new
model costs no numba compilation (per-model generated code took 6-30 s of LLVM time per fresh
process and per model here; the evaluator is compiled once per machine and cached, see
:mod:`.jit`).

A :class:`FloatTape` holds, per operation, the row ``(kind, out, a, b, const, param)`` (``-1``
where unused), the constants as the doubles nearest to the exact SymPy values, and the output
and auxiliary node indices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from .tape import OP_KINDS

__all__ = ["FloatTape", "encode", "KIND_CODES"]

#: Integer code of each operation kind (its position in the shared table).
KIND_CODES = {k: i for i, k in enumerate(OP_KINDS)}


@dataclass(frozen=True)
class FloatTape:
    """A tape as arrays: ``ops`` (int64, shape (n_ops, 6)), ``K`` (float64), ``outputs``, ``aux``."""

    ops: np.ndarray
    K: np.ndarray
    outputs: np.ndarray
    aux: np.ndarray
    n_inputs: int
    n_nodes: int
    mode: str


def encode(tape) -> FloatTape:
    """The :class:`FloatTape` of ``tape`` (any mode)."""
    rows = []
    for op in tape.ops:
        a = op.args[0] if op.args else -1
        b = op.args[1] if len(op.args) > 1 else -1
        rows.append((KIND_CODES[op.kind], op.out, a, b, -1 if op.const is None else op.const,
                     int(op.param) if isinstance(op.param, int) else 0))
    ops = np.array(rows, dtype=np.int64).reshape(len(rows), 6)
    K = np.array([float(sp.N(c, 30)) for c in tape.constants] or [0.0], dtype=np.float64)
    for arr in (ops, K):
        arr.setflags(write=False)
    return FloatTape(ops=ops, K=K, outputs=np.array(tape.outputs, dtype=np.int64),
                     aux=np.array(tape.aux, dtype=np.int64), n_inputs=len(tape.inputs), n_nodes=tape.n_nodes,
                     mode=tape.mode)
