"""The compile report at 80 columns: strips never cut, names never cut, the nadir has its unit."""

from __future__ import annotations

import dataclasses

import pytest
from rich.console import Console

from stlc.report.compile import STRIP_WIDTH, render, strip_width
from stlc.schedule import Schedule


def schedule(inputs: dict[str, list[int]], ts: float = 0.02) -> Schedule:
    steps = len(next(iter(inputs.values())))
    return Schedule(status="optimal", objective=1.0, effort=1, startups=1, ts=ts, horizon=steps * ts,
                    inputs=inputs, signals={"df": [0.0, -0.4952, -0.1]}, robustness={"nadir": 0.0048},
                    solver={"name": "highs", "time_s": 0.1, "gap": 0.0}, model={"variables": 1, "binaries": 1, "constraints": 1},
                    spec={"path": "specs/paper.stl", "params": {}}, plant={"path": "plants/microgrid.toml", "overrides": {}},
                    margins={"nadir": 0.0})


def text(s: Schedule, width: int = 80, **kw) -> str:
    console = Console(width=width, record=True, file=open("/dev/null", "w"), color_system=None)
    console.print(render(s, width=width, **kw))
    return console.export_text()


@pytest.mark.parametrize("inputs", [
    {"wtg1.on": [0] * 21 + [1] * 158 + [0] * 21, "a_very_long_unit_name.on": [0] * 33 + [1] * 134 + [0] * 33},
    {f"wtg{i}.on": [(k // (3 + i)) % 2 for k in range(200)] for i in range(1, 4)},
])
def test_nothing_is_cut_at_80_columns(inputs):
    s = schedule(inputs)
    out = text(s)
    assert "…" not in out
    assert max(len(line) for line in out.splitlines()) <= 80
    for name in inputs:
        assert name in out
    from stlc.report.compile import strip
    for seq in inputs.values():
        assert strip(seq, strip_width(s, 80)) in out


def test_strip_is_full_width_when_there_is_room():
    s = schedule({"wtg1.on": [1] * 100 + [0] * 100})
    assert strip_width(s, 120) == STRIP_WIDTH
    assert strip_width(s, 80) <= STRIP_WIDTH


def test_nadir_has_its_unit():
    s = schedule({"wtg1.on": [1, 0]})
    assert "df = -0.4952 Hz at t = 0.02 s" in text(s, units={"df": "Hz"})
    assert "df = -0.4952 at" in text(dataclasses.replace(s), units={})


def test_sets_are_shown_as_typed_and_titles_do_not_wrap():
    s = dataclasses.replace(schedule({"wtg1.on": [1, 0]}),
                            plant={"path": "plants/microgrid.toml", "overrides": {"schedule.ts": "0.05"}},
                            spec={"path": "specs/paper.stl", "params": {"eps": "-0.015"}})
    out = text(s)
    assert "(--set schedule.ts=0.05)" in out and "(--set eps=-0.015)" in out and "{" not in out
    assert "robustness (monitor, predicted)" in out


def test_tie_break_row_only_when_there_was_one():
    s = schedule({"wtg1.on": [0, 1]})
    assert "tie-break" not in text(s)
    tb = dataclasses.replace(s, mode="max-robustness",
                             solver={**s.solver, "tie_break": {"status": "timeout", "cost": 304.0, "time_s": 20.0}})
    out = text(tb)
    assert "tie-break" in out and "timeout, cost 304 in 20.00 s" in out
