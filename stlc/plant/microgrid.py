"""Reading a ``kind = "microgrid"`` plant file into `MicrogridData` (the paper's Sec. III).

Each ``[[wtg]]`` carries its first-order model either directly in ``[wtg.reduced]`` or as
the full DFIG data in ``[wtg.dfig]``, from which the AFR's model is derived by selective
modal analysis (`stlc.plant.sma`, in `stlc.plant.assemble`). A WTG may carry both: the AFR then
uses ``[wtg.reduced]`` (the paper's printed numbers, say) and the nonlinear verification model
uses ``[wtg.dfig]``. A WTG with only ``[wtg.reduced]`` takes the shared ``[nonlinear.dfig]``, if
any, for the nonlinear model. A top-level ``[nonlinear]`` table (DG machine, network, load)
belongs to the nonlinear model. A wind speed (``[wind] speed``, farm-wide, or ``wind_speed`` of one
WTG) sets a WTG's operating point from its power curve (`stlc.plant.operating_point`); ``online = false`` takes a
WTG out of both models.
"""

from __future__ import annotations

import re
from dataclasses import replace

from stlc.plant.data import DieselGenerator, MicrogridData, WtgData
from stlc.plant.dfig_params import parse_dfig
from stlc.plant.nonlinear_params import NonlinearParams, parse_nonlinear
from stlc.plant.schema import Table, did_you_mean
from stlc.plant.wind import wtg_at_wind

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def parse_dg(t: Table) -> DieselGenerator:
    return DieselGenerator(
        base=t.float("base", positive=True),
        H=t.float("H", positive=True),
        tau_d=t.float("tau_d", positive=True),
        tau_g=t.float("tau_g", positive=True),
        droop=t.float("droop", positive=True),
    )


def parse_reduced(t: Table) -> tuple[float, float, float, float]:
    return (t.float("A"), t.float("B"), t.float("C"), t.float("D"))


def parse_wtg(t: Table, index: int, *, f_nominal: float) -> WtgData:
    """One ``[[wtg]]``, before its wind speed (if any) moves the DFIG (`apply_wind`)."""
    name = t.str("name", default=f"wtg{index + 1}")
    if not _NAME.match(name):
        raise t.error("name", f"a WTG name must be an identifier (letters, digits, _), got {name!r}")
    base = t.float("base", positive=True)
    support = t.float("support")
    wind = t.float("wind_speed", default=None, positive=True)
    online = t.bool("online", default=True)
    reduced = t.table("reduced", optional=True)
    dfig_t = t.table("dfig", optional=True)
    if reduced is None and dfig_t is None:
        others = [k for k in t.keys() if k not in ("name", "base", "support", "wind_speed", "online")]
        hint = f"{did_you_mean(others[0], ['reduced', 'dfig'])}" if others else ""
        raise t.error("", f"a WTG needs [wtg.reduced] (A, B, C, D) or [wtg.dfig] (the full machine){hint}")
    model = parse_reduced(reduced) if reduced is not None else None
    params = parse_dfig(dfig_t, base_mva=base, f_nominal=f_nominal) if dfig_t is not None else None
    return WtgData(name=name, base=base, support=support, key=t.key, reduced=model, dfig=params, dfig_file=params,
                   wind_speed=wind, online=online)


def with_shared_dfig(w: WtgData, nl: NonlinearParams | None) -> WtgData:
    """A WTG without [wtg.dfig] takes [nonlinear.dfig] (on its own base) for the nonlinear model."""
    if w.dfig is not None or nl is None or nl.dfig is None:
        return w
    shared = replace(nl.dfig, base_mva=w.base)
    return replace(w, dfig=shared, dfig_file=shared, dfig_shared=True)


def parse_microgrid(root: Table) -> MicrogridData:
    """The typed contents of a microgrid file (root keys other than the shared ones)."""
    f_nominal = root.float("f_nominal", positive=True)
    wind_t = root.table("wind", optional=True)
    farm_wind = wind_t.float("speed", default=None, positive=True) if wind_t is not None else None
    dg = parse_dg(root.table("dg"))  # type: ignore[arg-type]
    wtg_tables = root.tables("wtg", optional=True)
    if not wtg_tables:  # absent or `wtg = []`: one message either way
        raise root.error("wtg", "a microgrid needs at least one [[wtg]]")
    parsed: list[WtgData] = []
    seen: dict[str, int] = {}
    for i, t in enumerate(wtg_tables):
        w = parse_wtg(t, i, f_nominal=f_nominal)
        if w.name in seen:
            raise t.error("name", f"duplicate WTG name {w.name!r} (also wtg[{seen[w.name]}])")
        seen[w.name] = i
        parsed.append(w)
    if not any(w.online for w in parsed):
        raise root.error("wtg", "every WTG is offline (online = false); a microgrid needs at least one online")
    cont = root.table("contingency")
    assert cont is not None
    load_step = cont.float("load_step")
    nl_t = root.table("nonlinear", optional=True)
    nl = parse_nonlinear(nl_t, f_nominal=f_nominal) if nl_t is not None else None
    wtgs = []
    for w in parsed:
        w = with_shared_dfig(w, nl)
        speed = w.wind_speed if w.wind_speed is not None else farm_wind
        if speed is not None:
            where = f"{w.key}.wind_speed" if w.wind_speed is not None else "wind.speed"
            w = wtg_at_wind(w, speed, path=root.path, key=where)
        wtgs.append(w)
    return MicrogridData(f_nominal=f_nominal, dg=dg, wtgs=tuple(wtgs), load_step=load_step, nonlinear=nl,
                         wind_speed=farm_wind)


__all__ = ["parse_dg", "parse_microgrid", "parse_wtg"]
