"""The SLIP model derivation (Section 2.4): (13) from the energy, (16)-(17), (23)."""

import sympy as sp

from symfactor.symbolic.derivation import get, identity_holds
from symfactor.symbolic.model_derivation import hamiltonian_field
from symfactor.symbolic.models import slip2d, slip3d, y, yd, z, zd


def test_slip_model_derivation_is_proved_and_labelled():
    d = get("slip_model")
    assert d.proved
    labels = {s.label for s in d.steps if hasattr(s, "label")}
    assert {"(13)", "(16)", "(17)", "(23)"} <= labels


def test_stance_field_is_hamiltonian_for_a_user_potential():
    m = slip2d(potential="gamma/2*(zeta-1)^2 + (zeta-1)^3*z")
    assert identity_holds(m.stance_field(), hamiltonian_field(m), m.state,
                          [(-0.5, 0.5), (0.6, 1.0), (0.5, 1.5), (-1, 1)], points=3)


def test_negative_control_field_without_gravity_is_not_hamiltonian():
    m = slip2d()
    wrong = m.stance_field() + sp.Matrix([0, 0, 0, 1])  # gravity removed
    assert not identity_holds(wrong, hamiltonian_field(m), m.state,
                              [(-0.5, 0.5), (0.6, 1.0), (0.5, 1.5), (-1, 1)], points=3)


def test_3dof_inertia_enters_the_pitch_equation():
    m = slip3d(I=sp.Rational(1, 2))
    H = hamiltonian_field(m)
    assert sp.simplify(H[5] * m.I + sp.diff(m.V, sp.Symbol("theta", real=True))) == 0
