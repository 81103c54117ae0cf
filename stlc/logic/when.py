"""The time term inside a `when` body counts from the trigger (docs/semantics.md, "Event triggers").

The body of `when c: b` is read at the trigger tau; a predicate of b that reads the time term
(``TIME``: the sample index k) reads k - tau there, so `t` in the spec language is seconds
since the trigger. That is b with each such predicate's constant moved by -c_t * tau, which
compiler and monitor both evaluate at tau. A nested `when` counts from its own trigger, so the
walk stops at it.
"""

from __future__ import annotations

from stlc.logic.formula import TIME, Formula, Pred, When
from stlc.logic.transform import map_bottom_up


def from_trigger(body: Formula, tau: int) -> Formula:
    """body with the time term counted from sample tau (body itself when it reads no time)."""
    if tau == 0:
        return body

    def shifted(f: Formula) -> Formula:
        if isinstance(f, Pred):
            ct = sum(c for s, c in f.terms if s == TIME)
            if ct:
                return Pred(f.terms, f.const - ct * tau, f.lags, span=f.span)
        return f

    return map_bottom_up(body, shifted, into=lambda f: not isinstance(f, When))
