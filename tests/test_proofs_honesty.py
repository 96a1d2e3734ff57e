"""The checker's own honesty (issue 8, item 7): pinned verdicts make a regression fail, the
velocity-sensing claim is a general symbolic proof, finding labels are computed, and the
duplicate or tautological confirmations are gone or judge something that can fail."""

import random
import types

import mpmath
import numpy as np
import pytest
import sympy as sp

from symfactor.proofs import claims_figures as cfig
from symfactor.proofs import claims_numbers as cn
from symfactor.proofs import registry
from symfactor.proofs.claims_singular import zd0_free_only_if_constant
from symfactor.proofs.registry import CheckContext, all_claims, get_claim, run_claim
from symfactor.symbolic.models import t, z0, zd0

REMOVED = ("num.xbar.fig4", "num.fig3a-1e-7", "num.fig5-parameters", "num.sec3.3.2-inputs")


def test_duplicates_are_removed_and_their_statements_kept_where_they_belong():
    ids = {c.id for c in all_claims()}
    assert not ids & set(REMOVED)
    assert "Fig. 4" in get_claim("num.xbar.appC").ref  # the caption prints the same x-bar
    assert "1e−7" in get_claim("fig3a.det-vs-eq50").ref  # the < 1e-7 agreement is judged there (to 25 digits)
    assert "1.0562" in get_claim("fig5.stable-3dof").ref


def test_a_printed_number_that_regresses_fails_the_check(tmp_path, capsys, monkeypatch):
    """num.xbar.appC is pinned 'confirmed': a fixed point off by 1e-3 becomes a discrepancy and exits 1."""
    from symfactor.proofs.cli import main

    with mpmath.mp.workdps(30):
        fake = types.SimpleNamespace(x=(mpmath.mpf("0.8782"), mpmath.mpf("-0.0764")), residual=mpmath.mpf(0))
    monkeypatch.setattr(cn, "fixed_point", lambda ctx, k: fake)
    assert main(["check", "--only", "num.xbar.appC", "--out", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert "got discrepancy, expected confirmed" in out
    assert main(["check", "--only", "num.xbar.appC", "--out", str(tmp_path / "j"), "--json"]) == 1
    assert '"unexpected": [\n    "num.xbar.appC"\n  ]' in capsys.readouterr().out


# ------------------------------------------------------------------------------ velocity sensing
def test_velocity_sensing_general_statement_is_a_proof_for_generic_phi():
    g = zd0_free_only_if_constant()
    Pu, Pv = sp.symbols("Phi_u Phi_v")
    assert g["free_of_phi"] and g["jacobian"] == 1 and len(g["inverse"]) == 1
    assert g["solution"] == [{Pu: 0, Pv: 0}]
    assert sp.expand(g["linear"] - (-Pu + zd0 * Pv)) == 0


def test_the_chain_rule_form_matches_numeric_differentiation_of_a_concrete_phi():
    """Independent route: mpmath.diff of Phi(t - zd0, z0 + zd0^2/2) for a concrete Phi."""
    g = zd0_free_only_if_constant()
    Pu, Pv = sp.symbols("Phi_u Phi_v")
    uu, vv = sp.symbols("uu vv")
    Phi = sp.sin(uu) * vv + uu**2 * sp.exp(vv / 3)
    rng = random.Random(8)
    with mpmath.mp.workdps(30):
        for _ in range(3):
            tt, zz, dd = (mpmath.mpf(rng.uniform(-1, 1)) for _ in range(3))
            f = sp.lambdify((uu, vv), Phi, "mpmath")
            num = mpmath.diff(lambda w: f(tt - w, zz + w**2 / 2), dd)
            at = {uu: sp.Float(str(tt - dd), 30), vv: sp.Float(str(zz + dd**2 / 2), 30)}
            sym = g["linear"].subs({Pu: sp.diff(Phi, uu).subs(at), Pv: sp.diff(Phi, vv).subs(at), zd0: sp.Float(str(dd), 30)})
            assert abs(num - mpmath.mpf(str(sp.N(sym, 30)))) < mpmath.mpf("1e-20")
            assert abs(num) > 1e-6  # a non-constant Phi does depend on zd0


def test_velocity_sensing_claim_is_proved_by_the_general_argument():
    r = run_claim(get_claim("sec3.3.1.velocity-sensing"), CheckContext(30)).result
    assert r.verdict == "proved" and "Proof holds: True" in r.note and "(Φ_u, Φ_v) = (0, 0)" in r.computed_value


# ------------------------------------------------------------------------------ fixed claims
def _fig5_fakes(monkeypatch, off_curve_images: bool):
    beta = float(cfig.FIG5_BETA)
    with mpmath.mp.workdps(30):
        th = mpmath.mpf("-0.0025")
        fp = types.SimpleNamespace(x=(mpmath.cos(th + mpmath.pi / 2 - mpmath.mpf(10562) / 10000), th, 0, 0))
    monkeypatch.setattr(cfig, "fig5_fixed_point", lambda ctx, reading: fp)
    thetas = np.linspace(-0.01, 0.01, 6)
    pts = [[float(np.cos(th + np.pi / 2 - beta)) + (1e-3 if i == 0 else 0.0) + (1e-6 if off_curve_images and i else 0.0),
            th, 0.0, 0.0] for i, th in enumerate(thetas)]
    from symfactor.proofs import figures

    monkeypatch.setattr(figures, "fig5_orbit", lambda xbar, strides: (None, np.asarray(pts), np.zeros(len(pts))))
    registry.clear_cache()


@pytest.mark.parametrize("off, verdict", [(False, "proved"), (True, "refuted")])
def test_fig5_z0_function_uses_its_numeric_check(monkeypatch, off, verdict):
    _fig5_fakes(monkeypatch, off)
    try:
        r = run_claim(get_claim("fig5.z0-function"), CheckContext(30)).result
    finally:
        registry.clear_cache()
    assert r.verdict == verdict, r.note


def test_fig2_region_is_judged_level_by_level_and_can_fail(monkeypatch):
    from symfactor.proofs import figures

    r = run_claim(get_claim("num.fig2-region"), CheckContext(30)).result
    assert r.verdict == "confirmed" and "level by level" in r.note
    monkeypatch.setattr(figures, "ZA_RANGE", (1.9, 2.3))  # above the reachable apex heights (< E0 = 2.1)
    r = run_claim(get_claim("num.fig2-region"), CheckContext(30)).result
    assert r.verdict == "discrepancy" and "have no reachable grid point" in r.note


def test_reachable_part_of_x_excludes_falling_liftoffs_and_infeasible_points():
    r = cn.apex_height_range(n=21, levels=10)
    assert r["reachable"] + r["infeasible"] + r["not_forward"] + r["not_rising"] == r["total"]
    assert r["next"][1] < 2.1  # no apex above the energy


# ------------------------------------------------------------------------------ findings
def test_body_frame_finding_verdicts_follow_the_checks(monkeypatch):
    from symfactor.proofs import findings_body_frame as fb
    from symfactor.proofs import printed
    from symfactor.symbolic import body_frame as bf

    d = bf.derive_body_frame()
    assert [f.verdict for f in fb.body_frame(d)] == ["typo", "typo", "discrepancy"]
    monkeypatch.setattr(printed, "COEFFICIENT_51", (z0**2 - 1 + zd0**2 * z0) / (1 - z0**2) ** sp.Rational(3, 2))
    assert fb.body_frame(d)[0].verdict == "agrees"  # the label is computed, not typed


def test_scaling_finding_is_computed_from_dimensions_and_geometry():
    from symfactor.proofs.findings_model import scaling_checks

    s = scaling_checks()
    assert s["printed_thetad_dimensionless"] is False and s["printed_zd_dimensionless"] is True
    assert s["printed_z_geometric"] is False and s["derived_ok"] is True


def test_slip_notes_do_not_blame_the_transcript():
    r = run_claim(get_claim("eq51.body-frame"), CheckContext(30)).result
    assert "paper or transcript" in r.note and "not an error of the paper" not in r.note
