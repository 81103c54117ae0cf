"""The policies side by side (pure): compliance, worst robustness, re-schedules, solve time.

Compliance counts the events at which every requirement holds on the nonlinear trace; an event
that could not be simulated counts as not compliant (and is reported). The solve time of a
policy is the sum over its attempts (build and solve), each counted in full even where another
policy shares that compile, so it is what the policy would cost alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from stlc.replay.run import FRESH, Replay


@dataclass(frozen=True)
class PolicySummary:
    policy: str
    kind: str
    describe: str
    events: int
    compliant: int
    worst: float | None  # the lowest robustness over every event and requirement
    reschedules: int  # attempts
    failed: int  # attempts that produced no schedule (the previous one stayed)
    solve_s: float
    mean_age_min: float | None  # the mean age of the schedule in force at the events

    @property
    def rate(self) -> float | None:
        return self.compliant / self.events if self.events else None

    def as_dict(self) -> dict[str, Any]:
        return {**self.__dict__, "rate": self.rate}


def summarize(rep: Replay, event_rows: list[dict[str, Any]]) -> list[PolicySummary]:
    out = []
    labels = [(p.name, p.kind.value, p.describe()) for p in rep.inputs.policies]
    labels.append((FRESH, FRESH, "a schedule computed at each event's conditions (the reference)"))
    for name, kind, text in labels:
        rows = [r for r in event_rows if r["policy"] == name]
        worsts = [r["worst"] for r in rows if r["worst"] is not None]
        ages = [r["schedule_age_min"] for r in rows if r["schedule_age_min"] is not None]
        if name == FRESH:
            keys = list(dict.fromkeys(rep.plan.event_keys))
        else:
            keys = list(rep.plan.attempt_keys[name])
        comp = [rep.compiles[k] for k in keys]
        out.append(PolicySummary(
            name, kind, text, len(rows), sum(1 for r in rows if r["holds"] is True),
            min(worsts) if worsts else None, len(comp), sum(1 for c in comp if not c.produced),
            sum(c.build_s + c.solve_s for c in comp), sum(ages) / len(ages) if ages else None))
    return out
