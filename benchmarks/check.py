"""Benchmark: the whole ``symfactor check`` at dps 30 and 50 (target: under 60 s at dps 30).

Each precision runs in a fresh process (no shared cache between them), exactly as a user runs
``symfactor check --dps N``; the wall time of the process and the checker's own ``elapsed_s``
are printed, with the verdict summary and the ratio to the 60 s target.

    python3 benchmarks/check.py [--dps 30 50] [--json]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time

TARGET_S = 60.0


def run(dps: int) -> dict:
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "symfactor.proofs.cli", "check", "--dps", str(dps), "--json",
                               "--out", out], capture_output=True, text=True)
        wall = time.perf_counter() - start
    if proc.returncode not in (0, 1):
        raise SystemExit(f"symfactor check --dps {dps} exited {proc.returncode}: {proc.stderr[-2000:]}")
    rep = json.loads(proc.stdout)
    return {"dps": dps, "wall_s": round(wall, 2), "elapsed_s": rep["elapsed_s"], "claims": len(rep["claims"]),
            "summary": rep["summary"], "exit_status": proc.returncode, "target_ratio": round(wall / TARGET_S, 3)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dps", type=int, nargs="+", default=[30, 50])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    runs = [run(d) for d in args.dps]
    if args.json:
        print(json.dumps({"target_s": TARGET_S, "runs": runs}, indent=2))
        return 0
    print(f"{'dps':>4} {'wall s':>8} {'checker s':>10} {'claims':>7} {'/ 60 s':>7}  summary")
    for r in runs:
        print(f"{r['dps']:>4} {r['wall_s']:>8.2f} {r['elapsed_s']:>10.2f} {r['claims']:>7} {r['target_ratio']:>7.2f}  "
              f"{r['summary']} exit {r['exit_status']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
