"""One DFIG at its operating point: the exact steady state, the calibrated turbine, the Jacobians.

`electrical_steady_state` solves the machine's algebraic steady state at a given P_g (Newton on
the four currents); `equilibrium` adds the controller states and the turbine (calibrated or
checked, `stlc.plant.aero`); `linearise` differentiates `stlc.plant.dfig`'s equations there by
complex steps. `stlc.plant.sma` reduces the result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from stlc.errors import PlantError
from stlc.plant.aero import Turbine, cp_curve, mppt_speed, optimal_tsr
from stlc.plant.dfig import coeffs, output_power, state_derivative
from stlc.plant.dfig_params import STATES, DfigParams

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Equilibrium:
    """The DFIG at its operating point (u = 0): states, algebraic values, calibrated turbine."""

    x: Array  # (10,) in STATES order
    values: dict[str, float]
    turbine: Turbine
    residual: float  # max |dx/dt| at x


@dataclass(frozen=True)
class Electrical:
    """The machine's electrical steady state at a generated power P_g (the rotor at its MPPT speed)."""

    w_r: float  # pu, from the MPPT law
    i_qs: float
    i_ds: float
    i_qr: float
    i_dr: float

    def torque(self, p: DfigParams) -> float:
        """The generator torque T_e (pu); the turbine must supply P_m = T_e w_r."""
        psi_qs = p.L_s * self.i_qs + p.L_m * self.i_qr
        psi_ds = p.L_s * self.i_ds + p.L_m * self.i_dr
        return p.L_m / p.L_s * (psi_ds * self.i_qr - psi_qs * self.i_dr)


def electrical_steady_state(p: DfigParams, P_g: float) -> Electrical | None:
    """The four currents at generated power P_g, Q_g = p.Q_g, the stator voltage of `p`; None if
    Newton does not converge (no steady state there)."""
    w_r = float(mppt_speed(p.mppt, p.eta, P_g))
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
            P_g + (p.v_qs * i_qs + p.v_ds * i_ds) + (v_qr * i_qr + v_dr * i_dr),
            p.Q_g + (p.v_qs * i_ds - p.v_ds * i_qs) + (v_qr * i_dr - v_dr * i_qr),
        ])

    # start from a lossless guess: stator flux = v/ω_s, stator current carries P_g
    v2 = p.v_qs**2 + p.v_ds**2
    i_qs0, i_ds0 = -P_g * p.v_qs / v2, -P_g * p.v_ds / v2
    psi_qs0, psi_ds0 = -p.v_ds / p.omega_s, p.v_qs / p.omega_s
    z = np.array([i_qs0, i_ds0, (psi_qs0 - L_s * i_qs0) / L_m, (psi_ds0 - L_s * i_ds0) / L_m])
    with np.errstate(all="ignore"):  # a diverging Newton is reported as None, not as warnings
        for _ in range(50):
            r = resid(z)
            if not np.all(np.isfinite(r)):
                return None
            if np.max(np.abs(r)) < 1e-15:
                break
            J = np.empty((4, 4))
            for j in range(4):
                h = 1e-7 * max(1.0, abs(z[j]))
                e = np.zeros(4)
                e[j] = h
                J[:, j] = (resid(z + e) - resid(z - e)) / (2 * h)
            try:
                z = z - np.linalg.solve(J, r)
            except np.linalg.LinAlgError:
                return None
        if not np.max(np.abs(resid(z))) <= 1e-12:
            return None
    i_qs, i_ds, i_qr, i_dr = (float(v) for v in z)
    return Electrical(w_r, i_qs, i_ds, i_qr, i_dr)


def equilibrium(p: DfigParams) -> Equilibrium:
    """Solve the steady state at the operating point exactly and calibrate the turbine; a
    PlantError naming the DFIG when its values leave what floats can compute with (v_qs = 0,
    v_wind = 1e300 and beta = 1e300 were ZeroDivisionError and OverflowError tracebacks)."""
    try:
        return _equilibrium(p)
    except PlantError:
        raise
    except (ArithmeticError, ValueError) as exc:  # ValueError: math domain errors
        what = ("a division by zero" if isinstance(exc, ZeroDivisionError) else
                "a number too large for a float" if isinstance(exc, OverflowError) else f"{exc}")
        raise PlantError(f"the DFIG's steady state cannot be computed with these values ({what}): a machine, "
                         "operating-point or turbine value too large, too small or zero?", path=p.path,
                         key=p.key) from None


def _equilibrium(p: DfigParams) -> Equilibrium:
    el = electrical_steady_state(p, p.P_g)
    if el is None:
        raise PlantError("no DFIG steady state at this operating point (P_g, Q_g, v_ds, v_qs)",
                         path=p.path, key=f"{p.key}.operating_point")
    w_r, slip = el.w_r, p.omega_s - el.w_r
    L_s, L_r, L_m = p.L_s, p.L_r, p.L_m
    i_qs, i_ds, i_qr, i_dr = el.i_qs, el.i_ds, el.i_qr, el.i_dr
    psi = (L_s * i_qs + L_m * i_qr, L_s * i_ds + L_m * i_dr, L_r * i_qr + L_m * i_qs, L_r * i_dr + L_m * i_ds)
    v_qr = p.R_r * i_qr + slip * psi[3]
    v_dr = p.R_r * i_dr - slip * psi[2]
    x1 = -L_m * p.Psi_s / L_s * i_qr
    x2 = i_dr
    x3 = v_qr - slip * (p.sigma_L_r * i_dr + p.Psi_s * L_m / L_s)
    x4 = v_dr + slip * p.sigma_L_r * i_qr
    T_e = L_m / L_s * (psi[1] * i_qr - psi[0] * i_dr)
    turbine = calibrate(p, w_r, T_e * w_r)
    x = np.array([*psi, w_r, w_r, x1, x2, x3, x4])
    values = dict(i_qs=i_qs, i_ds=i_ds, i_qr=i_qr, i_dr=i_dr, v_qr=v_qr, v_dr=v_dr, P_g=p.P_g, Q_g=p.Q_g,
                  T_e=T_e, P_m=T_e * w_r, P_s=-(p.v_qs * i_qs + p.v_ds * i_ds), Q_s=-(p.v_qs * i_ds - p.v_ds * i_qs))
    values["P_r"] = p.P_g - values["P_s"]
    c = coeffs([(p, turbine)])
    dx = state_derivative(c, x[:, None], p.v_ds, p.v_qs, p.omega_s, 0.0)
    return Equilibrium(x=x, values=values, turbine=turbine, residual=float(np.max(np.abs(dx))))


def calibrate(p: DfigParams, w_r: float, P_m: float) -> Turbine:
    """The turbine at the operating point: calibrated (no radius given) so that P_m is its exact
    aerodynamic power at rotor speed w_r, or the given radius and gear ratio checked against it."""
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
