"""Shared CLI rules: every --param is used, model constants have their own options, limits."""

import pytest

from symfactor.proofs.cli import main

POLICY = ["--policy", "omega*t + k*acos(z0) + alpha_A", "--param", "omega=14", "--param", "k=1", "--param", "alpha_A=pi"]


@pytest.mark.parametrize("extra, needle", [
    (["--param", "foo=1"], "parameter 'foo'"),
    (["--param", "E0=3"], "--E0 VALUE"),
    (["--param", "gamma=100"], "--gamma VALUE"),
    (["--param", "k=2"], "given once"),
    (["--gamma", "0"], "positive leg stiffness"),
    (["--E0", "-1"], "positive total energy"),
    (["--E0", "__import__('os')"], "parameter '--E0'"),
    (["--dps", "5"], "--dps"),
    (["--dps", "2000"], "--dps"),
])
def test_bad_input_exits_2_with_one_line(capsys, extra, needle):
    assert main(["fixed-point", *POLICY, *extra, "--json"]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err and "Traceback" not in err


def test_unusable_out_dir_is_named(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["derive", "latex", "--out", str(blocker)]) == 2
    assert "'--out'" in capsys.readouterr().err


def test_pitch_potential_constants_are_model_params(capsys):
    # c_tt is a parameter of slip3d's default potential: accepted, so the failure is the guess length
    code = main(["fixed-point", "--model", "slip3d", "--policy", "2*pi - beta - theta0 - thetad0*t", "--param", "beta=1",
                 "--param", "c_tt=5", "--guess", "1,2,3"])
    assert code == 2 and "--guess" in capsys.readouterr().err


def test_dps_limits_of_the_command_line():
    from symfactor.proofs.cli_common import DPS_HELP, DPS_RANGE, check_dps
    from symfactor.symbolic.errors import InvalidParameter

    lo, hi = DPS_RANGE
    assert check_dps(lo) == lo and check_dps(hi) == hi
    for bad in (lo - 1, hi + 1, 10**6, "30", 30.0, True):
        with pytest.raises(InvalidParameter, match="--dps"):
            check_dps(bad)
    assert f"{lo}..{hi}" in DPS_HELP


def test_param_names_are_read_by_the_parser(capsys):
    # a Cyrillic look-alike is named; before, a regex turned 'оmega' into a parameter 'mega'
    code = main(["derive", "det", "--policy", "\u043emega*t", "--param", "omega=14"])
    err = capsys.readouterr().err
    assert code == 2 and "CYRILLIC SMALL LETTER O" in err and "'mega'" not in err
