"""The scheduling level's policies as pure functions: which rows re-schedule, and which
schedule is in force at an instant when some re-schedules fail."""

from __future__ import annotations

from stlc.replay.conditions import parse_conditions
from stlc.replay.generate import DayModel, conditions_csv, events_csv, generate
from stlc.replay.policy import DAY_AHEAD, NO_SUPPORT, Policy, Tolerance, attempts, in_force, moved

WTGS = ("wtg1", "wtg2")


def _cond(winds: list[float], step: float = 10.0, online: list[int] | None = None):
    head = "time,wind_speed" + (",online.wtg2" if online else "")
    rows = [f"{i * step},{w}" + (f",{online[i]}" if online else "") for i, w in enumerate(winds)]
    return parse_conditions("\n".join([head, *rows]) + "\n", "c.csv", WTGS)


def test_period() -> None:
    c = _cond([10.0] * 13)  # 0..120 min
    a = attempts(Policy("p", every_min=30), c)
    assert [x.time for x in a] == [0, 30, 60, 90, 120]
    assert [x.reason for x in a] == ["start", "period", "period", "period", "period"]


def test_period_not_a_multiple_of_the_spacing() -> None:
    c = _cond([10.0] * 10, step=20.0)  # 0, 20, ..., 180
    assert [x.time for x in attempts(Policy("p", every_min=30), c)] == [0, 40, 80, 120, 160]


def test_drift_from_the_last_attempt() -> None:
    c = _cond([10.0, 10.4, 10.8, 11.2, 11.3, 9.0])
    a = attempts(Policy("d", tolerance=Tolerance(wind_speed=1.0)), c)
    # 10.8 is 0.8 from 10.0 (no), 11.2 is 1.2 (yes); then 9.0 is 2.2 from 11.2
    assert [x.row for x in a] == [0, 3, 5]
    assert a[1].reason == "drift (wind_speed 1.2 m/s)"


def test_both() -> None:
    c = _cond([10.0, 10.0, 12.0, 12.0, 12.0, 12.0, 12.0])
    a = attempts(Policy("b", every_min=40, tolerance=Tolerance(wind_speed=1.0)), c)
    assert [(x.row, x.reason) for x in a] == [(0, "start"), (2, "drift (wind_speed 2 m/s)"), (6, "period")]


def test_online_change_triggers_a_drift_policy() -> None:
    c = _cond([10.0] * 4, online=[1, 1, 0, 0])
    assert [x.row for x in attempts(Policy("d", tolerance=Tolerance(wind_speed=5.0)), c)] == [0, 2]
    assert [x.row for x in attempts(Policy("d", tolerance=Tolerance(wind_speed=5.0, online=False)), c)] == [0]
    assert moved(Tolerance(), c.states[2], c.states[0]) == ["online"]


def test_baselines() -> None:
    c = _cond([10.0, 14.0, 6.0])
    assert [x.row for x in attempts(DAY_AHEAD, c)] == [0]
    assert attempts(NO_SUPPORT, c) == ()


def test_a_failed_reschedule_keeps_the_previous_schedule() -> None:
    c = _cond([10.0] * 7)
    tried = attempts(Policy("p", every_min=20), c)  # 0, 20, 40, 60
    produced = [True, False, True, False]
    assert [in_force(tried, produced, t) for t in (0, 19, 20, 39, 40, 60, 65)] == [0, 0, 0, 0, 2, 2, 2]
    assert in_force(tried, [False, False, True, True], 30) is None  # nothing yet: no support
    assert in_force(tried, [False, False, True, True], 40) == 2


def test_generator_is_seeded() -> None:
    m = DayModel()
    a, b = generate(m), generate(m)
    assert conditions_csv(a, m) == conditions_csv(b, m) and events_csv(a, m) == events_csv(b, m)
    other = DayModel(seed=m.seed + 1)
    assert conditions_csv(generate(other), other) != conditions_csv(a, m)
    day = parse_conditions(conditions_csv(a, m), "g.csv", WTGS)
    assert len(day) == 144 and day.times[-1] == 23 * 60 + 50
    winds = [w for s in day.states for w in s.wind_speed]
    assert m.v_min <= min(winds) and max(winds) <= m.v_max
    assert sum(1 for s in day.states if not s.online[1]) == 12  # 13:00 to 15:00, wtg2 in maintenance
    assert len(a.event_times) == m.n_events
    assert m.step_range[0] - 1e-9 <= min(a.event_steps) and max(a.event_steps) <= m.step_range[1] + 1e-9
