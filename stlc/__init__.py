"""stlc: a declarative spec-to-schedule compiler for Signal Temporal Logic.

The Python API (docs/api.md), for notebooks and scripts; the `stlc` command is built on it:

    import stlc
    plant = stlc.load_plant("plants/microgrid.toml", overrides={"schedule.horizon": 4})
    spec = stlc.load_spec("specs/paper.stl", plant, params={"eps": -0.015})
    out = stlc.compile(spec, plant, stlc.CompileOptions(time_limit_s=60))
    out.schedule, out.status, out.to_json()

The names load their modules on first use: `import stlc` itself imports nothing heavy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from stlc import methodcache

__version__ = "0.1.0"

# Before any of stlc's dataclasses is made: their generated methods' code comes from a cache
# (stlc.methodcache; 0.05-0.1 s of every start otherwise goes to compiling the same texts).
methodcache.install()

if TYPE_CHECKING:
    from stlc.monitor.trace import Trace, read_trace
    from stlc.pipeline import (
        CompileOptions,
        CompileOutcome,
        CompileStatus,
        Explanation,
        Hooks,
        MarginOptions,
        MarginOutcome,
        MarginStatus,
        Plant,
        Spec,
        SpecSource,
        Stage,
        Timings,
        Verification,
        VerifyOutcome,
        VerifyStatus,
        as_trace,
        auto_margin,
        compile,
        emit_milp,
        load_plant,
        load_spec,
        spec_from_text,
        verify,
    )
    from stlc.pipeline import monitor as monitor_trace
    from stlc.schedule import Schedule, read_schedule

_PIPELINE = ("CompileOptions", "CompileOutcome", "CompileStatus", "Explanation", "Hooks", "MarginOptions",
             "MarginOutcome", "MarginStatus", "Plant", "Spec", "SpecSource", "Stage", "Timings", "Verification",
             "VerifyOutcome", "VerifyStatus", "as_trace", "auto_margin", "compile", "emit_milp", "load_plant",
             "load_spec", "spec_from_text", "verify")
# `stlc.monitor` is the monitor package, so the job that monitors a trace is `monitor_trace`.
_WHERE: dict[str, tuple[str, str]] = {
    **{n: ("stlc.pipeline", n) for n in _PIPELINE},
    "monitor_trace": ("stlc.pipeline.monitoring", "monitor"),
    "Trace": ("stlc.monitor.trace", "Trace"),
    "read_trace": ("stlc.monitor.trace", "read_trace"),
    "Schedule": ("stlc.schedule", "Schedule"),
    "read_schedule": ("stlc.schedule", "read_schedule"),
}

__all__ = [
    "CompileOptions", "CompileOutcome", "CompileStatus", "Explanation", "Hooks", "MarginOptions", "MarginOutcome",
    "MarginStatus", "Plant", "Schedule", "Spec", "SpecSource", "Stage", "Timings", "Trace", "Verification",
    "VerifyOutcome", "VerifyStatus", "__version__", "as_trace", "auto_margin", "compile", "emit_milp", "load_plant",
    "load_spec", "monitor_trace", "read_schedule", "read_trace", "spec_from_text", "verify",
]


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'stlc' has no attribute {name!r}")
    module, attr = _WHERE[name]
    value = getattr(importlib.import_module(module), attr)
    globals()[name] = value
    return value
