"""`when c: body`: the event's condition and its body, where t counts from the trigger."""

from __future__ import annotations

from stlc import logic
from stlc.dsl import ast
from stlc.dsl.lower.context import LowerContext


def _find_when(f: ast.Formula) -> ast.When | None:
    """The first `when` in f (pre-order), if any."""
    stack = [f]
    while stack:
        g = stack.pop()
        match g:
            case ast.When():
                return g
            case ast.Not(arg) | ast.Temporal(_, _, arg) | ast.Edge(_, arg):
                stack.append(arg)
            case ast.Binary(_, left, right) | ast.TemporalBinary(_, _, left, right):
                stack.extend((right, left))
            case ast.Chain(_, args):
                stack.extend(reversed(args))
    return None


class WhenLowering(LowerContext):
    def _when(self, f: ast.When, cond: ast.Formula, body: ast.Formula, unsupported: bool, *,
              unbounded_above: bool) -> logic.Formula | None:
        """`when c: body`; an event inside the event's own condition is refused (E130)."""
        inner = _find_when(cond)
        if inner is not None:
            self.error("E130", "a 'when' inside the condition of a 'when': the trigger must be a condition on "
                       "signals, not an obligation", inner.span,
                       "help: write the condition without 'when', or split the requirement")
        if self._under_window:
            self.warn("W230", "'when' inside a temporal operator re-arms at every step of the window: at each step "
                      "the first trigger from that step on counts", f.span,
                      "note: a requirement 'when c: ...' at the top level is judged at the first trigger")
        c = self._formula(cond, unbounded_above=unbounded_above) if inner is None else None
        outer, self._in_when_body = self._in_when_body, True
        try:
            b = self._formula(body, unbounded_above=unbounded_above)
        finally:
            self._in_when_body = outer
        if c is None or b is None:
            return None
        return logic.When(c, b, supported=not unsupported, span=f.span)
