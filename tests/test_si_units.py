"""The SI front door (issue 8, item 6): unit conversion, angle of attack, and a gait given in SI units
reproduced by an independent dimensional integration.

Independent route: the DIMENSIONAL planar SLIP (mass m, stiffness k, rest length l0, gravity g) is
integrated HERE with scipy ``solve_ivp`` (DOP853, events) from the apex the tool reports in SI
units: ballistic fall to the touchdown height l0 sin(A) (angle of attack A from the horizontal, toe
ahead), stance m r'' = k (l0 - |r|) r/|r| - m g e_z until the leg is back at l0, ballistic rise to the
next apex.  A fixed point of R is a gait whose apex repeats; the SI apex must repeat in SI units.
"""

import json
import math

import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from cli_helpers import numeric_only, run as _run  # noqa: F401  (tests/ is on sys.path; numeric_only is autouse)
from symfactor.proofs import cli
from symfactor.symbolic.errors import InvalidParameter
from symfactor.symbolic.units import SlipUnits, attack_angle_policy_angle

M_KG, K_N_M, L0_M, G = 80.0, 20000.0, 1.0, 9.81
SI = ["--units", "si", "--mass", "80", "--stiffness", "20000", "--leg-length", "1", "--gravity", "9.81"]
AOA = ["--angle-of-attack", "17*pi/45", "--from", "horizontal"]  # 68 degrees from the horizontal


def si_stance(y_foot, u0, m, k, l0, g):
    """Liftoff state ``(Y, Z, VY, VZ)`` of the dimensional stance ``m r'' = k (l0 - |r|) r/|r| - m g e_z``
    (toe at ``(y_foot, 0)``) from the touchdown state ``u0``, by scipy DOP853 with a liftoff event."""

    def field(_t, u):
        Y, Z, VY, VZ = u
        dy, r = Y - y_foot, math.hypot(Y - y_foot, Z)
        f = k * (l0 - r) / (m * r)
        return [VY, VZ, f * dy, f * Z - g]

    def liftoff(_t, u):
        return math.hypot(u[0] - y_foot, u[1]) - l0

    liftoff.terminal, liftoff.direction = True, 1
    sol = solve_ivp(field, (0, 5), u0, method="DOP853", rtol=1e-12, atol=1e-12, events=liftoff, first_step=1e-7)
    (state,) = sol.y_events[0]
    return tuple(state)


def si_apex_to_apex(H, V, A=17 * math.pi / 45, m=M_KG, k=K_N_M, l0=L0_M, g=G):
    """Next apex (height [m], forward speed [m/s]) of the dimensional SLIP from the apex (H, V)."""
    z_td = l0 * math.sin(A)
    t_fall = math.sqrt(2 * (H - z_td) / g)
    y_td, vz_td = V * t_fall, -g * t_fall
    y_foot = y_td + l0 * math.cos(A)  # toe ahead of the body
    _Y, Z, VY, VZ = si_stance(y_foot, [y_td, z_td, V, vz_td], m, k, l0, g)
    assert VZ > 0
    return Z + VZ**2 / (2 * g), VY


def test_conversion_matches_the_dimensional_energy():
    u = SlipUnits.from_user("80", "20000", "1", "9.81")
    assert u.gamma == sp.Rational(20000, 1) / (80 * sp.Rational(981, 100))  # k l0 / (m g)
    # apex state H = 1 m, V = 5 m/s: E = m g H + m V^2 / 2 = 784.8 J + 1000 J, E0 = E / (m g l0)
    E = 80 * 9.81 * 1 + 0.5 * 80 * 25
    assert abs(float(u.E0_from_apex("1", "5")) - E / (80 * 9.81 * 1)) < 1e-14
    assert u.E0_from_apex("1", "5") == u.E0_from_energy("1784.8")  # exact: 2231/981
    assert abs(float(u.time_unit) - math.sqrt(1 / 9.81)) < 1e-15 and abs(float(u.speed_unit) - math.sqrt(9.81)) < 1e-15
    # a 2 m leg and a 0.5 m apex height scale lengths by l0
    u2 = SlipUnits.from_user("80", "20000", "2", "9.81")
    assert u2.gamma == 2 * u.gamma and u2.E0_from_apex("1", "0") == sp.Rational(1, 2)


def test_angle_of_attack_puts_the_toe_ahead_of_the_body():
    for A, ref in (("pi/5", "vertical"), ("17*pi/45", "horizontal"), ("0.3", "horizontal")):
        phi = attack_angle_policy_angle(A, ref)
        assert float(sp.sin(phi)) < 0 < float(sp.cos(phi))  # y = sin(phi) < 0: COM behind the toe; toe below hip
    assert attack_angle_policy_angle("pi/5", "vertical") == 2 * sp.pi - sp.pi / 5
    assert attack_angle_policy_angle("pi/5", "horizontal") == 2 * sp.pi - (sp.pi / 2 - sp.pi / 5)
    for A, ref, word in (("-pi/5", "vertical", "behind"), ("2", "horizontal", "behind"), ("pi/2", "vertical", "above"),
                         ("0", "vertical", "behind")):
        with pytest.raises(InvalidParameter, match="--angle-of-attack") as info:
            attack_angle_policy_angle(A, ref)
        assert word in str(info.value)


def test_si_gait_reproduced_by_an_independent_dimensional_integration(capsys):
    code, out, err = _run(capsys, ["fixed-point", *SI, "--apex-height", "1", "--speed", "5", *AOA, "--dps", "20",
                                   "--all", "--json"])
    assert code == 0, err
    objs = json.loads(out)
    assert len(objs) == 2  # a stable and an unstable gait at this energy
    for o in objs:
        s = o["si"]
        assert s["gamma"] == "25000/981" and s["E0"] == "2231/981"
        H, V = float(s["apex_height_m"]), float(s["forward_speed_m_s"])
        # both unit systems: SI apex = model apex times l0 and sqrt(g l0)
        assert abs(H - float(o["apex"]["height"]) * L0_M) < 1e-15
        assert abs(V - float(o["apex"]["forward_speed"]) * math.sqrt(G * L0_M)) < 1e-12
        # energy of the reported apex state equals the requested one (m g H + m V^2/2 = 1784.8 J)
        assert abs(M_KG * G * H + 0.5 * M_KG * V * V - 1784.8) < 1e-9
        H2, V2 = si_apex_to_apex(H, V)
        assert abs(H2 - H) < 1e-10 and abs(V2 - V) < 1e-10, (H, V, H2, V2)
        assert o["singular"] is True  # the constant angle (44) is globally singular
    stab = {o["stability"] for o in objs}
    assert stab == {"asymptotically stable", "unstable"}
    # not a tautology: an apex 1 cm higher at the same energy does not repeat
    H, V = float(objs[0]["si"]["apex_height_m"]), float(objs[0]["si"]["forward_speed_m_s"])
    Vp = math.sqrt(V * V - 2 * G * 0.01)
    H2, V2 = si_apex_to_apex(H + 0.01, Vp)
    assert abs(H2 - (H + 0.01)) > 1e-4


def test_energy_option_equals_the_apex_state_and_human_output_shows_both_systems(capsys):
    code, out, err = _run(capsys, ["fixed-point", *SI, "--energy", "1784.8", *AOA, "--dps", "16"])
    assert code == 0, err
    assert "gamma = k l0 / (m g)   = 25000/981" in out and "E0    = E / (m g l0)   = 2231/981" in out
    assert "apex (SI)" in out and " m/s" in out and "(model units)" in out


@pytest.mark.parametrize("argv,needle", [
    ([*SI, "--apex-height", "1", "--speed", "5", "--angle-of-attack", "2", "--from", "horizontal"], "behind"),
    ([*SI, "--apex-height", "1", "--speed", "5", "--angle-of-attack", "pi/2"], "'--angle-of-attack'"),
    ([*SI, "--apex-height", "1", "--speed", "5", *AOA, "--policy", "2*pi - 1/2"], "not both"),
    ([*SI, "--energy", "1784.8", "--apex-height", "1", "--speed", "5", *AOA], "not both"),
    ([*SI, "--apex-height", "1", *AOA], "'--speed'"),
    ([*SI, *AOA], "--energy J or as --apex-height"),
    (["--units", "si", "--stiffness", "20000", "--leg-length", "1", "--energy", "1000", *AOA], "'--mass'"),
    ([*SI[:3], "-80", *SI[4:], "--energy", "1000", *AOA], "'--mass': received '-80'"),
    ([*SI, "--energy", "1000", "--E0", "2", *AOA], "'--E0'"),
    (["--mass", "80", "--E0", "2.1", *AOA], "--units si"),
    (["--model", "slip3d", *SI, "--energy", "1000", *AOA], "'--units'"),
    ([*SI, "--energy", "abc", *AOA], "'--energy'"),
    ([*SI, "--energy", "1000", "--angle-of-attack", "__import__('os')"], "'--angle-of-attack'"),
    (["--E0", "2.1"], "'--policy'"),
    (["--units", "si", "--mass", "0.00001", "--stiffness", "900000000", "--leg-length", "100", "--gravity", "0.01",
      "--energy", "1e11", *AOA], "'--energy': received 'E0 = E/(m g l0) = 10000000000000000'"),
])
def test_bad_si_input_exits_2_with_one_line(capsys, argv, needle):
    code, out, err = _run(capsys, ["fixed-point", *argv, "--dps", "15"])
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and needle in lines[0] and "Traceback" not in err, err


def test_help_states_the_si_limits(capsys):
    with pytest.raises(SystemExit):
        cli.main(["fixed-point", "--help"])
    out = capsys.readouterr().out
    for needle in ("--units", "--mass", "--angle-of-attack", "gamma = k l0/(m g)", "1e6 kg", "0 < A < pi/2"):
        assert needle in out, needle


def si_touchdown_to_touchdown(Z, VZ, E, A=17 * math.pi / 45, m=M_KG, k=K_N_M, l0=L0_M, g=G):
    """Next touchdown vertical speed [m/s] of the dimensional SLIP from a touchdown (Z, VZ) at energy E [J]."""
    VY = math.sqrt(2 * (E - m * g * Z) / m - VZ * VZ)
    y_foot = l0 * math.cos(A)  # body at y = 0, toe ahead
    _, Zl, _, VZl = si_stance(y_foot, [0.0, Z, VY, VZ], m, k, l0, g)
    return -math.sqrt(VZl * VZl + 2 * g * (Zl - l0 * math.sin(A)))  # lands after the apex at l0 sin(A)


def test_orbit_in_si_units_streams_both_systems_and_matches_the_dimensional_stride(capsys):
    Z = math.sin(17 * math.pi / 45)  # touchdown height of the 68-degree leg [m]
    code, out, err = _run(capsys, ["orbit", *SI, "--energy", "1784.8", *AOA, "--x0", f"{Z!r},-0.5", "--strides", "3",
                                   "--dps", "16", "--jsonl"])
    assert code == 0, err
    lines = [json.loads(s) for s in out.strip().splitlines()]
    assert lines[-1]["status"] == "ok" and len(lines) == 5
    assert abs(float(lines[0]["x_si"][1]) + 0.5) < 1e-14 and abs(float(lines[0]["x"][1]) + 0.5 / math.sqrt(G)) < 1e-14
    vz = -0.5
    for ln in lines[1:4]:
        vz = si_touchdown_to_touchdown(Z, vz, 1784.8)
        assert abs(float(ln["x_si"][1]) - vz) < 1e-9 and abs(float(ln["x_si"][0]) - Z) < 1e-12
