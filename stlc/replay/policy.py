"""The scheduling level as a policy: when to re-schedule, as pure functions of the conditions.

A policy re-schedules at a row of conditions when a period has passed since its last attempt
(``every``, minutes), or when the conditions have moved by more than a tolerance since that
attempt (``tolerance``), or either (both given). Every policy computes a schedule at the day's
first row. The attempts do not depend on their outcomes: the reference of the drift is the last
attempt's conditions, which is the schedule in force's unless that attempt failed, and retrying
at conditions that just failed would fail again (docs/replay.md). Which schedule is in force at
an instant is then the latest attempt, at or before it, that produced a schedule
(`in_force`): a failed or timed-out re-schedule keeps the previous one.

The two baselines are policies too: `DAY_AHEAD` (one schedule, at the first row) and
`NO_SUPPORT` (no schedule: the WTGs never support).
"""

from __future__ import annotations

import bisect
import enum
from collections.abc import Sequence
from dataclasses import dataclass

from stlc.replay.conditions import Conditions, State

EPS_MIN = 1e-9  # minutes: float noise in a period's arithmetic


class Kind(enum.Enum):
    POLICY = "policy"
    DAY_AHEAD = "day-ahead"
    NONE = "no-support"


@dataclass(frozen=True)
class Tolerance:
    """How far the conditions may move before a drift policy re-schedules (None: not watched)."""

    wind_speed: float | None = None  # m/s, the largest change of any WTG's wind speed
    load: float | None = None  # MW
    dg_p: float | None = None  # MW
    online: bool = True  # a WTG going on- or offline re-schedules (the schedule's inputs change)


@dataclass(frozen=True)
class Policy:
    name: str
    every_min: float | None = None
    tolerance: Tolerance | None = None
    kind: Kind = Kind.POLICY

    @property
    def baseline(self) -> bool:
        return self.kind is not Kind.POLICY

    def describe(self) -> str:
        if self.kind is Kind.DAY_AHEAD:
            return "one schedule, at the first conditions"
        if self.kind is Kind.NONE:
            return "no support"
        parts = []
        if self.every_min is not None:
            parts.append(f"every {self.every_min:g} min")
        if self.tolerance is not None:
            t = self.tolerance
            moved = [f"{name} > {v:g} {unit}" for name, v, unit in
                     (("wind", t.wind_speed, "m/s"), ("load", t.load, "MW"), ("dg_p", t.dg_p, "MW")) if v is not None]
            if t.online:
                moved.append("WTGs online")
            parts.append("on drift (" + ", ".join(moved) + ")")
        return " or ".join(parts)


DAY_AHEAD = Policy("day-ahead", kind=Kind.DAY_AHEAD)
NO_SUPPORT = Policy("no-support", kind=Kind.NONE)


@dataclass(frozen=True)
class Attempt:
    """One re-schedule a policy asks for: at a row of conditions, and why."""

    row: int
    time: float  # minutes (the row's time)
    reason: str  # "start", "period", "drift (wind_speed 1.2 m/s)", or both joined by " + "


def _diff(a: float | None, b: float | None) -> float:
    return abs(a - b) if a is not None and b is not None else 0.0


def moved(tol: Tolerance, now: State, ref: State) -> list[str]:
    """The quantities that moved past `tol` from `ref` to `now`, each with its change."""
    out = []
    if tol.wind_speed is not None and now.wind_speed is not None and ref.wind_speed is not None:
        d = max(abs(x - y) for x, y in zip(now.wind_speed, ref.wind_speed))
        if d > tol.wind_speed:
            out.append(f"wind_speed {d:.3g} m/s")
    for name, limit in (("load", tol.load), ("dg_p", tol.dg_p)):
        d = _diff(getattr(now, name), getattr(ref, name))
        if limit is not None and d > limit:
            out.append(f"{name} {d:.3g} MW")
    if tol.online and now.online != ref.online:
        out.append("online")
    return out


def attempts(policy: Policy, conditions: Conditions) -> tuple[Attempt, ...]:
    """Every re-schedule `policy` asks for over the day, in time order."""
    if policy.kind is Kind.NONE or not len(conditions):
        return ()
    out = [Attempt(0, conditions.times[0], "start")]
    if policy.kind is Kind.DAY_AHEAD:
        return tuple(out)
    last = out[0]
    for i in range(1, len(conditions)):
        t = conditions.times[i]
        why = []
        if policy.every_min is not None and t >= last.time + policy.every_min - EPS_MIN:
            why.append("period")
        if policy.tolerance is not None:
            d = moved(policy.tolerance, conditions.states[i], conditions.states[last.row])
            if d:
                why.append(f"drift ({', '.join(d)})")
        if why:
            last = Attempt(i, t, " + ".join(why))
            out.append(last)
    return tuple(out)


def in_force(tried: Sequence[Attempt], produced: Sequence[bool], t: float) -> int | None:
    """The index in `tried` of the schedule in force at `t`: the latest attempt at or before `t`
    that produced a schedule (`produced[i]`); None when there is none yet."""
    k = bisect.bisect_right([a.time for a in tried], t + EPS_MIN)
    for i in range(k - 1, -1, -1):
        if produced[i]:
            return i
    return None
