"""The operating day's conditions (a CSV of time-stamped operating status) and its contingency
events (a CSV, or ``[[event]]`` tables in the day file), read and checked before any work.

Conditions columns (docs/replay.md): ``time`` (``HH:MM[:SS]`` or minutes), then any of
``wind_speed`` (m/s, every WTG) or ``wind_speed.NAME`` (one WTG, by its name in the plant),
``load`` (MW, the load before any step) or ``dg_p`` (MW, the DG's dispatch), and
``online.NAME`` (0/1 or true/false). A row holds from its time until the next row's (the last
one until the day's end): the scheduling level sees the latest measurement.

Events columns: ``time``, ``load_step`` (MW, > 0) and an optional ``name``.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

from stlc.numtext import number
from stlc.plant.schema import did_you_mean
from stlc.replay.csvtable import Cell, CsvTable, read_csv
from stlc.replay.errors import ReplayError
from stlc.replay.times import clock, parse_time


@dataclass(frozen=True)
class State:
    """The operating status at an instant; None leaves a quantity as the plant file has it."""

    wind_speed: tuple[float, ...] | None = None  # m/s, one per WTG in the plant's order
    load: float | None = None  # MW, before any step
    dg_p: float | None = None  # MW, the DG's dispatch
    online: tuple[bool, ...] | None = None  # one per WTG

    def key(self) -> str:
        """A stable text of the state: equal states, equal keys (what a compile is cached by)."""
        parts = [f"w={','.join(repr(float(v)) for v in self.wind_speed)}" if self.wind_speed is not None else "w=-",
                 f"l={self.load!r}", f"d={self.dg_p!r}",
                 f"o={''.join('1' if x else '0' for x in self.online)}" if self.online is not None else "o=-"]
        return ";".join(parts)


@dataclass(frozen=True)
class Conditions:
    path: str
    wtgs: tuple[str, ...]  # the plant's WTG names, in its order
    times: tuple[float, ...]  # minutes, strictly increasing
    states: tuple[State, ...]
    lines: tuple[int, ...]  # the CSV line of each row
    columns: tuple[str, ...]  # the columns the file gives, in its order

    def index_at(self, t: float) -> int:
        """The row in force at `t` (the latest at or before it)."""
        return max(0, bisect.bisect_right(self.times, t + 1e-9) - 1)

    def __len__(self) -> int:
        return len(self.times)


@dataclass(frozen=True)
class Origin:
    """Where a value was written: a CSV cell (line, column, the line's text) or a TOML key path."""

    path: str
    key: str = ""
    line: int = 0
    col: int = 0
    text: str | None = None

    def error(self, message: str) -> ReplayError:
        return ReplayError(message, path=self.path, key=self.key, line=self.line, col=self.col, text=self.text)


@dataclass(frozen=True)
class Event:
    time: float  # minutes
    load_step: float  # MW
    name: str
    origin: Origin  # where its time was written (for an error about it)


QUANTITIES = ("wind_speed", "load", "dg_p", "online")


def _number(table: CsvTable, cell: Cell, what: str, *, nonneg: bool = False, positive: bool = False) -> float:
    try:
        x = number(cell.text)
    except ValueError:
        raise table.error(cell, f"{what}: expected a number, got {cell.text!r}") from None
    if not math.isfinite(x):
        raise table.error(cell, f"{what}: expected a finite number, got {cell.text!r}")
    if positive and not x > 0:
        raise table.error(cell, f"{what}: must be positive, got {cell.text}")
    if nonneg and x < 0:
        raise table.error(cell, f"{what}: must not be negative, got {cell.text}")
    return x


def _flag(table: CsvTable, cell: Cell, what: str) -> bool:
    t = cell.text.lower()
    if t in ("1", "true", "yes", "on"):
        return True
    if t in ("0", "false", "no", "off"):
        return False
    raise table.error(cell, f"{what}: expected 0/1 or true/false, got {cell.text!r}")


def _times(table: CsvTable, col: int, *, strict: bool) -> list[float]:
    out: list[float] = []
    prev: tuple[float, Cell] | None = None
    for row in table.rows:
        cell = row[col]
        t = parse_time(cell.text)
        if t is None:
            raise table.error(cell, f"time: expected HH:MM, HH:MM:SS or a number of minutes, got {cell.text!r}")
        if t < 0:
            raise table.error(cell, f"time: must not be negative, got {cell.text}")
        if prev is not None and (t <= prev[0] if strict else t < prev[0]):
            order = "after" if strict else "at or after"
            raise table.error(cell, f"time {clock(t)} is not {order} the previous row's {clock(prev[0])} "
                                    f"(line {prev[1].line}); rows must be in time order")
        prev = (t, cell)
        out.append(t)
    return out


def _header(table: CsvTable, known: list[str]) -> dict[str, int]:
    cols: dict[str, int] = {}
    for j, cell in enumerate(table.header):
        name = cell.text
        if name in cols:
            raise table.error(cell, f"column {name!r} given twice")
        if name not in known:
            raise table.error(cell, f"unknown column {name!r}{did_you_mean(name, known)} "
                                    f"(expected {', '.join(known)})")
        cols[name] = j
    if "time" not in cols:
        raise table.error(table.header[0], "the header has no 'time' column")
    return cols


def condition_columns(wtgs: tuple[str, ...]) -> list[str]:
    return ["time", "wind_speed", *[f"wind_speed.{w}" for w in wtgs], "load", "dg_p", *[f"online.{w}" for w in wtgs]]


def parse_conditions(text: str, path: str, wtgs: tuple[str, ...]) -> Conditions:
    """The conditions CSV, checked: known columns, numbers where numbers go, times in order."""
    table = read_csv(text, path)
    cols = _header(table, condition_columns(wtgs))
    if not table.rows:
        raise ReplayError("no rows: the day needs at least one row of conditions", path=path)
    per_wind = [w for w in wtgs if f"wind_speed.{w}" in cols]
    if "wind_speed" in cols and per_wind:
        cell = table.header[cols[f"wind_speed.{per_wind[0]}"]]
        raise table.error(cell, "give 'wind_speed' (every WTG) or 'wind_speed.NAME' columns, not both")
    if per_wind and len(per_wind) != len(wtgs):
        missing = [w for w in wtgs if w not in per_wind]
        cell = table.header[cols[f"wind_speed.{per_wind[0]}"]]
        raise table.error(cell, f"per-WTG wind speeds need a column for every WTG (missing: "
                                f"{', '.join('wind_speed.' + w for w in missing)})")
    if "load" in cols and "dg_p" in cols:
        raise table.error(table.header[cols["dg_p"]], "give 'load' or 'dg_p', not both (with the wind, one sets the "
                                                      "other)")
    times = _times(table, cols["time"], strict=True)
    states = []
    for row in table.rows:
        wind: tuple[float, ...] | None = None
        if "wind_speed" in cols:
            wind = (_number(table, row[cols["wind_speed"]], "wind_speed", nonneg=True),) * len(wtgs)
        elif per_wind:
            wind = tuple(_number(table, row[cols[f"wind_speed.{w}"]], f"wind_speed.{w}", nonneg=True) for w in wtgs)
        load = _number(table, row[cols["load"]], "load", nonneg=True) if "load" in cols else None
        dg_p = _number(table, row[cols["dg_p"]], "dg_p", nonneg=True) if "dg_p" in cols else None
        online = None
        if any(f"online.{w}" in cols for w in wtgs):
            online = tuple(_flag(table, row[cols[f"online.{w}"]], f"online.{w}") if f"online.{w}" in cols else True
                           for w in wtgs)
            if not any(online):
                raise table.error(row[cols[f"online.{wtgs[0]}"]] if f"online.{wtgs[0]}" in cols else row[0],
                                  "every WTG is offline in this row; a microgrid needs at least one online")
        states.append(State(wind, load, dg_p, online))
    return Conditions(path, wtgs, tuple(times), tuple(states), tuple(r[0].line for r in table.rows),
                      tuple(c.text for c in table.header))


def parse_events(text: str, path: str) -> list[Event]:
    """The events CSV (time, load_step, optional name), in time order."""
    table = read_csv(text, path)
    cols = _header(table, ["time", "load_step", "name"])
    if "load_step" not in cols:
        raise table.error(table.header[0], "the header has no 'load_step' column (MW)")
    times = _times(table, cols["time"], strict=False)
    out = []
    for i, (row, t) in enumerate(zip(table.rows, times)):
        step = _number(table, row[cols["load_step"]], "load_step", positive=True)
        name = row[cols["name"]].text if "name" in cols and row[cols["name"]].text else f"E{i + 1}"
        cell = row[cols["time"]]
        out.append(Event(t, step, name, Origin(path, line=cell.line, col=cell.col, text=table.line_text(cell.line))))
    return out


def check_events_in_day(events: list[Event], start: float, end: float) -> None:
    """ReplayError at the event's time for an event before the day's first conditions or after its end."""
    for ev in events:
        if not start - 1e-9 <= ev.time <= end + 1e-9:
            raise ev.origin.error(f"event {ev.name} at {clock(ev.time)} is outside the day ({clock(start)} to "
                                  f"{clock(end)}: from the first row of conditions to the day's end)")


def check_event_sizes(events: list[Event], dg_base: float) -> None:
    """ReplayError at the event for a load step the models cannot compute with (as the plant's
    own contingency.load_step is checked, stlc.plant.ranges): 1e300 MW made every policy's
    row of that event an error, found only once the day ran."""
    from stlc.plant.ranges import HIGHEST, LOWEST

    for ev in events:
        pu = ev.load_step / dg_base
        if not LOWEST <= pu <= HIGHEST:
            raise ev.origin.error(f"event {ev.name}: a load step of {ev.load_step:g} MW is {pu:.3g} pu of the DG "
                                  f"base ({dg_base:g} MVA), too large to compute with (stlc needs magnitudes from "
                                  f"{LOWEST:g} to {HIGHEST:g})")
