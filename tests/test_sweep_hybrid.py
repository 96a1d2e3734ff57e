"""Atlases of any HybridModel (issue 11 item 6(c)): the LLS over the hip offset d.

The atlas (one structural scan at the first grid point, warm-started Newton elsewhere) is compared
point by point with independent ``fixed_points`` scans at every grid point; the period doubling
of the LLS at d = 0 must be detected between the grid points and its MPFR refinement checked
against a fixed point computed at the refined d.
"""

import json

import mpmath
import numpy as np
import pytest
import sympy as sp

from symfactor.numeric.bifurcation import bifurcations
from symfactor.numeric.hybrid_fixed_point import fixed_points
from symfactor.numeric.sweep import HybridSweepSpec, sweep
from symfactor.proofs.cli import main
from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.models.lls import lls

GRID = "d=-0.0002:0.0002:4"
DPS = 15


@pytest.fixture(scope="module")
def atlas(tmp_path_factory):
    out = tmp_path_factory.mktemp("lls_atlas")
    ds = sweep("lls", None, [GRID], dps=DPS, out=out, workers=1, processes=False, scan_every=4).load()
    spec = HybridSweepSpec.build("lls", [GRID], dps=DPS, out=str(out.resolve()), scan_every=4)
    return out, ds, spec


def test_atlas_layout_is_named_by_the_section(atlas):
    _out, ds, _spec = atlas
    assert list(ds["coordinate"].values) == ["delta", "omega"]
    assert ds["x"].dims == ("d", "branch", "coordinate")
    assert ds.attrs["model"] == "lls" and ds.attrs["arith"] == "mpfr" and ds.attrs["dps"] == DPS
    assert set(json.loads(ds.attrs["fixed_params"])) == {"m", "I", "eta0", "k", "beta", "E"}


def test_atlas_points_match_independent_fixed_point_scans(atlas):
    """Every grid point: the same fixed points as a fresh scan (no warm start), same eigenvalues and class."""
    _out, ds, _spec = atlas
    for i, d in enumerate(sp.Rational(-2, 10000) + sp.Rational(4, 10000) * sp.Rational(j, 3) for j in range(4)):
        assert float(ds["d"].values[i]) == pytest.approx(float(d), rel=1e-15)
        ref = fixed_points(lls().with_params(d=d), dps=DPS)
        assert int(ds["n_fixed_points"].values[i]) == len(ref)
        X = ds["x"].values[i]
        for fp in ref:
            x = np.array([float(v) for v in fp.x])
            b = int(np.nanargmin(np.max(np.abs(X - x), axis=1)))
            assert np.max(np.abs(X[b] - x)) < 1e-12
            ev = np.sort_complex(np.array([complex(v) for v in fp.eigenvalues]))
            np.testing.assert_allclose(np.sort_complex(ds["eigenvalues"].values[i, b]), ev, atol=1e-12)
            assert str(ds["stability"].values[i, b]) == fp.stability
            assert fp.symmetric is not None and int(ds["symmetric"].values[i, b]) == int(fp.symmetric)
            assert bool(ds["converged"].values[i, b]) and float(ds["residual"].values[i, b]) < 1e-14
        assert int(ds["n_errors"].values[i]) == 0  # every Newton start converged or did not: no solver error
    # the stable gait for d < 0 loses stability for d > 0 (Schmitt & Holmes: the COP ahead destabilises)
    assert [str(s) for s in ds["stability"].values[:, 0]] == ["asymptotically stable"] * 2 + ["unstable"] * 2


def test_period_doubling_at_d0_detected_and_refined(atlas):
    out, _ds, spec = atlas
    obj = bifurcations(spec)
    (rec,) = obj["bifurcations"]
    assert rec["type"] == "period-doubling" and rec["grid_index"] == [1] and rec["refined"] is True
    d = mpmath.mpf(rec["params"]["d"])
    assert abs(d) < 1e-12  # the flip is at d = 0 (the reflection-symmetric gait), 0 not a grid point
    # independent route: a fixed point polished at the refined d has an eigenvalue -1
    with mpmath.workdps(DPS):
        fp = fixed_points(lls().with_params(d=sp.Rational(rec["params"]["d"])), dps=DPS, guess=rec["x"])[0]
        assert min(abs(e + 1) for e in fp.eigenvalues) < 1e-9
    assert min(abs(complex(float(re), float(im)) + 1) for re, im in rec["eigenvalues"]) < 1e-12


def test_hybrid_spec_refuses_bad_input():
    with pytest.raises(InvalidParameter, match="grid"):
        HybridSweepSpec.build("lls", ["nope=0:1:2"])
    with pytest.raises(InvalidParameter, match="arith"):
        HybridSweepSpec.build("lls", [GRID], arith="float64")
    with pytest.raises(InvalidParameter):
        HybridSweepSpec.build("lls", ["k=-1:1:2"])  # outside the parameter's range
    with pytest.raises(InvalidParameter, match="scan box"):  # no seed: was an atlas of 0 fixed points, exit 0
        HybridSweepSpec.build("oscillator", ["damping=0:1/5:3"])


@pytest.mark.parametrize("argv", [
    ["--grid", "nope=0:1:2"],
    ["--grid", GRID, "--arith", "float64"],
    ["--grid", GRID, "--policy", "t"],
    ["--grid", GRID, "--param", "d=0"],
    ["--grid", GRID, "--E0", "2"],
])
def test_sweep_command_bad_hybrid_input_exits_2(argv, tmp_path, capsys):
    assert main(["sweep", "--model", "lls", *argv, "--out", str(tmp_path / "o")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_tutorial_toml_atlas_neutral_family_has_no_spurious_crossings(tmp_path):
    """The tutorial's model file (docs/define-a-model.md) over gamma3: symmetric, neutral gaits whose
    |det| = 1 and unit-circle eigenvalues hold identically -- their rounding noise is no bifurcation."""
    import re
    from pathlib import Path

    from symfactor.symbolic.models.model_file import load_model_file

    text = (Path(__file__).resolve().parents[1] / "docs" / "define-a-model.md").read_text()
    (tmp_path / "my_slip.toml").write_text(re.search(r"```toml file=my_slip.toml\n(.*?)```", text, re.S).group(1))
    path = str(tmp_path / "my_slip.toml")
    grid = ["gamma3=20:60:3"]
    ds = sweep(load_model_file(path), None, grid, source=path, dps=DPS, out=tmp_path / "a", workers=1,
               processes=False).load()
    assert list(ds["coordinate"].values) == ["zt", "zdt"]
    for i, g in enumerate((20, 40, 60)):
        (fp,) = fixed_points(load_model_file(path).with_params(gamma3=g), dps=DPS)
        np.testing.assert_allclose(ds["x"].values[i, 0], [float(v) for v in fp.x], atol=1e-12)
        assert str(ds["stability"].values[i, 0]) == fp.stability == "neutral" and fp.symmetric is True
        assert int(ds["symmetric"].values[i, 0]) == 1
    spec = HybridSweepSpec.build(load_model_file(path), grid, source=path, dps=DPS, out=str((tmp_path / "a").resolve()))
    assert bifurcations(spec)["bifurcations"] == []


# ---------------------------------------------------------------------------- not tested / solver errors
def _tutorial_toml(tmp_path, name, *, symmetry=True, box_hi="0.98", extra=""):
    """docs/define-a-model.md's my_slip.toml, optionally without its symmetry test or with the scan
    box's upper end of zt replaced (e.g. by a parameter declared in ``extra``)."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "define-a-model.md").read_text()
    text = re.search(r"```toml file=my_slip.toml\n(.*?)```", text, re.S).group(1)
    assert 'box = [["0.8", "0.98"]' in text and "symmetry = " in text
    text = text.replace('box = [["0.8", "0.98"]', f'box = [["0.8", "{box_hi}"]')
    if not symmetry:
        text = "\n".join(line for line in text.splitlines() if not line.startswith("symmetry"))
    if extra:  # declared before the first parameter table (top-level keys must stay first)
        text = text.replace("[parameters.gamma]", extra + "[parameters.gamma]", 1)
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_no_symmetry_test_is_not_tested_not_false(tmp_path, capsys):
    """A section without a symmetry test: ``symmetric`` is None (JSON null) -- not False -- in the
    fixed point, the fixed-point JSON and the atlas (-1); the same model WITH the test decides the same
    point symmetric, so False would have been a wrong answer, not a neutral one."""
    from symfactor.symbolic.models.model_file import load_model_file

    bare = _tutorial_toml(tmp_path, "bare.toml", symmetry=False)
    full = _tutorial_toml(tmp_path, "full.toml")
    (fp,) = fixed_points(load_model_file(bare), dps=DPS)
    (ref,) = fixed_points(load_model_file(full), dps=DPS, guess=[mpmath.nstr(v, DPS) for v in fp.x])
    assert fp.symmetric is None and fp.symmetry_defect is None and fp.to_dict()["symmetric"] is None
    assert ref.symmetric is True and float(ref.symmetry_defect) < 1e-10
    guess = ",".join(mpmath.nstr(v, DPS) for v in fp.x)
    assert main(["fixed-point", "--model", bare, "--dps", str(DPS), "--guess", guess, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["symmetric"] is None
    ds = sweep(load_model_file(bare), None, ["gamma3=40:40:1"], source=bare, dps=DPS, out=tmp_path / "a", workers=1,
               processes=False).load()
    assert ds["symmetric"].dtype == np.int8 and int(ds["n_fixed_points"].values[0]) == 1
    assert int(ds["symmetric"].values[0, 0]) == -1 and ds["symmetric"].attrs["flag_meanings"].split()[-1] == "not_tested"
    np.testing.assert_allclose(ds["x"].values[0, 0], [float(v) for v in ref.x], atol=1e-12)


def test_solver_error_is_counted_not_dropped_into_none_found(tmp_path):
    """At zhi = 7/10 the section's scan box [0.8, zhi] is empty, so the scan raises (as ``fixed_points``
    does there, checked directly): the atlas counts one solver error at that grid point and keeps its
    message, instead of reporting "0 fixed points found"; at zhi = 49/50 there is no error and the
    fixed point of an independent ``fixed_points`` run."""
    from symfactor.numeric.sweep import HybridSweepSpec, run_sweep
    from symfactor.symbolic.models.model_file import load_model_file

    extra = '[parameters.zhi]\ndefault = "49/50"\ndoc = "upper end of the scan box in zt"\n'
    path = _tutorial_toml(tmp_path, "zhi.toml", box_hi="zhi", extra=extra)
    model = load_model_file(path)
    with pytest.raises(InvalidParameter, match="box"):
        fixed_points(model.with_params(zhi=sp.Rational(7, 10)), dps=DPS)
    (ref,) = fixed_points(model, dps=DPS)
    out = tmp_path / "a"
    spec = HybridSweepSpec.build(model, ["zhi=7/10:49/50:2"], source=path, dps=DPS, out=str(out.resolve()))
    stats = run_sweep(spec, workers=1, processes=False)
    assert stats["errors"] == 1 and stats["fixed_points"] == 1
    from symfactor.numeric.sweep import open_atlas

    ds = open_atlas(out).load()
    assert [int(v) for v in ds["n_errors"].values] == [1, 0]
    assert [int(v) for v in ds["n_fixed_points"].values] == [0, 1]
    np.testing.assert_allclose(ds["x"].values[1, 0], [float(v) for v in ref.x], atol=1e-12)
    (marker,) = (out / "chunks").glob("*.json")
    info = json.loads(marker.read_text())
    assert info["errors"] == 1 and info["error_examples"][0]["index"] == [0]
    assert info["error_examples"][0]["error"].startswith("scan: InvalidParameter") and "box" in info["error_examples"][0]["error"]


def test_scan_counts_newton_starts_that_raise(tmp_path, monkeypatch):
    """A Newton start that raises (here: made to, as a map that leaves its domain at an iterate would)
    is counted in the scan's report, named in NoFixedPointFound's message and counted by the atlas
    solver -- not merged into "did not converge"."""
    import symfactor.numeric.hybrid_fixed_point as hfp
    from symfactor.numeric.hybrid_map import HybridMap
    from symfactor.numeric.sweep import _HybridPoint
    from symfactor.symbolic.errors import NoTouchdown
    from symfactor.symbolic.models.model_file import load_model_file

    path = _tutorial_toml(tmp_path, "m.toml")
    model = load_model_file(path)
    assert hfp.scan(HybridMap(model, None, DPS), points=5, report=(ok := {})) and ok["errors"] == 0

    def raising(*args, **kwargs):
        raise NoTouchdown("made to raise by the test")

    monkeypatch.setattr(hfp, "newton", raising)
    info: dict = {}
    assert hfp.scan(HybridMap(model, None, DPS), points=5, report=info) == []
    assert info["starts"] >= 1 and info["errors"] == info["starts"] and "made to raise" in info["first_error"]
    with pytest.raises(hfp.NoFixedPointFound, match="raised, first: NoTouchdown"):
        fixed_points(model, dps=DPS, points=5)
    spec = HybridSweepSpec.build(model, ["gamma3=40:40:1"], source=path, dps=DPS, out=str(tmp_path / "a"),
                                 scan_points=5)
    errors: list = []
    assert _HybridPoint(spec).solve({"gamma3": sp.Integer(40)}, [], errors=errors) == []
    assert len(errors) == info["starts"] and errors[0].startswith("scan newton start: NoTouchdown")


def test_an_atlas_of_the_older_layout_is_not_resumed(tmp_path):
    """A directory whose atlas.zarr stores ``symmetric`` as bool without ``n_errors`` (the layout before
    the tri-state flag) is refused in one line instead of resumed with -1 cast to True."""
    import xarray as xr

    from symfactor.numeric.sweep import run_sweep
    from symfactor.symbolic.models.model_file import load_model_file

    extra = '[parameters.zhi]\ndefault = "49/50"\n'
    path = _tutorial_toml(tmp_path, "zhi.toml", box_hi="zhi", extra=extra)
    out = tmp_path / "a"
    spec = HybridSweepSpec.build(load_model_file(path), ["zhi=7/10:7/10:1"], source=path, dps=DPS, out=str(out))
    run_sweep(spec, workers=1, processes=False)  # the empty box: no scan, one error; fast
    run_sweep(spec, workers=1, processes=False)  # the same layout resumes (nothing to do)
    ds = xr.open_zarr(out / "atlas.zarr").load()
    old = ds.drop_vars("n_errors").assign(symmetric=ds["symmetric"] == 1)
    old.to_zarr(out / "atlas.zarr", mode="w", zarr_format=2, consolidated=True)
    with pytest.raises(InvalidParameter, match="older layout"):
        run_sweep(spec, workers=1, processes=False)
