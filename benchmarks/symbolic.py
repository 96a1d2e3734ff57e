"""Benchmark: time of every registered symbolic derivation (target: all together < 20 s).

Run ``python3 benchmarks/symbolic.py``.  Each derivation is run once in a fresh process state
(the registry caches results, so this script times the first, real run); module import time
(SymPy itself) is reported separately.  Prints per-derivation seconds, the total and the ratio
to the 20 s target.
"""

from __future__ import annotations

import importlib
import time

TARGET_SECONDS = 20.0


def main() -> int:
    start = time.perf_counter()
    from symfactor.symbolic import derivation

    for mod in derivation.DERIVATION_MODULES:
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name != mod:
                raise
            print(f"(module {mod} not present)")
    imported = time.perf_counter() - start
    print(f"{'derivation':32s} {'seconds':>8s}  proved")
    total = 0.0
    for key in list(derivation._REGISTRY):
        t0 = time.perf_counter()
        d = derivation.get(key)
        dt = time.perf_counter() - t0
        total += dt
        print(f"{key:32s} {dt:8.2f}  {d.proved}")
    print(f"{'import (sympy + modules)':32s} {imported:8.2f}")
    print(f"{'total (derivations)':32s} {total:8.2f}  target {TARGET_SECONDS:.0f} s, ratio {total / TARGET_SECONDS:.2f}")
    return 0 if total < TARGET_SECONDS else 1


if __name__ == "__main__":
    raise SystemExit(main())
