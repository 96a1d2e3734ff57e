"""The shape data a SlipModel declares for the numeric layer (issue 9), checked against the model's
own symbolic fields and maps, and the branch detector of benchmarks/branches.py on known snippets."""

import ast
import importlib.util
from pathlib import Path

import pytest
import sympy as sp

from symfactor.symbolic.models import slip2d, slip3d
from symfactor.symbolic.models.slip import generic_slip, p2_configuration, slip_of_dof, y, yd

MODELS = [slip2d(), slip3d()]


@pytest.mark.parametrize("m", MODELS, ids=lambda m: m.label)
def test_layout_agrees_with_the_symbolic_maps(m):
    X = sp.Matrix(m.state)
    # Pi's index map is the model's Pi
    assert [m.state[i] for i in m.reduced_index] == list(m.Pi(X))
    # masses: the kinetic energy's second derivatives in the velocities
    assert [sp.diff(m.energy(), v, 2) for v in m.velocities] == list(m.masses)
    # (position, velocity) pairs: d/dt of each reduced position along the flight field is its velocity
    f2 = dict(zip(m.state, m.flight_field()))
    for ip, iv in m.reduced_pairs:
        assert f2[m.reduced[ip]] == m.reduced[iv]
    # reduced masses: ydot^2 is 2 (E0 - z) minus the weighted squares of the reduced velocities
    expect = 2 * (m.E0 - m.reduced[0]) - sum(mass * m.reduced[i] ** 2 for i, mass in m.reduced_masses)
    assert sp.expand(m.ydot_squared() - expect) == 0
    # signs of the time reversals
    assert sp.diag(*m.G_signs) == m.G and sp.diag(*m.G_hat_signs) == m.G_hat
    # the symmetric family: Fix G-hat minus ydot; with the energy it fixes a mid-stance state
    fixed = [c for c, s in zip(m.state, m.G_hat_signs) if s == 1]
    assert set(m.symmetric_family) | {yd} == set(fixed) and yd not in m.symmetric_family
    assert m.configuration[0] == y and len(m.configuration) == len(m.velocities) == m.state_dim // 2
    assert m.section_dim == len(m.coordinate_names) == len(m.liftoff)


@pytest.mark.parametrize("dof", [2, 3])
def test_generic_models_by_dof(dof):
    m = slip_of_dof(dof)
    q, mirrored = p2_configuration(dof)
    assert q == m.configuration
    # the P2 mirror is G-hat restricted to the configuration
    assert list(mirrored) == [s * c for c, s in zip(q, m.G_hat_signs)]
    g = generic_slip(dof, sp.Integer(0))
    assert g.state == m.state and g.E0 == m.E0


def test_slip_of_dof_refuses_other_sizes():
    from symfactor.symbolic.errors import InvalidParameter

    with pytest.raises(InvalidParameter, match="dof"):
        slip_of_dof(4)


def _detector():
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "branches.py"
    spec = importlib.util.spec_from_file_location("branches_bench", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("src,counted", [
    ("if model.dof == 2: pass", True),
    ("x = a if self.n == 4 else b", True),
    ("if len(x) != 6: pass", True),
    ("if args.model in ('slip2d', 'slip3d'): pass", True),
    ("if len(self._family) == 1: pass", True),
    ("if isinstance(m, SlipModel): f()\nelse: g()", True),
    ("if not isinstance(m, SlipModel):\n    raise TypeError", False),
    ("if arr.ndim != 2: pass", False),
    ("if arr.shape[1] != self.n: pass", False),
    ("if len(items) == 1: pass", False),
])
def test_branch_detector(src, counted):
    det = _detector()
    tree = ast.parse(src)
    node = next(n for n in ast.walk(tree) if isinstance(n, (ast.If, ast.IfExp)))
    hit = det._mentions_model(node.test) and not det._only_refuses(node)
    assert hit == counted
