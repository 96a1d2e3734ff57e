"""A sweep through a real dask cluster: ``dask scheduler`` and two ``dask worker`` processes on
localhost; one worker is killed (SIGKILL) in the middle of a chunk, which alone is recomputed."""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import sympy as sp

from symfactor.numeric.sweep import MARKERS, SweepSpec, _chunk_slices, _solve_block, chunk_ids, open_atlas, run_sweep
from symfactor.symbolic.models import slip2d
from symfactor.symbolic.policy import rhex

#: The ``dask`` command line of the declared dependency dask[distributed], run through this
#: interpreter (no PATH lookup, no skip: a missing install fails the test).
DASK = [sys.executable, "-m", "dask"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def cluster(tmp_path):
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    procs = []
    logs = []

    def start(*args):
        log = open(tmp_path / f"dask-{len(procs)}.log", "wb")
        logs.append(log)
        procs.append(subprocess.Popen([*DASK, *args], stdout=log, stderr=subprocess.STDOUT, cwd=tmp_path))

    try:
        start("scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard")
        for _ in range(2):
            start("worker", addr, "--nthreads", "1", "--nworkers", "1", "--no-dashboard", "--death-timeout", "60",
                  "--local-directory", str(tmp_path / "scratch"))
        from dask.distributed import Client

        deadline = time.monotonic() + 60
        client = None
        while client is None:
            try:
                client = Client(addr, timeout="5s")
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        client.wait_for_workers(2, timeout=90)
        yield client
        client.shutdown()  # scheduler and workers exit
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=3)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)
        for log in logs:
            log.close()


def test_sweep_on_a_real_cluster_survives_a_killed_worker(tmp_path, cluster):
    out = tmp_path / "atlas"
    # 3 chunks of 2 grid points (each chunk ~0.5 s: a window wide enough to kill a worker inside it)
    spec = SweepSpec.build(slip2d(), rhex(None, None, sp.pi), ["k=0.75:1.25:3", "omega=13:15:2"], chunks=(1, 2),
                           out=str(out))
    workers = set(cluster.run(os.getpid).values())
    assert len(workers) == 2
    result, error = {}, []

    def run():
        try:
            result.update(run_sweep(spec, client=cluster))
        except Exception as exc:  # reported by the assertion below
            error.append(exc)

    th = threading.Thread(target=run)
    th.start()
    markers = out / MARKERS
    victim = None
    deadline = time.monotonic() + 120
    while victim is None and time.monotonic() < deadline and th.is_alive():
        if markers.exists():
            for p in markers.iterdir():
                m = re.fullmatch(r"(\d+_\d+)\.started\.(\d+)", p.name)
                if m and not (markers / f"{m.group(1)}.json").exists():
                    victim = (m.group(1), int(m.group(2)))
                    break
        time.sleep(0.02)
    assert victim is not None, "no chunk was seen in progress"
    chunk, pid = victim
    assert pid in workers and pid != os.getpid()
    os.kill(pid, signal.SIGKILL)  # a dask worker process this test started (via its nanny)
    th.join(timeout=180)
    assert not th.is_alive() and not error, error
    assert result["computed"] + result["skipped"] == 3
    starts = {c: sorted(p.name for p in markers.iterdir() if re.fullmatch(rf"{c}\.started\.\d+", p.name)) for c in
              ("_".join(map(str, cid)) for cid in chunk_ids(spec))}
    assert len(starts[chunk]) == 2, starts  # the killed chunk was computed again, on another process
    assert all(len(v) == 1 for c, v in starts.items() if c != chunk), starts  # no other chunk was redone
    assert all((markers / f"{c}.json").exists() for c in starts)
    ds = open_atlas(out).load()
    assert np.all(ds["n_fixed_points"].values >= 3)
    cid = tuple(int(v) for v in chunk.split("_"))
    blk, _ = _solve_block(spec, _chunk_slices(spec, cid))
    sl = _chunk_slices(spec, cid)
    np.testing.assert_allclose(ds["x"].values[sl], blk["x"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ds["eigenvalues"].values[sl], blk["eigenvalues"], rtol=1e-12, atol=1e-12)
