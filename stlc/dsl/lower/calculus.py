"""integral[a, b](e) and mean[a, b](e) as trapezoid sums over the window's samples; rate(e) as the
exact derivative signals of stlc.logic.names."""

from __future__ import annotations

from stlc import logic
from stlc.dsl import ast
from stlc.dsl.lower.context import LowerContext, shown
from stlc.dsl.lower.refs import refs
from stlc.dsl.lower.values import Lin
from stlc.dsl.printer import format_number
from stlc.logic.names import rate_name

MAX_WINDOW = 100_000  # samples in one integral/mean window: one term each in the predicate


def window_sum(arg: Lin, lo: int, hi: int, ts: float) -> Lin:
    """The trapezoid rule over samples lo .. hi of an affine value (lags added to its own):
    ts * (e(lo)/2 + e(lo+1) + ... + e(hi-1) + e(hi)/2), exact for a signal linear between samples."""
    coefs: dict[tuple[str, int], float] = {}
    for j in range(lo, hi + 1):
        w = ts / 2 if j in (lo, hi) else ts
        for (name, lag), c in arg.coefs.items():
            key = (name, lag + j)
            coefs[key] = coefs.get(key, 0.0) + w * c
    return Lin(coefs, arg.const * ts * (hi - lo))


class CalculusLowering(LowerContext):
    def _window(self, e: ast.WindowOp, allow_signals: bool) -> Lin | None:
        arg = self._expr(e.arg, allow_signals=allow_signals, target=self._target_of(refs(e.arg)))
        if e.interval.hi is None:
            self.error("E103", f"{e.op} needs a bounded window", e.interval.span,
                       f"help: write {e.op}[a, b](e) with a < b, in seconds from each instant")
            return None
        a, b = self._time(e.interval.lo, "a window bound"), self._time(e.interval.hi, "a window bound")
        if arg is None or a is None or b is None:
            return None
        if not arg.affine:
            self.error("E110", f"the argument of {e.op} must be affine", e.arg.span)
            return None
        if b <= a:
            self.error("E103", f"the window [{format_number(a)} s, {format_number(b)} s] of {e.op} is empty: "
                       "its upper bound must exceed its lower bound", e.interval.span, *self._from_set(e.interval.lo, e.interval.hi))
            return None
        ts = self.opts.ts
        if ts is None:  # nothing to count in: checked, not converted
            return arg
        lo = self._steps(a, e.interval.lo.span, ts, *self._from_set(e.interval.lo))
        hi = self._steps(b, e.interval.hi.span, ts, *self._from_set(e.interval.hi), role="hi")
        if lo is None or hi is None:
            return None
        if hi <= lo:  # rounded onto one sample (`set rounding`)
            self.error("E103", f"the window of {e.op} is empty in samples of {shown(ts)} s", e.interval.span)
            return None
        if hi - lo > MAX_WINDOW:
            self.error("E103", f"the window of {e.op} spans {hi - lo} samples of {shown(ts)} s; at most {MAX_WINDOW}",
                       e.interval.span, "help: a window is one term per sample: use a coarser ts or a shorter window")
            return None
        out = window_sum(arg, lo, hi, ts)
        if e.op == "mean":
            out = out.scaled(1.0 / ((hi - lo) * ts))
            out.dim = arg.dim
        return out

    def _rate(self, e: ast.Call, arg_expr: ast.Expr, allow_signals: bool) -> Lin | None:
        arg = self._expr(arg_expr, allow_signals=allow_signals, target=self._target_of(refs(arg_expr)))
        if arg is None:
            return None
        if not arg.affine:
            self.error("E110", "the argument of rate must be affine", arg_expr.span,
                       "help: rate(e) differentiates sums of scaled signals; min, max and |e| have no rate here")
            return None
        stepping = sorted({name for (name, _), c in arg.coefs.items() if c != 0.0 and name in self.opts.feedthrough})
        if stepping:
            first = stepping[0]
            self.warn("W215", f"'{first}' steps when an input switches (a feed-through term): its rate here is the "
                      "right derivative, which does not see that step", e.span,
                      "help: to limit the step too, bound the difference over one sample: "
                      f"{first} - {first}(-{shown(self.opts.ts) + ' s' if self.opts.ts else 'ts'})")
        coefs: dict[tuple[str, int], float] = {}
        const = 0.0
        for (name, lag), c in arg.coefs.items():
            if name == logic.TIME:  # c * k samples is c / ts per second: d/dt of t is 1
                const += c / (self.opts.ts or 1.0)
                continue
            key = (rate_name(name), lag)
            coefs[key] = coefs.get(key, 0.0) + c
        return Lin(coefs, const)  # a constant has no rate
