"""HybridModels pickle by value, so an atlas of a model built in Python runs on dask workers.

Round trips (pickle) give equal models (every component class) with the same fixed point; an
atlas of a model written here through the public API runs on a real 2-worker LocalCluster and is
compared with the closed form of its return map (a matrix exponential, ``mpmath.expm``).
"""

import json
import os
import pickle
import re
from pathlib import Path

import mpmath
import numpy as np
import pytest
import sympy as sp

from symfactor.numeric.hybrid_fixed_point import fixed_points
from symfactor.numeric.sweep import HybridSweepSpec, sweep
from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models import builtin_model
from symfactor.symbolic.models.hybrid import (Guard, HybridModel, Parameter, Phase, Reversor, Section, Transition,
                                              real_symbols)

q, p, s, qs, ps = real_symbols(["q", "p", "s", "qs", "ps"])
c, T, kick = real_symbols(["c", "T", "kick"])


def kicked_oscillator(field_p=None, **values) -> HybridModel:
    """A damped oscillator strobed at time ``T`` and kicked: ``P(x) = exp(A T) x + (0, kick)``,
    ``A = [[0, 1], [-1, -c]]`` -- a HybridModel a user writes in Python (no model file)."""
    flow = Phase("flow", (q, p, s), (p, -q - c * p if field_p is None else field_p, sp.Integer(1)))
    params = (Parameter("c", sp.Rational(1, 5), lo=0, hi=2, doc="damping"),
              Parameter("T", 1, lo=sp.Rational(1, 2), hi=2, unit="s", doc="strobe period"),
              Parameter("kick", sp.Rational(1, 2), lo=-1, hi=1, doc="momentum kick"))
    sec = Section("strobe", (qs, ps), (qs, ps, sp.Integer(0)), (q, p + kick), box=((-2, 2), (-2, 2)))
    rev = Reversor("(q, -p, -s)", "flow", (q, -p, -s))
    return HybridModel("kicked_oscillator", params, (flow,), (Transition("flow", Guard("s = T", s - T, +1), t_max=5),),
                       (sec,), reversors=(rev,), values=values, doc="strobed, kicked, damped oscillator")


def closed_form(cv, Tv=1, kv=sp.Rational(1, 2), dps=30):
    """Fixed point ``(I - exp(A T))^-1 (0, kick)`` and the eigenvalues of ``exp(A T)``."""
    with mpmath.workdps(dps):
        M = mpmath.expm(mpmath.matrix([[0, 1], [-1, -mpmath.mpf(sp.Rational(cv).p) / sp.Rational(cv).q]])
                        * mpmath.mpf(sp.Rational(Tv).p) / sp.Rational(Tv).q)
        x = mpmath.lu_solve(mpmath.eye(2) - M, mpmath.matrix([0, mpmath.mpf(kv.p) / kv.q]))
        ev = mpmath.eig(M)[0]
        return np.array([float(x[0]), float(x[1])]), np.sort_complex(np.array([complex(e) for e in ev]))


def roundtrip(obj):
    return pickle.loads(pickle.dumps(obj))


def test_component_classes_roundtrip_equal():
    L = (q ** 2 + p ** 2) / 2 - sp.cos(q)  # a Lagrangian phase in (q, p) as (position, velocity)
    objs = [
        Parameter("k", sp.Rational(7, 2), lo=0, hi=10, unit="N/m", doc="stiffness", positive=True),
        Guard("g", q - 1, -1),
        Phase.from_lagrangian("pend", L, [q], [p], invariants={"twice": 2 * q}),
        Transition("flow", Guard("s = T", s - T, +1), reset=(q, -p, s), target=None, t_max=T + 1),
        kicked_oscillator().sections[0],
        Reversor("mirror", "flow", (q, -p, -s), kind="reversal", holds=True, doc="d"),
    ]
    for obj in objs:
        back = roundtrip(obj)
        assert back == obj and type(back) is type(obj)
    ph = roundtrip(objs[2])
    assert ph.lagrangian == objs[2].lagrangian and dict(ph.invariants) == dict(objs[2].invariants)
    assert set(ph.invariants) == {"energy", "twice"}  # energy computed, not lost on the way


@pytest.mark.parametrize("name", ["lls", "slip2d", "slip3d", "oscillator"])
def test_builtin_models_roundtrip_equal(name):
    m = builtin_model(name)
    back = roundtrip(m)
    assert back == m and back.key == m.key and dict(back.values) == dict(m.values)
    assert [r.holds for r in back.verified_reversors()] == [r.holds for r in m.verified_reversors()]


def test_model_file_and_python_model_roundtrip_with_the_same_fixed_point(tmp_path):
    from symfactor.symbolic.models.model_file import load_model_file

    text = (Path(__file__).resolve().parents[1] / "docs" / "define-a-model.md").read_text()
    (tmp_path / "my_slip.toml").write_text(re.search(r"```toml file=my_slip.toml\n(.*?)```", text, re.S).group(1))
    toml = load_model_file(str(tmp_path / "my_slip.toml"))
    assert roundtrip(toml) == toml
    m = kicked_oscillator(c="3/10")
    back = roundtrip(m)
    assert back == m and back.values["c"] == sp.Rational(3, 10)
    (a,), (b,) = fixed_points(m, dps=20), fixed_points(back, dps=20)
    assert a.x == b.x and a.eigenvalues == b.eigenvalues and a.stability == b.stability
    x, ev = closed_form("3/10")
    np.testing.assert_allclose([float(v) for v in b.x], x, atol=1e-15)
    np.testing.assert_allclose(np.sort_complex(np.array([complex(e) for e in b.eigenvalues])), ev, atol=1e-15)


def test_a_python_model_atlas_on_a_two_worker_local_cluster(tmp_path):
    from dask.distributed import Client, LocalCluster

    grid = ["c=0:1:4", "T=1:2:2"]
    markers = lambda: {f.name: f.read_text() for f in (tmp_path / "a" / "chunks").glob("*.json")}  # noqa: E731
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=40) as cluster, Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        ds = sweep(kicked_oscillator(), None, grid, dps=20, out=tmp_path / "a", client=client, chunks=(2, 1)).load()
        first = markers()
        again = sweep(kicked_oscillator(), None, grid, dps=20, out=tmp_path / "a", client=client, chunks=(2, 1))
    assert ds.attrs["source"] == "python:kicked_oscillator" and list(ds["coordinate"].values) == ["qs", "ps"]
    pids = {json.loads(t)["pid"] for t in first.values()}
    assert len(first) == 4 and os.getpid() not in pids  # computed in the worker processes
    for i, cv in enumerate(sp.Rational(j, 3) for j in range(4)):
        for j, Tv in enumerate((1, 2)):
            assert int(ds["n_fixed_points"].values[i, j]) == 1
            x, ev = closed_form(cv, Tv)
            np.testing.assert_allclose(ds["x"].values[i, j, 0], x, atol=1e-14)
            np.testing.assert_allclose(np.sort_complex(ds["eigenvalues"].values[i, j, 0]), ev, atol=1e-14)
            want = "neutral" if cv == 0 else "asymptotically stable"  # |exp(lambda T)| = exp(-c T / 2)
            assert str(ds["stability"].values[i, j, 0]) == want
    assert markers() == first  # the rerun resumed: no chunk recomputed
    np.testing.assert_array_equal(again["x"].values, ds["x"].values)
    # the same name and values but another field: another model, never resumed into this atlas
    other = kicked_oscillator(field_p=-q - c * p - q ** 3)
    with pytest.raises(InvalidParameter, match="--out"):
        sweep(other, None, grid, dps=20, out=tmp_path / "a", workers=1, processes=False, chunks=(2, 1))


def test_a_model_that_does_not_pickle_is_refused_before_the_sweep():
    class f(sp.Function):  # a class local to a function cannot be pickled to a worker
        pass

    m = kicked_oscillator(field_p=-q - c * p + f(q))
    with pytest.raises(InvalidParameter, match="pickles to the workers"):
        HybridSweepSpec.build(m, ["c=0:1:2"])
    assert HybridSweepSpec.build(kicked_oscillator(), ["c=0:1:2"]).model == kicked_oscillator()
