"""Findings of the flight-map derivations (:mod:`symfactor.symbolic.flight_map`): the printed
(30), (31), (33), (32)/(34), the eigenvalues of Section 3.1.2, (35), (50) and its k-intervals,
and Appendix A's ``|det| = 1`` for ``k = 1``, each compared with what was derived."""

from __future__ import annotations

import sympy as sp

from symfactor.symbolic.derivation import Derivation, identity_holds
from symfactor.symbolic.flight_map import display
from symfactor.symbolic.latex import latex_of
from symfactor.symbolic.models import slip_of_dof

from . import printed
from .findings import Finding, audit, checked_sentence
from .verdict import finding_verdict

__all__: list[str] = []


#: The paper prints det D_xF_2 differently per model (keyed by the model's label): eq. (30) and (31)
#: for 3DoF, the restriction of (30) and (33) for 2DoF.  Per model: (ref, printed TeX, note) of
#: (30), the same of (31)/(33), and how the derived (31)/(33) is shown (the printed form's shape).
DET_F2_FORMS = {
    "slip3d": (
        ("eq. (30)", printed.TEX_30, "The derived determinant has $-\\partial_{\\dot z_0} t_{TD}$ as its first term; "
         "the printed $-\\partial_{z_0} t_{TD}$ lost the overdot. "),
        ("eq. (31)", printed.TEX_31, "First term of the bracket in $\\Delta^{num}$ is $\\partial_{\\dot z_0}\\phi$ "
         "(lost overdot). "),
        lambda num, den: (r"\Delta_2^{1\,\mathrm{num}} = " + latex_of(display(num))
                          + r",\quad \Delta_2^{1\,\mathrm{den}} = " + latex_of(display(den))),
    ),
    "slip2d": (
        ("eq. (30), 2DoF", printed.TEX_30_2DOF, "2DoF restriction. "),
        ("eq. (33)", printed.TEX_33, "Same lost overdot as in (31): the first partial in the numerator is "
         "$\\partial_{\\dot z_0}\\phi$. "),
        lambda num, den: r"\det D_xF_2 = " + latex_of(display(1 + num / den)),
    ),
}

#: Section 3.1.2's printed eigenvalue set of D_xR_2 per model: (ref, what the derived set equals when it
#: matches, the note before and after the mismatch remark).
EIGENVALUE_FINDINGS = {
    "slip3d": ("Section 3.1.2, eigenvalues (3DoF)",
               r" = \{1, 1, -1, -\det D_xF_2(G\bar x)\} = \{1, 1, -1, -\det D_xR_2(\bar x)\}",
               "Derived from the factored characteristic polynomial",
               "; only $t_{TD} = 2\\dot z_0$ is used. By (32) both readings of the printed notation coincide."),
    "slip2d": ("Section 3.1.2, eigenvalues (2DoF)",
               r" = \{1, -\det D_xF_2(G\bar x)\} = \{1, \det D_xR_2(\bar x)\}",
               "Derived",
               ". Agrees when the printed $D_x(F_2\\circ G(\\bar x))$ is read as $D_xF_2$ at $G(\\bar x)$, the "
               "notation of (50); read as $D_x(F_2\\circ G)(\\bar x) = D_xR_2(\\bar x)$ the sign would be wrong, "
               "since by (34) $\\det D_xR_2 = -\\det D_xF_2(G\\bar x)$ in 2DoF and the eigenvalues must multiply to "
               "$\\det D_xR_2(\\bar x)$."),
}


def _general(d: Derivation, label: str) -> tuple[Finding, ...]:
    D = d.data
    gd, gp, ph, syms = D["general"], D["grad_placeholders"], D["placeholders"], D["symbols"]
    ok_30, ok_31, num_c, den_c = D["ok_30"], D["ok_31"], D["num_31"], D["den_31"]
    printed_30_equal = identity_holds(D["det_30"], printed.eq30(gd.dof).subs(gp), list(gp.values()) + list(gd.variables))
    num_p, den_p = printed.eq31(gd)
    printed_31_equal = (identity_holds(gd.num.subs(ph), num_p.subs(ph), syms)
                        and identity_holds(gd.den.subs(ph), den_p.subs(ph), syms))
    (ref30, tex30, note30), (ref31, tex31, note31), shown_31 = DET_F2_FORMS[label]
    return (
        Finding(ref30, tex30, latex_of(display(D["form_30"])), finding_verdict(printed_30_equal, ok_30),
                note30 + checked_sentence(printed_30_equal, ok_30)),
        Finding(ref31, tex31, shown_31(num_c, den_c), finding_verdict(printed_31_equal, ok_31),
                note31 + checked_sentence(printed_31_equal, ok_31)),
    )


@audit("flight_det")
def flight_det(d: Derivation) -> tuple[Finding, ...]:
    """Eqs. (30), (31) (3DoF) as printed vs derived."""
    return _general(d, "slip3d")


@audit("flight_det_2d")
def flight_det_2d(d: Derivation) -> tuple[Finding, ...]:
    """Eqs. (30), (33) (2DoF) as printed vs derived."""
    return _general(d, "slip2d")


@audit("flight_det_relations")
def flight_det_relations(d: Derivation) -> tuple[Finding, ...]:
    """Eqs. (32), (34) and the eigenvalue sets of Section 3.1.2 as printed vs derived."""
    out = []
    for dof, D in d.data.items():
        model = slip_of_dof(dof).label
        label, sign_printed = printed.RELATION[model]
        A, detG, det_R2, got, detF = D["A"], D["det_G"], D["det_R2"], D["eigenvalues"], D["det_F"]
        printed_ok = sp.expand(det_R2 - sign_printed * A.det(method="berkowitz")) == 0
        sign = "" if detG == 1 else ("-" if detG == -1 else latex_of(detG) + r"\,")
        out.append(Finding(f"eq. {label}", printed.tex_relation(model), r"\det D_xR_2(x) = " + sign
                           + r"\det D_xF_2(Gx),\ \det G = " + latex_of(detG), finding_verdict(printed_ok),
                           f"{dof}DoF, G = diag{D['G_diagonal']}; the printed sign "
                           + ("is" if printed_ok else "is NOT") + " reproduced by det(D_xF_2(Gx) G)."))
        want = printed.eigenvalues_dr2(model, detF)
        match = (sorted(map(sp.expand, got), key=sp.default_sort_key)
                 == sorted(map(sp.expand, want), key=sp.default_sort_key))
        spec = r"\{" + ", ".join(latex_of(g) for g in got) + r"\}"
        ref, equals, head, tail = EIGENVALUE_FINDINGS[model]
        out.append(Finding(ref, printed.TEX_EIGENVALUES[model], spec + (equals if match else ""), finding_verdict(match),
                           head + ("" if match else " (MISMATCH with the printed set)") + tail))
    return tuple(out)


@audit("det_factorisation")
def det_factorisation(d: Derivation) -> tuple[Finding, ...]:
    """Eq. (35): the printed chain equals the derived one where every step was established."""
    ok = d.proved
    return (Finding("eq. (35)", printed.TEX_35, r"|\det D_xR(\bar x)| = |\det D_xR_2(\bar x)|", finding_verdict(ok),
                    "Holds at a fixed point common to $R_1$ and $R_2$, with $R_1$ an involution"
                    + ("." if ok else " -- but a step above was NOT established.")),)


@audit("rhex_det")
def rhex_det(d: Derivation) -> tuple[Finding, ...]:
    """Eq. (50) and its printed k-intervals vs the derived closed form and k*."""
    from symfactor.symbolic.models import z, zd

    D = d.data
    K, W, rng = D["k"], D["omega"], D["ranges"]
    k_star, closed = d.result["k_star"], d.result["det"]
    agrees = identity_holds(D["raw"], printed.eq50(K, W), [z, zd, K, W], rng)
    lower = printed.eq50_lower_bound(W)
    lower_agrees = identity_holds(k_star, lower, [z, zd, W], rng[:2] + rng[3:], simplify=False)
    zb, zdb = D["paper_point"]
    kstar_num = sp.N(k_star.subs({z: zb, zd: zdb, W: 14}), 8)
    printed_num = sp.N(lower.subs({z: zb, zd: zdb, W: 14}), 8)
    return (
        Finding("eq. (50)", printed.TEX_50, r"\det D_xF_2(G\bar x) = " + latex_of(closed), finding_verdict(agrees),
                "Derived value agrees with the printed one when $\\dot z$ is read as the touchdown velocity "
                "$\\dot{\\bar z}$ of the fixed point (the bar is lost in the transcript); "
                + ("identity established (simplify and random rational points)." if agrees else
                   "the identity check FAILED.")),
        Finding("eq. (50), k-intervals", printed.TEX_50_K,
                r"\begin{cases} <1: & k \text{ strictly between } k^* \text{ and } 1\\ =1: & k \in \{1, k^*\}\\"
                r" >1: & \text{otherwise}\end{cases},\quad k^* = " + latex_of(k_star), finding_verdict(lower_agrees),
                "The lower bound of the stable interval is $k^* = 2\\omega\\sqrt{1-\\bar z^2}/\\dot{\\bar z} - 1$, not "
                "$\\omega\\sqrt{1-\\bar z^2}/\\dot{\\bar z}$ (factor 2 and the $-1$ missing; the printed bound "
                + ("is not" if not lower_agrees else "IS") + " a root of $N^2 - D^2$); at $k = k^*$ the determinant is "
                + ("$-1$" if D["det_at_k_star_is_minus_one"] else "NOT $-1$ (check failed)") + ", so the '$=1$' set also "
                "contains $k^*$, and the '$>1$' set also contains $k < k^*$. At the paper's numbers "
                f"($\\bar z = 0.8772$, $\\dot{{\\bar z}} = -0.0764$, $\\omega = 14$) $k^* \\approx {kstar_num}$ vs printed "
                f"{printed_num}; all $k \\in \\{{1/6, 0.5, 1, 2, 3.3\\}}$ fall on the same side of either bound, so the "
                "figures are unaffected. Note the fixed point itself depends on $k$."),
    )


@audit("rhex_family_det")
def rhex_family_det(d: Derivation) -> tuple[Finding, ...]:
    """Appendix A's ``|det D_xF_2| = 1`` at a fixed point for ``k = 1``, family (53)."""
    at_one = d.result["k=1"]
    return (Finding("Appendix A, k = 1", printed.TEX_APPENDIX_A_K1,
                    r"\det D_xF_2(G\bar x)|_{k=1} = " + latex_of(at_one), finding_verdict(at_one == 1),
                    "Derived directly from (31) for an arbitrary $\\alpha$ (the paper argues via involutions); the "
                    "determinant is evaluated at the liftoff state $G\\bar x$ (by (32) equal to $\\det D_xR_2(\\bar x)$). "
                    "For k = 2 it is " + ("not identically 1 (negative control)." if not d.data["k_two_is_one"] else
                                          "identically 1: the negative control FAILED.")),)
