"""Replay an operating day: check every input, plan each policy's re-schedules, run the
re-schedules and the events as tasks on a Dask cluster, and gather the results.

    prepare(DAY.toml) -> Inputs          every check, before any work (exit 2 on bad input)
    plan(inputs) -> Plan                 each policy's attempts; the distinct compiles (pure)
    run_replay(inputs) -> Replay         compiles, then each event once the schedules it needs are known

A compile is keyed by its state (`State.key`): policies that re-schedule at the same row, and
the fresh compile an event asks for at that row, share one task. An event is submitted as soon
as every compile it depends on (each policy's attempts up to the event, and the fresh one) is
back, so compiles and events overlap on the workers.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stlc.errors import StlcError
from stlc.replay.conditions import (
    Conditions,
    Event,
    State,
    check_event_sizes,
    check_events_in_day,
    parse_conditions,
    parse_events,
)
from stlc.replay.day import DayFile, load_day, overrides
from stlc.replay.errors import ReplayError
from stlc.replay.policy import Attempt, Policy, attempts, in_force
from stlc.replay.tasks import NO_SCHEDULE, EventResult, Rescheduled, Shared, evaluate_event, reschedule, wtg_names

FRESH = "fresh"  # the label of the schedule computed at the event's own conditions


def _pipeline() -> Any:
    """`stlc.pipeline`, and the plant's operating points, which every replay task goes through
    (issues 12 and 14); a build without them says so instead of failing in a worker."""
    import importlib

    try:
        importlib.import_module("stlc.plant.operating_point")
        return importlib.import_module("stlc.pipeline")
    except ImportError as exc:
        missing = StlcError(f"error: stlc replay needs the pipeline package and the plant's operating points "
                            f"(stlc.pipeline, stlc.plant.operating_point), which this build does not have ({exc})")
        missing.exit_code = 3  # not the user's input: the build
        raise missing from None


@dataclass(frozen=True)
class Inputs:
    day: DayFile
    spec: Any  # stlc.pipeline.Spec
    plant: Any  # stlc.pipeline.Plant (the day's [set] applied)
    conditions: Conditions
    events: tuple[Event, ...]
    start: float  # minutes
    end: float

    @property
    def policies(self) -> tuple[Policy, ...]:
        return self.day.all_policies

    @property
    def requirements(self) -> tuple[str, ...]:
        return tuple(self.spec.requirements)

    @property
    def worst_case(self) -> float:
        return float(self.plant.linear.data.microgrid.load_step)


def _read(path: str, what: str, where: str) -> str:
    try:
        return Path(path).read_bytes().decode("utf-8-sig")
    except OSError as exc:
        raise ReplayError(f"cannot read the {what} {path}: {exc.strerror or exc}", path=where,
                          key="conditions" if what == "conditions" else "events") from None
    except UnicodeDecodeError as exc:
        raise ReplayError(f"not UTF-8 text (byte {exc.start})", path=path) from None


def day_end(conditions: Conditions, given: float | None) -> float:
    """The day's end: as given, else the last row's time plus the spacing before it (the last
    row holds as long as the one before it did), or that time itself for a single row."""
    if given is not None:
        return given
    t = conditions.times
    return t[-1] + (t[-1] - t[-2] if len(t) > 1 else 0.0)


def prepare(path: str | os.PathLike[str]) -> Inputs:
    """Read and check the day file and everything it names; nothing runs yet."""
    from stlc.errors import PlantError

    pipeline = _pipeline()

    day = load_day(path)
    plant = pipeline.load_plant(day.plant, day.plant_keys)
    lp = plant.linear
    if lp.data is None or lp.data.microgrid is None:
        raise PlantError('a replay needs a kind = "microgrid" plant (the nonlinear model replays each event)',
                         path=lp.path, key="kind")
    pipeline.check_compilable(plant, "nonlinear")
    spec = pipeline.load_spec(day.spec, plant, params=day.params)
    conditions = parse_conditions(_read(day.conditions, "conditions", day.path), day.conditions, wtg_names(plant))
    events = tuple(parse_events(_read(day.events_file, "events", day.path), day.events_file)
                   if day.events_file is not None else day.events)
    start, end = conditions.times[0], day_end(conditions, day.end)
    if end < conditions.times[-1]:
        raise ReplayError(f"the day ends before its last row of conditions (line {conditions.lines[-1]})",
                          path=day.path, key="end")
    check_events_in_day(list(events), start, end)
    check_event_sizes(list(events), lp.data.microgrid.dg.base)
    return Inputs(day, spec, plant, conditions, events, start, end)


def untriggered(plant: Any) -> Any:
    """The day's plant without its [trigger] (see `stlc.replay.tasks.evaluate_event`)."""
    from dataclasses import replace

    from stlc.pipeline import Plant
    from stlc.plant.assemble import assemble

    lp = plant.linear
    if lp.data.trigger is None:
        return plant
    return Plant(assemble(replace(lp.data, trigger=None), path=lp.path, sha256=lp.sha256), plant.overrides,
                 on_disk=plant.on_disk)


@dataclass(frozen=True)
class Plan:
    attempts: dict[str, tuple[Attempt, ...]]  # policy name -> its attempts
    states: dict[str, State]  # compile key -> the state it compiles at
    attempt_keys: dict[str, tuple[str, ...]]  # policy name -> the key of each attempt
    event_rows: tuple[int, ...]  # the row of conditions in force at each event
    event_keys: tuple[str, ...]  # the fresh compile of each event
    # compile key -> the compile whose schedule in force it is warm-started from (None: the first)
    previous: dict[str, str | None] = field(default_factory=dict)

    @property
    def compiles(self) -> int:
        return len(self.states)


def plan(inputs: Inputs) -> Plan:
    cond = inputs.conditions
    states: dict[str, State] = {}
    tried: dict[str, tuple[Attempt, ...]] = {}
    keys: dict[str, tuple[str, ...]] = {}
    for p in inputs.policies:
        tried[p.name] = attempts(p, cond)
        ks = []
        for a in tried[p.name]:
            s = cond.states[a.row]
            states.setdefault(s.key(), s)
            ks.append(s.key())
        keys[p.name] = tuple(ks)
    rows = tuple(cond.index_at(e.time) for e in inputs.events)
    ev_keys = []
    for r in rows:
        s = cond.states[r]
        states.setdefault(s.key(), s)
        ev_keys.append(s.key())
    return Plan(tried, states, keys, rows, tuple(ev_keys), warm_chain(inputs, tried, keys, rows, tuple(ev_keys)))


def warm_chain(inputs: Inputs, tried: dict[str, tuple[Attempt, ...]], keys: dict[str, tuple[str, ...]],
               rows: tuple[int, ...], ev_keys: tuple[str, ...]) -> dict[str, str | None]:
    """Which compile each one is warm-started from: the schedule in force when it is asked for.

    A compile is keyed by its state and shared by every policy that asks for it, so it takes the
    chain of the first policy that asks (in time order; at one time, in the day's policy order):
    that policy's previous attempt (whose result, or the schedule it kept, is then in force).
    A fresh compile no policy asked for follows the day's first policy: its latest attempt at or
    before the event. The day's first compile has none. Every key's predecessor comes earlier in
    time, so the chain has no cycle and a compile waits only for the ones before it."""
    order = sorted(((a.time, pi, j, name) for pi, name in enumerate(tried) for j, a in enumerate(tried[name])))
    prev: dict[str, str | None] = {}
    for _, _, j, name in order:
        k = keys[name][j]
        if k in prev:
            continue
        before = keys[name][j - 1] if j > 0 else None
        prev[k] = prev[before] if before == k else before
    lead = next(iter(tried), None)
    for ev, k in zip(inputs.events, ev_keys):
        if k in prev:
            continue
        if lead is None:
            prev[k] = None
            continue
        earlier = [kk for a, kk in zip(tried[lead], keys[lead]) if a.time <= ev.time + 1e-9]
        prev[k] = earlier[-1] if earlier else None
    return prev


def needed(plan_: Plan, event: Event, index: int) -> set[str]:
    """The compiles an event waits for: each policy's attempts up to it, and its fresh one."""
    out = {plan_.event_keys[index]}
    for name, tried in plan_.attempts.items():
        out.update(k for a, k in zip(tried, plan_.attempt_keys[name]) if a.time <= event.time + 1e-9)
    return out


def schedules_for(plan_: Plan, event: Event, index: int, done: dict[str, Rescheduled]
                  ) -> list[tuple[str, dict[str, tuple[int, ...]] | None]]:
    """(label, schedule in force) for each policy at the event, then the fresh schedule."""
    out: list[tuple[str, dict[str, tuple[int, ...]] | None]] = []
    for name, every in plan_.attempts.items():
        tried = [a for a in every if a.time <= event.time + 1e-9]  # the later ones may not be back yet
        keys = plan_.attempt_keys[name][: len(tried)]
        i = in_force(tried, [done[k].produced for k in keys], event.time)
        out.append((name, None if i is None else done[keys[i]].inputs))
    out.append((FRESH, done[plan_.event_keys[index]].inputs))
    return out


@dataclass(frozen=True)
class Progress:
    compiles_done: int
    compiles: int
    events_done: int
    events: int
    elapsed_s: float


@dataclass(frozen=True)
class Replay:
    inputs: Inputs
    plan: Plan
    compiles: dict[str, Rescheduled]
    events: tuple[EventResult, ...]
    wall_s: float
    workers: int


def run_replay(inputs: Inputs, *, workers: int | None = None, scheduler: str | None = None,
               on_progress: Callable[[Progress], None] | None = None,
               on_start: Callable[[int], None] | None = None) -> Replay:
    from distributed import as_completed

    from stlc.executor import cluster, worker_count

    pl = plan(inputs)
    shared = Shared(inputs.spec, inputs.plant, inputs.day.compile, untriggered(inputs.plant))
    with cluster(workers, scheduler) as client:
        n = worker_count(client, workers)
        if on_start is not None:
            on_start(n)
        t0 = time.perf_counter()
        client.run(warm_up)
        sh = client.scatter(shared, broadcast=True)
        kind: dict[Any, tuple[str, Any]] = {}
        futures = []
        submitted: dict[str, Any] = {}
        warm = inputs.day.compile.warm_start
        for key in pl.previous:  # each after the compile it is warm-started from
            before = pl.previous[key]
            f = client.submit(reschedule, sh, key, pl.states[key], submitted[before] if warm and before else None,
                              pure=False)
            submitted[key] = f
            kind[f] = ("compile", key)
            futures.append(f)
        submitted.clear()  # the scheduler keeps what a waiting compile needs
        done: dict[str, Rescheduled] = {}
        results: dict[int, EventResult] = {}
        waiting = {i: needed(pl, e, i) for i, e in enumerate(inputs.events)}

        def report() -> None:
            if on_progress is not None:
                on_progress(Progress(len(done), pl.compiles, len(results), len(inputs.events),
                                     time.perf_counter() - t0))

        report()
        stream = as_completed(futures)  # type: ignore[no-untyped-call]
        try:
            for fut in stream:
                what, ref = kind.pop(fut)
                value = fut.result()
                fut.release()
                if what == "compile":
                    done[ref] = value
                    for i in sorted(waiting):
                        if waiting[i] <= done.keys():
                            waiting.pop(i)
                            ev = inputs.events[i]
                            state = inputs.conditions.states[pl.event_rows[i]]
                            f = client.submit(evaluate_event, sh, i, ev, state, schedules_for(pl, ev, i, done),
                                              pure=False)
                            kind[f] = ("event", i)
                            stream.add(f)  # type: ignore[no-untyped-call]
                else:
                    results[ref] = value
                report()
        except BaseException:
            client.cancel(list(kind))
            raise
        wall = time.perf_counter() - t0
    return Replay(inputs, pl, done, tuple(results[i] for i in range(len(inputs.events))), wall, n)


def warm_up() -> None:
    """What a task needs imported, imported on each worker before its first task."""
    import stlc.pipeline.jobs
    import stlc.plant
    import stlc.simulate.microgrid  # noqa: F401


__all__ = ["FRESH", "NO_SCHEDULE", "Inputs", "Plan", "Progress", "Replay", "overrides", "plan", "prepare",
           "run_replay"]
