"""The data of the nonlinear verification model: the ``[nonlinear]`` table of a microgrid plant.

Layout (units in docs/plants.md and docs/nonlinear.md)::

    [nonlinear.dg]        two-axis machine (Ra, Xd, Xq, Xd_p, Xq_p, Td0_p, Tq0_p, pu / s),
                          damping (pu), valve limits P_v_min / P_v_max (pu on the DG base)
    [nonlinear.exciter]   SEXS: K_A, T_A, T_B, T_C (s), E_min / E_max (pu)
    [nonlinear.network]   bus_voltage (pu), load_q (MVAr), and exactly one of dg_p (MW, the DG's
                          electrical output before the step; the load is then derived) or
                          load_p (MW)
    [nonlinear.dfig]      a DFIG table (same layout as [wtg.dfig]) for WTGs without [wtg.dfig]

The DG's H, tau_d, tau_g, droop and base, the WTG bases and the load step come from the
plant's [dg], [[wtg]] and [contingency] tables, which the AFR uses too.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from stlc.plant.dfig_params import DfigParams, parse_dfig


@dataclass(frozen=True)
class MachineParams:
    """Sauer-Pai two-axis synchronous machine (generator convention), pu on the DG base."""

    Ra: float
    Xd: float
    Xq: float
    Xd_p: float
    Xq_p: float
    Td0_p: float
    Tq0_p: float
    damping: float
    P_v_min: float
    P_v_max: float


@dataclass(frozen=True)
class ExciterParams:
    """SEXS: lead-lag (1 + s T_C)/(1 + s T_B), then K_A/(1 + s T_A) limited to [E_min, E_max]."""

    K_A: float
    T_A: float
    T_B: float
    T_C: float
    E_min: float
    E_max: float


@dataclass(frozen=True)
class NetworkParams:
    bus_voltage: float  # pu
    load_q: float  # MVAr
    dg_p: float | None  # MW, DG electrical output at t = 0- (exactly one of dg_p, load_p)
    load_p: float | None  # MW


@dataclass(frozen=True)
class NonlinearParams:
    dg: MachineParams
    exciter: ExciterParams
    network: NetworkParams
    dfig: DfigParams | None  # default DFIG data for WTGs without their own [wtg.dfig]


def parse_nonlinear(table: Any, *, f_nominal: float = 60.0) -> NonlinearParams:
    """Read a ``[nonlinear]`` `Table`; raises PlantError with the key path on bad input."""
    dg = table.table("dg")
    machine = MachineParams(
        Ra=dg.float("Ra", nonneg=True),
        Xd=dg.float("Xd", positive=True),
        Xq=dg.float("Xq", positive=True),
        Xd_p=dg.float("Xd_p", positive=True),
        Xq_p=dg.float("Xq_p", positive=True),
        Td0_p=dg.float("Td0_p", positive=True),
        Tq0_p=dg.float("Tq0_p", positive=True),
        damping=dg.float("damping", default=0.0, nonneg=True),
        P_v_min=dg.float("P_v_min"),
        P_v_max=dg.float("P_v_max"),
    )
    if not machine.P_v_min < machine.P_v_max:
        raise dg.error("P_v_max", f"must exceed P_v_min ({machine.P_v_min}), got {machine.P_v_max}")
    if machine.Xd_p > machine.Xd or machine.Xq_p > machine.Xq:
        raise dg.error("Xd_p", "transient reactances must not exceed the synchronous ones (Xd_p <= Xd, Xq_p <= Xq)")
    ex = table.table("exciter")
    exciter = ExciterParams(
        K_A=ex.float("K_A", positive=True),
        T_A=ex.float("T_A", positive=True),
        T_B=ex.float("T_B", positive=True),
        T_C=ex.float("T_C", nonneg=True),
        E_min=ex.float("E_min"),
        E_max=ex.float("E_max"),
    )
    if not exciter.E_min < exciter.E_max:
        raise ex.error("E_max", f"must exceed E_min ({exciter.E_min}), got {exciter.E_max}")
    net = table.table("network")
    dg_p = net.float("dg_p", default=None)
    load_p = net.float("load_p", default=None)
    if (dg_p is None) == (load_p is None):
        raise net.error("dg_p", "give exactly one of dg_p (DG output, MW) and load_p (load, MW)")
    network = NetworkParams(
        bus_voltage=net.float("bus_voltage", positive=True),
        load_q=net.float("load_q", default=0.0),
        dg_p=dg_p,
        load_p=load_p,
    )
    dfig_t = table.table("dfig", optional=True)
    dfig = parse_dfig(dfig_t, f_nominal=f_nominal) if dfig_t is not None else None
    table.done()
    return NonlinearParams(dg=machine, exciter=exciter, network=network, dfig=dfig)
