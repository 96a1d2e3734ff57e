"""The symmetry-factored return map R = R2 o R1 of eq. (24), its factors and section maps.

On the reduced touchdown section ``x = (z, zd)`` (2DoF) or ``(z, theta, zd, thetad)`` (3DoF):

.. math::
    R_1 = \\Pi \\circ \\hat G \\circ \\hat F_1 \\circ \\Sigma, \\qquad R_2 = F_2 \\circ G, \\qquad
    R = R_2 \\circ R_1 = \\Pi \\circ \\hat F_2 \\circ \\hat F_1 \\circ \\Sigma      \\quad (22), (24)

with the lift :math:`\\Sigma` of (23) (``y = -sqrt(1 - z^2)`` behind the toe, ``ydot > 0`` from
energy, ``V = 0`` on the section by P3), the projection :math:`\\Pi`, and the involutions
``G_hat = diag(-1, 1, -1, 1, -1, 1)`` / ``diag(-1, 1, 1, -1)``, ``G = diag(1, -1, -1, 1)`` /
``diag(1, -1)``.  Jacobians follow from the chain rule:
``D R1 = Pi G_hat D F1_hat D Sigma`` (stance Jacobian with the event-time correction, from
:func:`symfactor.numeric.stance.integrate_stance`) and ``D R2(x) = D F2(G x) G``.

Precision (:mod:`symfactor.numeric.precision`): a map at ``dps`` works at ``dps + MAP_GUARD_DIGITS``
(``self.precision.working_dps``); it asks the stance integrator for those working digits (the
integrator adds only its own rounding bits) and the flight map for the requested ``dps`` (the flight
adds the same ``MAP_GUARD_DIGITS`` itself, so it runs at the map's working precision, not 8 digits
above it).
"""

from __future__ import annotations

from dataclasses import dataclass

import mpmath
from mpmath import mp

from symfactor.symbolic.errors import EnergyTooLow, InvalidParameter, InvalidState
from symfactor.symbolic.models import SlipModel

from ._util import check_dps, fmt_vector, mp_const
from .precision import Precision
from .flight import FlightResult, compile_policy, to_mpf_vector, touchdown

__all__ = ["MapResult", "StrideResult", "ApexResult", "ReturnMap", "mp_const"]



@dataclass(frozen=True)
class MapResult:
    """Image of a reduced state under R1, R2 or R.

    Attributes
    ----------
    x : tuple of mpf
        The image.
    jacobian : mpmath.matrix or None
    dps : int
    stance : StanceResult or None
        The stance integration used (R1, R).
    flight : FlightResult or None
        The flight phase used (R2, R).
    factors : (MapResult, MapResult) or None
        For ``R``: the results of ``R1(x)`` and ``R2(R1(x))``.

    Notes
    -----
    For ``R1``, :attr:`lifts_back` tells whether ``G_hat`` of the liftoff state lies on the
    section (20) (``y_LO > 0``: COM ahead of the toe at liftoff).  Only then is
    ``Sigma o Pi = id`` on it, the condition of Section 2.4.3 under which R1 inherits the
    involution property of S1_hat; a very short stance ("bounce") can end with ``y_LO < 0``.
    Such an R1 is still an involution when also ``ydot_LO < 0``: the reset state is then the
    image of the liftoff state under the mechanical reversor ``(q, qdot) -> (q, -qdot)``, another
    time-reversal symmetry of (13); with ``ydot_LO > 0`` it is not.
    """

    x: tuple
    jacobian: object
    dps: int
    stance: object = None
    flight: FlightResult | None = None
    factors: tuple | None = None

    @property
    def lifts_back(self) -> bool:
        """``Sigma o Pi = id`` on ``G_hat(liftoff)`` (COM ahead of the toe at liftoff); R1 only."""
        if self.stance is None:
            return True
        return bool(self.stance.x[0] > 0)


@dataclass(frozen=True)
class StrideResult:
    """One full stride ``S_hat = F2_hat o G_hat o G_hat o F1_hat`` (21) from a touchdown state.

    Attributes
    ----------
    liftoff : tuple of mpf
        Full liftoff state (COM relative to the stance toe).
    touchdown : tuple of mpf
        Full state at the next touchdown, COM still relative to the OLD toe (no reset).
    next_state : tuple of mpf
        The same state with ``y`` reset to the new toe, ``y = sin(phi_TD)`` (on the section (20)
        when ``y < 0``).
    x : tuple of mpf
        ``Pi`` of the next touchdown state (equals ``R(x)``).
    t_stance, t_flight : mpf
    step : mpf
        Fore-aft distance from the old toe to the new toe.
    dps : int
    """

    liftoff: tuple
    touchdown: tuple
    next_state: tuple
    x: tuple
    t_stance: mpmath.mpf
    t_flight: mpmath.mpf
    step: mpmath.mpf
    dps: int


@dataclass(frozen=True)
class ApexResult:
    """The apex section map ``T_A`` of Appendix B applied to a touchdown state ``x``.

    ``(z_LO, zd_LO) = G o R1(x)`` is the liftoff state of the stance that starts at ``x``; the
    next apex is reached ``t_apex = zd_LO`` after liftoff, so

    .. math:: y_A = y_{LO} + \\dot y_{LO}\\, \\dot z_{LO}, \\qquad
              z_A = z_{LO} + \\dot z_{LO}^2 / 2,

    with the fore-aft position and speed of the integrated liftoff state (relative to the stance
    toe).  By energy conservation ``ydot_LO = sqrt(2 (E0 - z_LO) - zd_LO^2 [- I thetad_LO^2])``
    when ``ydot_LO > 0``, and ``y_LO = sqrt(1 - z_LO^2)`` when the COM lifts off ahead of the toe
    (the paper's form); after a short stance ("bounce") ``y_LO = -sqrt(1 - z_LO^2) < 0``.  The
    fore-aft speed at the TOUCHDOWN state ``x``, ``yd_touchdown``, equals ``yd_liftoff`` only for an
    energy-symmetric stance (e.g. at a symmetric fixed point).

    Attributes
    ----------
    y_A, z_A : mpf
    theta_A, thetad_A : mpf or None (3DoF)
    t_apex : mpf
        Apex time after liftoff, ``zd_LO``.
    yd_liftoff, yd_touchdown : mpf
        The fore-aft speeds at liftoff (integrated) and at the touchdown state ``x`` (by energy).
    y_liftoff : mpf
        Fore-aft COM position relative to the stance toe at liftoff (``< 0`` after a bounce).
    u_A : mpf or None
        Apex-to-touchdown time ``t_TD - zd_LO`` (eq. (56)), when the flight could be computed.
    liftoff : tuple of mpf
        Reduced liftoff state ``G o R1(x)``.
    dps : int
    """

    y_A: mpmath.mpf
    z_A: mpmath.mpf
    theta_A: mpmath.mpf | None
    thetad_A: mpmath.mpf | None
    t_apex: mpmath.mpf
    yd_liftoff: mpmath.mpf
    yd_touchdown: mpmath.mpf
    u_A: mpmath.mpf | None
    liftoff: tuple
    dps: int
    y_liftoff: mpmath.mpf | None = None


def _stance_module():
    from . import stance  # noqa: PLC0415 - written by a parallel helper; imported lazily

    return stance


class ReturnMap:
    """The factored return map of a SLIP model under a leg-angle policy, at fixed precision.

    Parameters
    ----------
    model : SlipModel
    policy : Policy or CallablePolicy
    dps : int, default 30
        Working precision of every evaluation (scoped; results carry ``dps``).

    Examples
    --------
    >>> from symfactor.symbolic.models import slip2d
    >>> from symfactor.symbolic.policy import rhex
    >>> rm = ReturnMap(slip2d(), rhex(14, 1, "pi"))
    >>> r = rm.R(["0.8772", "-0.0764"], jacobian=True)       # doctest: +SKIP

    References
    ----------
    Eqs. (21)-(24) and Appendix B of Altendorfer, Koditschek, Holmes (2004).
    """

    def __init__(self, model: SlipModel, policy, dps: int = 30):
        if not isinstance(model, SlipModel):
            raise InvalidParameter("model", model, "a SlipModel (slip2d() or slip3d())")
        check_dps(dps)
        self.model = model
        self.policy = policy
        self.dps = dps
        #: every evaluation works at ``precision.working_dps`` (``dps + MAP_GUARD_DIGITS``)
        self.precision = Precision(dps)
        self.n = len(model.reduced)
        self.compiled = compile_policy(model, policy)
        self._E0 = model.E0
        self._I = model.I
        self._t_max = None
        # the model's layout: Pi's index map, the reduced velocities' masses, time-reversal signs
        self._pi = model.reduced_index
        self._masses = model.reduced_masses
        self._iyd = model.state.index(model.velocities[0])
        self._izd = model.reduced_pairs[0][1]
        self._g, self._ghat = model.G_signs, model.G_hat_signs

    def __repr__(self) -> str:
        return f"ReturnMap({self.model!r}, {self.policy!r}, dps={self.dps})"

    # ------------------------------------------------------------------ constants
    def _consts(self):
        return mp_const(self._E0), mp_const(self._I)

    def _vec(self, x, name="x"):
        return to_mpf_vector(x, self.n, name)

    # ------------------------------------------------------------------ section maps
    def ydot_squared(self, x) -> mpmath.mpf:
        """``ydot^2 = 2 (E0 - z) - zd^2 [- I thetad^2]`` on the touchdown section (V = 0, P3)."""
        with mp.workdps(self.precision.working_dps):
            x = self._vec(x)
            E0, _ = self._consts()
            val = 2 * (E0 - x[0])
            for i, m in self._masses:
                val -= mp_const(m) * x[i] ** 2
            return val

    def Sigma(self, x) -> tuple:
        """Lift (23) of a reduced touchdown state to the full state on the section (20).

        Raises
        ------
        InvalidState
            ``z`` outside ``(0, 1)`` (off the section ``y^2 + z^2 = 1, y < 0`` with the COM above
            ground).
        EnergyTooLow
            ``ydot^2 < 0``.
        """
        with mp.workdps(self.precision.working_dps):
            x = self._vec(x)
            z = x[0]
            if not (0 < z < 1):
                raise InvalidState(
                    f"touchdown state x={fmt_vector(x)}: z={mpmath.nstr(z, 10)} is off the Poincare section (20); "
                    "expected 0 < z < 1 (leg length 1, COM behind the toe and above ground)"
                )
            yd2 = self.ydot_squared(x)
            if yd2 < 0:
                raise EnergyTooLow(str(self._E0), fmt_vector(x), mpmath.nstr(yd2, 10))
            Y = -mpmath.sqrt(1 - z * z)
            YD = mpmath.sqrt(yd2)
            full = [None] * self.model.state_dim
            for j, i in enumerate(self._pi):
                full[i] = x[j]
            full[0], full[self._iyd] = Y, YD
            return tuple(full)

    def DSigma(self, x) -> mpmath.matrix:
        """Jacobian of :meth:`Sigma` (full state rows, reduced columns)."""
        with mp.workdps(self.precision.working_dps):
            x = self._vec(x)
            xh = self.Sigma(x)
            z = x[0]
            Y, YD = xh[0], xh[self._iyd]
            J = mpmath.matrix(self.model.state_dim, self.n)
            J[0, 0] = -z / Y  # d(-sqrt(1-z^2))/dz = z / sqrt(1-z^2) = -z / Y
            for j, i in enumerate(self._pi):  # the reduced coordinates are copied
                J[i, j] = 1
            # ydot = sqrt(2(E0 - z) - sum m v^2): d/dz = -1/ydot, d/dv = -m v/ydot
            J[self._iyd, 0] = -1 / YD
            for i, m in self._masses:
                J[self._iyd, i] = -mp_const(m) * x[i] / YD
            return J

    def Pi(self, xhat) -> tuple:
        """Projection onto the reduced coordinates (drops ``y, ydot``)."""
        xhat = tuple(xhat)
        if len(xhat) != self.model.state_dim:
            raise InvalidParameter("xhat", xhat, f"a full {self.model.dof}DoF state "
                                                 f"({', '.join(map(str, self.model.state))})")
        return tuple(xhat[i] for i in self._pi)

    def G(self, x) -> tuple:
        """Reduced involution ``G = diag(1, -1)`` or ``diag(1, -1, -1, 1)``."""
        x = tuple(x)
        if len(x) != self.n:
            raise InvalidParameter("x", x, f"{self.n} reduced coordinates {self.model.coordinate_names}")
        return tuple(v if s == 1 else -v for v, s in zip(x, self._g))

    def G_hat(self, xhat) -> tuple:
        """Full involution (14)/(18): ``diag(-1, 1, 1, -1)`` or ``diag(-1, 1, -1, 1, -1, 1)``."""
        xhat = tuple(xhat)
        return tuple(v if s == 1 else -v for v, s in zip(xhat, self._ghat))

    def _G_matrix(self):
        return mpmath.diag(list(self._g))

    def _Ghat_Pi_matrix(self):
        """``Pi G_hat`` as a matrix (reduced rows, full columns)."""
        M = mpmath.matrix(self.n, self.model.state_dim)
        for j, i in enumerate(self._pi):
            M[j, i] = self._ghat[i]
        return M

    # ------------------------------------------------------------------ factors
    def stance(self, x, jacobian: bool = False):
        """Stance phase from the touchdown state ``Sigma(x)``: the StanceResult of N1's integrator."""
        xh = self.Sigma(x)
        stance = _stance_module()
        if self._t_max is None:
            self._t_max = stance.default_t_max(self.model)  # computed once per map (symbolic work)
        return stance.integrate_stance(self.model, xh, dps=self.precision.working_dps, jacobian=jacobian, t_max=self._t_max)

    def R1(self, x, jacobian: bool = False) -> MapResult:
        """Stance factor ``R1 = Pi o G_hat o F1_hat o Sigma`` (24), an involution (Section 3.1.1)."""
        with mp.workdps(self.precision.working_dps):
            x = self._vec(x)
            st = self.stance(x, jacobian=jacobian)
            xo = self.Pi(self.G_hat(st.x))
            J = None
            if jacobian:
                J = self._Ghat_Pi_matrix() * st.jacobian * self.DSigma(x)
            return MapResult(x=tuple(xo), jacobian=J, dps=self.dps, stance=st)

    def R2(self, x, jacobian: bool = False) -> MapResult:
        """Flight factor ``R2 = F2 o G`` (24); ``D R2(x) = D F2(G x) G``."""
        with mp.workdps(self.precision.working_dps):
            x = self._vec(x)
            fl = touchdown(self.model, self.compiled, self.G(x), dps=self.dps, jacobian=jacobian)
            J = fl.jacobian * self._G_matrix() if jacobian else None
            return MapResult(x=tuple(fl.x), jacobian=J, dps=self.dps, flight=fl)

    def R(self, x, jacobian: bool = False) -> MapResult:
        """Return map ``R = R2 o R1`` (24) on the reduced touchdown section.

        Raises
        ------
        InvalidState, EnergyTooLow
            ``x`` off the section or with too little energy.
        NoLiftoff, NoTouchdown
            The runner does not complete the stride (falls).
        """
        with mp.workdps(self.precision.working_dps):
            r1 = self.R1(x, jacobian=jacobian)
            r2 = self.R2(r1.x, jacobian=jacobian)
            J = r2.jacobian * r1.jacobian if jacobian else None
            return MapResult(x=r2.x, jacobian=J, dps=self.dps, stance=r1.stance, flight=r2.flight, factors=(r1, r2))

    def __call__(self, x, jacobian: bool = False) -> MapResult:
        return self.R(x, jacobian=jacobian)

    # ------------------------------------------------------------------ full stride and apex
    def stride(self, x) -> StrideResult:
        """Full stride map ``S_hat = F2_hat o G_hat o G_hat o F1_hat`` (21) from ``Sigma(x)``.

        Uses no involution: liftoff by the stance integrator, flight by the full flow (17) with
        the touchdown time of the policy.  ``Pi`` of the result equals ``R(x)``.
        """
        with mp.workdps(self.precision.working_dps):
            x = self._vec(x)
            st = self.stance(x)
            lo = tuple(st.x)
            fl = touchdown(self.model, self.compiled, self.Pi(lo), dps=self.dps)
            tt = fl.t
            k = len(lo) // 2  # the full flow (17): positions q + qd t, z (index 1) also falls
            td = [lo[i] + lo[k + i] * tt for i in range(k)] + list(lo[k:])
            td[1] = td[1] - tt * tt / 2
            td[k + 1] = lo[k + 1] - tt
            td = tuple(td)
            y_new = mpmath.sin(fl.phi)
            nxt = (y_new,) + td[1:]
            return StrideResult(liftoff=lo, touchdown=td, next_state=nxt, x=self.Pi(td), t_stance=st.t,
                                t_flight=tt, step=td[0] - y_new, dps=self.dps)

    def apex(self, x, flight: bool = True) -> ApexResult:
        """Apex coordinates ``T_A(x)`` of the apex following the stance from ``x`` (Appendix B).

        ``y_LO`` and ``ydot_LO`` are the integrated liftoff state's (COM relative to the stance
        toe): after a short stance ("bounce") the COM can lift off behind the toe, ``y_LO < 0``,
        where the paper's ``sqrt(1 - z_LO^2)`` has the wrong sign.

        Raises
        ------
        InvalidState
            ``zd_LO <= 0``: the COM is not rising at liftoff and no apex follows (``t_apex = zd_LO``).
        """
        with mp.workdps(self.precision.working_dps):
            x = self._vec(x)
            r1 = self.R1(x)
            full_lo = r1.stance.x  # full liftoff state (y, z, [theta,] yd, zd, [thetad])
            lo = self.G(r1.x)  # reduced liftoff state G o R1(x)
            zl = lo[0]
            zdl = lo[self._izd]
            if not zdl > 0:
                raise InvalidState(
                    f"liftoff state {fmt_vector(full_lo)} of the stance from x={fmt_vector(x)} has zd_LO = "
                    f"{mpmath.nstr(zdl, 10)} <= 0: the COM is not rising at liftoff, so no apex follows it; "
                    "expected zd_LO > 0 (Appendix B: t_apex = zd_LO)")
            y_lo = full_lo[0]
            yd_lo = full_lo[self._iyd]
            yd_td = mpmath.sqrt(self.ydot_squared(x))
            y_A = y_lo + yd_lo * zdl
            z_A = zl + zdl**2 / 2
            th_A = thd_A = None
            for ip, iv in self.model.reduced_pairs[1:]:  # the pitch (3DoF) at the apex
                th_A, thd_A = lo[ip] + lo[iv] * zdl, lo[iv]
            u_A = None
            if flight:
                fl = touchdown(self.model, self.compiled, lo, dps=self.dps)
                u_A = fl.t - zdl
            return ApexResult(y_A=y_A, z_A=z_A, theta_A=th_A, thetad_A=thd_A, t_apex=zdl, yd_liftoff=yd_lo,
                              yd_touchdown=yd_td, u_A=u_A, liftoff=tuple(lo),
                              y_liftoff=y_lo, dps=self.dps)
