"""Expressions: the walk over one side of a comparison, names (params, signals, t), shifts,
+ - * /, |e|, and the overflow check at every operation."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import replace
from functools import partial

from stlc import logic
from stlc.dsl import ast, shapes
from stlc.dsl.lower.context import LowerContext
from stlc.dsl.lower.refs import TIME_NAME, mentions_time, refs
from stlc.dsl.lower.units import TIME_TARGET, rate_target
from stlc.dsl.lower.values import PENDING, Lin, Target
from stlc.dsl.units import unit_dim
from stlc.source import Span

_FLOAT_MAX = sys.float_info.max


def _prefix_refs(e: ast.Sum, n: int) -> list[str]:
    """The names the first n operands of a long sum read (a partial sum's, for E105's note)."""
    return [name for a in e.args[:n] for name in refs(a)]


class ExprLowering(LowerContext):
    def _expr(self, e: ast.Expr, *, allow_signals: bool, target: "Target | None" = None) -> Lin | None:
        """Lower an expression. `target` is the (scale, dim) of the predicate's signals' unit."""
        return self._finite(self._expr_raw(e, allow_signals=allow_signals, target=target), e.span)

    def _finite(self, lin: Lin | None, span: Span, what: str = "this expression") -> Lin | None:
        """None (and E107) when a sum or product of finite numbers overflowed: `1e308 * 10` is
        inf in floating point, and an inf (or the nan of inf - inf) is no bound a solver or
        monitor can use. Checked at every operation, so the caret is on the one that overflowed."""
        if lin is None or lin.finite:
            return lin
        self.error("E107", f"{what} overflows: its value is beyond the largest number, ±{_FLOAT_MAX:.3g}", span,
                   "help: every constant, and every sum and product of them, must stay below 1.8e308 in magnitude")
        return None

    def _expr_raw(self, e: ast.Expr, *, allow_signals: bool, target: "Target | None" = None) -> Lin | None:
        match e:
            case ast.Num(value, unit):
                if not math.isfinite(value):
                    self.error("E107", "number is not finite", e.span)
                    return None
                scale = self._scale(unit, e.span)
                return None if scale is None else self._in_target(value * scale, unit_dim(unit), e.span, target)
            case ast.Ref():
                return self._ref(e, allow_signals, target)
            case ast.Shifted():
                return self._shifted(e, allow_signals, target)
            case ast.Neg(arg):
                inner = self._expr(arg, allow_signals=allow_signals, target=target)
                return None if inner is None else inner.scaled(-1.0)
            case ast.BinOp("*", left, right) if allow_signals and (mentions_time(left) or mentions_time(right)):
                # a slope times t: the slope is a rate of the signal's unit (0.1 Hz/s against df), the
                # factor with t a time (t - 2 s)
                rate, time = (rate_target(target), TIME_TARGET)
                a = self._expr(left, allow_signals=True, target=time if mentions_time(left) else rate)
                b = self._expr(right, allow_signals=True, target=time if mentions_time(right) else rate)
                if a is None or b is None:
                    return None
                a.dim = b.dim = None  # checked against the rate and time targets above
                out = self._binop("*", a, b, e)
                if out is not None and target is not None:
                    out.dim = target.dim  # rate * time: the signal's own dimension
                return out
            case ast.BinOp(op, left, right):
                a = self._expr(left, allow_signals=allow_signals, target=target)
                b = self._expr(right, allow_signals=allow_signals, target=target)
                if a is None or b is None:
                    return None
                return self._binop(op, a, b, e)
            case ast.Sum():
                return self._sum(e, allow_signals=allow_signals, target=target)
            case ast.Abs(arg):
                inner = self._expr(arg, allow_signals=allow_signals, target=target)
                if inner is None:
                    return None
                if inner.constant:
                    return Lin(const=abs(inner.const), dim=inner.dim)
                if inner.shape is not None:  # |min(...)| is max(e, -e) of a tree: a tree again
                    node = inner.node()
                    return Lin(dim=inner.dim, shape=shapes.lattice("max", [node, shapes.scale(node, -1.0)]))
                if inner.absolutes:
                    self.error("E110", "an absolute value inside an absolute value is not affine", e.span)
                    return None
                return Lin(absolutes=[(1.0, inner)])
            case ast.Call("rate", (arg,)):
                return self._rate(e, arg, allow_signals)
            case ast.Call(fn, args):
                return self._call(e, fn, args, allow_signals, target)
            case ast.Pwl():
                return self._pwl(e, allow_signals, target)
            case ast.WindowOp():
                return self._window(e, allow_signals)
        raise TypeError(e)

    def _ref(self, e: ast.Ref, allow_signals: bool, target: "Target | None") -> Lin | None:
        name = e.name
        if name in self.params:
            self.used_params.add(name)
            q = self.params[name]
            return self._in_target(q.value, q.dim, e.span, target)
        if name in self.param_spans:  # defined, but its value failed to evaluate
            self.used_params.add(name)
            return None
        later = self.param_defs.get(name)
        if later is not None:
            self.used_params.add(name)
            self.error("E109", f"param '{name}' is used before its definition", e.span,
                       f"note: defined at line {later.name_span.line}")
            return None
        if name == TIME_NAME:
            return self._time_term(e, allow_signals)
        if not allow_signals:
            self.error("E102", f"undefined param '{name}'", e.span, *self._suggest(name, list(self.param_spans)))
            return None
        units = self.opts.signal_units
        if units is not None and name not in units and name not in self.opts.inputs:
            known = sorted(units)
            notes = self._suggest(name, known + sorted(self.opts.inputs) + list(self.param_spans))
            listing = ", ".join(known[:12]) + (", ..." if len(known) > 12 else "")
            self.error("E101", f"unknown signal '{name}'", e.span, *notes, f"note: the plant's signals are {listing}")
            return None
        return Lin(coefs={(name, 0): 1.0})

    def _time_term(self, e: ast.Ref, allow_signals: bool) -> Lin | None:
        """`t`, seconds since the start of the trace: the core's TIME (the sample index) times ts."""
        if not allow_signals:
            self.error("E122", "'t' is the time term: a param or an interval bound must be a constant", e.span,
                       "help: use t in a predicate, e.g. always[0, 2 s] df >= -0.5 Hz + 0.1 Hz/s * t")
            return None
        units = self.opts.signal_units
        if units is not None and TIME_NAME in units and not self._warned_time:
            self._warned_time = True
            self.warn("W211", "'t' is the time term; it hides the plant's signal 't'", e.span)
        # inside a `when` body the same term counts from the trigger: compiler and monitor read it
        # there as k - tau (stlc.logic.when.from_trigger)
        return Lin(coefs={(logic.TIME, 0): self.opts.ts if self.opts.ts is not None else 1.0})

    def _shifted(self, e: ast.Shifted, allow_signals: bool, target: "Target | None") -> Lin | None:
        """A signal at a shift of whole samples; a param has no time to shift."""
        name = e.name
        if name == TIME_NAME and name not in self.param_spans:
            self.error("E122", "the time term t cannot be shifted", e.span,
                       "help: t a second ago is t - 1 s")
            return None
        if name in self.param_spans or name in self.param_defs:
            self.used_params.add(name)
            self.error("E113", f"'{name}' is a param, not a signal: only a signal can be shifted", e.span,
                       f"help: write {name} without the shift, or shift a signal: df(-500 ms)")
            return None
        plain = self._ref(ast.Ref(name, span=e.span), allow_signals, target)
        lag = self._lag(e)
        if plain is None or lag is None:
            return None
        return Lin(coefs={(name, lag): 1.0})

    def _sum(self, e: ast.Sum, *, allow_signals: bool, target: "Target | None") -> Lin | None:
        """A long run of `+` / `-` (stlc.dsl.chains) as its left fold of BinOps lowers: operand by
        operand, left to right (the same floating-point sums), each partial sum checked at its
        own span (`steps`, where a BinOp's caret was); added in place, as the fold's copy of the
        partial sum at every `+` was quadratic."""
        acc = self._expr(e.args[0], allow_signals=allow_signals, target=target)
        if acc is not None:  # a copy of its own to add into (not acc.plus(Lin()): -0.0 + 0.0 is 0.0)
            acc = replace(acc, coefs=dict(acc.coefs), absolutes=list(acc.absolutes))
        for i, (op, arg) in enumerate(zip(e.ops, e.args[1:])):
            b = self._expr(arg, allow_signals=allow_signals, target=target)
            if acc is None or b is None:
                acc = None
                continue
            span = e.steps[i] if i < len(e.steps) else e.span
            if not self._sum_checks(op, acc, b, span, partial(_prefix_refs, e, i + 2)):
                acc = None
                continue
            if not acc.add_in_place(b.scaled(-1.0) if op == "-" else b) and i + 1 < len(e.ops):
                acc = self._finite(acc, span)  # the E107 of the partial sum that overflowed (the last: the caller's)
        return acc

    def _sum_checks(self, op: str, a: Lin, b: Lin, span: Span, names: Callable[[], list[str]]) -> bool:
        """The checks of a + b or a - b (E110, E105); False when the sum is refused."""
        if a.shape is not None and b.shape is not None and \
                shapes.size(a.shape) * shapes.size(b.shape) > shapes.MAX_LEAVES:
            # a + b distributes every piece of a over every piece of b: refuse before building it
            self.error("E110", f"this sum has more than {shapes.MAX_LEAVES} affine pieces", span,
                       "help: split it: a sum of several min/max/pwl terms multiplies their pieces")
            return False
        if a.dim and b.dim and a.dim != b.dim and a.constant and b.constant:
            given = [f"{r}={self.opts.params[r]}" for r in dict.fromkeys(names()) if r in self.opts.params]
            self.error("E105", f"cannot add a {a.dim} quantity and a {b.dim} quantity", span,
                       *([f"note: from --set {', '.join(given)}"] if given else []))
        return True

    def _binop(self, op: str, a: Lin, b: Lin, e: ast.BinOp) -> Lin | None:
        if op in "+-":
            if not self._sum_checks(op, a, b, e.span, lambda: refs(e)):
                return None
            return a.plus(b.scaled(-1.0) if op == "-" else b)
        if op == "*":
            if not a.constant and not b.constant:
                self.error("E110", "a product of two signals is not affine", e.span,
                           "help: multiply signals by constants only")
                return None
            if a.dim and b.dim:
                self.error("E105", "cannot multiply two quantities that both have units", e.span)
            k, other = (a, b) if a.constant else (b, a)
            out = other.scaled(k.const)
            out.dim = other.dim or k.dim
            if k.dim is not None and k.dim.startswith(PENDING) and not other.constant:
                return self._droop(k.dim[len(PENDING):], out, e)
            return out
        # division: only by a constant
        if not b.constant:
            self.error("E110", "division by a signal is not affine", e.right.span)
            return None
        if b.const == 0.0:
            self.error("E111", "division by zero", e.right.span)
            return None
        if a.dim and b.dim:
            self.error("E105", "cannot divide two quantities that both have units", e.span)
        out = a.scaled(1.0 / b.const)
        out.dim = a.dim or b.dim
        return out
