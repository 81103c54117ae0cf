"""Reading a ``kind = "microgrid"`` plant file into AFR parameters (the paper's Sec. III).

Each ``[[wtg]]`` carries its first-order model either directly in ``[wtg.reduced]`` or as
the full DFIG data in ``[wtg.dfig]``, from which `stlc.plant.dfig` derives it by selective
modal analysis. A WTG may carry both: the AFR then uses ``[wtg.reduced]`` (the paper's
printed numbers, say) and the nonlinear verification model uses ``[wtg.dfig]``. A top-level
``[nonlinear]`` table (DG machine, network, load) belongs to the nonlinear model; it is
validated by `stlc.plant.nonlinear_params` when that module is installed.
"""

from __future__ import annotations

import importlib
import re
from dataclasses import dataclass
from types import ModuleType

from stlc.plant.afr import DieselGenerator, ReducedWtg
from stlc.plant.schema import Table, did_you_mean

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class MicrogridParams:
    """Everything the AFR needs from a microgrid file."""

    f_nominal: float  # Hz
    dg: DieselGenerator
    wtgs: tuple[ReducedWtg, ...]
    load_step: float  # MW
    reduced_from_dfig: tuple[bool, ...]  # per WTG: derived by SMA (True) or given (False)


def _optional_module(name: str) -> ModuleType | None:
    """The module, or None if it does not exist (an import error inside it still propagates)."""
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name == name:
            return None
        raise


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


def _reduced_from_dfig(
    t: Table, *, needed: bool, base_mva: float, f_nominal: float
) -> tuple[float, float, float, float] | None:
    """Validate ``[wtg.dfig]`` and, if `needed`, reduce it to (A_rd, B_rd, C_rd, D_rd)."""
    dfig = _optional_module("stlc.plant.dfig")
    if dfig is None:
        if needed:
            raise t.error("", "a [wtg.dfig] table needs the DFIG model (stlc.plant.dfig), which is not installed")
        for k in t.keys():  # accepted as is, for the nonlinear model
            t.raw(k)
        return None
    params = dfig.parse_dfig(t, base_mva=base_mva, f_nominal=f_nominal)
    if not needed:
        return None
    red = dfig.reduce_dfig(params)
    return (float(red.A), float(red.B), float(red.C), float(red.D))


def parse_wtg(t: Table, index: int, *, f_nominal: float) -> tuple[ReducedWtg, bool]:
    name = t.str("name", default=f"wtg{index + 1}")
    if not _NAME.match(name):
        raise t.error("name", f"a WTG name must be an identifier (letters, digits, _), got {name!r}")
    base = t.float("base", positive=True)
    support = t.float("support")
    reduced = t.table("reduced", optional=True)
    dfig = t.table("dfig", optional=True)
    if reduced is None and dfig is None:
        others = [k for k in t.keys() if k not in ("name", "base", "support")]
        hint = f"{did_you_mean(others[0], ['reduced', 'dfig'])}" if others else ""
        raise t.error("", f"a WTG needs [wtg.reduced] (A, B, C, D) or [wtg.dfig] (the full machine){hint}")
    model = parse_reduced(reduced) if reduced is not None else None
    derived = None
    if dfig is not None:
        derived = _reduced_from_dfig(dfig, needed=model is None, base_mva=base, f_nominal=f_nominal)
    coeffs = model if model is not None else derived
    assert coeffs is not None
    A, B, C, D = coeffs
    return ReducedWtg(name=name, base=base, support=support, A=A, B=B, C=C, D=D), model is None


def parse_nonlinear(root: Table, *, f_nominal: float) -> None:
    """Validate a top-level ``[nonlinear]`` table if its validator exists, else accept it."""
    t = root.table("nonlinear", optional=True)
    if t is None:
        return
    mod = _optional_module("stlc.plant.nonlinear_params")
    if mod is None:
        for k in t.keys():
            t.raw(k)
        return
    mod.parse_nonlinear(t, f_nominal=f_nominal)


def parse_microgrid(root: Table) -> MicrogridParams:
    """The AFR parameters of a microgrid file (root keys other than the shared ones)."""
    f_nominal = root.float("f_nominal", positive=True)
    dg = parse_dg(root.table("dg"))  # type: ignore[arg-type]
    wtg_tables = root.tables("wtg", optional=True)
    if not wtg_tables:  # absent or `wtg = []`: one message either way
        raise root.error("wtg", "a microgrid needs at least one [[wtg]]")
    wtgs: list[ReducedWtg] = []
    derived: list[bool] = []
    seen: dict[str, int] = {}
    for i, t in enumerate(wtg_tables):
        w, from_dfig = parse_wtg(t, i, f_nominal=f_nominal)
        if w.name in seen:
            raise t.error("name", f"duplicate WTG name {w.name!r} (also wtg[{seen[w.name]}])")
        seen[w.name] = i
        wtgs.append(w)
        derived.append(from_dfig)
    cont = root.table("contingency")
    assert cont is not None
    load_step = cont.float("load_step")
    parse_nonlinear(root, f_nominal=f_nominal)
    return MicrogridParams(
        f_nominal=f_nominal,
        dg=dg,
        wtgs=tuple(wtgs),
        load_step=load_step,
        reduced_from_dfig=tuple(derived),
    )


__all__ = ["MicrogridParams", "parse_dg", "parse_microgrid", "parse_wtg"]
