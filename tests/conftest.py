"""Shared test configuration: precision hygiene, Hypothesis profiles, an in-process dask client."""

import os

import mpmath
import pytest
from hypothesis import HealthCheck, settings

settings.register_profile("default", max_examples=25, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("ci", max_examples=15, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else "default")


@pytest.fixture(autouse=True)
def _mpmath_precision_is_restored():
    """Every test starts at mpmath's, python-flint's and gmpy2's precisions and must leave them there."""
    import flint
    import gmpy2

    mpmath.mp.dps = 15
    flint_prec = flint.ctx.prec
    gmpy2_prec = gmpy2.get_context().precision
    yield
    leaked = mpmath.mp.dps
    mpmath.mp.dps = 15
    leaked_flint, flint.ctx.prec = flint.ctx.prec, flint_prec
    leaked_gmpy2 = gmpy2.get_context().precision
    gmpy2.get_context().precision = gmpy2_prec
    assert leaked == 15, f"test leaked mpmath precision mp.dps={leaked}"
    assert leaked_flint == flint_prec, f"test leaked python-flint precision ctx.prec={leaked_flint} (was {flint_prec})"
    assert leaked_gmpy2 == gmpy2_prec, f"test leaked gmpy2 context precision={leaked_gmpy2} (was {gmpy2_prec})"


@pytest.fixture(scope="module")
def client():
    """An in-process one-worker dask cluster (the atlas sweeps' scheduler), per test module."""
    from dask.distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None,
                           silence_logs=40)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()
