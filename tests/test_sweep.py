"""Stability atlases (issue 11): grid input, the Zarr store, resume, and atlas points against
single high-precision fixed-point runs (MPFR Taylor route, independent of the float64 DOP853 path).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import sympy as sp

from symfactor.numeric.fixed_point import find_fixed_point, symmetric_candidates
from symfactor.numeric.sweep import (ATLAS, MARKERS, SweepSpec, _prepare, _solve_block, _chunk_slices,
                                     chunk_ids, open_atlas, parse_grid, run_sweep, sweep)
from symfactor.proofs.cli import main
from symfactor.symbolic.errors import InvalidParameter, SymfactorError
from symfactor.symbolic.models import slip2d, slip3d
from symfactor.symbolic.policy import body_constant, constant_angle, rhex


def test_parse_grid_exact_values_and_bad_input():
    g = parse_grid("k=0:7/2:8")
    assert g.exact(7) == sp.Rational(7, 2) and g.exact(2) == 1
    assert np.allclose(g.values, np.linspace(0, 3.5, 8))
    for bad in ("k", "k=1:2", "k=2:1:3", "k=0:1:x", "k=0:1:0", "1k=0:1:3", "k=0:foo(1):3"):
        with pytest.raises(InvalidParameter):
            parse_grid(bad)


def test_cli_bad_grid_exits_2_with_one_line(tmp_path, capsys):
    rc = main(["sweep", "--policy", "omega*t + k*acos(z0) + alpha_A", "--param", "alpha_A=pi", "--param",
               "omega=14", "--grid", "k=2:1:3", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "grid k" in err and "START < STOP" in err
    rc = main(["sweep", "--policy", "omega*t + k*acos(z0) + alpha_A", "--param", "alpha_A=pi", "--grid",
               "k=0:1:3", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "omega" in err


def test_grid_name_must_be_a_parameter(tmp_path):
    with pytest.raises(InvalidParameter, match="grid"):
        SweepSpec.build(slip2d(), rhex(14, None, sp.pi), ["kk=0:1:2", "k=0:1:2"], out=str(tmp_path))


def test_other_sweep_in_out_dir_is_refused(tmp_path):
    a = SweepSpec.build(slip2d(), rhex(14, None, sp.pi), ["k=0.5:1.5:2"], out=str(tmp_path))
    b = SweepSpec.build(slip2d(), rhex(14, None, sp.pi), ["k=0.5:1.5:3"], out=str(tmp_path))
    _prepare(a, tmp_path)
    _prepare(a, tmp_path)  # same sweep: resumable
    with pytest.raises(InvalidParameter, match="--out"):
        _prepare(b, tmp_path)


def test_atlas_points_agree_with_single_mpfr_fixed_point_runs(tmp_path, client):
    """Every candidate of the MPFR scan is in the atlas, and every atlas fixed point is confirmed by a
    single MPFR fixed-point run (Newton at 30 digits) started from it: state, eigenvalues, |det|,
    class and symmetry."""
    ds = sweep(slip2d(), rhex(14, None, sp.pi), ["k=0.75:0.75:1"], out=tmp_path, client=client).load()
    assert set(ds.dims) >= {"k", "branch", "coordinate", "eigen"}
    assert ds.attrs["arith"] == "float64" and ds.attrs["policy"] == "(49) RHex-like"
    assert json.loads(ds.attrs["fixed_params"]) == {"E0": "21/10", "gamma": "13", "omega": "14", "alpha_A": "pi"}
    assert ds["eigenvalues"].dtype == np.complex128 and ds["symmetric"].dtype == np.int8  # 1, 0, -1 = not tested
    assert int(ds["n_errors"].sum()) == 0
    for i, k in enumerate([sp.Rational(3, 4)]):
        pol = rhex(14, k, sp.pi)
        conv = ds["converged"].values[i]
        X = ds["x"].values[i][conv]
        EV = ds["eigenvalues"].values[i][conv]
        assert len(X) >= 3 and ds["n_fixed_points"].values[i] == len(X)
        cands = symmetric_candidates(slip2d(), pol, dps=20)
        assert len(cands) >= 3
        for cx, _ in cands:  # the MPFR scan's candidates (solved at 20 digits) are all in the atlas
            x = np.array([float(v) for v in cx])
            j = int(np.argmin(np.max(np.abs(X - x), axis=1)))
            assert np.max(np.abs(X[j] - x)) < 1e-9
        for j in range(len(X)):
            fp = find_fixed_point(slip2d(), pol, guess=[repr(float(v)) for v in X[j]], dps=30)
            assert np.max(np.abs(np.array([float(v) for v in fp.x]) - X[j])) < 1e-9
            mp_ev = sorted((complex(v) for v in fp.eigenvalues), key=lambda c: (c.real, c.imag))
            at_ev = sorted(EV[j], key=lambda c: (c.real, c.imag))
            assert np.allclose(mp_ev, at_ev, rtol=1e-7, atol=1e-9)
            assert abs(abs(float(fp.det)) - float(ds["abs_det"].values[i][conv][j])) < 1e-8
            assert str(ds["stability"].values[i][conv][j]) == fp.stability
            assert bool(ds["singular"].values[i][conv][j]) == fp.singular
            assert int(ds["symmetric"].values[i][conv][j]) == int(fp.symmetric)  # the SLIP always tests it
            assert float(ds["residual"].values[i][conv][j]) < 1e-10



def test_3dof_atlas_point_is_the_mpfr_fig5_fixed_point(tmp_path, client):
    """A 3DoF atlas (policy (52), the Fig. 5 gait at beta = pi/2 - 1.0562, the horizontal reading) holds
    one stable fixed point, confirmed by a single MPFR run started from it: state, class, singular, |det|."""
    beta = sp.pi / 2 - sp.Rational(10562, 10000)
    ds = sweep(slip3d(), body_constant(None), [f"beta={float(beta)!r}:{float(beta)!r}:1"], out=tmp_path,
               client=client).load()
    conv = ds["converged"].values[0]
    X = ds["x"].values[0][conv]
    stable = [j for j in range(len(X)) if str(ds["stability"].values[0][conv][j]) == "asymptotically stable"]
    assert len(stable) == 1
    j = stable[0]
    # an independent route: MPFR Newton at 30 digits (its own Taylor stance and interval touchdown)
    fp = find_fixed_point(slip3d(), body_constant(beta), guess=[repr(float(v)) for v in X[j]], dps=30)
    xs = np.array([float(v) for v in fp.x])
    assert np.max(np.abs(xs - X[j])) < 1e-9
    assert fp.stability == "asymptotically stable" and bool(ds["singular"].values[0][conv][j]) == fp.singular
    assert abs(abs(float(fp.det)) - float(ds["abs_det"].values[0][conv][j])) < 1e-8


_INTERRUPTED = """
import sys, sympy as sp
from symfactor.numeric.sweep import SweepSpec, run_sweep
from symfactor.symbolic.models import slip2d
from symfactor.symbolic.policy import constant_angle, rhex
spec = SweepSpec.build(slip2d(), constant_angle(), ["gamma=15:16:2", "beta=0.45:0.48:4"], chunks=(1, 1),
                       out=sys.argv[1])
run_sweep(spec, workers=1, processes=False)
"""


def _spec(out):
    return SweepSpec.build(slip2d(), constant_angle(), ["gamma=15:16:2", "beta=0.45:0.48:4"], chunks=(1, 1),
                           out=str(out))


def test_resume_after_interruption_skips_finished_chunks(tmp_path, client):
    out = tmp_path / "atlas"
    proc = subprocess.Popen([sys.executable, "-c", _INTERRUPTED, str(out)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    markers = out / MARKERS
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and proc.poll() is None:
            if markers.exists() and any(p.suffix == ".json" for p in markers.iterdir()):
                break
            time.sleep(0.005)
    finally:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    done = {p.name: p.read_bytes() for p in markers.glob("*.json")}
    assert 1 <= len(done) < 8, "the interruption must leave some chunks finished and some not"
    spec = _spec(out)
    stats = run_sweep(spec, client=client)
    assert stats["skipped"] == len(done) and stats["computed"] == 8 - len(done)
    assert {p.name: p.read_bytes() for p in markers.glob("*.json") if p.name in done} == done  # untouched
    ds = open_atlas(out).load()
    assert np.all(ds["n_fixed_points"].values >= 2)
    # a finished chunk of the interrupted run holds what a fresh computation of it gives
    cid = tuple(int(v) for v in sorted(done)[0].removesuffix(".json").split("_"))
    blk, _ = _solve_block(spec, _chunk_slices(spec, cid))
    sl = _chunk_slices(spec, cid)
    np.testing.assert_allclose(ds["x"].values[sl], blk["x"], rtol=0, atol=1e-12)
    assert (ds["stability"].values[sl] == blk["stability"]).all()
    # a third run has nothing left to do
    again = run_sweep(spec, client=client)
    assert again["computed"] == 0 and again["skipped"] == 8
    assert len(chunk_ids(spec)) == 8 and (out / ATLAS).is_dir()


def test_sparse_scan_with_backward_continuation_finds_the_same_fixed_points(tmp_path, client):
    """scan_every = 3 (scan at points 0 and 3 of a 5-point chunk, Newton from neighbours elsewhere,
    then a backward pass) finds what the scan at every point finds."""
    grid = ["k=0.7:1.3:5"]
    full = sweep(slip2d(), rhex(14, None, sp.pi), grid, out=tmp_path / "a", client=client, chunks=5).load()
    sparse = sweep(slip2d(), rhex(14, None, sp.pi), grid, out=tmp_path / "b", client=client, chunks=5,
                   scan_every=3).load()
    assert sparse.attrs["scan_every"] == 3
    assert (sparse["n_fixed_points"].values == full["n_fixed_points"].values).all()
    np.testing.assert_allclose(sparse["x"].values, full["x"].values, rtol=0, atol=1e-10)
    assert (sparse["stability"].values == full["stability"].values).all()


def test_mpfr_arithmetic_sweep_agrees_with_float64(tmp_path, client):
    """--arith mpfr (MPFR scan + Newton at 20 digits, Taylor integrator) against the float64 atlas."""
    grid = ["k=0.75:0.75:1"]
    f = sweep(slip2d(), rhex(14, None, sp.pi), grid, out=tmp_path / "f", client=client).load()
    m = sweep(slip2d(), rhex(14, None, sp.pi), grid, out=tmp_path / "m", client=client, arith="mpfr", dps=20).load()
    assert m.attrs["arith"] == "mpfr" and m.attrs["dps"] == 20
    assert int(m["n_fixed_points"].values[0]) == int(f["n_fixed_points"].values[0]) >= 4
    np.testing.assert_allclose(m["x"].values, f["x"].values, rtol=0, atol=1e-9)
    np.testing.assert_allclose(m["abs_det"].values, f["abs_det"].values, rtol=1e-8)
    assert (m["stability"].values == f["stability"].values).all()
    assert np.nanmax(m["residual"].values) < 1e-18


def test_scan_finds_the_fixed_points_at_the_square_root_end_of_the_curve(tmp_path, client):
    """(49) at k = 20/7, omega = 884/49: two symmetric fixed points (touchdown z ~ 0.9983, 0.9967) lie
    where the mid-stance curve ends (E0 - z_m - V -> 0 at z_m ~ 0.5046; x(z_m) has a square-root
    end there, which the former 800-point scan stepped over).  Independent route, written here: the
    curve at 200 000 mid-stance heights, the symmetric-flight condition z0 = cos(phi(2 zd0)) with
    the policy typed in numpy, every sign change solved by scipy brentq on the exact curve, kept
    where the flight returns to the same state.  That set equals the atlas's symmetric fixed points,
    and each atlas point is confirmed by a single MPFR fixed-point run (30 digits) started from it."""
    from scipy.optimize import brentq

    from symfactor.numeric.fast import FastReturnMap

    k, omega = sp.Rational(20, 7), sp.Rational(884, 49)
    ds = sweep(slip2d(), rhex(None, None, sp.pi), [f"k={k}:{k}:1", f"omega={omega}:{omega}:1"], out=tmp_path,
               client=client).load()
    conv = ds["converged"].values[0, 0]
    X = ds["x"].values[0, 0][conv]
    assert (ds["symmetric"].values[0, 0][conv] == 1).all()
    model = slip2d()  # E0 = 21/10, gamma = 13
    fm = FastReturnMap(model, rhex(omega, k, sp.pi))
    kf, wf = float(k), float(omega)

    def cond(x):
        z0, zd0 = x[..., 0], -x[..., 1]
        return z0 - np.cos(wf * 2 * zd0 + kf * np.arccos(z0) + np.pi)

    zm = np.linspace(0.005, 0.9995, 200_001)
    g = cond(fm.mid_stance_curve(zm).x)
    ref = []
    for i in np.flatnonzero(np.isfinite(g[:-1]) & np.isfinite(g[1:]) & (g[:-1] * g[1:] < 0)):
        r = brentq(lambda s: float(cond(fm.mid_stance_curve([s]).x[0])), zm[i], zm[i + 1], xtol=1e-15)
        x = fm.mid_stance_curve([r]).x[0]
        try:
            back = fm.R2(x).x
        except SymfactorError:
            continue
        if np.max(np.abs(back - x)) < 1e-8:  # the first touchdown is the symmetric one
            ref.append(x)
    ref = np.array(ref)
    assert np.sum(ref[:, 0] > 0.995) >= 2  # the brute-force scan sees the points at the curve's end
    assert len(X) == len(ref)
    for x in ref:
        assert np.min(np.max(np.abs(X - x), axis=1)) < 1e-8
    pol = rhex(omega, k, sp.pi)
    for j in range(len(X)):
        fp = find_fixed_point(model, pol, guess=[repr(float(v)) for v in X[j]], dps=30)
        assert np.max(np.abs(np.array([float(v) for v in fp.x]) - X[j])) < 1e-9
        assert str(ds["stability"].values[0, 0][conv][j]) == fp.stability
        assert abs(abs(float(fp.det)) - float(ds["abs_det"].values[0, 0][conv][j])) < 1e-8 * max(1.0, abs(float(fp.det)))
