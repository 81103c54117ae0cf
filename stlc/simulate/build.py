"""Build the nonlinear microgrid from a plant's typed data and put it at an exact equilibrium.

The AFR and the nonlinear model read the same `stlc.plant.data.MicrogridData`: the DG (H, tau_d,
tau_g, droop, base), the online WTGs (name, base, support, and the DFIG at each one's operating
point: [wtg.dfig] or [nonlinear.dfig], moved by its wind speed if one is set), the load step and
[nonlinear] (machine, exciter, network). Initialisation, before the step:

1. each DFIG at its operating point: the equilibrium of the SMA reduction the AFR used
   (`stlc.plant.sma.reduce_cached`, residual ~1e-14);
2. the bus at |V| = bus_voltage carrying the WTGs' P_g (stator + converter) and stator Q;
   the DG supplies the rest of the load (or dg_p fixes the DG output and the load follows);
3. the DG from its terminal power: δ = arg(V + (R_a + jX_q) I), then E'_d, E'_q, E_fd, the
   SEXS state and V_ref, and P_m = P_v = P_ref = T_e;
4. φ, the angle from the DG frame to the WTG frame, so that each WTG sees its (v_ds, v_qs).
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from stlc.errors import PlantError
from stlc.plant import dfig
from stlc.plant.data import DieselGenerator, MicrogridData, PlantData
from stlc.plant.dfig_params import DfigParams
from stlc.plant.dfig_steady import Equilibrium
from stlc.plant.nonlinear_params import NonlinearParams
from stlc.simulate.equations import N_DG, System

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Wtg:
    name: str
    base: float  # MVA
    support: float  # u_C, pu
    params: DfigParams
    eq: Equilibrium
    sma: tuple[float, float, float, float]  # (A, B, C, D) of this DFIG


@dataclass(frozen=True)
class Microgrid:
    """The nonlinear microgrid at its pre-disturbance equilibrium."""

    system: System
    wtgs: tuple[Wtg, ...]
    f_nominal: float
    y0: Array  # equilibrium state
    V0: tuple[float, float]  # bus voltage (DG frame) at y0
    load_step: float  # pu on the DG base
    dg_base: float
    values: dict[str, float]  # initial DG/network quantities, for reports and tests

    @property
    def n(self) -> int:
        return len(self.wtgs)


def build_microgrid(data: PlantData | None, *, path: str = "<plant>") -> Microgrid:
    """The nonlinear microgrid of a ``kind = "microgrid"`` plant's data (PlantError if incomplete)."""
    if data is None or data.microgrid is None:
        kind = None if data is None else data.kind
        raise PlantError(f'the nonlinear model needs a kind = "microgrid" plant, got {kind!r}', path=path, key="kind")
    mg = data.microgrid
    if mg.nonlinear is None:
        raise PlantError("the nonlinear model needs a [nonlinear] table (DG machine, exciter, network)", path=path,
                         key="nonlinear")
    wtgs = _wtgs(mg, path)
    return _initialise(mg.dg, mg.nonlinear, wtgs, f_nom=mg.f_nominal, S_d=mg.dg.base,
                       load_step=mg.load_step / mg.dg.base, path=path, net_key="nonlinear.network")


def _wtgs(mg: MicrogridData, path: str) -> tuple[Wtg, ...]:
    """The online WTGs with the DFIG at each one's operating point: the reduction the AFR used."""
    out: list[Wtg] = []
    for w in mg.online:
        if w.dfig is None:
            raise PlantError("the nonlinear model needs DFIG data: add [wtg.dfig] or [nonlinear.dfig]", path=path,
                             key=w.key)
        red = w.reduction
        assert red is not None
        out.append(Wtg(name=w.name, base=w.base, support=w.support, params=w.dfig, eq=red.equilibrium,
                       sma=red.coefficients))
    return tuple(out)


def _initialise(dg: DieselGenerator, nl: NonlinearParams, wtgs: tuple[Wtg, ...], *, f_nom: float, S_d: float,
                load_step: float, path: str, net_key: str) -> Microgrid:
    m, ex, net = nl.dg, nl.exciter, nl.network
    V0 = net.bus_voltage
    vw = {(w.params.v_ds, w.params.v_qs) for w in wtgs}
    if len(vw) != 1:
        raise PlantError("all WTGs are on one bus: their operating points need the same (v_ds, v_qs)", path=path,
                         key="wtg")
    v_ds, v_qs = vw.pop()
    if abs(math.hypot(v_ds, v_qs) - V0) > 1e-9:
        raise PlantError(f"the WTG operating point has |v_s| = {math.hypot(v_ds, v_qs):.6g} pu but the bus voltage is "
                         f"{V0:.6g} pu; make them equal", path=path, key=f"{net_key}.bus_voltage")
    scale = np.array([w.base / S_d for w in wtgs])
    P_w = float(sum(s * w.params.P_g for s, w in zip(scale, wtgs)))
    Q_w = float(sum(s * w.eq.values["Q_s"] for s, w in zip(scale, wtgs)))  # converter at unity pf
    P_dg = net.dg_p / S_d if net.dg_p is not None else net.load_p / S_d - P_w  # type: ignore[operator]
    P_L = P_dg + P_w
    Q_L = net.load_q / S_d
    Q_dg = Q_L - Q_w
    # DG phasors with the bus at angle 0, then the dq frame of the rotor
    V = complex(V0, 0.0)
    I = ((P_dg + 1j * Q_dg) / V).conjugate()
    delta = cmath.phase(V + (m.Ra + 1j * m.Xq) * I)
    rot = cmath.exp(-1j * (delta - math.pi / 2))
    Vdq, Idq = V * rot, I * rot
    Vd, Vq, Id, Iq = Vdq.real, Vdq.imag, Idq.real, Idq.imag
    Ed = Vd + m.Ra * Id - m.Xq_p * Iq
    Eq = Vq + m.Ra * Iq + m.Xd_p * Id
    Efd = Eq + (m.Xd - m.Xd_p) * Id
    Te = Ed * Id + Eq * Iq + (m.Xq_p - m.Xd_p) * Id * Iq
    if not ex.E_min <= Efd <= ex.E_max:
        # Efd follows from the DG's P and Q together, so the error names the operating point, not one key.
        raise PlantError(f"the initial field voltage {Efd:.4g} pu is outside [E_min, E_max] = [{ex.E_min:g}, "
                         f"{ex.E_max:g}] pu: the DG cannot excite the operating point P = {P_dg * S_d:.4g} MW, "
                         f"Q = {Q_dg * S_d:.4g} MVAr at {V0:g} pu (dg_p or load_p, load_q, bus_voltage)",
                         path=path, key=net_key)
    if not m.P_v_min <= Te <= m.P_v_max:
        raise PlantError(f"the initial DG power {Te:.4g} pu is outside the valve limits [{m.P_v_min}, {m.P_v_max}]",
                         path=path, key=f"{net_key}.dg_p")
    xe = Efd / ex.K_A
    phi = math.atan2(v_qs, v_ds) - math.atan2(Vq, Vd)
    system = System(
        n=len(wtgs), H=dg.H, tau_d=dg.tau_d, tau_g=dg.tau_g, droop=dg.droop, P_ref=Te,
        V_ref=V0 + xe, machine=m, exciter=ex, P_load=P_L, Q_load=Q_L, cos_phi=math.cos(phi), sin_phi=math.sin(phi),
        scale=scale, c=dfig.coeffs([(w.params, w.eq.turbine) for w in wtgs]),
        c_col=_column(dfig.coeffs([(w.params, w.eq.turbine) for w in wtgs])),
    )
    X0 = np.stack([w.eq.x for w in wtgs], axis=1)  # (10, n)
    y0 = np.concatenate([[Eq, Ed, 1.0, Te, Te, xe, Efd], X0.ravel()])
    values = dict(E_d=Ed, E_q=Eq, E_fd=Efd, T_e=Te, P_ref=Te, V_d=Vd, V_q=Vq, I_d=Id, I_q=Iq, delta=delta,
                  phi=phi, V_ref=V0 + xe, x_e=xe, P_load=P_L, Q_load=Q_L, P_dg=P_dg, Q_dg=Q_dg, P_wtg=P_w, Q_wtg=Q_w)
    assert y0.size == N_DG + 10 * len(wtgs)
    return Microgrid(system=system, wtgs=wtgs, f_nominal=f_nom, y0=y0, V0=(Vd, Vq), load_step=load_step,
                     dg_base=S_d, values=values)


def _column(c: dfig.Coeffs) -> dfig.Coeffs:
    """The same coefficients with shape (n, 1), to broadcast over a time axis."""
    kw: dict[str, Any] = {}
    for name, v in vars(c).items():
        if isinstance(v, np.ndarray):
            kw[name] = v[:, None]
        elif isinstance(v, tuple):
            kw[name] = tuple(a[:, None] for a in v)
        else:
            kw[name] = v
    return dfig.Coeffs(**kw)
