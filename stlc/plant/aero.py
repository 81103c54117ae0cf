"""The turbine's aerodynamics: the c_p curve, the MPPT law and the calibrated rotor.

MATLAB/Heier form, constant wind: P_m = k_p c_p(lambda, beta), lambda = k_lambda w_r,
T_m = P_m / w_r, where k_p = 1/2 rho pi R^2 v^3 / S_w and k_lambda = (w_base / p) R / (N v).
Everything here is pure arithmetic on the parameters; `stlc.plant.operating_point` uses it to
move a WTG along its power curve.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


def cp_curve(cp: tuple[float, ...], lam: Any, beta: float) -> Any:
    """Power coefficient c_p(λ, β) (Heier form); analytic in λ (complex-step safe)."""
    c1, c2, c3, c4, c5, c6 = cp
    inv_li = 1.0 / (lam + 0.08 * beta) - 0.035 / (beta**3 + 1.0)
    return c1 * (c2 * inv_li - c3 * beta - c4) * np.exp(-c5 * inv_li) + c6 * lam


def optimal_tsr(cp: tuple[float, ...], beta: float) -> tuple[float, float]:
    """(λ_opt, c_p,max): the maximum of c_p over λ at pitch β."""
    from scipy.optimize import minimize_scalar  # on use: loading a plant module should not wait for scipy

    res = minimize_scalar(lambda lam: -cp_curve(cp, lam, beta), bounds=(1.0, 20.0), method="bounded",
                          options={"xatol": 1e-12})
    return float(res.x), float(-res.fun)


def mppt_speed(mppt: tuple[float, float, float], eta: float, P_g: Any) -> Any:
    """The MPPT law (paper eq. 18): the rotor-speed reference w_r* at generated power P_g."""
    a, b, c = mppt
    e = eta * P_g
    return a * e * e + b * e + c


@dataclass(frozen=True)
class Turbine:
    """The calibrated aerodynamic constants: P_m = k_p c_p(k_λ ω_r, β)."""

    k_p: float
    k_lambda: float
    tsr: float  # λ at the operating point
    cp: float  # c_p at the operating point
    radius: float | None  # m (None when the base is unknown)
    gear_ratio: float | None
