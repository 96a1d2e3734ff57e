"""The generic flight-map route (symbolic/hybrid_flight_map.py) against the SLIP route and numerics.

* the SLIP view (closed-form flow (17), guard z - cos(phi) with the policy variable phi) through
  the generic route gives the same det D F and the same PDE residual as symbolic/flight_map.py and
  symbolic/characteristics.py for (49) and (44) (differences simplified to 0; independent
  derivations: reduced 2x2 vs full 4x4 / 6x6 state, gradient symbols vs undefined t_TD);
* the determinant of a TOML SLIP variant (cubic spring) equals a finite-difference Jacobian of
  its touchdown map computed here with an mpmath root of the threshold (independent numerics);
* a wrong declared flow is refused; lls / oscillator answer in one line with exit 2.
"""

from pathlib import Path

import mpmath
import pytest
import sympy as sp

from symfactor.proofs import cli
from symfactor.symbolic.errors import InvalidModel, InvalidParameter, NotApplicable
from symfactor.symbolic.hybrid_flight_map import (check_involution, classify_singular, det_touchdown_map,
                                                  det_at_symmetric_touchdown, flight_phase, general_determinant)
from symfactor.symbolic.models import builtin_model, slip2d, slip3d, t, theta0, z0, zd0
from symfactor.symbolic.models.hybrid import Phase, real_symbols
from symfactor.symbolic.models.model_file import ModelFileError, load_model_file, model_from_toml
from symfactor.symbolic.policy import constant_angle, rhex

DATA = Path(__file__).resolve().parent / "data"
CUBIC = DATA / "slip2d_cubic_policy.toml"
POL49 = "14*t + k*acos(z0) + pi"


def _run(capsys, argv):
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("name, policy", [
    ("slip2d", rhex(14, sp.Rational(1, 2), sp.pi)), ("slip2d", rhex(14, 1, sp.pi)),
    ("slip2d", constant_angle(sp.Rational(6, 5))), ("slip3d", rhex(14, 2, sp.pi))])
def test_slip_view_det_equals_the_slip_route(name, policy):
    from symfactor.symbolic.flight_map import det_flight_map

    slip = slip2d() if name == "slip2d" else slip3d()
    fp = flight_phase(builtin_model(name))
    expr = policy.bound(slip)
    assert sp.simplify(det_flight_map(slip, policy) - det_touchdown_map(fp, expr)) == 0


@pytest.mark.parametrize("policy", [rhex(14, sp.Rational(1, 2), sp.pi), rhex(14, 1, sp.pi),
                                    constant_angle(sp.Rational(6, 5))])
def test_slip_view_pde_equals_the_slip_route(policy):
    from symfactor.symbolic.characteristics import classify_singular as slip_classify

    fp = flight_phase(builtin_model("slip2d"))
    ours = classify_singular(fp, policy.bound(slip2d()))
    theirs = slip_classify(slip2d(), policy)
    assert ours.globally_singular == theirs.globally_singular
    assert sp.simplify(ours.residual - theirs.residual) == 0
    if not ours.globally_singular:  # the counterexample's det is non-zero at a computed touchdown
        assert ours.counterexample["t_is_touchdown"] and abs(float(ours.counterexample["det"])) > 1e-12


@pytest.mark.parametrize("name, policy", [
    ("slip2d", rhex(14, sp.Rational(1, 2), sp.pi)), ("slip2d", rhex(14, sp.Rational(1, 6), sp.pi)),
    ("slip2d", rhex(14, 1, sp.pi)), ("slip3d", rhex(14, 2, sp.pi))])
def test_det_at_symmetric_touchdown_equals_the_slip_route(name, policy):
    """F(x0) = G x0 solved for t_TD (here 2 zd0) and the guard's toe-ahead branch phi = 2 pi n - acos(z0):
    the SLIP's det at a symmetric fixed point (liftoff coordinates), which substitutes t_TD = 2 zd0 and
    sin(phi) = -sqrt(1 - z0^2) by hand."""
    from symfactor.symbolic.flight_map import det_at_symmetric_fixed_point
    from symfactor.symbolic.hybrid_flight_map import det_at_symmetric_touchdown

    slip = slip2d() if name == "slip2d" else slip3d()
    sym = det_at_symmetric_touchdown(flight_phase(builtin_model(name)), policy.bound(slip), coordinates="liftoff")
    assert sp.simplify(sym.time - 2 * zd0) == 0
    values = dict(sym.values)
    (ahead,) = [v for b, v in values.items() if b.startswith("-acos")]
    ref = det_at_symmetric_fixed_point(slip, policy, coordinates="liftoff")
    assert sp.simplify(ahead - ref) == 0
    (behind,) = [v for b, v in values.items() if not b.startswith("-acos")]
    assert sp.simplify(behind - ref) != 0  # the other branch is a different number: the branch matters


@pytest.mark.parametrize("name, policy", [("slip2d", rhex(14, sp.Rational(1, 6), sp.pi)), ("slip3d", rhex(14, 2, sp.pi))])
def test_det_at_symmetric_touchdown_default_is_the_slip_route_in_its_names(name, policy):
    """Default coordinates: the touchdown state G x0 in the model's state names, which is where the SLIP
    route's det_at_symmetric_fixed_point (default "touchdown": z, zd[, theta, thetad]) lives; the two
    independent derivations agree symbol for symbol (matched by name), and t_TD = 2 zd0 reads -2 zd."""
    from symfactor.symbolic.flight_map import det_at_symmetric_fixed_point

    slip = slip2d() if name == "slip2d" else slip3d()
    fp = flight_phase(builtin_model(name))
    sym = det_at_symmetric_touchdown(fp, policy.bound(slip))
    assert sym.state == "touchdown" and sym.coordinates == tuple(fp.phase.state)
    ref = det_at_symmetric_fixed_point(slip, policy)
    by_name = {s.name: s for s in ref.free_symbols}
    rename = {s: by_name.get(s.name, s) for s in fp.phase.state}
    zd_ = {s.name: s for s in fp.phase.state}["zd"]
    assert sp.simplify(sym.time + 2 * zd_) == 0
    (ahead,) = [v for b, v in sym.values if b.startswith("-acos(z)")]
    assert not ahead.free_symbols & set(fp.start)
    assert sp.simplify(ahead.subs(rename, simultaneous=True) - ref) == 0
    with pytest.raises(InvalidParameter, match="coordinates"):
        det_at_symmetric_touchdown(fp, policy.bound(slip), coordinates="apex")


@pytest.mark.parametrize("name, dof", [("slip2d", 2), ("slip3d", 3)])
def test_operator_is_eq40_plus_the_decoupled_horizontal_term(name, dof):
    from symfactor.symbolic.characteristics import pde_operator

    hd = general_determinant(flight_phase(builtin_model(name)))
    op = {w.name: c for w, c in hd.operator}
    for v, c in pde_operator(dof).coefficients:
        assert sp.simplify(op[v.name] - c) == 0, v
    assert sp.simplify(op["y0"] + sp.Symbol("yd0", real=True)) == 0 and op["yd0"] == 0
    assert hd.inhomogeneous == 0
    assert sp.simplify(hd.factor - sp.sin(hd.phi)) == 0


def _touchdown(h, lo=mpmath.mpf("1e-6"), step=mpmath.mpf("0.01")):
    """First downward root of h (an mpmath function of t) after lo, by a scan and findroot (test-own)."""
    a = lo
    while a < 20:
        b = a + step
        if h(a) > 0 >= h(b):
            return mpmath.findroot(h, (a, b), solver="illinois")
        a = b
    raise AssertionError("no touchdown")


def test_toml_cubic_variant_det_equals_finite_differences():
    model = load_model_file(CUBIC)
    fp = flight_phase(model)
    assert "gamma3" in sp.sstr(model.phase("stance").field)  # a different leg spring law
    k = sp.Rational(1, 2)
    expr = 14 * t + k * sp.acos(z0) + sp.pi
    det = det_touchdown_map(fp, expr)
    x0 = [mpmath.mpf(v) for v in ("0.1", "0.9", "0.4", "0.5")]  # y0, z0, yd0, zd0
    with mpmath.workdps(40):
        def F(x):
            y, zz, yd, zdd = x
            T = _touchdown(lambda s: zz + zdd * s - s**2 / 2 - mpmath.cos(14 * s + mpmath.mpf(k) * mpmath.acos(zz) + mpmath.pi))
            return [y + yd * T, zz + zdd * T - T**2 / 2, yd, zdd - T], T

        eps = mpmath.mpf("1e-12")
        cols = []
        for j in range(4):
            xp, xm = list(x0), list(x0)
            xp[j] += eps
            xm[j] -= eps
            cols.append([(a - b) / (2 * eps) for a, b in zip(F(xp)[0], F(xm)[0])])
        fd = mpmath.det(mpmath.matrix(cols).T)
        T = F(x0)[1]
        sym = sp.N(det.subs({t: sp.Float(str(T), 40), **{s: sp.Rational(str(v)) for s, v in zip(fp.start, x0)}}), 30)
        assert abs(fd - mpmath.mpf(str(sym))) < mpmath.mpf("1e-15")
        assert abs(fd - 1) > mpmath.mpf("1e-3")  # k != 1: not volume preserving, a non-trivial check


def test_toml_cubic_variant_cli_det_is_the_slip_flight_det(capsys):
    import json

    from symfactor.symbolic.flight_map import det_flight_map

    code, out, err = _run(capsys, ["derive", "det", "--model", str(CUBIC), "--policy", POL49, "--param", "k=1/2",
                                   "--json"])
    assert code == 0, err
    obj = json.loads(out)
    # the symmetric point in the touchdown state (y, z, yd, zd) = G x0, as the SLIP route writes it
    assert obj["route"] == "generic" and obj["symmetric_touchdown"]["t_TD"] == "-2*zd"
    assert obj["symmetric_touchdown"]["coordinates"] == ["y", "z", "yd", "zd"]
    assert len(obj["det_at_symmetric_fixed_point"]) == 2  # one value per branch of z = cos(phi)
    from symfactor.symbolic.expressions import parse_expression

    names = {"t": t, "z0": z0, "zd0": zd0}
    got = parse_expression(obj["det"], names)
    # the flight-map determinant does not see the leg spring: the SLIP's for the same policy
    assert sp.simplify(got - det_flight_map(slip2d(), rhex(14, sp.Rational(1, 2), sp.pi))) == 0
    # one naming rule: the SLIP route's det_at_symmetric_fixed_point (z, zd) is the generic route's
    # toe-ahead branch, read with the same names (they were (z, zd) vs (z0, zd0) before)
    code, out, err = _run(capsys, ["derive", "det", "--policy", POL49, "--param", "k=1/2", "--json"])
    assert code == 0, err
    zz, zzd = sp.symbols("z zd", real=True)
    slip_at = parse_expression(json.loads(out)["det_at_symmetric_fixed_point"], {"z": zz, "zd": zzd})
    (ahead,) = [v for b, v in obj["det_at_symmetric_fixed_point"].items() if b.startswith("-acos(z)")]
    assert sp.simplify(parse_expression(ahead, {"z": zz, "zd": zzd}) - slip_at) == 0
    assert slip_at.free_symbols == {zz, zzd}


def test_involution_generic_agrees_with_the_slip_route():
    from symfactor.symbolic.involution import check_flight_involution

    fp = flight_phase(load_model_file(CUBIC), need_reversor=True)
    good = check_involution(fp, 14 * t + sp.acos(z0) + sp.pi)
    bad = check_involution(fp, 14 * t + sp.acos(z0) / 2 + sp.pi)
    assert good.involution and good.status == "numerical evidence" and good.evidence["valid"] > 0
    # Appendix A's branch: with phi(t_TD) = 2 pi n - acos(z(t_TD)) (toe ahead of the hip) the condition
    # vanishes identically for k = 1, on the other branch it does not; k = 1/2 fails on both
    toe_ahead = [b for b in good.evidence["branches"] if b.startswith("-acos")]
    assert toe_ahead and all(good.evidence["branches"][b] for b in toe_ahead)
    assert not all(good.evidence["branches"].values())
    assert sum(good.evidence["touchdowns_on_branch"].get(b, 0) for b in toe_ahead) == good.evidence["valid"]
    assert not any(bad.evidence["branches"].values())
    assert not bad.involution and bad.status == "refuted" and bad.counterexample is not None
    assert check_flight_involution(slip2d(), rhex(14, sp.Rational(1, 2), sp.pi)).status == "refuted"


def test_singular_and_involution_cli(capsys):
    import json

    code, out, err = _run(capsys, ["derive", "singular", "--model", str(CUBIC), "--policy", "6/5", "--json"])
    assert code == 0, err
    assert json.loads(out)["globally_singular"] is True
    code, out, err = _run(capsys, ["derive", "involution", "--model", str(CUBIC), "--policy", POL49, "--param",
                                   "k=1/2", "--json"])
    assert code == 0, err
    assert json.loads(out)["status"] == "refuted"


def test_wrong_declared_flow_is_refused(capsys, tmp_path):
    x, v = real_symbols(["x", "v"])
    with pytest.raises(InvalidModel, match="phases.osc.flow"):
        Phase("osc", (x, v), (v, -x), flow=(x * sp.cos(t) + v * sp.sin(t), v * sp.cos(t) + x * sp.sin(t)))
    with pytest.raises(InvalidModel, match="flow\\(0\\) = x0"):
        Phase("osc", (x, v), (v, -x), flow=(x * sp.cos(t) + v * sp.sin(t) + 1, v * sp.cos(t) - x * sp.sin(t) - t))
    ok = Phase("osc", (x, v), (v, -x), flow=(x * sp.cos(t) + v * sp.sin(t), v * sp.cos(t) - x * sp.sin(t)))
    assert ok.flow is not None
    bad = CUBIC.read_text().replace('"z + zd*t - t^2/2"', '"z + zd*t - t^2"')
    with pytest.raises(ModelFileError, match="phases\\[1\\].flow"):
        model_from_toml(bad, "bad.toml")
    path = tmp_path / "bad.toml"
    path.write_text(bad)
    code, out, err = _run(capsys, ["derive", "det", "--model", str(path), "--policy", "t"])
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and "phases[1].flow" in err


@pytest.mark.parametrize("name", ["lls", "oscillator"])
@pytest.mark.parametrize("what", ["det", "singular", "involution"])
def test_models_without_a_closed_form_flight_answer_in_one_line(capsys, name, what):
    code, out, err = _run(capsys, ["derive", what, "--model", name, "--policy", "t"])
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and f"model '{name}' has no flight phase with a closed-form flow" in lines[0]


def test_flow_without_policy_variable_says_why():
    text = CUBIC.read_text().replace('guard = "z - cos(phi)"', 'guard = "z - cos(6/5)"').replace('policy = "phi"\n', "")
    with pytest.raises(NotApplicable, match="has no policy variable in the guard 'touchdown'"):
        flight_phase(model_from_toml(text, "nopolicy.toml"))


def test_bad_policy_names_are_refused(capsys):
    code, out, err = _run(capsys, ["derive", "det", "--model", str(CUBIC), "--policy", "theta0 + t"])
    assert code == 2 and "theta0" in err and len(err.strip().splitlines()) == 1
    code, out, err = _run(capsys, ["derive", "det", "--model", str(CUBIC), "--policy", "t", "--param", "kk=1"])
    assert code == 2 and "kk" in err
    code, out, err = _run(capsys, ["derive", "det", "--model", str(CUBIC), "--policy", "t", "--E0", "2"])
    assert code == 2 and "--E0" in err
    assert theta0 not in flight_phase(load_model_file(CUBIC)).variables.values()


def test_flow_and_guard_policy_survive_pickling():
    import pickle

    model = load_model_file(CUBIC)
    copy = pickle.loads(pickle.dumps(model))
    assert copy == model and copy.phase("flight").flow == model.phase("flight").flow
    assert copy.cycle[-1].guard.policy == "phi" and copy.policy == ("phi",) and not copy.runnable


@pytest.mark.parametrize("old, new, field", [
    ('flow = ["y + yd*t", "z + zd*t - t^2/2", "yd", "zd - t"]', 'flow = ["y + yd*t", "yd", "zd - t"]', "phases[1].flow"),
    ('flow = ["y + yd*t", "z + zd*t - t^2/2", "yd", "zd - t"]', 'flow = ["y + yd*s", "z + zd*t - t^2/2", "yd", "zd - t"]',
     "phases[1].flow[0]"),
    ('flow = ["y + yd*t", "z + zd*t - t^2/2", "yd", "zd - t"]', 'flow = ["y + yd*t", "z + zd*t - t^2/2", "yd", "__import__"]',
     "phases[1].flow[3]"),
    ('policy = "phi"', 'policy = "gamma"', "cycle[1].policy"),
    ('policy = "phi"', 'policy = "__class__"', "cycle[1].policy"),
    ('policy = "phi"', 'policy = "t"', "cycle[1].policy"),  # the policy's time argument (det was zoo*(...))
    ('guard = "z - cos(phi)"', 'guard = "z - cos(psi)"', "cycle[1].guard"),
])
def test_bad_flow_or_policy_fields_are_named(old, new, field):
    text = CUBIC.read_text()
    assert text.count(old) == 1
    with pytest.raises(ModelFileError) as info:
        model_from_toml(text.replace(old, new), "bad.toml")
    assert info.value.field == field


def test_characteristic_invariants_are_the_apex_coordinates():
    """dsolve on the generic operator: the SLIP's (41)-(42) apex coordinates (characteristics.py's own
    dsolve on the reduced operator), plus the decoupled y_A = y0 + yd0 zd0 and yd0; each annihilated by L."""
    from symfactor.symbolic.characteristics import characteristic_invariants as slip_invariants
    from symfactor.symbolic.hybrid_flight_map import characteristic_invariants

    hd = general_determinant(flight_phase(builtin_model("slip3d")))
    ours = characteristic_invariants(hd)
    assert ours["eliminated"] == "zd0"
    inv = ours["invariants"]
    ref = slip_invariants(3)
    for mine, theirs in (("t", "t - t_A"), ("z0", "z_A"), ("theta0", "theta_A"), ("thetad0", "thetad_A")):
        assert sp.simplify(inv[mine] - ref[theirs]) == 0, mine
    for e in inv.values():
        assert sp.simplify(hd.apply_operator(e)) == 0
    assert len(inv) == len(hd.operator) - 1


_HOSTILE = '__import__("os").system("echo PWNED")'


@pytest.mark.parametrize("fn", [det_touchdown_map, det_at_symmetric_touchdown, classify_singular, check_involution])
def test_a_policy_string_is_refused_not_sympified(fn, capfd):
    """The Python API takes SymPy expressions; a string (which sympify would evaluate) is refused."""
    from symfactor.symbolic.errors import InvalidExpression

    with pytest.raises(InvalidExpression, match="whitelist parser"):
        fn(flight_phase(load_model_file(CUBIC)), _HOSTILE)
    assert "PWNED" not in capfd.readouterr().out


# ---------------------------------------------------------------------------- --policy outside derive
def test_fixed_point_and_orbit_bind_the_policy_variable_of_a_model_file(capsys):
    """fixed-point / orbit --model PATH --policy EXPR bind the model's policy variable (they refused
    --policy as 'a SLIP option'): the cubic TOML at gamma3 = 0 under (49), k = 1, has the SLIP
    engine's symmetric fixed point (numeric/fixed_point.py's own scan, an independent route), and one
    stride from it returns to it."""
    import json

    from symfactor.numeric.fixed_point import find_fixed_point

    ref = find_fixed_point(slip2d(), rhex(14, 1, sp.pi), dps=20)
    argv = ["--model", str(CUBIC), "--policy", "14*t + k*acos(z0) + pi", "--param", "k=1", "--param", "gamma3=0",
            "--dps", "20"]
    code, out, err = _run(capsys, ["fixed-point", *argv, "--guess", "0.88,-0.08", "--json"])
    assert code == 0, err
    xs = json.loads(out)["x"]
    with mpmath.workdps(30):
        x = [mpmath.mpf(v) for v in xs]
        assert max(abs(a - b) for a, b in zip(x, ref.x)) < mpmath.mpf("1e-18")
    code, out, err = _run(capsys, ["orbit", *argv, "--x0", ",".join(xs), "--strides", "1", "--json"])
    assert code == 0, err
    with mpmath.workdps(30):
        p0, p1 = ([mpmath.mpf(v) for v in p] for p in json.loads(out)["points"])
        assert max(abs(a - b) for a, b in zip(p0, p1)) < mpmath.mpf("1e-18")


@pytest.mark.parametrize("argv, name", [
    (["fixed-point", "--model", "lls", "--policy", "t"], "--policy"),  # lls has no policy variable
    (["orbit", "--model", "lls", "--policy", "t", "--x0", "0,1", "--strides", "1"], "--policy"),
    (["fixed-point", "--model", str(CUBIC), "--guess", "0.88,-0.08"], "--policy"),  # needed: phi is unbound
    (["fixed-point", "--model", str(CUBIC), "--policy", "14*t + acos(z0) + pi", "--active-after", "apex"],
     "--active-after"),
    (["fixed-point", "--model", str(CUBIC), "--policy", "14*t + k*acos(z0) + pi", "--param", "k=1",
      "--param", "kk=2"], "kk"),
    (["analyze", "--model", str(CUBIC), "--policy", "t"], "--policy"),
    (["prove", "--model", str(CUBIC), "--policy", "t"], "--policy"),
    (["sweep", "--model", str(CUBIC), "--policy", "t", "--grid", "gamma3=0:1:2", "--out", "unused-dir"], "--policy"),
    (["continuation", "--model", "lls", "--policy", "t", "--vary", "d=0:1/1000:2"], "--policy"),
])
def test_commands_refuse_a_policy_they_do_not_use_in_one_line(capsys, argv, name):
    try:
        code, out, err = _run(capsys, argv)
    except SystemExit as exc:  # argparse: a command without the option (one line, status 2)
        out, err = capsys.readouterr()
        code = exc.code
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert name in err
