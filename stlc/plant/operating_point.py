"""A plant rebuilt at another operating point, by a pure function of the loaded plant.

`with_operating_point(plant, wind_speed=..., P_g=..., load_step=..., dg_p=..., load_p=...,
online=...)` changes what the arguments name in the plant's typed data and assembles it again:
each WTG whose AFR model comes from its DFIG data is reduced by SMA at its new operating point,
and the nonlinear model (built from the same data) starts from the same equilibrium. Every
argument is also a plant key, so `operating_point_overrides` gives the `--set` keys that load the
same plant from its file (docs/plants.md, "Operating points"; tests/plant/test_operating_point.py
holds the two equal).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace

from stlc.errors import PlantError
from stlc.plant.aero import mppt_speed
from stlc.plant.assemble import assemble
from stlc.plant.data import MicrogridData, PlantData, WtgData
from stlc.plant.model import LinearPlant
from stlc.plant.nonlinear_params import NonlinearParams
from stlc.plant.wind import MPPT_RANGE, wtg_at_wind

WtgKey = int | str  # a WTG by its index in the file (0-based, as in wtg[i]) or by its name
PerWtg = float | Mapping[WtgKey, float]  # one value for every WTG, or values for some


def _microgrid(plant: LinearPlant) -> tuple[PlantData, MicrogridData]:
    data = plant.data
    if data is None or data.microgrid is None:
        kind = None if data is None else data.kind
        raise PlantError(f'an operating point needs a kind = "microgrid" plant, got {kind!r}', path=plant.path,
                         key="kind")
    return data, data.microgrid


def _index(wtgs: tuple[WtgData, ...], which: WtgKey, *, path: str, what: str) -> int:
    if isinstance(which, bool) or not isinstance(which, (int, str)):
        raise PlantError(f"{what}: a WTG is named by its index or name, got {which!r}", path=path, key="wtg")
    if isinstance(which, int):
        if not 0 <= which < len(wtgs):
            raise PlantError(f"{what}: no WTG {which} (the plant has {len(wtgs)}, counted from 0)", path=path,
                             key="wtg")
        return which
    for i, w in enumerate(wtgs):
        if w.name == which:
            return i
    names = ", ".join(w.name for w in wtgs)
    raise PlantError(f"{what}: no WTG named {which!r} (the plant has {names})", path=path, key="wtg")


def _per_wtg(values: PerWtg | Mapping[WtgKey, bool], wtgs: tuple[WtgData, ...], *, path: str,
             what: str) -> dict[int, float | bool]:
    if isinstance(values, Mapping):
        return {_index(wtgs, k, path=path, what=what): v for k, v in values.items()}
    return dict.fromkeys(range(len(wtgs)), values)


def _number(value: object, *, path: str, key: str, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
        raise PlantError(f"expected a finite number, got {value!r}", path=path, key=key)
    if positive and not float(value) > 0:
        raise PlantError(f"must be positive, got {value!r}", path=path, key=key)
    return float(value)


def _with_power(w: WtgData, P: float, *, path: str, key: str) -> WtgData:
    """`w` at generated power P (pu): the file's P_g replaced, the turbine calibrated there."""
    if w.reduced is not None or w.dfig_file is None or w.dfig_shared:
        raise PlantError(f"{w.name}'s AFR model is given in [{w.key}.reduced], which a new P_g cannot move; give the "
                         "WTG [wtg.dfig] without [wtg.reduced]", path=path, key=key)
    if w.wind_speed is not None:
        raise PlantError(f"{w.name}'s operating point follows its wind speed ({w.wind_speed:g} m/s); change the wind "
                         "speed instead, or remove wind_speed from the file", path=path, key=key)
    p = replace(w.dfig_file, P_g=P)
    w_r = float(mppt_speed(p.mppt, p.eta, P))
    if not MPPT_RANGE[0] < w_r < MPPT_RANGE[1]:
        raise PlantError(f"the MPPT curve gives rotor speed {w_r:.4f} pu at this P_g (expected 0.5-1.5)", path=path,
                         key=key)
    return replace(w, dfig=p, dfig_file=p)


def with_operating_point(
    plant: LinearPlant,
    *,
    wind_speed: PerWtg | None = None,
    P_g: PerWtg | None = None,
    load_step: float | None = None,
    dg_p: float | None = None,
    load_p: float | None = None,
    online: Mapping[WtgKey, bool] | None = None,
) -> LinearPlant:
    """`plant` (a loaded ``kind = "microgrid"`` plant) at another operating point.

    Parameters (None leaves a quantity as the plant has it)
    ----------
    wind_speed
        m/s; one number for every WTG or ``{index or name: m/s}``. Sets each WTG's P_g from its
        power curve (`stlc.plant.wind`); needs the WTG's AFR model to come from its [wtg.dfig].
    P_g
        pu on the WTG base, generated active power; the same forms. Replaces
        ``[wtg.dfig.operating_point].P_g`` (the turbine is recalibrated there, as a ``--set`` of
        that key does); refused for a WTG whose operating point follows a wind speed.
    load_step
        MW, the contingency's load step (``[contingency].load_step``).
    dg_p, load_p
        MW, the nonlinear model's pre-step dispatch (``[nonlinear.network]``): whichever of the
        two the file gives.
    online
        ``{index or name: bool}``; an offline WTG is in neither model (its input disappears).

    Raises
    ------
    PlantError
        With the plant key the argument stands for (e.g. ``wtg[1].wind_speed``).
    """
    data, mg = _microgrid(plant)
    path = plant.path
    wtgs = list(mg.wtgs)
    if online is not None:
        for i, flag in _per_wtg(online, mg.wtgs, path=path, what="online").items():
            if not isinstance(flag, bool):
                raise PlantError(f"expected true or false, got {flag!r}", path=path, key=f"wtg[{i}].online")
            wtgs[i] = replace(wtgs[i], online=flag)
        if not any(w.online for w in wtgs):
            raise PlantError("every WTG is offline; a microgrid needs at least one online", path=path, key="wtg")
    powers = _per_wtg(P_g, mg.wtgs, path=path, what="P_g") if P_g is not None else {}
    winds = _per_wtg(wind_speed, mg.wtgs, path=path, what="wind_speed") if wind_speed is not None else {}
    for i in sorted(set(powers) & set(winds)):
        raise PlantError("give a WTG a wind speed or a P_g, not both (the wind sets P_g)", path=path,
                         key=f"wtg[{i}].wind_speed")
    for i, P in powers.items():
        key = f"wtg[{i}].dfig.operating_point.P_g"
        wtgs[i] = _with_power(wtgs[i], _number(P, path=path, key=key), path=path, key=key)
    for i, v in winds.items():
        key = f"wtg[{i}].wind_speed"
        wtgs[i] = wtg_at_wind(wtgs[i], _number(v, path=path, key=key, positive=True), path=path, key=key)
    new_mg = replace(mg, wtgs=tuple(wtgs))
    if load_step is not None:
        new_mg = replace(new_mg, load_step=_number(load_step, path=path, key="contingency.load_step"))
    if dg_p is not None or load_p is not None:
        new_mg = replace(new_mg, nonlinear=_dispatch(new_mg, dg_p, load_p, path=path))
    return assemble(replace(data, microgrid=new_mg), path=path, sha256=plant.sha256)


def _dispatch(mg: MicrogridData, dg_p: float | None, load_p: float | None, *, path: str) -> NonlinearParams:
    nl = mg.nonlinear
    if nl is None:
        raise PlantError("a DG dispatch needs the nonlinear model's [nonlinear] table", path=path, key="nonlinear")
    net = nl.network
    for name, value, given in (("dg_p", dg_p, net.dg_p), ("load_p", load_p, net.load_p)):
        if value is not None and given is None:
            other = "load_p" if name == "dg_p" else "dg_p"
            raise PlantError(f"the file fixes {other}, not {name} (exactly one of the two is given); set {other}",
                             path=path, key=f"nonlinear.network.{name}")
    network = replace(
        net,
        dg_p=_number(dg_p, path=path, key="nonlinear.network.dg_p") if dg_p is not None else net.dg_p,
        load_p=_number(load_p, path=path, key="nonlinear.network.load_p") if load_p is not None else net.load_p,
    )
    return replace(nl, network=network)


def operating_point_overrides(
    plant: LinearPlant,
    *,
    wind_speed: PerWtg | None = None,
    P_g: PerWtg | None = None,
    load_step: float | None = None,
    dg_p: float | None = None,
    load_p: float | None = None,
    online: Mapping[WtgKey, bool] | None = None,
) -> dict[str, str]:
    """The ``--set`` keys that load `plant`'s file at the operating point `with_operating_point`
    builds from the same arguments (for a schedule's provenance, or a command line)."""
    _, mg = _microgrid(plant)
    out: dict[str, str] = {}
    if online is not None:
        for i, flag in _per_wtg(online, mg.wtgs, path=plant.path, what="online").items():
            out[f"wtg[{i}].online"] = "true" if flag else "false"
    if P_g is not None:
        for i, P in _per_wtg(P_g, mg.wtgs, path=plant.path, what="P_g").items():
            out[f"wtg[{i}].dfig.operating_point.P_g"] = repr(float(P))
    if wind_speed is not None:
        for i, v in _per_wtg(wind_speed, mg.wtgs, path=plant.path, what="wind_speed").items():
            out[f"wtg[{i}].wind_speed"] = repr(float(v))
    if load_step is not None:
        out["contingency.load_step"] = repr(float(load_step))
    if dg_p is not None:
        out["nonlinear.network.dg_p"] = repr(float(dg_p))
    if load_p is not None:
        out["nonlinear.network.load_p"] = repr(float(load_p))
    return out


__all__ = ["PerWtg", "WtgKey", "operating_point_overrides", "with_operating_point"]
