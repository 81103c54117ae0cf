"""The judged span of a requirement: how far past the schedule's horizon it is evaluated.

docs/semantics.md, "Beyond the horizon", is the definition. A requirement is judged on the
samples 0 .. E, where E is the later of the trace's own end (the schedule's horizon T for a
prediction, the last sample of a recording) and the requirement's *reach*: the furthest
sample its windows look at from k = 0. An operator written without an interval ranges to
the end of that span (so it counts its lower bound only here: it stretches to E, whatever E
is); a bounded window at k = 0, and every window nested in it, then lies inside 0 .. E and
is never cut.

For a spec whose windows fit in the horizon E = T: it is judged exactly as before.
"""

from __future__ import annotations

from stlc.logic.formula import (
    Always,
    And,
    Const,
    Eventually,
    Formula,
    Historically,
    Input,
    Once,
    Or,
    Pattern,
    Pred,
    Release,
    Since,
    Trigger,
    Until,
    When,
)
from stlc.logic.transform import fold_bottom_up


def reach(phi: Formula) -> int:
    """Future samples phi looks at beyond k, an operator without an interval counting its
    lower bound (the `horizon` of stlc.logic.formula with hi = lo for those)."""
    return fold_bottom_up(phi, _node)


def _node(f: Formula, inner: tuple[int, ...]) -> int:
    match f:
        case Pred(lags=lags):
            return max((0, *lags))
        case Const():
            return 0
        case And() | Or():
            return max(inner, default=0)
        case Always(lo, hi, _) | Eventually(lo, hi, _) | Until(lo, hi, _, _) | Release(lo, hi, _, _):
            return (lo if hi is None else hi) + max(inner)
        case Historically() | Once() | Since() | Trigger():
            return max(inner)
        case When():  # the trigger is searched for to the end of the span, as by an unbounded operator
            return max(inner)
        case Input(lag=lag):
            return max(0, lag)
        case Pattern():  # a rule on the whole schedule: it reads no future beyond it
            return 0
    raise TypeError(f"not a formula: {f!r}")


# The furthest a prediction is judged (steps from 0): as far as a schedule may be long
# (stlc.plant.load.MAX_STEPS). Every step of the span is simulated and bounded for every
# predicate; a span of 950,000 steps took 77 s and 830 MB before the solver started.
MAX_PREDICTED_REACH = 100_000


def judged_end(phi: Formula, end: int) -> int:
    """The last sample requirement phi is judged on, for a trace that ends at `end`."""
    return max(end, reach(phi))
