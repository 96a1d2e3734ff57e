"""Tests of ``symfactor analyze`` against independent routes."""

import json

import mpmath
import numpy as np
import pytest
import sympy as sp

from symfactor.proofs.analyze import analyze, markdown, write_analysis
from symfactor.symbolic.errors import InvalidParameter, InvalidPolicy
from symfactor.symbolic.expressions import parse_params
from symfactor.symbolic.models import slip2d
from symfactor.symbolic.policy import Policy, constant_angle, rhex


@pytest.fixture(scope="module")
def new_policy_result(tmp_path_factory):
    """A policy not in the paper: (49) plus a height-feedback term c (z0 - z*)."""
    pol = Policy.from_string("omega*t + k*acos(z0) + alpha_A + c*(z0 - zs)",
                             parse_params(["omega=14", "k=1", "alpha_A=pi", "c=1/2", "zs=0.88"]))
    out = tmp_path_factory.mktemp("an")
    return out, pol, write_analysis(out, slip2d(), pol, dps=20, strides=40)


def test_analysis_json_has_the_contract_keys(new_policy_result):
    out, _, res = new_policy_result
    data = json.loads((out / "analysis.json").read_text())
    for key in ("det", "det_at_symmetric_fixed_point", "globally_singular", "residual", "involution"):
        assert key in data["symbolic"]
    for key in ("x", "eigenvalues", "stability", "det", "symmetric"):
        assert key in data["fixed_points"][0]
    assert "velocity_sensing" in data["sensing"]
    assert (out / "analysis.md").read_text().startswith("# symfactor analyze")
    assert (out / "phase_portrait.png").stat().st_size > 1000


def test_closed_form_determinant_matches_the_jacobian(new_policy_result):
    _, _, res = new_policy_result
    for f in res["fixed_points"]:
        assert f["symmetric"]
        assert float(f["abs_difference"]) < 1e-17  # dps 20
        with mpmath.workdps(20):
            assert abs(abs(mpmath.mpf(f["det"])) - mpmath.mpf(f["det_closed_form"])) < mpmath.mpf(10) ** -17


def test_new_policy_verdicts_from_independent_routes(new_policy_result):
    _, pol, res = new_policy_result
    s = res["symbolic"]
    assert s["globally_singular"] is False and s["involution"] is False  # c != 0 breaks the form (53)
    assert res["sensing"]["velocity_sensing"] is False and res["sensing"]["uses"] == ["z0"]
    # stability of the first fixed point against the double-precision path's eigenvalues
    from symfactor.numeric.fast import FastReturnMap

    f = res["fixed_points"][0]
    fm = FastReturnMap(slip2d(), pol)
    ev = np.linalg.eigvals(fm.jacobian(np.array([float(v) for v in f["x"]])))
    rho = np.max(np.abs(ev))
    assert abs(rho - float(f["spectral_radius"])) < 1e-10
    assert (f["stability"] == "asymptotically stable") == (rho < 1)


def test_singular_policy_is_reported_singular():
    res = analyze(slip2d(), constant_angle(sp.Rational(1, 2)), dps=16, max_fixed_points=1)
    assert res["symbolic"]["globally_singular"] is True
    assert res["sensing"]["velocity_sensing"] is True  # apex detection (Section 3.3.1)
    f = res["fixed_points"][0] if res["fixed_points"] else None
    assert f is not None and f["singular"] is True  # det = 0; stability is the eigenvalue class (issue 8)
    rho = max(abs(complex(float(re), float(im))) for re, im in f["eigenvalues"])
    assert f["stability"] == ("asymptotically stable" if rho < 1 else "unstable")


def test_paper_policy_k1_is_an_involution():
    res = analyze(slip2d(), rhex(14, 1, sp.pi), dps=16, max_fixed_points=1)
    assert res["symbolic"]["involution"] is True
    f = res["fixed_points"][0]
    assert f["stability"] == "neutral"
    assert abs(float(f["x"][0]) - 0.8772) < 5e-5 and abs(float(f["x"][1]) + 0.0764) < 5e-5
    assert "Fixed point 1" in markdown(res)


def test_bad_input():
    with pytest.raises(InvalidPolicy):
        analyze(slip2d(), Policy(sp.Symbol("k", real=True) * sp.Symbol("t", real=True), {}))  # k has no value
    with pytest.raises(InvalidParameter):
        analyze(slip2d(), rhex(14, 1, sp.pi), dps=3)


def test_cli_analyze_exit_codes(tmp_path, capsys):
    from symfactor.proofs.cli import main

    rc = main(["analyze", "--policy", "__import__('os')", "--out", str(tmp_path)])
    assert rc == 2
    assert "invalid expression" in capsys.readouterr().err
    rc = main(["analyze", "--policy", "2*pi - beta", "--param", "beta=1/2", "--active-after", "apex",
               "--guess", "0.87758,-0.0736", "--dps", "16", "--no-portrait", "--json", "--out", str(tmp_path)])
    assert rc == 0
    data = json.loads(capsys.readouterr().out)
    assert data["symbolic"]["globally_singular"] is True


def test_fixed_points_polish_the_candidates_of_one_scan(monkeypatch):
    """All candidates come from ONE scan (not one scan per candidate); each is a fixed point of R."""
    import symfactor.numeric.fixed_point as fpm
    from symfactor.numeric.return_map import ReturnMap
    from symfactor.proofs.analyze import _fixed_points

    calls = []
    real = fpm.symmetric_candidates

    def counting(*args, **kw):
        calls.append(kw.get("limit"))
        return real(*args, **kw)

    monkeypatch.setattr(fpm, "symmetric_candidates", counting)
    pol = rhex(14, 1, sp.pi)
    fps, errors = _fixed_points(slip2d(), pol, None, 16, 3)
    assert calls == [3] and not errors and len(fps) >= 2
    rm = ReturnMap(slip2d(), pol, dps=16)
    with mpmath.workdps(16):
        for fp in fps:  # independent of the scan: R(x) = x evaluated afresh
            assert max(abs(a - b) for a, b in zip(rm.R(fp.x).x, fp.x)) < mpmath.mpf(10) ** -14
    assert len({mpmath.nstr(fp.x[0], 8) for fp in fps}) == len(fps)  # distinct fixed points


def test_fixed_points_report_energy_too_low_and_an_empty_scan():
    from symfactor.proofs.analyze import _fixed_points

    fps, errors = _fixed_points(slip2d(E0="1/2"), rhex(14, 1, sp.pi), None, 16, 3)
    assert fps == [] and len(errors) == 1 and "InvalidParameter" in errors[0] and "'E0'" in errors[0]
    fps, errors = _fixed_points(slip2d(E0="1"), rhex(14, 1, sp.pi), None, 16, 3)
    assert fps == [] and len(errors) == 1 and "no symmetric fixed point found" in errors[0]
    assert "residual" not in errors[0]
