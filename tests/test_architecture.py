"""Data flows one way (docs/architecture.md): each stlc package imports only the packages
listed for it here. An import that reaches back (the monitor importing the encoder, a backend
importing the DSL, ...) fails this test; widening the map is a design decision, made here."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "stlc"
BASE = {"source", "errors", "fileio", "diskcache", "numtext", "cpus", "digest"}

ALLOWED: dict[str, set[str]] = {
    "source": set(),
    "errors": {"source"},
    "fileio": set(),
    "diskcache": set(),
    "numtext": set(),
    "cpus": set(),
    "digest": set(),
    "methodcache": {"diskcache"},
    "logic": {"source"},
    "dsl": BASE | {"logic"},
    "plant": BASE,
    "monitor": BASE | {"logic"},
    "milp": BASE,
    "solve": BASE | {"milp"},
    "encode": BASE | {"logic", "plant", "milp"},
    "schedule": BASE,
    "simulate": BASE | {"plant"},
    # the order of the stages; everything below it, nothing at the edges (report, cli)
    "pipeline": BASE | {"logic", "dsl", "plant", "monitor", "milp", "encode", "solve", "simulate", "schedule"},
    "report": BASE | {"logic", "monitor", "schedule", "pipeline"},
    # the sweep's one adapter (sweep/point.py) calls the pipeline a direct compile/verify calls
    "executor": {"errors", "cpus"},  # generic: a Dask cluster, knows nothing of what runs on it (its ClusterError)
    "replay": BASE | {"logic", "plant", "simulate", "schedule", "report", "pipeline", "executor"},
    "sweep": BASE | {"logic", "dsl", "plant", "pipeline", "schedule", "executor"},
    # the edge: parses arguments, calls the pipeline, renders; the MILP and its solvers only through the pipeline
    "cli": BASE | {"logic", "dsl", "plant", "monitor", "simulate", "schedule", "pipeline", "report", "sweep", "replay",
                   "executor",
                   "__version__"},  # `from stlc import __version__`
    "__main__": {"cli"},
}


def _package(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    return rel.parts[0]


def _imports_of(src: str, here: tuple[str, ...]) -> set[str]:
    """stlc packages imported by module `here` (e.g. ("stlc", "monitor", "kernels"))."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(src)):  # function-level imports count too
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if node.level:
                module = ".".join(here[: len(here) - node.level] + ((module,) if module else ()))
            # `from stlc import logic` (and `from .. import solve`) name the package in the alias
            names = [f"{module}.{a.name}" for a in node.names] if module == "stlc" else [module]
        else:
            continue
        out |= {n.split(".")[1] for n in names if n.startswith("stlc.")}
    return out


def _imports(path: Path) -> set[str]:
    return _imports_of(path.read_text(encoding="utf-8"), path.relative_to(ROOT.parent).with_suffix("").parts)


def test_every_package_has_a_rule():
    packages = {_package(p) for p in ROOT.rglob("*.py") if p.name != "__init__.py" or p.parent != ROOT}
    assert packages <= set(ALLOWED), sorted(packages - set(ALLOWED))


def test_imports_flow_one_way():
    bad = []
    for path in sorted(ROOT.rglob("*.py")):
        if path.parent == ROOT and path.name == "__init__.py":
            continue
        pkg = _package(path)
        allowed = ALLOWED.get(pkg)
        if allowed is None:
            continue
        for dep in _imports(path) - {pkg}:
            if dep not in allowed:
                bad.append(f"{path.relative_to(ROOT.parent)} imports stlc.{dep}")
    assert not bad, "\n".join(bad)


def test_the_check_sees_a_reaching_back_import():
    """The parser behind the rule finds absolute, relative and function-level imports."""
    assert "logic" in _imports(ROOT / "monitor" / "semantics.py")
    src = ("import numpy\nfrom stlc import plant\ndef f():\n    from stlc.encode import build_model\n"
           "    from ..solve import backend\n    from .. import milp\n")
    assert _imports_of(src, ("stlc", "monitor", "probe")) == {"plant", "encode", "solve", "milp"}


def test_every_module_has_a_line_in_the_module_map() -> None:
    """docs/architecture.md's "Where each module is" names every module, so that a newcomer's
    map cannot fall behind the code (package __init__ files excepted, bar the top one)."""
    doc = (ROOT.parent / "docs" / "architecture.md").read_text(encoding="utf-8")
    section = doc.split("## Where each module is", 1)[1]
    missing = []
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if rel.endswith("/__init__.py") and rel != "cli/__init__.py":
            continue
        if f"`{rel}`" not in section:
            missing.append(rel)
    assert not missing, f"add these to docs/architecture.md: {missing}"
