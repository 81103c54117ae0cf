"""Surface AST -> core logic IR (stlc.logic): the lowering shared by compiler and monitor.

In order: params are evaluated (`--set` overrides first), numbers are converted to the unit of
the signal they are compared with, `|e| <= c` / `|e| >= c` become pairs of linear predicates,
`->` and `<->` are expanded, negation is pushed to the predicates (NNF), and interval bounds
and signal shifts (`df(-500 ms)`) in seconds become whole numbers of samples for the given ts.
A term is a (signal, lag) pair, so `df - df(0 s)` cancels and `df - df(-1 s)` does not.

Every problem is collected as a Diagnostic; `lower_spec` raises them together as a SpecError,
`stlc lint` shows them (with the warnings this pass also finds) and goes on.

This module holds the entry points and the requirement level; each construct is lowered in a
module of this package (`expr`, `units`, `time`, `shapes`, `calculus`, `formula`, `when`,
`patterns`, `params`; docs/architecture.md), all methods of one `_Lowerer` that share
`context.LowerContext`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from stlc import logic
from stlc.dsl import ast
from stlc.dsl.lower.calculus import CalculusLowering
from stlc.dsl.lower.context import LowerOptions
from stlc.dsl.lower.expr import ExprLowering
from stlc.dsl.lower.formula import FormulaLowering
from stlc.dsl.lower.params import ParamsLowering
from stlc.dsl.lower.patterns import PatternsLowering
from stlc.dsl.lower.shapes import ShapesLowering
from stlc.dsl.lower.time import TimeLowering, round_steps
from stlc.dsl.lower.units import UnitsLowering
from stlc.dsl.lower.when import WhenLowering
from stlc.dsl.printer import format_formula, format_number
from stlc.errors import SpecError
from stlc.logic.span import MAX_PREDICTED_REACH, reach
from stlc.source import NO_SPAN, Diagnostic, Severity, Source, Span


class _Lowerer(FormulaLowering, WhenLowering, PatternsLowering, ExprLowering, ShapesLowering, CalculusLowering,
               UnitsLowering, TimeLowering, ParamsLowering):
    """The whole lowering: each construct's part (docs/architecture.md lists them), with one state."""

    def run(self) -> tuple[logic.Requirement, ...]:
        defined = list(self.param_defs)
        for name in self.opts.params:
            if name not in defined:
                self.error("E102", f"--set {name}: the spec has no param '{name}'", NO_SPAN, *self._suggest(name, defined))
        self._settings()
        requirements: list[logic.Requirement] = []
        names: dict[str, Span] = {}
        for stmt in self.spec.statements:
            match stmt:
                case ast.ParamDef():
                    self._define(stmt)
                case ast.RequirementDef(name, formula):
                    if name in names:
                        self.error("E106", f"duplicate requirement name '{name}'", stmt.name_span,
                                   f"note: first defined at line {names[name].line}")
                    names[name] = stmt.name_span
                    requirements.append(self._requirement(name, formula, stmt.span))
                case ast.BareFormula(formula):
                    requirements.append(self._requirement(self._bare_name(stmt, names), formula, stmt.span))
        for name, span in self.param_spans.items():
            if name not in self.used_params:
                self.warn("W201", f"param '{name}' is never used", span)
        return tuple(requirements)

    def _bare_name(self, stmt: ast.BareFormula, names: dict[str, Span]) -> str:
        text = format_formula(stmt.formula)
        name = text if len(text) <= 40 else f"line {stmt.span.line}"
        while name in names:
            name = f"{name} (line {stmt.span.line})"
        names[name] = stmt.span
        return name

    def _requirement(self, name: str, f: ast.Formula, span: Span) -> logic.Requirement:
        for e in _bare_edges(f):
            at0 = "its argument at the first sample" if e.op == "rise" else "false (nothing is before the first sample)"
            self.warn("W208", f"'{e.op}(...)' outside a temporal operator is judged at the first sample only, "
                      f"where it is {at0}", e.span,
                      f"help: put it under an operator, e.g. always ({e.op}(...) -> ...) or eventually {e.op}(...)")
        core = self._formula(f, unbounded_above=False, top=True)
        if core is not None and self.opts.horizon_steps is not None and self.opts.ts:
            h = reach(core)  # how far it is judged (docs/semantics.md section 7)
            if h > MAX_PREDICTED_REACH:
                self.error("E123", f"requirement '{name}' looks {format_number(h * self.opts.ts)} s ahead "
                           f"({f'{h:,}' if h < 10**12 else f'{h:.3g}'} steps of {format_number(self.opts.ts)} s); a prediction is judged at most "
                           f"{MAX_PREDICTED_REACH:,} steps ahead", span,
                           "help: shorten its windows, or schedule with a larger ts (--set schedule.ts=...)")
            elif h > self.opts.horizon_steps:
                self.warn("W202", f"requirement '{name}' looks {format_number(h * self.opts.ts)} s ahead, "
                          f"past the plant's horizon of {format_number(self.opts.horizon_steps * self.opts.ts)} s", span,
                          f"note: it is judged on the predicted response up to {format_number(h * self.opts.ts)} s, "
                          "with every input off after the horizon (docs/semantics.md section 7)")
        return logic.Requirement(name, core if core is not None else logic.Const(True), span=span)


def _bare_edges(f: ast.Formula) -> list[ast.Edge]:
    """The rise/fall nodes of f that no temporal operator encloses (judged at k = 0 only)."""
    match f:
        case ast.Edge():
            return [f, *_bare_edges(f.arg)]
        case ast.Not(arg):
            return _bare_edges(arg)
        case ast.Binary(_, left, right):
            return _bare_edges(left) + _bare_edges(right)
        case ast.Chain(_, args):
            return [e for a in args for e in _bare_edges(a)]
    return []


def lower_collect(spec: ast.SpecFile, opts: LowerOptions) -> tuple[tuple[logic.Requirement, ...], list[Diagnostic]]:
    """Lower and return every diagnostic (errors and warnings) instead of raising."""
    lowerer = _Lowerer(spec, opts)
    reqs = lowerer.run()
    return reqs, lowerer.diags


def lower_spec(spec: ast.SpecFile, *, ts: float, params: Mapping[str, str | float] | None = None,
               signal_units: Mapping[str, str] | None = None, source: Source | None = None,
               f_nominal: float | None = None, rounding: str | None = None,
               inputs: frozenset[str] = frozenset(), bases: Mapping[str, float] | None = None) -> logic.CoreSpec:
    """The core IR of a parsed spec for sample time `ts`; raises SpecError on any error."""
    return lower_checked(spec, ts=ts, params=params, signal_units=signal_units, source=source,
                         f_nominal=f_nominal, rounding=rounding, inputs=inputs, bases=bases)[0]


def lower_checked(spec: ast.SpecFile, *, ts: float, params: Mapping[str, str | float] | None = None,
                  signal_units: Mapping[str, str] | None = None, horizon_steps: int | None = None,
                  source: Source | None = None, f_nominal: float | None = None,
                  rounding: str | None = None,
                  feedthrough: frozenset[str] = frozenset(),
                  inputs: frozenset[str] = frozenset(),
                  bases: Mapping[str, float] | None = None) -> tuple[logic.CoreSpec, tuple[Diagnostic, ...]]:
    """`lower_spec` and its warnings (by position, as `stlc lint` sorts them) in one pass; with
    `horizon_steps`, the warnings include the windows that reach past the plant's horizon.
    `f_nominal` (Hz) is what `cycles` count in; `rounding` overrides the spec's `set rounding`."""
    if not (ts > 0 and math.isfinite(ts)):
        raise ValueError(f"ts must be positive, got {ts}")
    opts = LowerOptions(ts=ts, params=params or {}, signal_units=signal_units, horizon_steps=horizon_steps,
                        f_nominal=f_nominal, rounding=rounding, feedthrough=feedthrough,
                        inputs=frozenset(inputs), signal_bases=dict(bases or {}))
    reqs, diags = lower_collect(spec, opts)
    errors = [d for d in diags if d.severity is Severity.ERROR]
    if errors:
        raise SpecError(errors, source)
    if not reqs:
        raise SpecError([Diagnostic(Severity.ERROR, "E112", "the spec has no requirement or formula", NO_SPAN, spec.path)], source)
    warnings = sorted((d for d in diags if d.severity is Severity.WARNING), key=lambda d: (d.span.line, d.span.col))
    return logic.CoreSpec(reqs, ts, spec.path), tuple(warnings)


__all__ = ["LowerOptions", "lower_checked", "lower_collect", "lower_spec", "round_steps"]
