"""Findings of the globally-singular-policy derivations (:mod:`symfactor.symbolic.characteristics`):
the printed PDE (40) and its claimed necessity, the apex invariants (41), (42), the touchdown
condition (43) and Section 3.3.1's classification of the catalogue, compared with what was derived."""

from __future__ import annotations

import sympy as sp

from symfactor.symbolic.characteristics import pde_operator
from symfactor.symbolic.derivation import Derivation
from symfactor.symbolic.latex import latex_of
from symfactor.symbolic.models import zd0

from . import printed
from .findings import Finding, audit
from .verdict import finding_verdict

__all__ = ["same_operator"]


def same_operator(op: dict, other: dict) -> bool:
    """Whether two first-order operators ``{variable: coefficient}`` are equal (expanded coefficients)."""
    keys = set(op) | set(other)
    return all(sp.expand(op.get(v, 0) - other.get(v, 0)) == 0 for v in keys)


@audit("singular_pde")
def singular_pde(d: Derivation) -> tuple[Finding, ...]:
    """The printed (40) (lost overdot) vs the derived operator; (40) claimed necessary vs the example."""
    op3 = d.result.as_dict()
    printed_ok, corrected_ok = same_operator(op3, printed.OPERATOR_40), same_operator(op3, printed.OPERATOR_40_OVERDOT)
    not_necessary = d.data["singular_off_pde"]
    return (
        Finding("eq. (40)", printed.TEX_40, latex_of(sp.Symbol(r"L\phi")) + " = " + pde_operator(3).latex() + r"\,\phi = 0",
                finding_verdict(printed_ok, corrected_ok),
                "The second term is $\\partial_{\\dot z_0}\\phi$ (coefficient "
                f"{op3[zd0]}); the printed $\\partial_{{z_0}}\\phi$ "
                + ("lost the overdot (same slip as (30), (31))." if corrected_ok and not printed_ok else
                   "reproduces the derived operator." if printed_ok else
                   "differs, and the overdot reading does NOT reproduce the derived operator either.")),
        Finding("eq. (40), necessity", printed.TEX_40_NECESSITY,
                r"\det D_xF_2(x_0) = 0\ \forall x_0 \iff \sin\phi\,L\phi = 0 \text{ on } t = t_{TD}(x_0)",
                finding_verdict(not not_necessary),
                "The determinant only sees $\\phi$ at $t = t_{TD}(x_0)$, so (40) is sufficient, not necessary: "
                "$\\phi = 2\\pi - \\beta + (t - t_A - \\sqrt{2(z_A - \\cos\\beta)})\\,z_0$ has the same touchdown "
                "time as (44) and "
                + ("is globally singular ($L\\phi = 0$ at $t = t_{TD}$) while $L\\phi \\ne 0$ off the touchdown set "
                   "(computed above)." if not_necessary else "the computation did NOT confirm this example.")
                + " The necessary and sufficient condition is (43) on $t_{TD}$; "
                "(41) is the general solution of the PDE, not of global singularity (cf. the redundancy (29))."),
    )


@audit("characteristics")
def characteristics(d: Derivation) -> tuple[Finding, ...]:
    """The derived invariants of (40) vs the printed apex coordinates (41), (42)."""
    inv3, names = d.result, d.data["names"]
    agree = all(sp.simplify(inv3[k] - printed.INVARIANTS_41_42[k]) == 0 for k in printed.INVARIANTS_41_42)
    return (Finding("eqs. (41), (42)", printed.TEX_41_42,
                    ", ".join(f"{names[k]} = {latex_of(inv3[k])}" for k in names), finding_verdict(agree),
                    f"Derived invariants equal the printed apex coordinates: {agree}."),)


@audit("singular_touchdown")
def singular_touchdown(d: Derivation) -> tuple[Finding, ...]:
    """The printed (43) vs the derived general solution of (30) = 0."""
    ok = d.proved
    return (Finding("eq. (43)", printed.TEX_43, latex_of(d.result), finding_verdict(ok),
                    "Derived from (30) = 0 (M t_A = 1 and M annihilates the invariants: "
                    + ("established" if ok else "NOT established") + "); this condition on $t_{TD}$ (not (40)) is "
                    "necessary and sufficient."),)


def _classification_latex(rows: dict) -> str:
    """``\\text{globally singular: (44), ...; not: (49) } k \\in \\{...\\}, ...`` from the computed rows."""
    groups: dict[bool, dict[str, list[str]]] = {True: {}, False: {}}
    for label, res in rows.items():
        base, _, param = label.partition(" k=")
        groups[bool(res.globally_singular)].setdefault(base, []).append(param)

    def part(g):
        return ",\\ ".join(rf"\text{{{b}}}" + (rf"\ k \in \{{{', '.join(ps)}\}}" if any(ps) else "")
                           for b, ps in g.items()) or r"\text{none}"

    return r"\text{globally singular: }" + part(groups[True]) + r";\quad \text{not: }" + part(groups[False])


@audit("singular_catalogue")
def singular_catalogue(d: Derivation) -> tuple[Finding, ...]:
    """Section 3.3.1: the printed classification and 'requires zd0' vs the derived classification."""
    rows = d.result
    as_printed = all(res.globally_singular == printed.CATALOGUE_SINGULAR.get(label, False) for label, res in rows.items())
    sing_2d = d.data["singular_by_model"].get("slip2d", [])  # the paper's statement is about the 2DoF SLIP
    needs_zd0 = bool(sing_2d) and all(rows[lab].sensing["velocity_sensing"] for lab in sing_2d)
    return (Finding("Section 3.3.1", printed.TEX_331, _classification_latex(rows),
                    finding_verdict(needs_zd0 and d.proved and as_printed),
                    "All globally singular catalogue policies either use zd0 explicitly ((45), via z_A) or need apex "
                    "detection ((44), (46), (47): active after t_A = zd0); (52) uses thetad0."),)
