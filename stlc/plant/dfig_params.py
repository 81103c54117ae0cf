"""The data of one DFIG wind turbine, as a ``[wtg.dfig]`` (or ``[nonlinear.dfig]``) table gives it.

Machine, rotor-side control, turbine and operating point, all per unit on the WTG base, time in
s (units in docs/plants.md). `parse_dfig` reads and checks a table; `stlc.plant.aero` holds the
turbine's physics, `stlc.plant.dfig_steady` the steady state and the linearisation,
`stlc.plant.dfig` the vectorised equations and `stlc.plant.sma` the reduction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from stlc.plant.aero import mppt_speed

STATES = ("psi_qs", "psi_ds", "psi_qr", "psi_dr", "w_r", "w_f", "x1", "x2", "x3", "x4")
W_R = 4  # index of the rotor speed in STATES
CP_DEFAULT = (0.5176, 116.0, 0.4, 5.0, 21.0, 0.0068)  # MathWorks "Wind Turbine" block
MPPT_DEFAULT = (-0.67, 1.42, 0.51)  # paper eq. 18: w_r* = a (eta P)^2 + b (eta P) + c
RATED_POWER_DEFAULT = 1.0  # pu on the WTG base: the base is the unit's rating unless the file says otherwise
CUT_OUT_DEFAULT = 25.0  # m/s, ASSUMED: the usual cut-out of a utility-scale turbine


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
    rated_power: float  # pu on the WTG base: P_g is capped here when the wind would give more
    cut_out: float  # m/s: above it the turbine is shut down (a wind speed there is refused)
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
        rated_power=tur.float("rated_power", default=RATED_POWER_DEFAULT, positive=True),
        cut_out=tur.float("cut_out", default=CUT_OUT_DEFAULT, positive=True),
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
    w_r0 = mppt_speed(params.mppt, params.eta, params.P_g)
    if not 0.5 < w_r0 < 1.5:
        raise op.error("P_g", f"the MPPT curve gives rotor speed {w_r0:.4f} pu at this P_g (expected 0.5-1.5)")
    return params


def _vector(t: Any, name: str, n: int, default: tuple[float, ...]) -> tuple[float, ...]:
    if not t.has(name):
        t.raw(name, default=None)  # mark as read
        return default
    arr = t.array(name, shape=(n,))
    return tuple(float(v) for v in arr)
