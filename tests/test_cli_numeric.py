"""Tests of ``symfactor fixed-point`` and ``symfactor orbit`` (issue-3 CLI contract).

The parser is built with only the numeric subcommands (``cli.COMMANDS`` patched), so these
tests do not depend on the other subcommand modules.
"""

import json

import mpmath
import pytest

from cli_helpers import numeric_only, run as _run  # noqa: F401  (numeric_only is autouse)
from symfactor.proofs import cli
from test_numeric_fixed_point import independent_symmetric_fixed_point  # tests/ is on sys.path (rootdir conftest)

RHEX = ["--policy", "omega*t + k*acos(z0) + alpha_A", "--param", "omega=14", "--param", "alpha_A=pi"]


def test_fixed_point_json_contract(capsys):
    code, out, err = _run(capsys, ["fixed-point", *RHEX, "--param", "k=1", "--guess", "0.8772,-0.0764", "--json"])
    assert code == 0, err
    obj = json.loads(out)
    assert set(obj) == {"x", "coordinates", "residual", "iterations", "eigenvalues", "det", "stability",
                        "singular", "symmetric", "symmetry_residual", "dps", "apex", "precision"}
    assert obj["coordinates"] == ["z", "zd"] and obj["dps"] == 30 and obj["symmetric"] is True
    assert obj["precision"]["dps"] == 30 and obj["precision"]["working_dps"] > 30  # what the map worked at
    assert obj["stability"] == "neutral" and obj["singular"] is False and isinstance(obj["iterations"], int)
    assert set(obj["apex"]) == {"height", "forward_speed"}
    assert all(isinstance(v, str) for v in obj["x"]) and len(obj["x"][0]) >= 30
    assert all(len(p) == 2 and all(isinstance(v, str) for v in p) for p in obj["eigenvalues"])
    (zb, zdb), _ = independent_symmetric_fixed_point("1")  # odefun + findroot, no symfactor.numeric code
    with mpmath.workdps(30):
        assert abs(mpmath.mpf(obj["x"][0]) - zb) < mpmath.mpf("1e-15")
        assert abs(mpmath.mpf(obj["x"][1]) - zdb) < mpmath.mpf("1e-15")
        assert mpmath.mpf(obj["residual"]) <= mpmath.mpf("1e-30")


def test_fixed_point_without_guess_and_other_dps(capsys):
    code, out, err = _run(capsys, ["fixed-point", *RHEX, "--param", "k=1/6", "--dps", "20", "--json"])
    assert code == 0, err
    obj = json.loads(out)
    assert obj["dps"] == 20 and obj["stability"] == "asymptotically stable"


def test_orbit_json_contract(capsys):
    code, out, err = _run(capsys, ["orbit", *RHEX, "--param", "k=1", "--x0", "0.88,-0.1", "--strides", "3",
                                   "--dps", "20", "--json"])
    assert code == 0, err
    obj = json.loads(out)
    assert set(obj) == {"points", "status", "message", "dps", "precision"}
    assert obj["dps"] == 20 and obj["precision"]["dps"] == 20 and obj["precision"]["working_dps"] > 20
    assert obj["status"] == "ok" and len(obj["points"]) == 4 and obj["points"][0] == ["0.88", "-0.1"]


def test_orbit_fall_is_reported_not_raised(capsys):
    code, out, err = _run(capsys, ["orbit", "--policy", "3.1 + 0*t", "--x0", "0.9,-0.2", "--strides", "3", "--json"])
    assert code == 0
    obj = json.loads(out)
    assert obj["status"] == "fell" and "stride 1" in obj["message"]


@pytest.mark.parametrize("argv,needle", [
    (["fixed-point", *RHEX, "--json"], "unknown name 'k'"),                       # k missing
    (["fixed-point", *RHEX, "--param", "k=1", "--guess", "0.9", "--json"], "--guess"),   # wrong length
    (["fixed-point", *RHEX, "--param", "k=1", "--guess", "0.9,abc", "--json"], "guess"),
    (["fixed-point", *RHEX, "--param", "k=1", "--dps", "5", "--json"], "--dps"),
    (["fixed-point", "--policy", "__import__('os')", "--json"], "invalid expression"),
    (["orbit", *RHEX, "--param", "k=1", "--x0", "0.9,-3", "--strides", "2"], "too low"),  # energy
    (["orbit", *RHEX, "--param", "k=1", "--x0", "1.2,-0.1", "--strides", "2"], "off the Poincare section"),
    (["orbit", "--policy", "0*t", "--x0", "0.9,-0.2", "--strides", "2"], None),             # toe below ground -> fell
    (["fixed-point", *RHEX, "--param", "k=1", "--guess", "0.8772,-0.0764", "--E0", "0.5"], "too low"),
    (["fixed-point", *RHEX, "--param", "k=1", "--E0", "0.5"], "parameter 'E0': received 1/2, expected E0 > 0.96153846"),
    (["fixed-point", *RHEX, "--param", "k=1", "--E0", "1", "--dps", "15"], "no symmetric fixed point found"),
    (["fixed-point", "--policy", "1/2", "--active-after", "apex", "--dps", "15"], "the leg is on the wrong side"),
    (["fixed-point", *RHEX, "--param", "k=1", "--scan-points", "1"], "'--scan-points': received 1"),
    (["fixed-point", *RHEX, "--param", "k=1", "--scan-points", "100000"], "between 3 and 2000"),
    (["fixed-point", *RHEX, "--param", "k=1", "--refine", "-1"], "'--refine'"),
    (["fixed-point", *RHEX, "--param", "k=1", "--max-iter", "0"], "'--max-iter'"),
    (["fixed-point", *RHEX, "--param", "k=1", "--all", "--guess", "0.88,-0.07"], "'--all'"),
    (["orbit", *RHEX, "--param", "k=1", "--x0", "0.88,-0.1", "--strides", "100001"], "between 0 and 100000"),
    (["orbit", *RHEX, "--param", "k=1", "--x0", "0.88,-0.1", "--strides", "2", "--json", "--jsonl"], "--jsonl"),
])
def test_bad_input_exits_2_with_one_line(capsys, argv, needle):
    code, out, err = _run(capsys, argv)
    if needle is None:
        assert code == 0 and "fell" in out
        return
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("symfactor: error:") and needle in lines[0]
    assert "Traceback" not in err


def test_human_readable_output(capsys):
    code, out, err = _run(capsys, ["fixed-point", *RHEX, "--param", "k=2", "--guess", "0.88,-0.06", "--dps", "15"])
    assert code == 0 and "unstable" in out and "det DR" in out and "singular    False" in out


def test_constant_angle_gait_reads_its_eigenvalue_class_and_singular_separately(capsys):
    """(44) is globally singular: det = 0 at every fixed point, yet its class is the eigenvalues' (issue 8)."""
    code, out, err = _run(capsys, ["fixed-point", "--policy", "2*pi - beta", "--param", "beta=1/2",
                                   "--active-after", "apex", "--dps", "20", "--json", "--all"])
    assert code == 0, err
    objs = json.loads(out)
    assert isinstance(objs, list) and objs
    for o in objs:
        rho = max(abs(complex(float(re), float(im))) for re, im in o["eigenvalues"])
        assert o["singular"] is True and abs(float(o["det"])) < 1e-15
        assert o["stability"] == ("asymptotically stable" if rho < 1 else "unstable")


def test_orbit_jsonl_streams_points_then_status(capsys):
    code, out, err = _run(capsys, ["orbit", *RHEX, "--param", "k=1", "--x0", "0.88,-0.1", "--strides", "3",
                                   "--dps", "20", "--jsonl"])
    assert code == 0, err
    lines = [json.loads(s) for s in out.strip().splitlines()]
    assert [ln["stride"] for ln in lines[:-1]] == [0, 1, 2, 3] and lines[-1] == {"status": "ok", "message": "",
                                                                                 "strides": 3}
    # the streamed points are those of the one-object contract
    code, out2, _ = _run(capsys, ["orbit", *RHEX, "--param", "k=1", "--x0", "0.88,-0.1", "--strides", "3",
                                  "--dps", "20", "--json"])
    assert [ln["x"] for ln in lines[:-1]] == json.loads(out2)["points"]


def test_orbit_jsonl_reports_a_fall_as_the_last_line(capsys):
    code, out, err = _run(capsys, ["orbit", "--policy", "3.1 + 0*t", "--x0", "0.9,-0.2", "--strides", "3", "--jsonl"])
    lines = [json.loads(s) for s in out.strip().splitlines()]
    assert code == 0 and len(lines) == 2 and lines[-1]["status"] == "fell" and lines[-1]["strides"] == 0


def test_help_states_the_limits(capsys):
    for cmd, needles in (("fixed-point", ["2000", "--scan-points", "--refine", "--max-iter", "SI units"]),
                         ("orbit", ["100000", "--jsonl"])):
        with pytest.raises(SystemExit):
            cli.main([cmd, "--help"])
        out = capsys.readouterr().out
        assert all(n in out for n in needles), (cmd, needles)


def test_console_script_end_to_end():
    """The installed ``symfactor`` entry point: JSON on success, exit 2 + one line on bad input."""
    import shutil
    import subprocess

    exe = shutil.which("symfactor")
    assert exe is not None, "the console script 'symfactor' is not installed (pip install -e .)"
    base = [exe]
    ok = subprocess.run(base + ["fixed-point", *RHEX, "--param", "k=1", "--guess", "0.8772,-0.0764", "--dps", "15",
                                "--json"], capture_output=True, text=True, timeout=300)
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["stability"] == "neutral"
    bad = subprocess.run(base + ["orbit", *RHEX, "--param", "k=1", "--x0", "0.9,-3", "--strides", "2"],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "Traceback" not in bad.stderr
