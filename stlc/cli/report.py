"""What the figures and HTML reports need from a plant or a spec that the report may not read
itself (it imports no plant or DSL): the unsupported response, the nominal frequency, the WTG
bases, the signals' units."""

from __future__ import annotations

from typing import Any

import numpy as np


def plant_context(plant: Any) -> dict[str, Any]:
    """Keyword arguments of `stlc.report.plot.verification_figure` for `plant`."""
    from stlc.plant.model import simulate

    _, baseline = simulate(plant, np.zeros((len(plant.inputs), plant.steps)))
    cfg = plant.config or {}
    nominal = {"df": float(cfg["f_nominal"])} if "df" in plant.signals and isinstance(cfg.get("f_nominal"), (int, float)) else {}
    bases = {f"{w['name']}.dPg": float(w["base"]) for w in cfg.get("wtg", []) or []
             if isinstance(w, dict) and "name" in w and isinstance(w.get("base"), (int, float))}
    return {"baseline": baseline, "nominal": nominal, "bases": bases,
            "units": {n: sig.unit for n, sig in plant.signals.items()}}


# The base unit of each dimension a spec's constants may carry (stlc.dsl.units).
_BASE_UNIT = {"frequency": "Hz", "frequency rate": "Hz/s", "power": "MW", "per-unit": "pu"}


def spec_units(path: str) -> dict[str, str]:
    """Each signal's unit as the spec's own constants give it (`|df| <= 0.5 Hz` makes df Hz,
    and so does `|df| >= fc` with `param fc = 0.45 Hz`): a monitored trace has no plant to say.
    A signal compared with constants of two dimensions, or with plain numbers only, gets none."""
    from stlc.dsl import ast, parse_spec, read_spec_text
    from stlc.dsl.units import unit_dim

    try:
        tree = parse_spec(read_spec_text(path), path=path)
    except Exception:  # the spec was loaded already; a unit label is not worth a second error
        return {}

    def units_in(node: Any, params: dict[str, set[str]]) -> tuple[set[str], set[str]]:
        names: set[str] = set()
        units: set[str] = set()
        stack = [node]
        while stack:
            n = stack.pop()
            if isinstance(n, ast.Num) and n.unit and unit_dim(n.unit) in _BASE_UNIT:
                units.add(_BASE_UNIT[str(unit_dim(n.unit))])
            elif isinstance(n, ast.Ref) and n.name in params:
                units |= params[n.name]
            elif isinstance(n, (ast.Ref, ast.Shifted)):
                names.add(n.name)
            stack.extend(_children(n))
        return names, units

    params: dict[str, set[str]] = {}
    found: dict[str, set[str]] = {}
    for st in tree.statements:
        if isinstance(st, ast.ParamDef):
            params[st.name] = units_in(st.value, params)[1]
            continue
        stack: list[Any] = [st]
        while stack:
            n = stack.pop()
            if isinstance(n, ast.Compare):
                names, units = units_in(n, params)
                for name in names:
                    found.setdefault(name, set()).update(units)
            else:
                stack.extend(_children(n))
    return {name: next(iter(us)) for name, us in found.items() if len(us) == 1}


def _children(node: Any) -> list[Any]:
    """The AST nodes directly below `node` (tuples of nodes flattened)."""
    import dataclasses

    if isinstance(node, (list, tuple)):
        return [v for v in node if dataclasses.is_dataclass(v)]
    if not dataclasses.is_dataclass(node):
        return []
    out: list[Any] = []
    for f in dataclasses.fields(node):
        v = getattr(node, f.name)
        if isinstance(v, (list, tuple)):
            out.extend(x for x in v if dataclasses.is_dataclass(x))
        elif dataclasses.is_dataclass(v) and not isinstance(v, type):
            out.append(v)
    return out
