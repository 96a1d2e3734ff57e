"""P1-P3 validation of symfactor.symbolic.models, stance field (13) and energy (independent routes)."""

import pytest
import sympy as sp

from symfactor.symbolic.derivation import identity_holds
from symfactor.symbolic.errors import InvalidModel, SymfactorError
from symfactor.symbolic.models import (SlipModel, slip2d, slip3d, theta, thetad, y, yd, z, zd,
                                       zeta)
from symfactor.symbolic.symmetry import generic_stance_model, instantiate_functions

R3 = [(-0.7, 0.7), (0.5, 1.2), (-0.5, 0.5), (-1, 1), (-1, 1), (-1, 1)]


def test_default_models_pass_p1_p3():
    for m in (slip2d(), slip3d()):
        m.validate()  # raises on failure
        assert m.V.free_symbols <= {y, z, theta}


@pytest.mark.parametrize("dof, potential", [
    (2, "gamma/2*(zeta-1)**2 + (zeta-1)*y"),           # odd term in y
    (3, "gamma/2*(zeta-1)**2*(1 + theta*z)"),          # odd in theta
    (3, "gamma/2*(zeta-1)**2 + (zeta-1)*y*z"),
])
def test_p2_violation_is_refused_naming_p2(dof, potential):
    build = slip2d if dof == 2 else slip3d
    with pytest.raises(InvalidModel) as exc:
        build(potential=potential)
    assert exc.value.condition == "P2"
    assert "P2" in str(exc.value)
    assert isinstance(exc.value, SymfactorError) and isinstance(exc.value, ValueError)


def test_p2_symmetric_odd_pair_is_accepted():
    # y*theta is even under (y, theta) -> (-y, -theta): allowed by P2.
    slip3d(potential="gamma/2*(zeta-1)**2*(1 + 3*y*theta)")


def test_p3_violation_is_refused_naming_p3():
    with pytest.raises(InvalidModel) as exc:
        SlipModel(2, V_r=zeta**2, params={"E0": sp.Rational(21, 10)})
    assert exc.value.condition == "P3"
    with pytest.raises(InvalidModel) as exc:
        slip2d(potential="gamma/2*zeta**2")
    assert exc.value.condition == "P3" and "zeta = 1" in str(exc.value)


@pytest.mark.parametrize("model", [slip2d(), slip3d()], ids=["2d", "3d"])
def test_stance_field_equals_hamiltons_equations(model):
    # Independent route: Hamilton's equations of H(q, p) with p = (yd, zd, I thetad).
    I = model.I
    py, pz, pth = sp.symbols("p_y p_z p_theta", real=True)
    q = [y, z, theta] if model.dof == 3 else [y, z]
    p = [py, pz, pth] if model.dof == 3 else [py, pz]
    H = (py**2 + pz**2) / 2 + z + model.V + (pth**2 / (2 * I) if model.dof == 3 else 0)
    qdot = [sp.diff(H, pi) for pi in p]
    pdot = [-sp.diff(H, qi) for qi in q]
    vel = {py: yd, pz: zd, pth: I * thetad}
    if model.dof == 3:
        field = sp.Matrix(qdot + [pdot[0], pdot[1], pdot[2] / I]).subs(vel)
        ranges = R3
    else:
        field = sp.Matrix(qdot + pdot).subs(vel)
        ranges = [R3[0], R3[1], R3[3], R3[4]]
    assert identity_holds(model.stance_field(), field, list(model.state), ranges)


@pytest.mark.parametrize("dof", [2, 3])
def test_energy_is_first_integral_for_generic_p2_potential(dof):
    m = generic_stance_model(dof)  # V = U(y,z,theta) + U(-y,z,-theta), U undefined
    E = m.energy()
    dE = (sp.Matrix([E]).jacobian(m.state) * m.stance_field())[0]
    assert sp.simplify(dE) == 0
    ranges = R3 if dof == 3 else [R3[0], R3[1], R3[3], R3[4]]
    assert identity_holds(instantiate_functions(dE), 0, list(m.state), ranges, simplify=False)


def test_energy_not_conserved_by_a_wrong_field():
    # Negative control for the first-integral check: flip the sign of gravity.
    m = slip2d()
    f = m.stance_field()
    f[3] = f[3] + 2
    dE = (sp.Matrix([m.energy()]).jacobian(m.state) * f)[0]
    assert not identity_holds(dE, 0, list(m.state), [R3[0], R3[1], R3[3], R3[4]])


@pytest.mark.parametrize("potential, vanishes", [
    ("gamma/2*(zeta-1)**2*(1 + 3*psi**2)", True),
    ("gamma/2*(zeta**2 - 1)", True),
    ("gamma/2*(sqrt(y**2 + z**2) - 1)**2", True),
    ("(y**2 + z**2)**(3/2) - 1", True),
    ("gamma/2*(zeta-1)**2 + 1/10", False),
    ("(y**2 + z**2 - 1)*(1 + y**2)", False),   # zero on the circle, but not by setting zeta = 1
])
def test_rest_length_route_agrees_with_the_angle_parametrised_circle(potential, vanishes):
    """P3's exact shortcut (zeta = 1 substituted) against V(sin a, cos a) at 40 digits on the circle:
    a True must mean V vanishes there; a False only means the shortcut is undecided."""
    import mpmath

    from symfactor.symbolic.models.slip import DEFAULT_2D, _potential_expr, _vanishes_at_rest_length, _PSI, _ZETA, psi

    V = _potential_expr(potential, dict(DEFAULT_2D))
    assert _vanishes_at_rest_length(V) is vanishes
    a = sp.Symbol("a", real=True)
    on_circle = V.subs({zeta: _ZETA, psi: _PSI}).subs({y: sp.sin(a), z: sp.cos(a), sp.Symbol("gamma", real=True): 13},
                                                      simultaneous=True)
    values = [abs(sp.N(on_circle.subs(a, sp.Rational(k, 7)), 40)) for k in range(-8, 9)]
    if vanishes:
        assert max(values) < mpmath.mpf(10) ** -35
    if potential.endswith("1/10"):
        assert min(values) > 0.09  # the shortcut is undecided and the model is refused (test above)


def test_p3_by_the_angle_route_when_the_shortcut_is_undecided():
    # V = (y^2 + z^2 - 1)(1 + y^2) vanishes on the circle only after sin^2 + cos^2 = 1: built, not refused
    m = slip2d(potential="(y**2 + z**2 - 1)*(1 + y**2)")
    assert sp.simplify(m.V.subs({y: sp.sin(sp.Symbol("a")), z: sp.cos(sp.Symbol("a"))})) == 0


def test_cached_stance_field_is_a_fresh_matrix_equal_to_the_field_built_from_V():
    m = slip3d()
    f = m.stance_field()
    f[0] = sp.Integer(99)  # a caller's change does not reach the model
    g = m.stance_field()
    assert g[0] == yd
    fresh = sp.Matrix([yd, zd, thetad, -sp.diff(m.V, y), -1 - sp.diff(m.V, z), -sp.diff(m.V, theta) / m.I])
    assert (g - fresh).applyfunc(sp.expand) == sp.zeros(6, 1)


def test_default_models_are_shared_and_equal_to_freshly_built_ones():
    from symfactor.symbolic.models.slip import DEFAULT_2D, DEFAULT_3D

    assert slip2d() is slip2d() and slip3d() is slip3d()
    g = sp.Symbol("gamma", real=True)
    fresh2 = SlipModel(2, V_r=g / 2 * (zeta - 1) ** 2, params=dict(DEFAULT_2D), name="slip2d")
    assert slip2d() == fresh2 and slip2d(gamma=13) == fresh2 and slip2d(gamma=13) is not slip2d()
    assert slip2d().stance_field() == fresh2.stance_field()
    assert slip2d(name="other") is not slip2d() and slip3d(I="0.5") != slip3d()
    assert slip3d().params == DEFAULT_3D
