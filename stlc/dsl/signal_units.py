"""The unit of each signal, as a spec's constants give it: what a report labels a monitored
trace's axes with when no plant says (a spec is checked for one unit per comparison when it is
lowered; this asks the surface AST the lighter question, before any lowering)."""

from __future__ import annotations

import dataclasses
from typing import Any

from stlc.dsl import ast
from stlc.dsl.units import unit_dim

# The base unit of each dimension a spec's constants may carry (stlc.dsl.units).
_BASE_UNIT = {"frequency": "Hz", "frequency rate": "Hz/s", "power": "MW", "per-unit": "pu"}


def signal_units(tree: ast.SpecFile) -> dict[str, str]:
    """Each signal's unit as the spec's own constants give it (`|df| <= 0.5 Hz` makes df Hz,
    and so does `|df| >= fc` with `param fc = 0.45 Hz`). A signal compared with constants of
    two dimensions, or with plain numbers only, gets none.

    Examples
    --------
    >>> from stlc.dsl import parse_spec
    >>> signal_units(parse_spec("param fc = 450 mHz\\nalways (|df| >= fc -> x >= 1)"))
    {'df': 'Hz'}
    """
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
