"""The nonlinear microgrid's equations: DG (two-axis machine, SEXS, engine, governor), n DFIGs, one bus.

State vector y = [E'_q, E'_d, ω_d, P_m, P_v, x_e, E_fd, X.ravel()] with X the (10, n) DFIG
states (state-major: y[7 + j n + k] is DFIG state j of WTG k). Per unit on the DG base
S_d except the DFIG quantities (WTG base S_w); ω_d in pu; time in s. The network frame is the DG
rotor's dq frame; WTG k sees the bus voltage rotated by the constant angle φ (its dq frame
turns at ω_s = ω_d too) and injects s_k = S_w,k / S_d times its stator current plus a grid-side
converter current that carries the rotor power P_r at unity power factor.

The bus voltage V = (V_d, V_q) is algebraic. Every WTG quantity the network needs is affine in
V once the states are known (`stlc.plant.dfig.rotor_side`), so the network reduces to two
equations in V that Newton's method solves to 1e-13 in two or three iterations, in plain
scalar arithmetic (or elementwise over many time points, for outputs).

Everything is written with arithmetic operators so that complex states work: the Jacobian is
built by complex-step differentiation (exact to rounding) of the equations at fixed V, with V
eliminated by the implicit-function theorem: J = F_y − F_V G_V⁻¹ G_y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from stlc.errors import SimulationError
from stlc.plant import dfig
from stlc.plant.nonlinear_params import ExciterParams, MachineParams

Array = npt.NDArray[np.float64]
N_DG = 7
DG_STATES = ("Eq_p", "Ed_p", "w_d", "P_m", "P_v", "x_e", "E_fd")
NEWTON_TOL = 1e-13
NEWTON_MAX = 30


@dataclass(frozen=True)
class System:
    """Everything the equations need; built once by `stlc.simulate.build`."""

    n: int  # number of WTGs
    H: float
    tau_d: float
    tau_g: float
    droop: float
    P_ref: float
    V_ref: float
    machine: MachineParams
    exciter: ExciterParams
    P_load: float  # pu on S_d, before the step
    Q_load: float
    cos_phi: float  # rotation DG frame -> WTG frame
    sin_phi: float
    scale: Array  # (n,) S_w / S_d
    c: dfig.Coeffs  # arrays of shape (n,)
    c_col: dfig.Coeffs  # the same with shape (n, 1), for evaluation over many time points

    @property
    def size(self) -> int:
        return N_DG + 10 * self.n


def _where(cond: Any, a: Any, b: Any) -> Any:
    return np.where(cond, a, b) if isinstance(cond, np.ndarray) else (a if cond else b)


def dg_current(s: System, Eq: Any, Ed: Any, Vd: Any, Vq: Any) -> tuple[Any, Any]:
    """Stator current (generator convention) from V = E' − (R_a + saliency) I."""
    m = s.machine
    det = m.Ra * m.Ra + m.Xq_p * m.Xd_p
    a, b = Ed - Vd, Eq - Vq
    return (m.Ra * a + m.Xq_p * b) / det, (-m.Xd_p * a + m.Ra * b) / det


class Aggregate:
    """The WTGs' total injection as an affine-in-V expression (DG frame, DG base).

    Σ_k s_k I_w,k = −I_s + (a0 + b·V) V/|V|², with I_s the stator currents and a0 + b·V the
    total rotor power sent through the grid-side converters.
    """

    __slots__ = ("Isd", "Isq", "a0", "bd", "bq")

    def __init__(self, s: System, rs: dfig.RotorSide):
        cs, sn = s.cos_phi, s.sin_phi
        sc = s.scale  # (n,) @ (n[, N]) sums over the WTGs
        isd = sc @ rs.i_ds
        isq = sc @ rs.i_qs
        # rotate WTG frame -> DG frame: (d + jq) e^{-jφ}
        self.Isd = cs * isd + sn * isq
        self.Isq = -sn * isd + cs * isq
        alpha = -(rs.v_qr * rs.i_qr + rs.r0 * rs.i_dr)
        self.a0 = sc @ alpha
        bwd = -(sc @ (rs.i_dr * rs.rd))  # coefficient of v_ds (WTG frame)
        bwq = -(sc @ (rs.i_dr * rs.rq))
        # b·v_w with v_w = R(φ) V  ->  (R(φ)^T b)·V
        self.bd = cs * bwd + sn * bwq
        self.bq = -sn * bwd + cs * bwq
        if np.ndim(self.a0) == 0:  # plain floats: the scalar Newton iteration is then cheap
            self.Isd, self.Isq, self.a0 = float(self.Isd), float(self.Isq), float(self.a0)
            self.bd, self.bq = float(self.bd), float(self.bq)


def network_residual(s: System, ag: Aggregate, Eq: Any, Ed: Any, P_L: Any, Vd: Any, Vq: Any) -> tuple[Any, Any]:
    Id, Iq = dg_current(s, Eq, Ed, Vd, Vq)
    r2 = Vd * Vd + Vq * Vq
    p = ag.a0 + ag.bd * Vd + ag.bq * Vq - P_L
    # load current (P_L V + Q_L (V_q, −V_d))/|V|² moved to the injection side
    gd = (p * Vd - s.Q_load * Vq) / r2
    gq = (p * Vq + s.Q_load * Vd) / r2
    return Id - ag.Isd + gd, Iq - ag.Isq + gq


def solve_network(s: System, ag: Aggregate, Eq: Any, Ed: Any, P_L: Any, Vd: Any, Vq: Any) -> tuple[Any, Any, int]:
    """Newton's method on the two KCL equations, from (Vd, Vq); returns V and the iterations."""
    m = s.machine
    det = m.Ra * m.Ra + m.Xq_p * m.Xd_p
    k11, k12, k21, k22 = -m.Ra / det, -m.Xq_p / det, m.Xd_p / det, -m.Ra / det  # dI_dg/dV
    Q = s.Q_load
    for it in range(1, NEWTON_MAX + 1):
        Fd, Fq = network_residual(s, ag, Eq, Ed, P_L, Vd, Vq)
        r2 = Vd * Vd + Vq * Vq
        p = ag.a0 + ag.bd * Vd + ag.bq * Vq - P_L
        gd = p * Vd - Q * Vq
        gq = p * Vq + Q * Vd
        # d(g/r²)/dV = (dg/dV)/r² − g (2V)ᵀ/r⁴
        j11 = k11 + (p + Vd * ag.bd) / r2 - 2 * gd * Vd / (r2 * r2)
        j12 = k12 + (Vd * ag.bq - Q) / r2 - 2 * gd * Vq / (r2 * r2)
        j21 = k21 + (Vq * ag.bd + Q) / r2 - 2 * gq * Vd / (r2 * r2)
        j22 = k22 + (p + Vq * ag.bq) / r2 - 2 * gq * Vq / (r2 * r2)
        dj = j11 * j22 - j12 * j21
        dVd = (j22 * Fd - j12 * Fq) / dj
        dVq = (-j21 * Fd + j11 * Fq) / dj
        Vd = Vd - dVd
        Vq = Vq - dVq
        if isinstance(dVd, np.ndarray):
            step = float(np.max(np.abs(dVd)) + np.max(np.abs(dVq)))
        else:
            step = abs(dVd) + abs(dVq)
        if step < NEWTON_TOL:
            return Vd, Vq, it
        if not step < 10.0:  # diverging (or NaN): the bus has collapsed
            break
    raise SimulationError(f"the network equations did not converge (bus voltage {math.hypot(np.max(np.real(Vd)), np.max(np.real(Vq))):.3g} pu)")


def swing_rate(s: System, Eq: Any, Ed: Any, w: Any, Pm: Any, Id: Any, Iq: Any) -> Any:
    """dω_d/dt (pu/s), the swing equation, at the DG's states and stator current.

    The right-hand side's ω_d row, and (times f_nominal) the `rocof` output.
    """
    m = s.machine
    Te = Ed * Id + Eq * Iq + (m.Xq_p - m.Xd_p) * Id * Iq
    return (Pm / w - Te - m.damping * (w - 1.0)) / (2.0 * s.H)


def _limited(x: Any, dx: Any, lo: float, hi: float) -> Any:
    """Non-windup limit: a state at a limit does not move further out."""
    xr, dr = x.real, dx.real  # limits act on the real trajectory (complex-step safe)
    stop = ((xr >= hi) & (dr > 0)) | ((xr <= lo) & (dr < 0))
    return _where(stop, 0.0 * dx, dx)


def local(
    s: System, c: dfig.Coeffs, dg: Any, X: Any, Vd: Any, Vq: Any, u: Any, rs: dfig.RotorSide | None = None,
    *, full: bool = True,
) -> tuple[list[Any], Any, dfig.RotorSide, dfig.Algebraic]:
    """Derivatives at a given bus voltage: (DG derivatives (7), DFIG derivatives (10, n), rs, al).

    `dg` holds the 7 DG states, `X` the (10, n[, N]) DFIG states; the network is not solved
    here. `rs` may be passed when already computed for these states; `full=False` leaves the
    stator/rotor power split out of the algebraic values (the right-hand side does not need it).
    """
    Eq, Ed, w, Pm, Pv, xe, Efd = dg
    m, ex = s.machine, s.exciter
    Id, Iq = dg_current(s, Eq, Ed, Vd, Vq)
    Vm = (Vd * Vd + Vq * Vq) ** 0.5
    e = s.V_ref - Vm
    y_ll = xe + ex.T_C / ex.T_B * (e - xe)
    dEfd = _limited(Efd, (ex.K_A * y_ll - Efd) / ex.T_A, ex.E_min, ex.E_max)
    dPv = _limited(Pv, (-Pv + s.P_ref - (w - 1.0) / s.droop) / s.tau_g, m.P_v_min, m.P_v_max)
    ddg = [
        (-Eq - (m.Xd - m.Xd_p) * Id + Efd) / m.Td0_p,
        (-Ed + (m.Xq - m.Xq_p) * Iq) / m.Tq0_p,
        swing_rate(s, Eq, Ed, w, Pm, Id, Iq),
        (-Pm + Pv) / s.tau_d,
        dPv,
        (e - xe) / ex.T_B,
        dEfd,
    ]
    vds, vqs = wtg_voltage(s, Vd, Vq)
    if rs is None:
        rs = dfig.rotor_side(c, X, w, u)
    al = dfig.close(rs, vds, vqs, full=full)
    dX = dfig.derivatives(c, X, rs, al, vds, vqs, w, u)
    return ddg, dX, rs, al


def wtg_voltage(s: System, Vd: Any, Vq: Any) -> tuple[Any, Any]:
    """Bus voltage in the WTG frame: (d + jq) e^{jφ}."""
    return s.cos_phi * Vd - s.sin_phi * Vq, s.sin_phi * Vd + s.cos_phi * Vq


def wtg_injection(s: System, rs: dfig.RotorSide, al: dfig.Algebraic, Vd: Any, Vq: Any) -> tuple[Any, Any]:
    """Per-WTG current injected into the bus, DG frame and base, shape (n[, N])."""
    vds, vqs = wtg_voltage(s, Vd, Vq)
    r2 = vds * vds + vqs * vqs
    wd = -rs.i_ds + al.P_r * vds / r2
    wq = -rs.i_qs + al.P_r * vqs / r2
    sc = s.scale if np.ndim(wd) <= 1 else s.scale[:, None]
    cs, sn = s.cos_phi, s.sin_phi
    return sc * (cs * wd + sn * wq), sc * (-sn * wd + cs * wq)


def kcl(s: System, dg: Any, rs: dfig.RotorSide, al: dfig.Algebraic, Vd: Any, Vq: Any, P_L: Any) -> tuple[Any, Any, Any, Any]:
    """KCL residual parts: (DG current + load, per-WTG injections) so that G = first + Σ second."""
    Id, Iq = dg_current(s, dg[0], dg[1], Vd, Vq)
    r2 = Vd * Vd + Vq * Vq
    Ld = (P_L * Vd + s.Q_load * Vq) / r2
    Lq = (P_L * Vq - s.Q_load * Vd) / r2
    wd, wq = wtg_injection(s, rs, al, Vd, Vq)
    return Id - Ld, Iq - Lq, wd, wq
