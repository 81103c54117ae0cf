"""Params and settings: `param` definitions, `--set` overrides of them, `set rounding = ...`."""

from __future__ import annotations

import math
import re

from stlc.dsl import ast
from stlc.dsl.lower.context import LowerContext
from stlc.dsl.lower.time import ROUNDINGS
from stlc.dsl.lower.values import Quantity
from stlc.dsl.units import UNITS, unit_dim
from stlc.source import NO_SPAN

_OVERRIDE = re.compile(
    r"^\s*([+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)\s*(" + "|".join(sorted(UNITS, key=len, reverse=True)) + r")?\s*$"
)


class ParamsLowering(LowerContext):
    def _settings(self) -> None:
        """`set rounding = MODE` statements (anywhere in the file); `--rounding` wins over them."""
        seen: dict[str, ast.Setting] = {}
        for stmt in self.spec.statements:
            if not isinstance(stmt, ast.Setting):
                continue
            if stmt.name != "rounding":
                self.error("E121", f"unknown setting '{stmt.name}'", stmt.name_span,
                           "help: the one setting is `set rounding = strict | nearest | inward | outward`",
                           *self._suggest(stmt.name, ["rounding"]))
                continue
            if stmt.name in seen:
                self.error("E121", f"'{stmt.name}' is set twice", stmt.span,
                           f"note: first set at line {seen[stmt.name].span.line}")
                continue
            seen[stmt.name] = stmt
            if stmt.value not in ROUNDINGS:
                self.error("E121", f"unknown rounding '{stmt.value}'", stmt.value_span,
                           f"help: rounding is one of {', '.join(ROUNDINGS)}", *self._suggest(stmt.value, list(ROUNDINGS)))
                continue
            self.rounding = stmt.value
        if self.opts.rounding is not None:
            if self.opts.rounding not in ROUNDINGS:
                self.error("E121", f"--rounding {self.opts.rounding}: expected one of {', '.join(ROUNDINGS)}")
            else:
                self.rounding = self.opts.rounding

    def _define(self, stmt: ast.ParamDef) -> None:
        if stmt.name in self.param_spans:
            self.error("E108", f"param '{stmt.name}' is defined twice", stmt.name_span,
                       f"note: first defined at line {self.param_spans[stmt.name].line}")
            return
        value = self._constant(stmt.value)
        if stmt.name in self.opts.params:
            value = self._override(stmt.name, self.opts.params[stmt.name], value)
        if value is not None:
            self.params[stmt.name] = value
        self.param_spans[stmt.name] = stmt.name_span
        if self.opts.signal_units and stmt.name in self.opts.signal_units:
            self.warn("W206", f"param '{stmt.name}' hides the signal of the same name", stmt.name_span)

    def _override(self, name: str, raw: str | float, default: Quantity | None) -> Quantity | None:
        if isinstance(raw, (int, float)):
            return Quantity(float(raw), default.dim if default else None)
        m = _OVERRIDE.match(raw)
        if not m or not math.isfinite(float(m.group(1))):
            self.error("E107", f"--set {name}={raw}: expected a finite number, optionally with a unit")
            return default
        unit = m.group(2)
        scale = self._scale(unit, NO_SPAN)
        if scale is None:
            return default
        return Quantity(float(m.group(1)) * scale, unit_dim(unit) if unit else (default.dim if default else None))

    def _constant(self, e: ast.Expr) -> Quantity | None:
        """Evaluate a param expression (numbers and earlier params only)."""
        lin = self._expr(e, allow_signals=False)
        return None if lin is None else Quantity(lin.const, lin.dim)
