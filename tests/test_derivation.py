"""Derivation records and the double-route identity check."""

import pytest
import sympy as sp

from symfactor.proofs.findings import Finding
from symfactor.proofs.latex_document import document
from symfactor.symbolic.derivation import Derivation, Equation, identity_holds

x, w = sp.symbols("x w", real=True)


def test_identity_needs_both_routes():
    assert identity_holds(sp.sin(x) ** 2 + sp.cos(x) ** 2, 1, [x])
    assert not identity_holds(sp.sin(x), x, [x])
    # true at the sample points only by accident is not enough: simplify must agree too
    assert not identity_holds(sp.sin(sp.pi * 1000 * x), 0, [x], points=3)


def test_finding_verdict_is_checked():
    with pytest.raises(ValueError, match="verdict"):
        Finding("eq. (1)", "a", "b", "maybe")


def test_document_contains_labels_and_both_forms():
    d = Derivation("k", "Title", ("(33)",), (Equation(x, w**2, "(33)"), "text with $x_1$ and a_b"))
    found = {"k": (Finding("eq. (30)", r"\partial_{z_0}", r"\partial_{\dot z_0}", "typo", "lost overdot"),)}
    tex = document([d], found.__getitem__)
    assert r"\tag{33}" in tex and r"\partial_{\dot z_0}" in tex and "a\\_b" in tex
