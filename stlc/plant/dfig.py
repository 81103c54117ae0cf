"""The DFIG wind-turbine equations of the paper (Sec. III-B, eqs. 2-19) with the documented corrections.

States x_w = [psi_qs, psi_ds, psi_qr, psi_dr, w_r, w_f*, x1, x2, x3, x4] (w_r is index 4, 0-based).
Synchronous dq frame at w_s, Krause convention (q leads d), currents in motor convention
(psi = L i as printed), P_g and Q_g generated powers. All per unit on the WTG base, time in s.

Corrections to the printed equations (../shared/docs/microgrid-parameters.md §9):

1. P_g = -(v_qs i_qs + v_ds i_ds) - (v_qr i_qr + v_dr i_dr)  (the paper repeats the q terms).
2. The swing equation uses the *generator* torque T_e,gen = (L_m/L_s)(psi_ds i_qr - psi_qs i_dr),
   minus the printed T_e; taken literally the speed loop is unstable.
3. Q_g includes the rotor term as printed (the controller's Q); the network sees stator Q only.
4. Psi_s (the RSC's flux magnitude) is a constant, 1.0 pu by default.

The algebraic part has a closed-form solution: currents from fluxes, v_qr explicit, and Q_g, v_dr
linear in each other. `rotor_side` returns that solution in a form that is affine in the stator
voltage (v_ds, v_qs), which is what lets the microgrid solve its network without nesting
iterations. Every function here is written with plain arithmetic on numpy arrays so it works
for many WTGs at once (arrays of shape (n,)) and with complex numbers (complex-step derivatives).
The parameters are `stlc.plant.dfig_params`; the steady state and the Jacobians,
`stlc.plant.dfig_steady`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from stlc.plant.aero import Turbine
from stlc.plant.dfig_params import DfigParams

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Coeffs:
    """The parameters of n DFIGs as arrays of shape (n,), for vectorised evaluation.

    Besides the parameters it holds the constant combinations the equations use, so that an
    evaluation is as few array operations as possible (it runs thousands of times per simulation).
    """

    R_s: Array
    R_r: Array
    L_s: Array
    L_r: Array
    L_m: Array
    sLr: Array
    H_T: Array
    KP_T: Array
    KI_T: Array
    omega_c: Array
    KP_Q: Array
    KI_Q: Array
    KP_C: Array
    KI_C: Array
    Psi_s: Array
    eta: Array
    m2: Array
    m1: Array
    m0: Array
    Q_ref: Array
    k_p: Array
    k_lambda: Array
    beta: Array
    cp: tuple[Array, ...]
    omega_base: float
    # derived constants
    ia: Array  # L_r/det: i_s = ia ψ_s − ib ψ_r
    ib: Array  # L_m/det
    ic: Array  # L_s/det: i_r = ic ψ_r − ib ψ_s
    kT: Array  # −L_s/(L_m Ψ_s): i_qr* per unit of torque reference
    kPT: Array  # kT KP_T
    kF: Array  # Ψ_s L_m/L_s
    kCQ: Array  # KP_C KP_Q
    aQ: Array  # KP_C KP_Q Q*
    kTe: Array  # L_m/L_s
    inv2H: Array  # 1/(2 H_T)
    wRs: Array  # ω̄ R_s
    wRr: Array  # ω̄ R_r
    m2e: Array  # m2 η², m1 η: the MPPT polynomial in P_g
    m1e: Array
    cp_a: Array  # c_p = cp_a·inv − cp_b, times e^(−c5 inv), + c6 λ, with inv = 1/λ_i
    cp_b: Array
    cp_s: Array  # 0.08 β
    cp_t: Array  # 0.035/(β³ + 1)


def coeffs(items: list[tuple[DfigParams, Turbine]]) -> Coeffs:
    """Stack the parameters of several DFIGs (all must share f_nominal)."""
    ps = [p for p, _ in items]
    tb = [t for _, t in items]

    def arr(vals: list[float]) -> Array:
        return np.array(vals, dtype=float)

    L_s = arr([p.L_s for p in ps])
    L_r = arr([p.L_r for p in ps])
    L_m = arr([p.L_m for p in ps])
    det = L_s * L_r - L_m**2
    Psi = arr([p.Psi_s for p in ps])
    KP_T = arr([p.KP_T for p in ps])
    KP_C = arr([p.KP_C for p in ps])
    KP_Q = arr([p.KP_Q for p in ps])
    Q_ref = arr([p.Q_g for p in ps])
    H_T = arr([p.H_T for p in ps])
    eta = arr([p.eta for p in ps])
    m2, m1, m0 = (arr([p.mppt[i] for p in ps]) for i in range(3))
    cp = tuple(arr([p.cp[i] for p in ps]) for i in range(6))
    beta = arr([p.beta for p in ps])
    R_s = arr([p.R_s for p in ps])
    R_r = arr([p.R_r for p in ps])
    wb = ps[0].omega_base
    kT = -L_s / (L_m * Psi)
    return Coeffs(
        R_s=R_s, R_r=R_r, L_s=L_s, L_r=L_r, L_m=L_m, sLr=L_r - L_m**2 / L_s, H_T=H_T, KP_T=KP_T,
        KI_T=arr([p.KI_T for p in ps]), omega_c=arr([p.omega_c for p in ps]), KP_Q=KP_Q,
        KI_Q=arr([p.KI_Q for p in ps]), KP_C=KP_C, KI_C=arr([p.KI_C for p in ps]), Psi_s=Psi, eta=eta,
        m2=m2, m1=m1, m0=m0, Q_ref=Q_ref, k_p=arr([t.k_p for t in tb]), k_lambda=arr([t.k_lambda for t in tb]),
        beta=beta, cp=cp, omega_base=wb,
        ia=L_r / det, ib=L_m / det, ic=L_s / det, kT=kT, kPT=kT * KP_T, kF=Psi * L_m / L_s, kCQ=KP_C * KP_Q,
        aQ=KP_C * KP_Q * Q_ref, kTe=L_m / L_s, inv2H=1.0 / (2.0 * H_T), wRs=wb * R_s, wRr=wb * R_r,
        m2e=m2 * eta * eta, m1e=m1 * eta, cp_a=cp[0] * cp[1], cp_b=cp[0] * (cp[2] * beta + cp[3]),
        cp_s=0.08 * beta, cp_t=0.035 / (beta**3 + 1.0),
    )


class RotorSide(NamedTuple):
    """The closed-form algebraic solution, affine in the stator voltage v_s = (v_ds, v_qs).

    Q_g = q0 + qd v_ds + qq v_qs, v_dr = r0 + rd v_ds + rq v_qs.
    """

    i_qs: Any
    i_ds: Any
    i_qr: Any
    i_dr: Any
    v_qr: Any
    i_qr_ref: Any
    q0: Any
    qd: Any
    qq: Any
    r0: Any
    rd: Any
    rq: Any
    slip: Any
    e_w: Any  # speed error ω_f* − ω_r + u_ie


def rotor_side(c: Coeffs, x: Any, w_s: Any, u: Any) -> RotorSide:
    """Currents, RSC voltages and the Q_g/v_dr coefficients from the states (shape (10, n))."""
    psi_qs, psi_ds, psi_qr, psi_dr, w_r, w_f, x1, x2, x3, x4 = x
    # ψ_s = L_s i_s + L_m i_r, ψ_r = L_r i_r + L_m i_s, per axis
    i_qs = c.ia * psi_qs - c.ib * psi_qr
    i_qr = c.ic * psi_qr - c.ib * psi_qs
    i_ds = c.ia * psi_ds - c.ib * psi_dr
    i_dr = c.ic * psi_dr - c.ib * psi_ds
    slip = w_s - w_r
    e_w = w_f - w_r + u
    i_qr_ref = c.kT * x1 + c.kPT * e_w
    v_qr = x3 + c.KP_C * (i_qr_ref - i_qr) + slip * (c.sLr * i_dr + c.kF)
    # v_dr = a − KP_C KP_Q Q_g with i_dr* = x2 + KP_Q (Q* − Q_g), and
    # Q_g = −(v_qs i_ds − v_ds i_qs) − v_qr i_dr + v_dr i_qr: solve the pair in closed form
    a = x4 + c.KP_C * (x2 - i_dr) + c.aQ - slip * c.sLr * i_qr
    inv = 1.0 / (1.0 + c.kCQ * i_qr)
    q0 = (i_qr * a - v_qr * i_dr) * inv
    qd = i_qs * inv
    qq = -i_ds * inv
    return RotorSide(i_qs, i_ds, i_qr, i_dr, v_qr, i_qr_ref, q0, qd, qq,
                     a - c.kCQ * q0, -c.kCQ * qd, -c.kCQ * qq, slip, e_w)


class Algebraic(NamedTuple):
    Q_g: Any
    v_dr: Any
    P_g: Any  # total generated (stator + rotor)
    P_s: Any  # stator generated
    P_r: Any  # rotor generated (through the converter)
    Q_s: Any  # stator generated


def close(rs: RotorSide, v_ds: Any, v_qs: Any, *, full: bool = True) -> Algebraic:
    """The algebraic values at stator voltage (v_ds, v_qs); `full=False` skips P_s, P_r, Q_s."""
    Q_g = rs.q0 + rs.qd * v_ds + rs.qq * v_qs
    v_dr = rs.r0 + rs.rd * v_ds + rs.rq * v_qs
    if not full:  # what the state derivative needs, nothing more (the hot path)
        return Algebraic(Q_g, v_dr, -(v_qs * rs.i_qs + v_ds * rs.i_ds + rs.v_qr * rs.i_qr + v_dr * rs.i_dr),
                         None, None, None)
    P_s = -(v_qs * rs.i_qs + v_ds * rs.i_ds)
    P_r = -(rs.v_qr * rs.i_qr + v_dr * rs.i_dr)
    Q_s = -(v_qs * rs.i_ds - v_ds * rs.i_qs)
    return Algebraic(Q_g, v_dr, P_s + P_r, P_s, P_r, Q_s)


def mech_torque(c: Coeffs, w_r: Any) -> Any:
    lam = c.k_lambda * w_r
    inv = 1.0 / (lam + c.cp_s) - c.cp_t
    cp = (c.cp_a * inv - c.cp_b) * np.exp(-c.cp[4] * inv) + c.cp[5] * lam
    return c.k_p * cp / w_r


def derivatives(c: Coeffs, x: Any, rs: RotorSide, al: Algebraic, v_ds: Any, v_qs: Any, w_s: Any, u: Any) -> Any:
    """dx/dt (a list of 10 arrays of shape (n,)) given the algebraic solution."""
    psi_qs, psi_ds, psi_qr, psi_dr, w_r, w_f, x1, x2, x3, x4 = x
    wb = c.omega_base
    wbs = wb * w_s
    wsl = wb * rs.slip
    T_e = c.kTe * (psi_ds * rs.i_qr - psi_qs * rs.i_dr)  # generator torque (correction 2)
    dQ = c.Q_ref - al.Q_g
    P = al.P_g
    return [
        wb * v_qs - c.wRs * rs.i_qs - wbs * psi_ds,
        wb * v_ds - c.wRs * rs.i_ds + wbs * psi_qs,
        wb * rs.v_qr - c.wRr * rs.i_qr - wsl * psi_dr,
        wb * al.v_dr - c.wRr * rs.i_dr + wsl * psi_qr,
        (mech_torque(c, w_r) - T_e) * c.inv2H,
        c.omega_c * ((c.m2e * P + c.m1e) * P + c.m0 - w_f),
        c.KI_T * rs.e_w,
        c.KI_Q * dQ,
        c.KI_C * (rs.i_qr_ref - rs.i_qr),
        c.KI_C * (x2 + c.KP_Q * dQ - rs.i_dr),
    ]


def state_derivative(c: Coeffs, x: Any, v_ds: Any, v_qs: Any, w_s: Any, u: Any) -> Array:
    """dx/dt of standalone DFIGs at a fixed terminal voltage (shape (10, n))."""
    rs = rotor_side(c, x, w_s, u)
    al = close(rs, v_ds, v_qs)
    return np.array(derivatives(c, x, rs, al, v_ds, v_qs, w_s, u))


def output_power(c: Coeffs, x: Any, v_ds: Any, v_qs: Any, w_s: Any, u: Any) -> Any:
    return close(rotor_side(c, x, w_s, u), v_ds, v_qs).P_g
