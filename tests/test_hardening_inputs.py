"""Issue 8, items 1-3: one test per class of hostile input found by the new-user trial.

Every refusal must be exit status 2 with ONE line on stderr that names the input (the policy
text, the option) and says what was expected -- never a traceback, a hang or a made-up name.
Accepted inputs of the same classes (long chains) are checked against an independently built
SymPy value.
"""

import json
import time

import pytest
import sympy as sp

from symfactor.proofs.cli import main
from symfactor.symbolic.expressions import MAX_DEPTH, MAX_LENGTH

RHEX = "omega*t + k*acos(z0) + alpha_A"
RHEX_PARAMS = ["--param", "omega=14", "--param", "k=1/6", "--param", "alpha_A=4"]
t_sym = sp.Symbol("t", real=True)


def _run(capsys, argv):
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse errors
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def _refused(capsys, argv, *needles, seconds: float = 20.0):
    """Run ``argv``; assert exit 2, one line, every needle in it, within ``seconds``; return the line."""
    start = time.monotonic()
    code, out, err = _run(capsys, argv)
    elapsed = time.monotonic() - start
    line = err.strip()
    assert code == 2, (code, out[-300:], err[-600:])
    assert "\n" not in line and "Traceback" not in line, err
    assert line.startswith("symfactor: error: "), line
    for needle in needles:
        assert needle in line, (needle, line)
    assert elapsed < seconds, f"took {elapsed:.1f} s"
    return line


# ----------------------------------------------------------------------------- singular at t = 0
SINGULAR = [RHEX + " + 1/t", RHEX + " + log(t)", RHEX + " + 1/(t*z0)"]


@pytest.mark.parametrize("policy", SINGULAR)
def test_policy_singular_at_liftoff_fixed_point(capsys, policy):
    _refused(capsys, ["fixed-point", "--policy", policy, *RHEX_PARAMS, "--dps", "15"], policy, "t=0", "singular")


def test_policy_singular_at_liftoff_orbit(capsys):
    policy = SINGULAR[0]
    _refused(capsys, ["orbit", "--policy", policy, *RHEX_PARAMS, "--x0", "0.9,0.1", "--strides", "2", "--dps", "15"],
             policy, "t=0")


def test_policy_singular_at_liftoff_analyze_writes_nothing(capsys, tmp_path):
    policy = SINGULAR[0]
    out = tmp_path / "an"
    _refused(capsys, ["analyze", "--policy", policy, *RHEX_PARAMS, "--dps", "15", "--out", str(out)], policy, "t=0")
    assert not out.exists() or not any(out.iterdir())


def test_apex_policy_singular_at_apex(capsys):
    policy = "2*pi - beta + 1/(t - zd0)"
    _refused(capsys, ["orbit", "--policy", policy, "--param", "beta=1.2", "--active-after", "apex",
                      "--x0", "0.9,0.1", "--strides", "1", "--dps", "15"], policy, "apex t=zd0")


# ----------------------------------------------------------------------------- infinite constants
@pytest.mark.parametrize("snippet", ["log(0)", "0**-1", "0^(-2)", "tan(pi/2)", "log(1-1)"])
@pytest.mark.parametrize("command", [["derive", "det"], ["fixed-point", "--dps", "15"]])
def test_infinite_constant_is_named_not_an_unused_parameter(capsys, snippet, command):
    policy = f"omega*t + {snippet}"
    line = _refused(capsys, [*command, "--policy", policy, "--param", "omega=14"],
                    policy, "infinite or undefined constant")
    assert "parameter of the policy" not in line and "check the spelling" not in line


@pytest.mark.parametrize("name", ["zoo", "nan", "oo", "inf", "I"])
def test_sympy_names_are_unknown_names(capsys, name):
    policy = f"omega*t + {name}"
    line = _refused(capsys, ["derive", "det", "--policy", policy, "--param", "omega=14"], policy,
                    f"unknown name '{name}'")
    assert "parameter of the policy" not in line


# ----------------------------------------------------------------------------- nesting and long chains
def test_long_sum_chain_is_accepted_without_recursion(capsys):
    policy = "+".join(["t"] * 999)
    code, out, err = _run(capsys, ["derive", "det", "--policy", policy, "--json"])
    assert code == 0, err
    det = sp.sympify(json.loads(out)["det"])  # reading our own output back (trusted text)
    z0, zd0 = sp.symbols("z0 zd0")
    t = sp.Symbol("t")
    expected = 999 * sp.sin(999 * t) / (zd0 - t + 999 * sp.sin(999 * t))  # eq. (31) with phi = 999 t
    assert sp.simplify(det - expected) == 0


@pytest.mark.parametrize("n, sign", [(1500, 1), (1499, -1)])
def test_long_sign_chain_is_accepted(capsys, n, sign):
    code, out, err = _run(capsys, ["derive", "det", f"--policy={'-' * n}t", "--json"])
    assert code == 0, err
    t, zd0 = sp.symbols("t zd0")
    expected = sign * sp.sin(sign * t) / (zd0 - t + sign * sp.sin(sign * t))
    assert sp.simplify(sp.sympify(json.loads(out)["det"]) - expected) == 0


@pytest.mark.parametrize("policy, needle", [
    ("**".join(["t"] * 600), "nested 600 levels"),
    ("sin(" * 100 + "t" + ")" * 100, "nested 101 levels"),
    ("(" * 300 + "t" + ")" * 300, "too many nested parentheses"),
    ("t*(1+" * 40 + "t" + ")" * 40, "levels deep"),  # alternating * and + nest; a chain of one kind does not
])
def test_deep_nesting_is_refused(capsys, policy, needle):
    line = _refused(capsys, ["derive", "det", f"--policy={policy}"], needle, seconds=5)
    assert policy[:60] in line  # the input is named (shown by head and tail when long)
    assert str(MAX_DEPTH) in line or "parentheses" in line


def test_over_long_policy_is_refused(capsys):
    policy = "+".join(["t"] * (MAX_LENGTH // 2 + 1))
    _refused(capsys, ["derive", "det", "--policy", policy], f"longer than {MAX_LENGTH} characters", seconds=5)


# ----------------------------------------------------------------------------- exponent towers
TOWER = "((((9**64)**64)**64)**64)"


@pytest.mark.parametrize("argv, needles", [
    (["derive", "det", "--policy", f"t*{TOWER}"], [f"t*{TOWER}", "magnitude"]),
    (["fixed-point", "--policy", f"{RHEX} + {TOWER}", *RHEX_PARAMS, "--dps", "15"], ["magnitude"]),
    (["fixed-point", "--policy", RHEX, *RHEX_PARAMS, "--gamma", TOWER, "--dps", "15"], ["'--gamma'", TOWER]),
    (["fixed-point", "--policy", RHEX, *RHEX_PARAMS, "--E0", TOWER, "--dps", "15"], ["'--E0'", TOWER]),
    (["derive", "det", "--policy", "omega*t", "--param", f"omega={TOWER}"], ["'omega'", TOWER]),
    (["derive", "det", "--policy", "t*exp(exp(exp(10)))"], ["exp(exp(10))", "magnitude"]),
    (["derive", "det", "--policy", "(t**64)**64"], ["after combining powers"]),
    (["derive", "det", "--policy", "t**(9**64)"], ["exponent 9**64"]),
    (["derive", "det", "--policy", "t**t**t**t**t**t"], ["t**t**t**t**t**t", "power tower"]),
    # harmless as symbols, enormous once the parameter's value is in place (potential parsed twice)
    (["fixed-point", "--potential", "gamma/2*(zeta-1)**2*c**c**c**c", "--param", "c=9", "--policy", RHEX,
      *RHEX_PARAMS, "--dps", "15"], ["c**c**c", "magnitude"]),
])
def test_exponent_towers_refused_at_once(capsys, argv, needles):
    _refused(capsys, argv, *needles, seconds=3)


# ----------------------------------------------------------------------------- model constants and --dps
@pytest.mark.parametrize("option, value, name", [
    ("--E0", "1e300", "'E0'"), ("--E0", "10001", "'E0'"), ("--gamma", "1e5", "'gamma'"),
    ("--gamma", "1e300", "'gamma'"),
])
def test_model_constants_have_sanity_bounds(capsys, option, value, name):
    _refused(capsys, ["fixed-point", "--policy", RHEX, *RHEX_PARAMS, option, value, "--dps", "15"], name, "<=",
             seconds=5)


@pytest.mark.parametrize("extra, name", [(["--I", "1e-3"], "'I'"), (["--I", "1e5"], "'I'"),
                                         (["--param", "c_tt=1e5"], "'c_tt'"), (["--param", "c_tp=-2e4"], "'c_tp'")])
def test_pitch_constants_have_sanity_bounds(capsys, extra, name):
    _refused(capsys, ["fixed-point", "--model", "slip3d", "--policy", "2*pi - beta - theta0 - thetad0*t",
                      "--param", "beta=1.07", *extra, "--dps", "15"], name, "<=", seconds=5)


@pytest.mark.parametrize("dps", ["101", "1000", "14"])
def test_dps_upper_limit(capsys, dps):
    _refused(capsys, ["fixed-point", "--policy", RHEX, *RHEX_PARAMS, "--dps", dps], "'--dps'", dps, "15 and 100")


# ----------------------------------------------------------------------------- derive: complex or infinite policies
@pytest.mark.parametrize("policy, needle", [
    ("t*2**(100*sqrt(-1))", "imaginary unit"),
    ("t + sqrt(-1)", "imaginary unit"),
    ("t*log(0) + z0", "infinite or undefined constant"),
    ("t + acos(2)", "acos(2)"),
    ("t + sqrt(1 - E0)", "imaginary unit"),  # complex only once the model's E0 = 2.1 is substituted
    ("t*(-8)**(1/3)", "not real"),
])
@pytest.mark.parametrize("sub", ["det", "singular", "involution"])
def test_derive_refuses_complex_or_infinite_policies(capsys, policy, needle, sub):
    _refused(capsys, ["derive", sub, "--policy", policy], policy, needle)


# ----------------------------------------------------------------------------- messages naming the real problem
def test_cyrillic_lookalike_is_named_not_a_made_up_parameter(capsys):
    policy = "\u043emega*t + k*acos(z0) + alpha_A"
    line = _refused(capsys, ["derive", "det", "--policy", policy, *RHEX_PARAMS], policy,
                    "CYRILLIC SMALL LETTER O", "U+043E", "position 0")
    assert "'mega'" not in line


def test_cyrillic_lookalike_in_param_name(capsys):
    line = _refused(capsys, ["derive", "det", "--policy", "omega*t", "--param", "\u043emega=14"],
                    "'--param'", "CYRILLIC SMALL LETTER O")
    assert "'mega'" not in line


def test_cyrillic_lookalike_in_potential(capsys):
    _refused(capsys, ["derive", "det", "--policy", "t", "--potential", "g*(zeta - 1)**2/2", "--param", "g=10",
                      "--param", "\u0261=1"], "'--param'", "LATIN SMALL LETTER SCRIPT G")


@pytest.mark.parametrize("text, needle", [("t\x00", "control character"), ("t\u200b+1", "ZERO WIDTH SPACE"),
                                          ("\uff54", "FULLWIDTH LATIN SMALL LETTER T")])
def test_invisible_and_fullwidth_characters_are_named(capsys, text, needle):
    _refused(capsys, ["derive", "det", "--policy", text], needle)


@pytest.mark.parametrize("item", ["k", "k:1", "k 1"])
@pytest.mark.parametrize("with_k", [False, True])
def test_param_without_equals_says_name_value(capsys, item, with_k):
    # also when k is given properly as well: a missing '=' is not reported as a repeated name
    _refused(capsys, ["derive", "det", "--policy", RHEX, "--param", "omega=14", "--param", "alpha_A=4",
                      *(["--param", "k=1"] if with_k else []), "--param", item], "NAME=VALUE", repr(item))


def test_long_input_is_shown_shortened_on_one_line(capsys):
    policy = "+".join(["t"] * 500) + "+log(0)"
    line = _refused(capsys, ["derive", "det", "--policy", policy], "infinite or undefined constant log(0)")
    assert len(line) < 600 and "characters)" in line


# ----------------------------------------------------------------------------- the same bounds in the Python API
@pytest.mark.parametrize("kwargs, name", [({"E0": 10**5}, "E0"), ({"E0": "1e300"}, "E0"), ({"gamma": 10**4 + 1}, "gamma")])
def test_api_model_bounds_2d(kwargs, name):
    from symfactor.symbolic.errors import InvalidParameter
    from symfactor.symbolic.models import slip2d

    with pytest.raises(InvalidParameter) as info:
        slip2d(**kwargs)
    assert info.value.name == name


def test_api_model_bounds_3d_and_corners_accepted():
    from symfactor.symbolic.errors import InvalidParameter
    from symfactor.symbolic.models import MODEL_BOUNDS, slip2d, slip3d

    slip2d(E0=MODEL_BOUNDS["E0"][1], gamma=MODEL_BOUNDS["gamma"][1])  # the corners themselves are allowed
    slip3d(I=MODEL_BOUNDS["I"][0])
    with pytest.raises(InvalidParameter) as info:
        slip3d(I=sp.Rational(1, 101))
    assert info.value.name == "I"
    with pytest.raises(InvalidParameter) as info:
        slip3d(params={"c_tt": 10**4 + 1})
    assert info.value.name == "c_tt"


@pytest.mark.parametrize("make, needle", [(lambda t: t + sp.log(0), "infinite or undefined"),
                                          (lambda t: sp.zoo * t, "infinite or undefined"),
                                          (lambda t: 3 + 1 / t, "singular at liftoff t=0"),
                                          (lambda t: sp.log(t), "singular at liftoff t=0")])
def test_api_policies_built_in_python_are_refused_before_evaluation(make, needle):
    # a Policy made from a SymPy expression bypasses the parser: the numeric compiler refuses it
    # (before: KeyError('ComplexInfinity') from lambdify, or a ZeroDivisionError at t = 0)
    from symfactor.numeric.flight import touchdown
    from symfactor.symbolic.errors import InvalidPolicy
    from symfactor.symbolic.models import slip2d, t
    from symfactor.symbolic.policy import Policy

    with pytest.raises(InvalidPolicy, match=needle):
        touchdown(slip2d(), Policy(make(t)), ["0.9", "0.1"], dps=15)


@pytest.mark.parametrize("policy, extra", [("alpha_A**294634.52752005286**alpha_A", ["--param", "alpha_A=4"]),
                                           ("E0**294634.52752005286**E0", [])])
def test_parameter_values_are_checked_like_constants(capsys, policy, extra):
    # parameters are symbols while parsing; their values (and E0's) must pass the same constant limits,
    # else substituting them made SymPy expand 4**(7.5e21) (found by the CLI fuzz: > 3 GB)
    _refused(capsys, ["derive", "det", "--policy", policy, *extra], policy, seconds=5)


# ----------------------------------------------------------------------------- vectors (--guess, --x0)
@pytest.mark.parametrize("argv", [
    ["fixed-point", "--policy", RHEX, *RHEX_PARAMS, "--guess", "1/0,1", "--dps", "15"],
    ["orbit", "--policy", RHEX, *RHEX_PARAMS, "--x0", "1/0,1", "--strides", "1", "--dps", "15"],
    ["fixed-point", "--model", "lls", "--guess", "log(0),1"],
    ["prove", "--policy", RHEX, *RHEX_PARAMS, "--guess", "1/0,1"],
    ["continuation", "--model", "lls", "--vary", "d=-0.001:0.001:2", "--guess", "1/0,1"],
])
def test_vector_entries_go_through_the_whitelist(capsys, argv):
    """A ``--guess``/``--x0`` entry such as 1/0 is refused in one line (was a ZeroDivisionError traceback)."""
    option = "--guess" if "--guess" in argv else "--x0"
    _refused(capsys, argv, f"'{option}'", "entry", seconds=10)


# ----------------------------------------------------------------------------- derive's time limit
def _heavy_policy() -> str:
    """Within every parser limit, yet far too heavy for SymPy to differentiate in a second."""
    terms = []
    for j in range(1, 9):
        s = f"z0*{j}+zd0"
        for i in range(4):
            s = f"acos(sin({s})*t/{j + i + 1})"
        terms.append(s)
    return "+".join(terms)


def test_derive_time_limit_answers_in_one_line(capsys):
    _refused(capsys, ["derive", "det", "--policy", _heavy_policy(), "--time-limit", "1"],
             "derive det did not finish within 1 s", "--time-limit", seconds=10)


@pytest.mark.parametrize("value", ["0", "-1", "1e9", "nan"])
def test_derive_time_limit_range(capsys, value):
    _refused(capsys, ["derive", "det", "--policy", "t", "--time-limit", value], "'--time-limit'", seconds=5)


def test_derive_involution_with_a_policy_complex_on_the_flight(capsys):
    """acos of a value beyond [-1, 1] on the flight: undecided with the reason, not a TypeError."""
    code, out, err = _run(capsys, ["derive", "involution", "--policy", _heavy_policy(), "--json"])
    assert code == 0, err
    assert json.loads(out)["status"] in {"undecided", "refuted", "numerical evidence", "proved"}


def test_closed_pipe_is_not_a_traceback():
    import subprocess
    import sys

    proc = subprocess.run(f"{sys.executable} -m symfactor.proofs.cli check --list | head -1", shell=True,
                          capture_output=True, text=True, timeout=120)
    assert "Traceback" not in proc.stderr and proc.stderr == "", proc.stderr
