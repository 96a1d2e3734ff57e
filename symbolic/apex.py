"""Apex and touchdown Poincare sections, Appendix B (the map T_A and eq. (56)).

After the stance of stride ``k`` the body lifts off at the reduced state
:math:`(z_{LO}, \\dot z_{LO}) = G\\circ R_1(x)` with :math:`y_{LO} = +\\sqrt{1 - z_{LO}^2}` (the COM
ahead of the toe, rest length) and :math:`\\dot y_{LO}` from energy conservation (``V = 0`` at
liftoff, P3).  The flight flow (17) reaches the apex (:math:`\\dot z = 0`) after
:math:`t_A = \\dot z_{LO}`, at

.. math:: z_A = z_{LO} + \\dot z_{LO}^2/2, \\qquad y_A = y_{LO} + \\dot y_{LO}\\,\\dot z_{LO}.

:func:`apex_from_liftoff` derives these from the flow; :func:`apex_speed_condition` compares
:math:`y_A` with the one computed from the *touchdown* :math:`\\dot y` and gives the exact
condition under which the two agree.  :func:`apex_time_relation` derives (56),
and :func:`apex_decoupling` shows that the apex maps :math:`A_z, A_y` do not depend on
:math:`y_A(k)`.
"""

from __future__ import annotations

import sympy as sp

from .derivation import Derivation, Equation, identity_holds, register
from .errors import InvalidParameter
from .models import SlipModel, slip2d, slip3d, slip_of_dof, t, y, yd, z, zd, theta, thetad

__all__ = [
    "z_LO", "zd_LO", "thetad_LO", "u", "E0",
    "liftoff_lift",
    "apex_from_liftoff",
    "apex_speed_condition",
    "apex_time_relation",
    "apex_decoupling",
]

z_LO, zd_LO, thetad_LO = sp.symbols("z_LO zd_LO thetad_LO", real=True)
#: Liftoff-to-touchdown time u (= t_TD) and the energy as a symbol.
u = sp.Symbol("u", positive=True)
E0 = sp.Symbol("E0", positive=True)


def _energy(model: SlipModel | None):
    return E0 if model is None else model.E0


def liftoff_lift(model: SlipModel | None = None, x_LO=None, dof: int = 2) -> sp.Matrix:
    """Full liftoff state from the reduced one: :math:`y_{LO} = +\\sqrt{1-z_{LO}^2}`, :math:`\\dot y_{LO}` by energy.

    The mirror of :math:`\\Sigma` (23) on the liftoff side (:math:`y > 0`).  ``x_LO`` is
    ``(z_LO, zd_LO)`` (2DoF) or ``(z_LO, theta_LO, zd_LO, thetad_LO)`` (3DoF); default symbols.
    """
    m = model if model is not None else slip_of_dof(dof)  # the layout of the reduced and full states
    E = _energy(model)
    I = model.I if model is not None else sp.Symbol("I", positive=True)  # noqa: E741
    if x_LO is None:
        x_LO = tuple(sp.Symbol(f"{c}_LO", real=True) for c in m.reduced)
    x_LO = list(x_LO)
    if len(x_LO) != m.section_dim:
        raise InvalidParameter("x_LO", x_LO, f"{m.section_dim} reduced liftoff coordinates")
    xs = dict(zip(m.reduced, x_LO))
    xs[y] = sp.sqrt(1 - xs[z] ** 2)
    xs[yd] = sp.sqrt(m.ydot_squared(x_LO, E0=E, I=I))
    return sp.Matrix([xs[c] for c in m.state])


def apex_from_liftoff(model: SlipModel | None = None, x_LO=None, dof: int = 2) -> dict:
    """Apex time and apex coordinates from the flight flow (17), Appendix B.

    Solves :math:`\\dot z(t) = 0` on the flow from the lifted liftoff state.

    Returns
    -------
    dict
        ``"t_A"``, ``"y_A"``, ``"z_A"`` (and ``"theta_A"``, ``"thetad_A"`` for 3DoF), ``"yd_A"``.
    """
    m = model or slip_of_dof(dof)
    start = liftoff_lift(model, x_LO, dof=m.dof)
    flow = m.flight_flow(t, start)
    zd_index = m.state.index(zd)
    sols = sp.solve(sp.Eq(flow[zd_index], 0), t)
    if len(sols) != 1:
        raise ArithmeticError(f"apex time: expected one solution of zdot(t) = 0, got {sols}")
    tA = sols[0]
    at = flow.subs(t, tA)
    out = {"t_A": tA, "y_A": at[m.state.index(y)], "z_A": sp.expand(at[m.state.index(z)]),
           "yd_A": at[m.state.index(yd)]}
    for c in m.reduced:  # the pitch and its rate (3DoF)
        if c not in (z, zd):
            out[f"{c}_A"] = sp.expand(at[m.state.index(c)]) if c in m.configuration else at[m.state.index(c)]
    return out


def apex_speed_condition(dof: int = 2) -> dict:
    """When does :math:`y_A` with the touchdown horizontal speed equal :math:`y_A` (liftoff speed)?

    :math:`y_A(\\dot y_{LO}) - y_A(\\dot y_{TD}) = \\dot z_{LO}(\\dot y_{LO} - \\dot y_{TD})`; with both speeds
    positive it vanishes iff :math:`\\dot z_{LO} = 0` or :math:`\\dot y_{LO}^2 = \\dot y_{TD}^2`,
    i.e. (energy conservation, ``V = 0`` at both events)

    .. math:: z + \\tfrac12\\dot z^2 (+\\tfrac I2\\dot\\theta^2) = z_{LO} + \\tfrac12\\dot z_{LO}^2
              (+\\tfrac I2\\dot\\theta_{LO}^2),

    which holds for a symmetric stance (:math:`z_{LO} = z`, :math:`\\dot z_{LO} = -\\dot z`,
    :math:`\\dot\\theta_{LO} = \\dot\\theta`).

    Returns
    -------
    dict
        ``"difference"`` (liftoff-speed minus touchdown-speed ``y_A``), ``"condition"`` (expression
        that must vanish),
        ``"factor_ok"`` (the factorisation identity holds), ``"symmetric_ok"`` (condition holds
        on a symmetric stance).
    """
    I = sp.Symbol("I", positive=True)  # noqa: E741
    m = slip_of_dof(dof)
    # liftoff coordinates z_LO, zd_LO[, thetad_LO]; touchdown z, zd[, thetad_TD]
    lo = {c: sp.Symbol(f"{c}_LO", real=True) for c in m.reduced}
    td = {c: c if c in (z, zd) else sp.Symbol(f"{c}_TD", real=True) for c in m.reduced}
    yd_lo2 = m.ydot_squared([lo[c] for c in m.reduced], E0=E0, I=I)
    yd_td2 = m.ydot_squared([td[c] for c in m.reduced], E0=E0, I=I)
    yd_lo, yd_td = sp.sqrt(yd_lo2), sp.sqrt(yd_td2)
    cond = (yd_lo2 - yd_td2) / 2  # the energy z + zd^2/2 (+ I thetad^2/2) at touchdown minus at liftoff
    sym = {lo[c]: s * td[c] for c, s in zip(m.reduced, m.G_signs)}  # a symmetric stance: x_LO = G x
    # sample ranges of every symbol that can occur (touchdown falling, liftoff rising)
    box = {z: (0.8, 0.95), zd: (-0.5, -0.1), z_LO: (0.8, 0.95), zd_LO: (0.1, 0.5), thetad_LO: (-0.3, 0.3),
           sp.Symbol("thetad_TD", real=True): (-0.3, 0.3), E0: (2, 3), I: (0.3, 0.6)}
    free = yd_lo2.free_symbols | yd_td2.free_symbols
    syms = [s for s in box if s in free]
    ranges = [box[s] for s in syms]
    derived = sp.sqrt(1 - z_LO**2) + yd_lo * zd_LO
    with_touchdown_speed = sp.sqrt(1 - z_LO**2) + yd_td * zd_LO
    difference = derived - with_touchdown_speed
    # (yd_lo - yd_td)(yd_lo + yd_td) = yd_lo^2 - yd_td^2 = 2 * cond
    factor_ok = identity_holds((yd_lo - yd_td) * (yd_lo + yd_td), 2 * cond, syms, ranges)
    symmetric_ok = sp.simplify(cond.subs(sym, simultaneous=True)) == 0 and \
        sp.simplify(difference.subs(sym, simultaneous=True)) == 0
    return {"difference": difference, "condition": cond, "factor_ok": factor_ok, "symmetric_ok": symmetric_ok,
            "derived": derived, "touchdown_speed": with_touchdown_speed}


def apex_time_relation(model: SlipModel | None = None) -> dict:
    """Eq. (56): :math:`u_A = u - \\dot z_{LO}` (apex-to-touchdown = liftoff-to-touchdown - apex time).

    Derived from the flight flow: the apex time is :math:`t_A = \\dot z_{LO}`; the flow from the
    apex state over :math:`u_A = u - t_A` reproduces the flow from liftoff over :math:`u`.

    Returns
    -------
    dict
        ``"u_A"``, ``"flow_ok"`` (the two flows agree at touchdown), ``"touchdown_from_apex"``.
    """
    m = model or slip2d()
    ap = apex_from_liftoff(m if model is not None else None, dof=m.dof)
    u_A = sp.simplify(u - ap["t_A"])
    start = liftoff_lift(model, dof=m.dof)
    from_lo = m.flight_flow(u, start)
    apex_state = m.flight_flow(ap["t_A"], start)
    from_apex = m.flight_flow(u_A, list(apex_state))
    syms = sorted((from_lo - from_apex).free_symbols, key=str)
    ranges = [(0.3, 0.9)] * len(syms)
    ok = identity_holds(from_lo, from_apex, syms, ranges)
    return {"u_A": u_A, "flow_ok": ok, "touchdown_from_apex": from_apex}


def apex_decoupling() -> dict:
    """Appendix B: :math:`z_A(k+1) = A_z(z_A(k), u_A(k))`, :math:`y_A(k+1) = A_y(z_A(k), u_A(k))`.

    From the apex state :math:`(y_A, z_A, \\dot y_A = \\sqrt{2(E_0 - z_A)}, \\dot z = 0)` the next
    touchdown after :math:`u_A` has :math:`(z, \\dot z) = (z_A - u_A^2/2, -u_A)`; the stance map
    (undefined functions :math:`\\rho_z, \\rho_{\\dot z}` for :math:`G\\circ R_1`) and the apex
    formulas then give :math:`z_A(k+1)`, :math:`y_A(k+1)` with no :math:`y_A(k)` in them.

    Returns
    -------
    dict
        ``"touchdown"`` (z, zd), ``"A_z"``, ``"A_y"``, ``"independent"`` (derivatives in
        :math:`y_A(k)` vanish), ``"touchdown_y"`` (the touchdown y relative to the OLD toe,
        which does depend on :math:`y_A` but is reset by the new foothold).
    """
    yA, zA, uA = sp.symbols("y_A z_A u_A", real=True)
    m = slip2d()
    apex_state = [yA, zA, sp.sqrt(2 * (E0 - zA)), 0]
    td = m.flight_flow(uA, apex_state)
    z_td, zd_td = td[1], td[3]
    rho_z, rho_zd = sp.Function("rho_z"), sp.Function("rho_zd")
    zl, zdl = rho_z(z_td, zd_td), rho_zd(z_td, zd_td)
    nxt = apex_from_liftoff(None, (zl, zdl), dof=2)
    A_z, A_y = nxt["z_A"], nxt["y_A"]
    indep = sp.diff(A_z, yA) == 0 and sp.diff(A_y, yA) == 0 and sp.diff(z_td, yA) == 0 and sp.diff(zd_td, yA) == 0
    return {"touchdown": (z_td, zd_td), "A_z": A_z, "A_y": A_y, "independent": indep,
            "touchdown_y": td[0]}


@register("apex_sections")
def derive_apex() -> Derivation:
    """Appendix B: T_A, y_A from the liftoff and from the touchdown speed, (56) and the decoupling."""
    ap = apex_from_liftoff()
    cond2 = apex_speed_condition(2)
    cond3 = apex_speed_condition(3)
    rel = apex_time_relation()
    rel3 = apex_time_relation(slip3d())
    dec = apex_decoupling()
    expected_yA = sp.sqrt(1 - z_LO**2) + sp.sqrt(2 * (E0 - z_LO) - zd_LO**2) * zd_LO
    ok = (identity_holds(ap["y_A"], expected_yA, [z_LO, zd_LO, E0], [(0.5, 0.95), (0.1, 0.6), (2, 3)])
          and identity_holds(ap["z_A"], z_LO + zd_LO**2 / 2, [z_LO, zd_LO], [(0.5, 0.95), (0.1, 0.6)])
          and ap["t_A"] == zd_LO
          and cond2["factor_ok"] and cond2["symmetric_ok"] and cond3["factor_ok"] and cond3["symmetric_ok"]
          and rel["flow_ok"] and rel3["flow_ok"] and sp.simplify(rel["u_A"] - (u - zd_LO)) == 0
          and dec["independent"])
    steps = [
        "Liftoff state lifted with $y_{LO} = +\\sqrt{1-z_{LO}^2}$ and $\\dot y_{LO}$ from energy; "
        "apex where $\\dot z(t) = 0$ on the flow (17):",
        Equation("t_A", ap["t_A"], ""),
        Equation("z_A", ap["z_A"], "App. B"),
        Equation("y_A", ap["y_A"], "App. B", note="derived: the LIFTOFF horizontal speed"),
        Equation(r"y_A(\dot y_{LO}) - y_A(\dot y_{TD})", cond2["difference"], "",
                 note="minus the same formula with the touchdown horizontal speed"),
        "Vanishes (for $\\dot z_{LO} \\ne 0$) iff",
        Equation("0", cond2["condition"], "", note="2DoF; 3DoF adds I thetadot^2/2 on both sides"),
        "which holds on a symmetric stance $z_{LO} = z$, $\\dot z_{LO} = -\\dot z$.",
        Equation("u_A", rel["u_A"], "(56)", note="the flows from liftoff (time u) and from apex "
                 "(time u_A) agree identically, 2DoF and 3DoF"),
        Equation(r"(z, \dot z)_{TD}(k)", sp.Matrix(list(dec["touchdown"])), "",
                 note="touchdown reached from the apex: no y_A(k)"),
        Equation(r"A_z(z_A(k), u_A(k))", dec["A_z"], ""),
        Equation(r"A_y(z_A(k), u_A(k))", dec["A_y"], "", note="rho_z, rho_zd: components of G o R_1 "
                 "(undefined); d/dy_A(k) of both vanish"),
    ]
    return Derivation("apex_sections", "Apex and touchdown Poincare sections (Appendix B)",
                      ("Appendix B", "(56)"), tuple(steps), ap, ok,
                      data={"u_A": rel["u_A"], "flows_agree": rel["flow_ok"] and rel3["flow_ok"]})
