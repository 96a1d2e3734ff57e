"""Tests of the data behind each figure (not pixels)."""

import json
import math

import numpy as np
import pytest
import sympy as sp

from symfactor.proofs import figures as F
from symfactor.numeric.fast import FastReturnMap
from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models import slip2d


@pytest.fixture(scope="module", params=["a", "b", "c", "d"])
def fig2(request):
    return F.fig2_data(request.param, grid=15, levels=5)


def test_fig2_each_inverse_image_maps_to_one_point(fig2):
    """All elements of a coloured line are mapped to the point of identical colour (Fig. 2)."""
    counted = [c for c in fig2["image_counts"] if c]
    assert len(counted) >= 3 and min(counted) >= 3
    assert max(s for s in fig2["image_spread"] if s is not None) < 1e-9


def test_fig2_return_map_jacobian_has_rank_one(fig2):
    sv = np.array(fig2["singular_values"])
    assert len(sv) >= 5
    assert np.all(sv[:, 0] > 1e-3)
    assert np.all(sv[:, 1] <= 1e-9 * sv[:, 0])


def test_fig2_image_is_a_curve_ordered_by_apex_height(fig2):
    pts = np.array([p for p in fig2["image_points"] if p is not None])
    # distinct levels give distinct image points: the image is one-dimensional, not a point
    d = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert np.all(d > 1e-4)


def test_fig2_fixed_points_lie_on_the_footnote12_curve(fig2):
    fm = FastReturnMap(slip2d(), F._fig2_policy(fig2["panel"], slip2d())[0])
    assert fig2["fixed_points"], "each Fig. 2 policy has a symmetric fixed point"
    for f in fig2["fixed_points"]:
        x = np.array(f["x"])
        assert np.max(np.abs(fm.R1(x).x - x)) < 1e-10  # on the R1 fixed-point set
        assert f["stability"] == "singular"


def test_fig2a_image_is_the_vertical_line_z_equal_cos_beta():
    d = F.fig2_data("a", grid=11, levels=4)
    z = [p[0] for p in d["image_points"] if p is not None]
    assert max(abs(v - math.cos(0.5)) for v in z) < 1e-12


def test_fig2d_is_two_step_deadbeat():
    d = F.fig2_data("d", grid=11, levels=4)
    ts = d["two_step"]
    assert len(ts["after_two"]) >= 10
    assert ts["spread_after_two"] < 1e-5  # one stride onto X^I, the second onto the target
    spread_one = np.max(np.abs(np.array(ts["after_one"]) - ts["target_point"]))
    assert spread_one > 1e-2  # ... which one stride alone does not achieve


def test_fig3a_numeric_determinant_equals_eq50():
    d = F.fig3a_data(dps=20)
    assert [r["k"] for r in d["rows"]] == ["1/6", "1/2", "1", "2", "33/10"]
    for r in d["rows"]:
        assert float(r["abs_difference"]) < 1e-15
    st = {r["k"]: r["stability"] for r in d["rows"]}
    assert st["1/6"] == st["1/2"] == "asymptotically stable"
    assert st["1"] == "neutral"
    assert st["2"] == st["33/10"] == "unstable"


def test_fig3b_iterates_move_away():
    d = F.fig3_orbit_data(sp.Rational(33, 10), strides=200)
    dist = np.array(d["distance"][0])
    assert d["stability"] == "unstable"
    assert dist[-30:].max() > 2.5 * dist[:30].max()  # |lambda| = sqrt(det) ~ 1.0066 per stride
    assert len(d["shown"][0]) == len(d["orbits"][0][::9])


def test_fig3c_iterates_move_towards():
    d = F.fig3_orbit_data(sp.Rational(1, 6), strides=300)
    dist = np.array(d["distance"][0])
    assert d["stability"] == "asymptotically stable"
    assert dist[-30:].max() < 0.5 * dist[:30].max()
    assert len(d["shown"][0]) == len(d["orbits"][0][::5])


def test_fig3d_iterates_stay_on_a_closed_curve():
    """k = 1: 2000 strides stay in an annulus around x_bar and wind around it."""
    d = F.fig3_orbit_data(1, strides=2000, starts=[(0.01, 0.0)])
    assert d["status"] == ["ok"]
    pts = np.array(d["orbits"][0])
    dist = np.array(d["distance"][0])
    assert dist.min() > 0.5 * 0.01 and dist.max() < 10 * 0.01
    # no drift: the first and last 500 strides fill the same annulus
    assert abs(dist[:500].max() - dist[-500:].max()) < 0.05 * dist.max()
    assert abs(dist[:500].min() - dist[-500:].min()) < 0.05 * dist.max()
    ang = np.arctan2(pts[:, 1] - d["x_bar"][1], pts[:, 0] - d["x_bar"][0])
    assert np.histogram(ang, bins=12, range=(-np.pi, np.pi))[0].min() > 0  # closed curve around x_bar


def test_fig4_unit_contour_passes_through_the_fixed_point():
    d = F.fig4_data(grid=9)
    assert abs(d["abs_det_at_x_bar"] - 1) < 1e-9
    det = np.array(d["abs_det"], dtype=float)
    assert np.nanmin(det) < 0.97 and np.nanmax(det) > 1.03  # area not preserved away from x_bar
    fm = FastReturnMap(slip2d(), F.rhex(14, 1, sp.pi))
    xb = np.array(d["x_bar"])
    ring = np.array([xb + 1e-3 * np.array([math.cos(a), 0.5 * math.sin(a)]) for a in np.linspace(0, 2 * math.pi, 8, endpoint=False)])
    vals = np.abs(fm.det_batch(ring))
    assert vals.min() < 1 < vals.max()


def test_fig5_trajectory_converges_and_z0_is_a_function_of_theta0():
    d = F.fig5_data(strides=40)
    assert d["status"] == "ok"
    assert d["reading"] == "horizontal" and d["eigen_stability"] == "asymptotically stable"
    dist = np.array(d["distance"])
    assert dist[-1] < 1e-2 * dist[0]
    assert d["z0_from_theta0"]["max_abs_deviation"] < 1e-12
    # the vertical reading of beta gives no symmetric fixed point; the caption says so
    assert "x" not in d["reading_check"]["vertical"]
    assert "horizontal" in d["caption"]


def test_bad_panel_and_k():
    with pytest.raises(InvalidParameter):
        F.fig2_data("e")
    with pytest.raises(InvalidParameter):
        F.fig3_orbit_data(0.7)


def test_figures_command_writes_png_pdf_and_data(tmp_path):
    import argparse

    from symfactor.proofs import cmd_figures

    p = argparse.ArgumentParser()
    sub = p.add_subparsers()
    cmd_figures.add_parser(sub)
    args = p.parse_args(["figures", "--out", str(tmp_path), "--only", "fig4", "--no-progress"])
    assert args.run(args) == 0
    for ext in ("png", "pdf", "json", "txt"):
        assert (tmp_path / f"fig4.{ext}").stat().st_size > 100
    data = json.loads((tmp_path / "fig4.json").read_text())
    assert data["axes"] == ["z0", "zd0"] and "caption" in data
    args = p.parse_args(["figures", "--out", str(tmp_path), "--only", "fig9", "--no-progress"])
    with pytest.raises(InvalidParameter, match="fig9"):
        args.run(args)


def test_fig2c_and_fig2d_converge_to_the_same_point():
    """Section 3.3.1: 'Both return maps converge to the same point' (our parameters are chosen so)."""
    c = F.fig2_data("c", grid=9, levels=3)
    d = F.fig2_data("d", grid=9, levels=3)
    xd = np.array(d["two_step"]["target_point"])
    near = [f for f in c["fixed_points"] if np.max(np.abs(np.array(f["x"]) - xd)) < 1e-6]
    assert near, (c["fixed_points"], xd)
    lam = max(abs(complex(*e)) for e in near[0]["eigenvalues"])
    assert lam < 1  # (c) converges to it; (d) reaches it in two strides
