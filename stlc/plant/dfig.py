"""The DFIG wind-turbine model of the paper (Sec. III-B, eqs. 2-19) with the documented corrections.

States x_w = [ψ_qs, ψ_ds, ψ_qr, ψ_dr, ω_r, ω_f*, x1, x2, x3, x4] (ω_r is index 4 here, 0-based).
Synchronous dq frame at ω_s, Krause convention (q leads d), currents in motor convention
(ψ = L i as printed), P_g and Q_g generated powers. All per unit on the WTG base, time in s.

Corrections to the printed equations (../shared/docs/microgrid-parameters.md §9):

1. P_g = −(v_qs i_qs + v_ds i_ds) − (v_qr i_qr + v_dr i_dr)  (the paper repeats the q terms).
2. The swing equation uses the *generator* torque T_e,gen = (L_m/L_s)(ψ_ds i_qr − ψ_qs i_dr),
   minus the printed T_e; taken literally the speed loop is unstable.
3. Q_g includes the rotor term as printed (the controller's Q); the network sees stator Q only.
4. Ψ_s (the RSC's flux magnitude) is a constant, 1.0 pu by default.

The algebraic part has a closed-form solution: currents from fluxes, v_qr explicit, and Q_g, v_dr
linear in each other. `rotor_side` returns that solution in a form that is affine in the stator
voltage (v_ds, v_qs), which is what lets the microgrid solve its network without nesting
iterations. Every function here is written with plain arithmetic on numpy arrays so it works
for many WTGs at once (arrays of shape (n,)) and with complex numbers (complex-step derivatives).

Aerodynamics (MATLAB/Heier form, constant wind, β = 0 unless given):
P_m = k_p c_p(λ, β), λ = k_λ ω_r, T_m = P_m/ω_r, where k_p = ½ρπR²v³/S_w and k_λ = (ω̄/p) R/(N v);
when the blade radius R and gear ratio N are not given they are calibrated so that the
operating point is an exact equilibrium at tip-speed ratio `tsr_ratio`·λ_opt.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from stlc.errors import PlantError

Array = npt.NDArray[np.float64]

STATES = ("psi_qs", "psi_ds", "psi_qr", "psi_dr", "w_r", "w_f", "x1", "x2", "x3", "x4")
W_R = 4  # index of the rotor speed in STATES
CP_DEFAULT = (0.5176, 116.0, 0.4, 5.0, 21.0, 0.0068)  # MathWorks "Wind Turbine" block
MPPT_DEFAULT = (-0.67, 1.42, 0.51)  # paper eq. 18: w_r* = a (ηP)² + b (ηP) + c


@dataclass(frozen=True)
class DfigParams:
    """Everything the DFIG model needs, as read from a ``[wtg.dfig]`` table (units in docs/plants.md)."""

    # machine (pu on the WTG base)
    R_s: float
    L_ls: float
    R_r: float
    L_lr: float
    L_m: float
    pole_pairs: int
    H_T: float  # s, turbine + generator as one mass
    # rotor-side converter control
    KP_T: float
    KI_T: float
    omega_c: float  # rad/s, speed-reference filter
    KP_Q: float
    KI_Q: float
    KP_C: float
    KI_C: float
    Psi_s: float
    eta: float
    mppt: tuple[float, float, float]
    # turbine
    rho: float
    beta: float  # deg
    cp: tuple[float, float, float, float, float, float]
    tsr_ratio: float  # λ_op / λ_opt when calibrating
    radius: float | None  # m; None: calibrated
    gear_ratio: float | None  # None: calibrated
    # operating point
    v_wind: float
    P_g: float
    Q_g: float
    v_ds: float
    v_qs: float
    omega_s: float
    # reduction and context
    mode_selection: str = "participation"
    f_nominal: float = 60.0
    base_mva: float | None = None
    path: str = "<plant>"  # where the table came from, for errors found later (equilibrium)
    key: str = "dfig"

    @property
    def L_s(self) -> float:
        return self.L_ls + self.L_m

    @property
    def L_r(self) -> float:
        return self.L_lr + self.L_m

    @property
    def sigma_L_r(self) -> float:
        return self.L_r - self.L_m**2 / self.L_s

    @property
    def omega_base(self) -> float:
        return 2.0 * math.pi * self.f_nominal


def parse_dfig(table: Any, *, base_mva: float | None = None, f_nominal: float = 60.0) -> DfigParams:
    """Read a ``[wtg.dfig]`` (or ``[nonlinear.dfig]``) `Table` into `DfigParams`.

    Layout: machine keys and ``H_T`` at the top, sub-tables ``control``, ``turbine`` and
    ``operating_point``. `base_mva` (S_w) is needed only when the blade radius is given;
    `f_nominal` sets ω̄. Calls ``done()`` on the tables it reads (unknown keys are errors).
    """
    t = table
    ctl = t.table("control")
    tur = t.table("turbine")
    op = t.table("operating_point")
    mppt = _vector(ctl, "mppt", 3, MPPT_DEFAULT)
    cp = _vector(tur, "cp", 6, CP_DEFAULT)
    radius = tur.float("radius", default=None, positive=True)
    gear = tur.float("gear_ratio", default=None, positive=True)
    if (radius is None) != (gear is None):
        missing = "gear_ratio" if gear is None else "radius"
        raise tur.error(missing, "give both radius and gear_ratio, or neither (then both are calibrated)")
    params = DfigParams(
        R_s=t.float("R_s", nonneg=True),
        L_ls=t.float("L_ls", positive=True),
        R_r=t.float("R_r", nonneg=True),
        L_lr=t.float("L_lr", positive=True),
        L_m=t.float("L_m", positive=True),
        pole_pairs=t.int("pole_pairs", positive=True),
        H_T=t.float("H_T", positive=True),
        KP_T=ctl.float("KP_T", nonneg=True),
        KI_T=ctl.float("KI_T", positive=True),
        omega_c=ctl.float("omega_c", positive=True),
        KP_Q=ctl.float("KP_Q", nonneg=True),
        KI_Q=ctl.float("KI_Q", positive=True),
        KP_C=ctl.float("KP_C", nonneg=True),
        KI_C=ctl.float("KI_C", positive=True),
        Psi_s=ctl.float("Psi_s", default=1.0, positive=True),
        eta=ctl.float("eta", positive=True),
        mppt=mppt,  # type: ignore[arg-type]
        rho=tur.float("rho", default=1.225, positive=True),
        beta=tur.float("beta", default=0.0, nonneg=True),
        cp=cp,  # type: ignore[arg-type]
        tsr_ratio=tur.float("tsr_ratio", default=1.0, positive=True),
        radius=radius,
        gear_ratio=gear,
        v_wind=op.float("v_wind", positive=True),
        P_g=op.float("P_g"),
        Q_g=op.float("Q_g", default=0.0),
        v_ds=op.float("v_ds"),
        v_qs=op.float("v_qs"),
        omega_s=op.float("omega_s", default=1.0, positive=True),
        mode_selection=t.str("mode_selection", default="participation", choices=("participation", "slowest_real")),
        f_nominal=f_nominal,
        base_mva=base_mva,
        path=t.path,
        key=t.key,
    )
    t.done()
    w_r0 = mppt_speed(params, params.P_g)
    if not 0.5 < w_r0 < 1.5:
        raise op.error("P_g", f"the MPPT curve gives rotor speed {w_r0:.4f} pu at this P_g (expected 0.5-1.5)")
    return params


def _vector(t: Any, name: str, n: int, default: tuple[float, ...]) -> tuple[float, ...]:
    if not t.has(name):
        t.raw(name, default=None)  # mark as read
        return default
    arr = t.array(name, shape=(n,))
    return tuple(float(v) for v in arr)


# -- aerodynamics ------------------------------------------------------------------------


def cp_curve(cp: tuple[float, ...], lam: Any, beta: float) -> Any:
    """Power coefficient c_p(λ, β) (Heier form); analytic in λ (complex-step safe)."""
    c1, c2, c3, c4, c5, c6 = cp
    inv_li = 1.0 / (lam + 0.08 * beta) - 0.035 / (beta**3 + 1.0)
    return c1 * (c2 * inv_li - c3 * beta - c4) * np.exp(-c5 * inv_li) + c6 * lam


def optimal_tsr(cp: tuple[float, ...], beta: float) -> tuple[float, float]:
    """(λ_opt, c_p,max): the maximum of c_p over λ at pitch β."""
    from scipy.optimize import minimize_scalar  # here: importing the model must not cost scipy.optimize

    res = minimize_scalar(lambda lam: -cp_curve(cp, lam, beta), bounds=(1.0, 20.0), method="bounded",
                          options={"xatol": 1e-12})
    return float(res.x), float(-res.fun)


def mppt_speed(p: Any, P_g: Any) -> Any:
    a, b, c = p.mppt if isinstance(p, DfigParams) else (p.m2, p.m1, p.m0)
    e = p.eta * P_g
    return a * e * e + b * e + c


# -- vectorised coefficients -------------------------------------------------------------


@dataclass(frozen=True)
class Turbine:
    """The calibrated aerodynamic constants: P_m = k_p c_p(k_λ ω_r, β)."""

    k_p: float
    k_lambda: float
    tsr: float  # λ at the operating point
    cp: float  # c_p at the operating point
    radius: float | None  # m (None when the base is unknown)
    gear_ratio: float | None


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


# -- the single machine: equilibrium and linearisation -----------------------------------


@dataclass(frozen=True)
class Equilibrium:
    """The DFIG at its operating point (u = 0): states, algebraic values, calibrated turbine."""

    x: Array  # (10,) in STATES order
    values: dict[str, float]
    turbine: Turbine
    residual: float  # max |dx/dt| at x


def equilibrium(p: DfigParams) -> Equilibrium:
    """Solve the steady state at the operating point exactly and calibrate the turbine."""
    w_r = float(mppt_speed(p, p.P_g))
    slip = p.omega_s - w_r
    L_s, L_r, L_m = p.L_s, p.L_r, p.L_m

    def resid(z: Array) -> Array:
        i_qs, i_ds, i_qr, i_dr = z
        psi_qs, psi_ds = L_s * i_qs + L_m * i_qr, L_s * i_ds + L_m * i_dr
        psi_qr, psi_dr = L_r * i_qr + L_m * i_qs, L_r * i_dr + L_m * i_ds
        v_qr = p.R_r * i_qr + slip * psi_dr
        v_dr = p.R_r * i_dr - slip * psi_qr
        return np.array([
            p.v_qs - p.R_s * i_qs - p.omega_s * psi_ds,
            p.v_ds - p.R_s * i_ds + p.omega_s * psi_qs,
            p.P_g + (p.v_qs * i_qs + p.v_ds * i_ds) + (v_qr * i_qr + v_dr * i_dr),
            p.Q_g + (p.v_qs * i_ds - p.v_ds * i_qs) + (v_qr * i_dr - v_dr * i_qr),
        ])

    # start from a lossless guess: stator flux = v/ω_s, stator current carries P_g
    v2 = p.v_qs**2 + p.v_ds**2
    i_qs0, i_ds0 = -p.P_g * p.v_qs / v2, -p.P_g * p.v_ds / v2
    psi_qs0, psi_ds0 = -p.v_ds / p.omega_s, p.v_qs / p.omega_s
    z = np.array([i_qs0, i_ds0, (psi_qs0 - L_s * i_qs0) / L_m, (psi_ds0 - L_s * i_ds0) / L_m])
    for _ in range(50):
        r = resid(z)
        if np.max(np.abs(r)) < 1e-15:
            break
        J = np.empty((4, 4))
        for j in range(4):
            h = 1e-7 * max(1.0, abs(z[j]))
            e = np.zeros(4)
            e[j] = h
            J[:, j] = (resid(z + e) - resid(z - e)) / (2 * h)
        z = z - np.linalg.solve(J, r)
    if np.max(np.abs(resid(z))) > 1e-12:
        raise PlantError("no DFIG steady state at this operating point (P_g, Q_g, v_ds, v_qs)",
                         path=p.path, key=f"{p.key}.operating_point")
    i_qs, i_ds, i_qr, i_dr = (float(v) for v in z)
    psi = (L_s * i_qs + L_m * i_qr, L_s * i_ds + L_m * i_dr, L_r * i_qr + L_m * i_qs, L_r * i_dr + L_m * i_ds)
    v_qr = p.R_r * i_qr + slip * psi[3]
    v_dr = p.R_r * i_dr - slip * psi[2]
    x1 = -L_m * p.Psi_s / L_s * i_qr
    x2 = i_dr
    x3 = v_qr - slip * (p.sigma_L_r * i_dr + p.Psi_s * L_m / L_s)
    x4 = v_dr + slip * p.sigma_L_r * i_qr
    T_e = L_m / L_s * (psi[1] * i_qr - psi[0] * i_dr)
    turbine = _calibrate(p, w_r, T_e * w_r)
    x = np.array([*psi, w_r, w_r, x1, x2, x3, x4])
    values = dict(i_qs=i_qs, i_ds=i_ds, i_qr=i_qr, i_dr=i_dr, v_qr=v_qr, v_dr=v_dr, P_g=p.P_g, Q_g=p.Q_g,
                  T_e=T_e, P_m=T_e * w_r, P_s=-(p.v_qs * i_qs + p.v_ds * i_ds), Q_s=-(p.v_qs * i_ds - p.v_ds * i_qs))
    values["P_r"] = p.P_g - values["P_s"]
    c = coeffs([(p, turbine)])
    dx = state_derivative(c, x[:, None], p.v_ds, p.v_qs, p.omega_s, 0.0)
    return Equilibrium(x=x, values=values, turbine=turbine, residual=float(np.max(np.abs(dx))))


def _calibrate(p: DfigParams, w_r: float, P_m: float) -> Turbine:
    lam_opt, _ = optimal_tsr(p.cp, p.beta)
    if p.radius is None:
        tsr = p.tsr_ratio * lam_opt
        cp = float(cp_curve(p.cp, tsr, p.beta))
        if cp <= 0:
            raise PlantError(f"c_p = {cp:.4f} <= 0 at tsr_ratio {p.tsr_ratio}", path=p.path, key=f"{p.key}.turbine.tsr_ratio")
        k_p, k_lambda = P_m / cp, tsr / w_r
        radius = gear = None
        if p.base_mva is not None:
            radius = math.sqrt(k_p * p.base_mva * 1e6 / (0.5 * p.rho * math.pi * p.v_wind**3))
            gear = p.omega_base / p.pole_pairs * radius / (p.v_wind * k_lambda)
        return Turbine(k_p, k_lambda, tsr, cp, radius, gear)
    if p.base_mva is None or p.gear_ratio is None:
        raise PlantError("a given blade radius needs the WTG base (MVA) to convert power to pu",
                         path=p.path, key=f"{p.key}.turbine.radius")
    k_p = 0.5 * p.rho * math.pi * p.radius**2 * p.v_wind**3 / (p.base_mva * 1e6)
    k_lambda = p.omega_base / p.pole_pairs * p.radius / (p.gear_ratio * p.v_wind)
    tsr = k_lambda * w_r
    cp = float(cp_curve(p.cp, tsr, p.beta))
    if abs(k_p * cp - P_m) > 1e-9 * max(1.0, abs(P_m)):
        raise PlantError(
            f"the turbine gives P_m = {k_p * cp:.6f} pu at the operating point, which needs {P_m:.6f} pu; "
            "adjust radius/gear_ratio or remove both to calibrate them", path=p.path, key=f"{p.key}.turbine.radius")
    return Turbine(k_p, k_lambda, tsr, cp, p.radius, p.gear_ratio)


def state_derivative(c: Coeffs, x: Any, v_ds: Any, v_qs: Any, w_s: Any, u: Any) -> Array:
    """dx/dt of standalone DFIGs at a fixed terminal voltage (shape (10, n))."""
    rs = rotor_side(c, x, w_s, u)
    al = close(rs, v_ds, v_qs)
    return np.array(derivatives(c, x, rs, al, v_ds, v_qs, w_s, u))


def output_power(c: Coeffs, x: Any, v_ds: Any, v_qs: Any, w_s: Any, u: Any) -> Any:
    return close(rotor_side(c, x, w_s, u), v_ds, v_qs).P_g


@dataclass(frozen=True)
class Linearisation:
    A: Array  # (10, 10)
    B: Array  # (10, 1)
    C: Array  # (1, 10)
    D: Array  # (1, 1)


def linearise(p: DfigParams, eq: Equilibrium) -> Linearisation:
    """Exact Jacobians at the equilibrium by complex-step differentiation (input u = u_ie = u_s).

    Wind speed, v_qs, v_ds, ω_s and Q_g* are held constant. The algebraic equations are solved
    in closed form at every evaluation, so this equals f_x − f_y g_y⁻¹ g_x.
    """
    c = coeffs([(p, eq.turbine)])
    h = 1e-30
    n = len(STATES)
    A = np.empty((n, n))
    C = np.empty((1, n))
    for j in range(n):
        x = eq.x.astype(complex)[:, None]
        x[j] += 1j * h
        A[:, j] = state_derivative(c, x, p.v_ds, p.v_qs, p.omega_s, 0.0)[:, 0].imag / h
        C[0, j] = np.imag(output_power(c, x, p.v_ds, p.v_qs, p.omega_s, 0.0))[0] / h
    x = eq.x[:, None].astype(complex)
    B = (state_derivative(c, x, p.v_ds, p.v_qs, p.omega_s, 1j * h)[:, 0].imag / h)[:, None]
    D = np.array([[np.imag(output_power(c, x, p.v_ds, p.v_qs, p.omega_s, 1j * h))[0] / h]])
    return Linearisation(A, B, C, D)


def reduce_dfig(params: DfigParams) -> Any:
    """The SMA first-order model of a DFIG (see stlc.plant.sma.reduce)."""
    from stlc.plant.sma import reduce

    return reduce(params)
