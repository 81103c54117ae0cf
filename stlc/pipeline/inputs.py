"""The pipeline's typed inputs, each read once: a spec (its source, core IR and warnings) and a
plant (the linear model and the overrides it was loaded with).

A spec file is opened once (`SpecSource.read`: its bytes hashed and decoded together), parsed
once and lowered once, with the warnings a compile shows; a plant file is opened once by
`stlc.plant.load`. Everything downstream (the compiler, the explainer, provenance) takes these
objects, never a path.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

from stlc.digest import sha256_hex
from stlc.dsl import decode_spec, lower_checked
from stlc.dsl.ast import ParamDef
from stlc.dsl.ast_cache import parse_spec  # a spec parsed before: no lark
from stlc.dsl.check import RESULT_WARNINGS
from stlc.errors import SpecError
from stlc.logic import CoreSpec
from stlc.source import Diagnostic, Source

if TYPE_CHECKING:  # a monitor needs a Spec, not the plant modules
    from stlc.plant.model import LinearPlant

Value = str | float | int | bool


@dataclass(frozen=True)
class SpecSource:
    """A spec's text, where it came from and the sha256 of its bytes (as read, before decoding)."""

    text: str
    path: str = "<string>"
    sha256: str = ""
    on_disk: bool = False  # read from `path` (so its absolute path is worth recording)

    @staticmethod
    def read(path: str | os.PathLike[str]) -> SpecSource:
        name = os.fspath(path)
        data = Path(name).read_bytes()
        return SpecSource(decode_spec(data, name), name, sha256_hex(data), on_disk=True)

    @staticmethod
    def of_text(text: str, path: str = "<string>") -> SpecSource:
        return SpecSource(text, path, sha256_hex(text.encode("utf-8")))

    @property
    def source(self) -> Source:
        return Source(self.text, self.path)


@dataclass(frozen=True)
class Plant:
    """A loaded plant: the linear model, and the `--set` overrides it was built with."""

    linear: LinearPlant
    overrides: Mapping[str, str] = field(default_factory=dict)
    on_disk: bool = False
    taken: frozenset[str] = frozenset()  # `--set` names without a dot that set top-level keys (f_nominal)
    top_level: tuple[str, ...] = ()  # the file's top-level value keys (what a name without a dot may set)

    @property
    def path(self) -> str:
        return self.linear.path

    @property
    def sha256(self) -> str:
        return self.linear.sha256

    @property
    def ts(self) -> float:
        return float(self.linear.ts)

    @property
    def steps(self) -> int:
        return int(self.linear.steps)

    @property
    def name(self) -> str:
        return str(self.linear.name)

    @property
    def units(self) -> dict[str, str]:
        """Each signal's unit, which the spec's limits are checked against."""
        return {n: s.unit for n, s in self.linear.signals.items()}

    @property
    def f_nominal(self) -> float | None:
        """Hz, the nominal frequency (a microgrid's `f_nominal`; None for a linear plant): what a
        spec's `cycles` count in."""
        data = self.linear.data
        mg = data.microgrid if data is not None else None
        return None if mg is None else float(mg.f_nominal)

    @property
    def input_names(self) -> list[str]:
        return [u.name for u in self.linear.inputs]

    @property
    def bases(self) -> dict[str, float]:
        """MW per pu of each power signal in pu: what a spec's MW and kW limits convert through."""
        return {n: float(s.base) for n, s in self.linear.signals.items() if s.base is not None}

    @property
    def boolean_inputs(self) -> frozenset[str]:
        """The inputs a spec may name as Boolean formulas (`wtg1.on`) and 0/1 terms."""
        return frozenset(u.name for u in self.linear.inputs if u.boolean)


@dataclass(frozen=True)
class Spec:
    """A spec lowered for one sample time: its source, the core IR, the params it was lowered
    with, and the warnings of that lowering (a window past the horizon, a vacuous comparison)."""

    source: SpecSource
    core: CoreSpec
    params: Mapping[str, str] = field(default_factory=dict)
    warnings: tuple[Diagnostic, ...] = ()
    rounding: str | None = None  # `--rounding`, when given (the spec's own `set rounding` is in its text)

    @property
    def path(self) -> str:
        return self.source.path

    @property
    def requirements(self) -> list[str]:
        return [r.name for r in self.core.requirements]

    @property
    def result_warnings(self) -> tuple[Diagnostic, ...]:
        """The warnings that change what a result means (a window the horizon cuts, a comparison
        that always holds: `stlc.dsl.check.RESULT_WARNINGS`), which a compile shows."""
        return tuple(d for d in self.warnings if d.code in RESULT_WARNINGS)


def set_value(value: Value) -> str:
    """A `--set` value as the text the command line would give (True -> "true", as TOML writes it)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def load_plant(path: str | os.PathLike[str], overrides: Mapping[str, Value] | None = None, *,
               undotted: Mapping[str, Value] | None = None) -> Plant:
    """Read a plant file once, with `--set`-style overrides ({"trigger.threshold": 0.1}).

    `undotted` are the `--set NAME=VALUE` without a dot (spec params, to the command line):
    each that is a top-level key of the file (`f_nominal`) overrides it as well; `load_spec`
    with this plant then does not ask the spec for it unless the spec has that param too."""
    from stlc.plant.load import load_plant_offering

    keys = {k: set_value(v) for k, v in (overrides or {}).items()}
    offered = {k: set_value(v) for k, v in (undotted or {}).items()}
    loaded = load_plant_offering(path, overrides=keys, undotted=offered)
    return Plant(loaded.plant, {**keys, **loaded.taken}, on_disk=True, taken=frozenset(loaded.taken),
                 top_level=loaded.top_level)


def lower(source: SpecSource, *, ts: float, params: Mapping[str, Value] | None = None,
          units: Mapping[str, str] | None = None, horizon_steps: int | None = None,
          f_nominal: float | None = None, rounding: str | None = None, plant: Plant | None = None,
          inputs: frozenset[str] = frozenset(), bases: Mapping[str, float] | None = None) -> Spec:
    """Parse and lower a spec source once; SpecError (with the source, for carets) on any error.

    With `plant`, a param the spec lacks is no error when the plant took it (`Plant.taken`), and
    the error for one neither has says that both were looked at."""
    given = {k: set_value(v) for k, v in (params or {}).items()}
    try:
        parsed = parse_spec(source.text, path=source.path)
    except SpecError as exc:
        raise SpecError(exc.diagnostics, source.source) from None
    if plant is not None and plant.taken:
        declared = {s.name for s in parsed.statements if isinstance(s, ParamDef)}
        given = {k: v for k, v in given.items() if k in declared or k not in plant.taken}
    try:
        core, warnings = lower_checked(parsed, ts=ts, params=given, signal_units=units, horizon_steps=horizon_steps,
                                       source=source.source, f_nominal=f_nominal, rounding=rounding,
                                       feedthrough=_feedthrough(plant),
                                       inputs=inputs, bases=bases)
    except SpecError as exc:
        if plant is None:
            raise
        raise SpecError([_looked_in_plant(d, plant) for d in exc.diagnostics], exc.source) from None
    return Spec(source, core, given, warnings, rounding)


def _looked_in_plant(d: Diagnostic, plant: Plant) -> Diagnostic:
    """E102 for a `--set NAME` the spec lacks: say that the plant's top level was looked at too."""
    if d.code != "E102" or not d.message.startswith("--set "):
        return d
    import difflib

    name = d.message.removeprefix("--set ").partition(":")[0]
    close = difflib.get_close_matches(name, plant.top_level, n=1)
    keys = ", ".join(plant.top_level) or "none"
    note = (f"note: nor is it a top-level key of the plant file {plant.path} (it has {keys}"
            + (f"; did you mean {close[0]!r}?" if close else "") + "); "
            "a key inside a table is dotted: --set dg.H=4, --set trigger.threshold=0.1")
    return replace(d, notes=d.notes + (note,))


def _feedthrough(plant: Plant | None) -> frozenset[str]:
    """The plant's signals with a feed-through term (they step when an input switches): W215."""
    if plant is None:
        return frozenset()
    return frozenset(n for n, s in plant.linear.signals.items() if any(float(v) != 0.0 for v in s.d))


def load_spec(spec: str | os.PathLike[str] | SpecSource, plant: Plant | None = None, *, ts: float | None = None,
              params: Mapping[str, Value] | None = None, rounding: str | None = None,
              f_nominal: float | None = None) -> Spec:
    """A spec file (or a `SpecSource`) lowered for `plant` (its ts, signal units, horizon and
    f_nominal), or, without a plant, for sample time `ts` (a trace's) and `f_nominal` (Hz, what
    `cycles` count in). `rounding` overrides the spec's `set rounding`."""
    source = spec if isinstance(spec, SpecSource) else SpecSource.read(spec)
    if plant is not None:
        return lower(source, ts=plant.ts, params=params, units=plant.units, horizon_steps=plant.steps,
                     f_nominal=plant.f_nominal if f_nominal is None else f_nominal, rounding=rounding, plant=plant,
                     inputs=plant.boolean_inputs, bases=plant.bases)
    if ts is None:
        raise TypeError("load_spec needs a plant or a sample time ts")
    return lower(source, ts=ts, params=params, f_nominal=f_nominal, rounding=rounding)


def spec_from_text(text: str, plant: Plant | None = None, *, ts: float | None = None,
                   params: Mapping[str, Value] | None = None, path: str = "<string>",
                   rounding: str | None = None, f_nominal: float | None = None) -> Spec:
    """`load_spec` on spec text (a notebook cell) instead of a file."""
    return load_spec(SpecSource.of_text(text, path), plant, ts=ts, params=params, rounding=rounding,
                     f_nominal=f_nominal)
