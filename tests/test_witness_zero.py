"""The witness shortcut of proofs/claims_singular.py (eq. (44)): a value at a point disproves an
identity, and only the exact zero test can prove one.

Independent routes: the shortcut against ``sympy.simplify(e) == 0`` on the very expressions of
the eq. (44) claim (both touchdown-height readings against the printed interval), and on a true
identity that no witness can refute.
"""

import sympy as sp

from symfactor.proofs.claims_singular import _identically_zero
from symfactor.symbolic.models import z0, zd0


def test_witness_shortcut_agrees_with_simplify_on_the_eq44_interval_ends():
    beta, c, tt = sp.symbols("beta c tt", real=True)
    roots = sp.solve(sp.Eq(z0 + zd0 * tt - tt**2 / 2, c), tt)
    printed = [zd0 - sp.sqrt(zd0**2 + 2 * (z0 - sp.sin(beta))), zd0 + sp.sqrt(zd0**2 + 2 * (z0 - sp.sin(beta)))]
    witness = {z0: sp.Rational(99, 100), zd0: sp.Rational(1, 5), beta: sp.Rational(1, 3)}
    seen = set()
    for height in (sp.cos(beta), sp.sin(beta)):
        for r in roots:
            d = r.subs(c, height)
            for p in printed:
                fast = _identically_zero(p - d, witness)
                assert fast == (sp.simplify(p - d) == 0)
                seen.add(fast)
    assert seen == {True, False}  # both answers occur: the sin(beta) reading matches, cos(beta) does not


def test_a_true_identity_is_never_refuted_by_the_witness():
    x = sp.Symbol("x", real=True)
    e = sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1 + sp.sqrt(zd0**2 + 1) - sp.sqrt(1 + zd0**2)
    assert _identically_zero(e, {x: sp.Rational(7, 3), zd0: sp.Rational(1, 5)})
    assert not _identically_zero(e + x / 10**9, {x: sp.Rational(7, 3), zd0: sp.Rational(1, 5)})
