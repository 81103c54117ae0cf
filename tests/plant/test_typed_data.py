"""What `stlc.plant` hands downstream is typed: no raw TOML mapping leaves the package, the
plant modules import each other without a circle and without `importlib`."""

from __future__ import annotations

import ast
import dataclasses
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pytest

from stlc.plant import load_plant
from stlc.plant.model import LinearPlant, Signal
from stlc.plant.operating_point import with_operating_point
from tests.plant.helpers import ROOT

PLANT_DIR = ROOT / "stlc" / "plant"


def mappings(obj: object, where: str = "plant", seen: set[int] | None = None) -> list[tuple[str, Mapping]]:
    """Every mapping reachable from `obj` through dataclass fields, tuples and mapping values."""
    seen = set() if seen is None else seen
    if id(obj) in seen or isinstance(obj, (str, bytes, int, float, np.ndarray)) or obj is None:
        return []
    seen.add(id(obj))
    found: list[tuple[str, Mapping]] = []
    if isinstance(obj, Mapping):
        found.append((where, obj))
        for k, v in obj.items():
            found += mappings(v, f"{where}[{k!r}]", seen)
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            found += mappings(getattr(obj, f.name), f"{where}.{f.name}", seen)
    elif isinstance(obj, (tuple, list)):
        for i, v in enumerate(obj):
            found += mappings(v, f"{where}[{i}]", seen)
    return found


def raw_mappings(p: LinearPlant) -> list[str]:
    """Paths of mappings that are not the plant's signal table (a dict of `Signal`s)."""
    return [where for where, m in mappings(p)
            if not (where in ("plant.signals", "plant.data.linear.signals")
                    and all(isinstance(v, Signal) for v in m.values()))]


@pytest.mark.parametrize(("name", "sets"), [
    ("microgrid.toml", {}),
    ("microgrid.toml", {"trigger.threshold": "0.1"}),
    ("microgrid_dfig.toml", {}),
    ("microgrid_dfig.toml", {"wtg[1].wind_speed": "8", "wtg[0].online": "false"}),
    ("linear_example.toml", {}),
])
def test_a_loaded_plant_holds_no_raw_mapping(name: str, sets: dict[str, str]) -> None:
    p = load_plant(ROOT / "plants" / name, overrides=sets)
    assert p.data is not None and not hasattr(p, "config")
    assert raw_mappings(p) == []


def test_the_check_sees_a_raw_mapping() -> None:
    """The walker finds a TOML tree however deep it is stored (so the test above can fail)."""
    p = load_plant(ROOT / "plants" / "microgrid_dfig.toml")
    mg = p.data.microgrid  # type: ignore[union-attr]
    nl = dataclasses.replace(mg.nonlinear, dfig={"R_s": 0.023})  # type: ignore[arg-type]
    bad = dataclasses.replace(p, data=dataclasses.replace(p.data, microgrid=dataclasses.replace(mg, nonlinear=nl)))
    assert raw_mappings(bad) == ["plant.data.microgrid.nonlinear.dfig"]


def test_a_rebuilt_plant_holds_no_raw_mapping() -> None:
    p = with_operating_point(load_plant(ROOT / "plants" / "microgrid_dfig.toml"), wind_speed=9.0, load_step=0.6)
    assert raw_mappings(p) == []


def _plant_imports(path: Path) -> set[str]:
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module:
            mod = node.module
            if mod == "stlc.plant":
                out |= {a.name for a in node.names if (PLANT_DIR / f"{a.name}.py").exists()}
            elif mod.startswith("stlc.plant."):
                out.add(mod.split(".")[2])
        elif isinstance(node, ast.Import):
            out |= {a.name.split(".")[2] for a in node.names if a.name.startswith("stlc.plant.")}
    return out


def find_cycle(graph: dict[str, set[str]]) -> list[str]:
    """One import cycle of `graph` (module -> modules it imports), or []."""
    done: set[str] = set()

    def visit(n: str, stack: list[str]) -> list[str]:
        if n in stack:
            return stack[stack.index(n):] + [n]
        if n in done:
            return []
        for m in sorted(graph.get(n, ())):
            found = visit(m, stack + [n])
            if found:
                return found
        done.add(n)
        return []

    for n in sorted(graph):
        found = visit(n, [])
        if found:
            return found
    return []


def test_the_plant_modules_import_each_other_without_a_circle() -> None:
    graph = {p.stem: _plant_imports(p) - {p.stem} for p in PLANT_DIR.glob("*.py") if p.stem != "__init__"}
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]  # the check can fail
    assert find_cycle(graph) == []
    assert "sma" not in graph["dfig"] and "dfig_steady" in graph["sma"]  # the reduction sits above the model


def test_no_plant_module_hides_an_import_behind_importlib() -> None:
    users = [p.name for p in PLANT_DIR.glob("*.py") if "importlib" in p.read_text(encoding="utf-8")]
    assert users == []
