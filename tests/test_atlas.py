"""Atlas reproductions (issue 11, item 6) and the stability diagram.

(a) 2DoF RHex policy (49): the ``|det| = 1`` crossings of the atlas, refined in MPFR, against the
    closed-form boundaries of the derived eq. (50) (symbolic, ``k_intervals_at``);
(b) constant-angle SLIP (44): the self-stable band between period doubling and fold over angle
    of attack x stiffness, the refined boundaries checked by the float64 engine on both sides.
"""

from __future__ import annotations

import json

import mpmath
import numpy as np
import sympy as sp

from symfactor.numeric.bifurcation import detect, refine, bifurcations, write_bifurcations
from symfactor.numeric.fast import FastReturnMap
from symfactor.numeric.sweep import SweepSpec, open_atlas, run_sweep
from symfactor.proofs.atlas_plot import plot_atlas
from symfactor.proofs.cli import main
from symfactor.symbolic.flight_map import eq50_expression, k_intervals_at
from symfactor.symbolic.models import slip2d
from symfactor.symbolic.policy import constant_angle, rhex

DPS = 20


def _closed_form_roots():
    """k with |det D_xR| = 1 from the derived (50), as functions of (z, zd, omega)."""
    expr = eq50_expression()
    syms = {s.name: s for s in expr.free_symbols}
    N, D = sp.fraction(sp.together(expr))
    k = syms["k"]
    roots = sp.solve(sp.expand(N**2 - D**2), k)
    args = (syms["z"], syms["zd"], syms["omega"])
    return [sp.lambdify(args, r, "numpy") for r in roots]


def test_a_rhex_abs_det_crossings_are_the_closed_form_boundaries(tmp_path, client):
    spec = SweepSpec.build(slip2d(), rhex(None, None, sp.pi), ["k=0.5:1.5:2", "omega=8:20:2"], chunks=(2, 1),
                           dps=DPS, out=str(tmp_path))
    run_sweep(spec, client=client)
    ds = open_atlas(tmp_path).load()
    roots = _closed_form_roots()
    crossings = [c for c in detect(tmp_path) if c.type == "abs-det-one"]
    # every matched branch on every omega line crosses |det| = 1 exactly where (50) says
    for j, om in enumerate(ds["omega"].values):
        conv = ds["converged"].values[0, j]
        for b in np.nonzero(conv)[0]:
            z, zd = ds["x"].values[0, j, b]
            ks = [float(r(z, zd, om)) for r in roots]
            inside = [v for v in ks if 0.5 < v < 1.5]
            outside = [v for v in ks if not 0.5 <= v <= 1.5]
            assert len(inside) == 1 and len(outside) == 1 and outside[0] < 0  # k* < 0: outside [0, 3.5]
    assert len(crossings) >= 6
    for c in crossings:
        assert c.bracket == (0.5, 1.5)
    # refined in MPFR: one crossing on the eigenvalue boundary, one off it
    on = [c for c in crossings if c.eigenvalue_boundary]
    off = [c for c in crossings if c.eigenvalue_boundary is False]
    assert on and off
    for c in (on[0], off[0]):
        b = refine(spec, c, dps=DPS)
        assert b.refined, b.message
        exact = k_intervals_at(b.x[0], b.x[1], b.params["omega"])["=1"]
        k_ref = mpmath.mpf(b.params["k"])
        with mpmath.workdps(DPS + 5):
            gap = min(abs(k_ref - mpmath.mpf(str(sp.N(r, DPS + 5)))) for r in exact)
        assert gap < mpmath.mpf(10) ** (-(DPS - 2)), (b.params, exact)
        assert len(b.params["k"].replace("-", "").replace(".", "")) >= DPS
    # where they differ: at k < 1 |det| < 1, yet the fixed point is unstable (a real eigenvalue < -1)
    c = off[0]
    i = (0,) + tuple(c.index[1:])
    assert ds["abs_det"].values[i + (c.branch,)] < 1
    assert ds["stability"].values[i + (c.branch,)] == "unstable"
    assert np.max(np.abs(ds["eigenvalues"].values[i + (c.branch,)])) > 1


def _fixed_points_near(gamma, beta, x, radius):
    fm = FastReturnMap(slip2d(gamma=gamma), constant_angle(beta))
    out = []
    for r in fm.symmetric_fixed_points(z_mid=np.linspace(0.005, 0.9995, 800)):
        fp = fm.fixed_point(r)
        if np.max(np.abs(fp.x - x)) < radius:
            out.append(fp)
    return out


def test_b_constant_angle_self_stable_band(tmp_path, client):
    spec = SweepSpec.build(slip2d(), constant_angle(), ["gamma=15:16:2", "beta=0.44:0.52:5"], chunks=(1, 5),
                           dps=DPS, out=str(tmp_path))
    run_sweep(spec, client=client)
    obj = bifurcations(spec, client=client, refine_axes=["beta"], types=("fold", "period-doubling"))
    # (refinement of the gamma = 15 row too; each costs an MPFR Newton on the extended system)
    write_bifurcations(tmp_path, obj)
    recs = [r for r in obj["bifurcations"] if r["axis"] == "beta"]
    ds = open_atlas(tmp_path).load()
    for j, g in enumerate(("15", "16")):
        pd = [r for r in recs if r["type"] == "period-doubling" and r["params"]["gamma"].startswith(g)]
        fold = [r for r in recs if r["type"] == "fold" and r["params"]["gamma"].startswith(g)]
        assert len(pd) == 1 and len(fold) == 1, recs
        pd, fold = pd[0], fold[0]
        assert pd["refined"] and fold["refined"], (pd, fold)
        b_pd, b_f = mpmath.mpf(pd["params"]["beta"]), mpmath.mpf(fold["params"]["beta"])
        assert b_pd < b_f
        lam_pd = [complex(float(a), float(b)) for a, b in pd["eigenvalues"]]
        assert min(abs(v + 1) for v in lam_pd) < 1e-15
        lam_f = [complex(float(a), float(b)) for a, b in fold["eigenvalues"]]
        assert min(abs(v - 1) for v in lam_f) < 1e-15
        gamma = int(g)
        eps = sp.Rational(1, 10**5)
        beta_pd = sp.Rational(str(b_pd))
        x_pd = np.array([float(v) for v in pd["x"]])
        # float64 engine on both sides of the MPFR period doubling: the eigenvalue passes -1
        lams = []
        for beta in (beta_pd - eps, beta_pd + eps):
            fps = _fixed_points_near(gamma, beta, x_pd, 1e-2)
            assert len(fps) == 1
            lams.append(min(fps[0].eigenvalues.real, key=lambda v: abs(v + 1)))
        assert (lams[0] + 1) * (lams[1] + 1) < 0
        # ... and on both sides of the fold: two fixed points near x on one side, none on the other
        beta_f = sp.Rational(str(b_f))
        x_f = np.array([float(v) for v in fold["x"]])
        counts = [len(_fixed_points_near(gamma, beta, x_f, 0.05)) for beta in (beta_f - eps, beta_f + eps)]
        assert sorted(counts) == [0, 2], counts
        # the atlas's classes agree with the band: stable grid points lie between the boundaries
        betas = ds["beta"].values
        stable = np.any(ds["stability"].values[j] == "asymptotically stable", axis=-1)
        for i, be in enumerate(betas):
            assert stable[i] == (float(b_pd) < be < float(b_f)), (g, be, stable)
    paths = plot_atlas(tmp_path)
    assert all(p.exists() and p.stat().st_size > 1000 for p in paths)
    assert main(["atlas", "plot", str(tmp_path)]) == 0


def test_cli_sweep_end_to_end(tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["sweep", "--policy", "2*pi - beta", "--active-after", "apex", "--gamma", "16", "--grid",
            "beta=0.49:0.5:2", "--dps", "16", "--workers", "1", "--out", str(out)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "atlas" in text and "bifurcations" in text
    obj = json.loads((out / "bifurcations.json").read_text())
    assert [r["type"] for r in obj["bifurcations"]] == ["fold"] and obj["bifurcations"][0]["refined"]
    assert {"type", "params", "eigenvalues", "branch"} <= set(obj["bifurcations"][0])
    assert 0.49 < float(obj["bifurcations"][0]["params"]["beta"]) < 0.5
    assert all(isinstance(v, str) for r in obj["bifurcations"] for v in r["params"].values())
    assert (out / "stability.png").exists() and (out / "stability.pdf").exists()
    assert main(argv) == 0  # resume: nothing left to compute, the refined bifurcations are kept
    assert "0 computed, 1 already done" in capsys.readouterr().out
    assert json.loads((out / "bifurcations.json").read_text()) == obj
