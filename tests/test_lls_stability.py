"""Stability of the LLS gait against the hip offset d: location and type of the change, the command."""

import json

import mpmath
import pytest

from symfactor.numeric.hybrid_continuation import stability_change
from symfactor.proofs.cli import main
from symfactor.symbolic.models.lls import lls


def test_stable_gait_loses_stability_at_d0_through_minus_one():
    """Bracket [-3e-4, 4e-4] (0 is no grid point): regula falsi on prod(|lambda| - 1)."""
    c = stability_change(lls(), "d", "-0.0003", "0.0004", ["-0.1732", "0.158"], dps=15, tol="1e-9")
    with mpmath.workdps(15):
        assert abs(c.value) <= 2 * c.tol and c.tol <= mpmath.mpf("1e-9")
        assert abs(c.eigenvalue + 1) < mpmath.mpf("1e-6")
    assert c.kind == "flip (period doubling)" and c.stable_side == "below"


def test_continuation_command_writes_json_and_figure(tmp_path, capsys):
    out = tmp_path / "cont"
    rc = main(["continuation", "--model", "lls", "--vary", "d=-0.0005:0.0005:3", "--guess=-0.1733,0.264",
               "--dps", "15", "--out", str(out), "--json"])
    assert rc == 0
    obj = json.loads(capsys.readouterr().out)
    assert [c["kind"] for c in obj["changes"]] == ["flip (period doubling)"]
    assert [p["stability"] for p in obj["branches"][0]["points"]] == ["asymptotically stable", "neutral", "unstable"]
    assert (out / "eigenvalue_moduli.png").stat().st_size > 1000 and (out / "continuation.json").exists()


@pytest.mark.parametrize("vary", ["d=1:0:3", "d=0:1", "nope=0:1:3", "d=0:0.001:1"])
def test_bad_vary_exits_2(vary, capsys):
    assert main(["continuation", "--model", "lls", "--vary", vary]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
