"""Boolean inputs as formulas (`wtg1.on`) and the schedule patterns on them (stlc.logic.patterns)."""

from __future__ import annotations

from stlc import logic
from stlc.dsl import ast
from stlc.dsl.lower.context import LowerContext
from stlc.dsl.lower.refs import ref_nodes
from stlc.source import Span


class PatternsLowering(LowerContext):
    def _input_name(self, name: str, span: Span, what: str) -> bool:
        """Whether `name` may stand as a Boolean input; E150/E101 when it cannot. Without a
        plant every name may (there is nothing to tell an input from a signal by)."""
        if name in self.param_spans or name in self.param_defs:
            self.used_params.add(name)
            self.error("E150", f"'{name}' is a param, not a Boolean input: {what}", span)
            return False
        units = self.opts.signal_units
        if units is None or name in self.opts.inputs:
            return True
        inputs = ", ".join(sorted(self.opts.inputs))
        if name in units:
            unit = f" (in {units[name]})" if units[name] else ""
            self.error("E150", f"'{name}' is a signal{unit}, not a Boolean input: {what}", span,
                       f"help: compare it ({name} <= ...)" + (f", or name a Boolean input of the plant: {inputs}"
                                                              if inputs else "; the plant has no Boolean input"))
        else:
            self.error("E101", f"unknown Boolean input '{name}'", span,
                       *self._suggest(name, sorted(self.opts.inputs) + sorted(units)),
                       f"note: the plant's Boolean inputs are {inputs or 'none'}")
        return False

    def _atom(self, expr: ast.Ref | ast.Shifted, sp: Span) -> logic.Formula | None:
        if not self._input_name(expr.name, expr.span, "a formula needs a comparison (<, <=, >, >=) here"):
            return None
        lag = self._lag(expr) if isinstance(expr, ast.Shifted) else 0
        return None if lag is None else logic.Input(expr.name, lag, True, span=sp)

    def _pattern(self, f: ast.PatternCall, top: bool) -> logic.Formula | None:
        sp, kind = f.span, f.name
        arity = 1 if kind == "stays_off_after" else 2
        usage = {"min_up": "min_up(INPUT, TIME)", "min_down": "min_down(INPUT, TIME)",
                 "max_starts": "max_starts(INPUT, COUNT)", "stays_off_after": "stays_off_after(INPUT)"}[kind]
        if not top:
            self.error("E151", f"{kind} is a rule on a whole schedule: it can only be a requirement, or one of its "
                       "top-level 'and's", sp, f"help: write it as its own requirement: requirement r: {usage}")
            return None
        if len(f.args) != arity:
            self.error("E152", f"{kind} takes {arity} argument{'s' if arity > 1 else ''}, got {len(f.args)}", sp,
                       f"help: {usage}")
            return None
        first = f.args[0]
        if not isinstance(first, ast.Ref):
            self.error("E152", f"the first argument of {kind} must be a Boolean input, such as wtg1.on", first.span,
                       f"help: {usage}")
            return None
        if not self._input_name(first.name, first.span, f"{kind} rules a Boolean input's schedule"):
            return None
        if kind == "stays_off_after":
            return logic.Pattern(kind, first.name, None, span=sp)
        arg = f.args[1]
        value = self._constant(arg)  # numbers and params: `min_up(wtg1.on, t_up)`, `2 * t_up`
        if value is None:
            return None
        notes = self._from_set(*(r for r in ref_nodes(arg)))
        if kind == "max_starts":
            if value.dim is not None or value.value < 0 or value.value != int(value.value):
                self.error("E152", f"the count of {kind} must be a whole number >= 0 without a unit", arg.span, *notes)
                return None
            return logic.Pattern(kind, first.name, int(value.value), span=sp)
        if value.dim not in (None, "time"):
            self.error("E105", f"the duration of {kind} must be a time, not a {value.dim} quantity", arg.span, *notes)
            return None
        if value.value < 0:
            self.error("E103", f"the duration of {kind} cannot be negative", arg.span, *notes)
            return None
        ts = self.opts.ts
        steps = 0 if ts is None else self._steps(value.value, arg.span, ts, *notes, what="durations")
        return None if steps is None else logic.Pattern(kind, first.name, steps, span=sp)
