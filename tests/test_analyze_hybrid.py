"""``symfactor analyze --model lls``: fixed points, reversors, generic claims and a phase portrait.

Checks by independent routes: the fixed points are re-evaluated with the return map at twice the
precision; the phase portrait's contraction rate near the stable gait (iterates of the nonlinear
map) must approach the spectral radius of the variational Jacobian; the claims are those of
``symfactor models --claims`` (same model, same fixed point) and the reversor verdicts those of
``symfactor models --json``.
"""

import json

import mpmath
import numpy as np
import pytest

from symfactor.numeric.hybrid_map import HybridMap
from symfactor.proofs.cli import main
from symfactor.symbolic.models.lls import lls

DPS = 15


@pytest.fixture(scope="module")
def analysis(tmp_path_factory):
    out = tmp_path_factory.mktemp("lls_analyze") / "an"
    rc = main(["analyze", "--model", "lls", "--dps", str(DPS), "--strides", "6", "--scan-points", "5",
               "--out", str(out)])
    assert rc == 0
    return out, json.loads((out / "analysis.json").read_text())


def test_files_and_fixed_points(analysis):
    out, r = analysis
    for name in ("analysis.json", "analysis.md", "phase_portrait.png", "phase_portrait.pdf"):
        assert (out / name).stat().st_size > 200
    assert r["coordinates"] == ["delta", "omega"] and len(r["fixed_points"]) >= 2
    assert {f["stability"] for f in r["fixed_points"]} >= {"asymptotically stable", "unstable"}
    P = HybridMap(lls(), r["section"], 2 * DPS)  # re-evaluated at twice the precision
    with mpmath.workdps(2 * DPS):
        for f in r["fixed_points"]:
            x = [mpmath.mpf(v) for v in f["x"]]
            assert max(abs(a - b) for a, b in zip(P(x).x, x)) < 1e-12


def test_portrait_contracts_at_the_spectral_radius(analysis):
    _out, r = analysis
    stable = [i for i, f in enumerate(r["fixed_points"]) if f["stability"] == "asymptotically stable"]
    assert stable
    orbits = [o for o in r["phase_portrait"]["orbits"] if o["fixed_point"] == stable[0]]
    assert orbits and all(o["status"] == "ok" and len(o["points"]) == 7 for o in orbits)
    rho = float(r["fixed_points"][stable[0]]["spectral_radius"])
    xb = np.array([float(v) for v in r["fixed_points"][stable[0]]["x"]])
    for o in orbits:
        d = [np.linalg.norm(np.array(p) - xb) for p in o["points"]]
        assert d[-1] < d[1]
        assert d[-1] / d[-2] == pytest.approx(rho, abs=0.02)


def test_claims_and_reversors_match_the_models_command(analysis, capsys):
    _out, r = analysis
    assert main(["models", "--model", "lls", "--json"]) == 0
    desc = json.loads(capsys.readouterr().out)
    assert {x["name"]: x["holds"] for x in r["reversors"]} == {x["name"]: x["holds"] for x in desc["reversors"]}
    f = r["fixed_points"][0]
    assert main(["models", "--model", "lls", "--claims", "--json", "--dps", str(DPS), "--guess=" + ",".join(f["x"])]) == 0
    ref = json.loads(capsys.readouterr().out)["claims"]
    assert [(c["ref"], c["statement"], c["verdict"]) for c in f["claims"]] == \
        [(c["ref"], c["statement"], c["verdict"]) for c in ref]
    # a non-symmetric gait (d != 0): Theorem 2 refuted, so Theorem 4 is not claimed
    assert f["symmetric"] is False and not any(c["ref"] == "Theorem 4" for c in f["claims"])  # tested: not None


@pytest.mark.parametrize("argv", [["--policy", "t"], ["--param", "nope=1"], ["--guess", "1"], ["--E0", "2"],
                                  ["--scan-points", "50"]])
def test_bad_hybrid_analyze_input_exits_2(argv, tmp_path, capsys):
    assert main(["analyze", "--model", "lls", *argv, "--out", str(tmp_path / "o")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()
