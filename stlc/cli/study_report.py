"""The HTML reports of the two studies: `stlc sweep show --report` (many operating points) and
`stlc replay --report` (an operating day's policies and events), as `stlc.report.document.Report`s.

A study's requirement table holds, per column, the worst robustness over its points or events
(docs/report.md): a sweep's columns are the models (AFR, nonlinear), a day's are its policies, the
two baselines and the fresh schedule. The points or the events themselves are a table of their
own, every number rounded with its exact value in a title attribute and a data attribute.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from stlc.cli.report import _base, _spec_notes, write_report

MAX_TABLE_ROWS = 500  # rows of a points or events table; the rest are counted


def _exact(x: Any) -> str:
    from stlc.report.html_text import exact

    if x is None:
        return ""
    return exact(float(x)) if isinstance(x, (int, float)) and not isinstance(x, bool) else str(x)


def _shown(x: Any, digits: int = 4, *, sign: bool = False) -> str:
    from stlc.report.html_text import rounded

    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        return rounded(float(x), digits, sign=sign)
    return str(x)


def _finite(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(float(x))


def _verdict(x: Any) -> str:
    from stlc.report.document import FAILS, HOLDS, INCONCLUSIVE

    if not _finite(x):
        return INCONCLUSIVE
    return HOLDS if float(x) >= 0 else FAILS


def _rob_cell(x: Any, **data: str) -> Any:
    from stlc.report.document import Cell

    return Cell(_shown(x, sign=True), _exact(x), _verdict(x), True, {**data, "robustness": _exact(x)})


def _spec_rows(spec_path: str, plant_path: str, plant_keys: dict[str, Any], params: dict[str, Any],
               names: Sequence[str], results: dict[str, dict[str, Any]]) -> tuple[tuple[Any, ...], str, tuple[Any, ...]]:
    """(requirement rows, the spec's text, its notes): from the spec and plant as the study read them;
    when they can no longer be loaded, the rows carry the names alone."""
    from stlc.errors import StlcError
    from stlc.report.document import RequirementRow, requirement_rows

    try:
        from stlc import pipeline

        plant = pipeline.load_plant(plant_path, {k: v for k, v in plant_keys.items()})
        spec = pipeline.load_spec(spec_path, plant, params={k: v for k, v in params.items()})
        text, notes = _spec_notes(spec_path, plant.linear, {k: str(v) for k, v in params.items()})
        return requirement_rows(spec.core, spec.source.text, results), text, notes
    except (StlcError, OSError, ValueError):
        rows = tuple(RequirementRow(n, n, 0, results={m: r[n] for m, r in results.items() if n in r}) for n in names)
        return rows, "", ()


# ---- stlc sweep show --report ----------------------------------------------------------------


def sweep_report(path: str, *, results_dir: str, man: dict[str, Any], rows: list[dict[str, Any]],
                 axes: list[str], reqs: list[str], figure: Any = None) -> None:
    """The report of `stlc sweep show`: each requirement's worst robustness over the points with
    a schedule, per model; every point (its axes, status, cost, worst robustness); the sweep's
    figure (`figure`: the (x, y, others) of `sweep show --plot`, or None for none)."""
    import matplotlib.pyplot as plt

    from stlc.report.document import Cell, Figure, Report, Result, TableSection
    from stlc.report.plot import figure_svg
    from stlc.sweep.plot import has_schedule, sweep_figure, worst

    opts = man.get("options", {}) or {}
    models = ["afr"] + (["nonlinear"] if opts.get("verify") in ("nonlinear", "both") else [])
    with_schedule = [r for r in rows if has_schedule(r)]
    results: dict[str, dict[str, Any]] = {}
    for m in models:
        per: dict[str, Any] = {}
        for q in reqs:
            vals = [float(r[f"rho_{m}.{q}"]) for r in with_schedule if r.get(f"rho_{m}.{q}") is not None]
            if not vals:
                continue
            low = min(vals)
            # The AFR check is against each point's margin (holds_afr); the nonlinear one against 0.
            ok = all(bool(r.get(f"holds_{m}")) for r in with_schedule) if m == "afr" else low >= 0
            per[q] = Result(low, ok)
        results[m] = per
    fixed = dict(man.get("fixed") or {})
    params = {k: v for k, v in fixed.items() if "." not in k}
    plant_keys = {k: v for k, v in fixed.items() if "." in k}
    req_rows, text, notes = _spec_rows(str(man.get("spec")), str(man.get("plant")), plant_keys, params, reqs, results)
    sweep_path = str(man.get("sweep") or "")
    base = _base("sweep show", f"{Path(sweep_path).name}: {len(rows)} points",
                 [("sweep", sweep_path), ("spec", str(man.get("spec"))), ("plant", str(man.get("plant"))),
                  ("results", str(Path(results_dir) / "_sweep.json"))], fixed)
    extra = {}
    for m in models:
        col = f"holds_{m}"
        count = sum(1 for r in with_schedule if r.get(col) is True)
        extra[m] = (f"holds at {count} of the {len(with_schedule)} points with a schedule; "
                    f"{len(rows) - len(with_schedule)} of {len(rows)} points have none (infeasible, timed out or failed)")
    failure = "" if with_schedule else f"no point of the sweep has a schedule ({len(rows)} points)"
    columns = (*axes, "status", "cost", "gap", *(f"worst ρ {m}" for m in models),
               *(["margin"] if opts.get("auto_margin") else []), "message")
    table_rows = []
    for r in rows[:MAX_TABLE_ROWS]:
        cells = [Cell(_shown(r.get(a), 6), _exact(r.get(a)), number=isinstance(r.get(a), (int, float)),
                      data={"axis": a}) for a in axes]
        cells += [Cell(str(r.get("status")), data={"status": str(r.get("status"))}),
                  Cell(_shown(r.get("objective"), 6), _exact(r.get("objective")), number=True),
                  Cell("–" if r.get("gap") is None else _shown(100 * float(r["gap"]), 3) + " %", _exact(r.get("gap")),
                       number=True)]
        cells += [_rob_cell(worst(r, f"rho_{m}", reqs), model=m, point=str(r.get("key"))) for m in models]
        if opts.get("auto_margin"):
            cells.append(Cell(_shown(worst(r, "margin", reqs)), _exact(worst(r, "margin", reqs)), number=True))
        msg = str(r.get("message") or "")
        cells.append(Cell(msg.splitlines()[0][:160] if msg else ""))
        table_rows.append(tuple(cells))
    points = TableSection("Points", columns, tuple(table_rows),
                          note="One row per point, in the order of its axes: the solve's status and cost, and the "
                               "worst robustness over the requirements on each model (a point without a schedule "
                               "has none). Hover a number for its exact value.", key="points", total=len(rows))
    figures: tuple[Any, ...] = ()
    if figure is not None and rows:
        x, y, others = figure
        fig = sweep_figure(rows, x=x, y=y, others=others, requirements=reqs, title=base["title"])
        try:
            svg = figure_svg(fig)
        finally:
            plt.close(fig)
        alt = (f"The sweep's cost and feasibility over {x}" + (f" and {y}" if y else "")
               + ", the feasibility boundary and the margin of each point.")
        figures = (Figure(f"Cost and feasibility over {x}" + (f" × {y}" if y else "")
                          + (f", one row of panels per value of {', '.join(others)}" if others else "")
                          + "; the boundary between feasible and infeasible points; the margin where it was searched.",
                          alt, svg),)
    sv = {"name": str(opts.get("solver", "highs")),
          "settings": {k: str(v) for k, v in opts.items() if k not in ("solver",) and v is not None}}
    note = (f"Robustness: the worst over the {len(with_schedule)} points with a schedule, per model (the points "
            "table says which point). On the AFR model a point holds when it meets its margin.")
    report = Report(**base, models=tuple(models), requirements=req_rows, spec_text=text, notes=notes, failure=failure,
                    solver=sv, tables=(points,), figures=figures, figures_heading="Sweep", extra=extra,
                    results_note=note)
    write_report(path, report)


# ---- stlc replay --report --------------------------------------------------------------------


def replay_report(path: str, *, rep: Any, ev_rows: list[dict[str, Any]], rs_rows: list[dict[str, Any]],
                  summary: Sequence[Any]) -> None:
    """The report of `stlc replay`: per policy (the baselines and the fresh schedule included) each
    requirement's worst robustness over the day's events, the policies side by side, every event
    under every policy, and the day's two figures."""
    import matplotlib.pyplot as plt

    from stlc.replay.plot import day_figure, events_figure
    from stlc.report.document import Cell, Figure, Report, Result, TableSection
    from stlc.report.plot import figure_svg

    inp = rep.inputs
    day = inp.day
    reqs = list(inp.requirements)
    labels = [s.policy for s in summary]
    results: dict[str, dict[str, Any]] = {}
    for name in labels:
        per: dict[str, Any] = {}
        mine = [r for r in ev_rows if r["policy"] == name]
        for q in reqs:
            vals = [float(r[f"rho.{q}"]) for r in mine if r.get(f"rho.{q}") is not None]
            if vals:
                low = min(vals)
                per[q] = Result(low, low >= 0)
        results[name] = per
    req_rows, text, notes = _spec_rows(day.spec, day.plant, dict(day.plant_keys), dict(day.params), reqs, results)
    inputs = [("day", day.path), ("spec", day.spec), ("plant", day.plant), ("conditions", day.conditions)]
    if day.events_file:
        inputs.append(("events", day.events_file))
    base = _base("replay", f"{Path(day.path).name}: {len(inp.events)} events, {len(inp.policies)} policies",
                 inputs, dict(day.sets))
    extra = {}
    for s in summary:
        extra[s.policy] = (f"{s.describe}: {s.compliant} of {s.events} events comply; "
                           f"{s.reschedules} re-schedule{'s' if s.reschedules != 1 else ''}"
                           + (f" ({s.failed} kept the previous schedule)" if s.failed else "")
                           + f", solve {s.solve_s:.3g} s"
                           + ("" if s.mean_age_min is None else f"; mean age at the events {s.mean_age_min:.3g} min"))
    side = TableSection(
        "Policies side by side", ("policy", "what it does", "compliant events", "worst robustness", "re-schedules",
                                  "kept previous", "solve [s]", "mean age [min]"),
        tuple((Cell(s.policy, data={"policy": s.policy}), Cell(s.describe),
               Cell(f"{s.compliant} / {s.events}", number=True, data={"compliant": str(s.compliant),
                                                                      "events": str(s.events)}),
               _rob_cell(s.worst, policy=s.policy), Cell(str(s.reschedules), number=True),
               Cell(str(s.failed), number=True), Cell(_shown(s.solve_s), _exact(s.solve_s), number=True),
               Cell(_shown(s.mean_age_min), _exact(s.mean_age_min), number=True)) for s in summary),
        note="Compliance: the events at which every requirement holds on the nonlinear model. Solve time: each "
             "policy's compiles counted in full, as if it ran alone.", key="policies")
    by_event: dict[int, dict[str, dict[str, Any]]] = {}
    for r in ev_rows:
        by_event.setdefault(int(r["event"]), {})[r["policy"]] = r
    ev_table = []
    for i, ev in enumerate(inp.events[:MAX_TABLE_ROWS]):
        rows = by_event.get(i, {})
        any_row = next(iter(rows.values()), {})
        fired = any_row.get("fired")
        cells = [Cell(ev.name, data={"event": ev.name}), Cell(str(any_row.get("clock", ""))),
                 Cell(_shown(ev.load_step), _exact(ev.load_step), number=True),
                 Cell("–" if fired is None else ("yes" if fired else "no"))]
        cells += [_rob_cell(rows.get(p, {}).get("worst"), policy=p, event=ev.name) for p in labels]
        ev_table.append(tuple(cells))
    events = TableSection("Events", ("event", "time", "step [MW]", "trigger", *labels), tuple(ev_table),
                          note="The worst robustness over the requirements at each event, under the schedule each "
                               "policy had in force (no-support: none; fresh: one computed at the event's conditions).",
                          key="events", total=len(inp.events))
    figures: list[Any] = []
    builds: tuple[tuple[Callable[[], Any], str, str], ...] = (
            (lambda: day_figure(rep, rs_rows),
             "The day's conditions; each policy's re-schedules (● a schedule, × none: the previous one stays); the "
             "events in red with their load step.",
             "Wind speed, load or DG dispatch over the day, the re-schedule instants of each policy and the events."),
            (lambda: events_figure(rep, ev_rows),
             "Each event on the nonlinear model: df after the step under each schedule in force, against the spec's "
             "limits on df (✓: every requirement holds).",
             "One panel per event: the frequency deviation under each policy's schedule and the limits."))
    for build, caption, alt in builds:
        fig = build()
        try:
            figures.append(Figure(caption, alt, figure_svg(fig)))
        finally:
            plt.close(fig)
    c = day.compile
    sv = {"name": c.solver, "settings": {"time limit": f"{c.time_limit_s:g} s per re-schedule",
                                         "threads": str(c.threads), "warm start": "on" if c.warm_start else "off"}}
    note = ("Robustness: the worst over the day's events under each policy's schedule in force, on the nonlinear "
            "model (the events table says which event).")
    report = Report(**base, models=tuple(labels), requirements=req_rows, spec_text=text, notes=notes, solver=sv,
                    tables=(side, events), figures=tuple(figures), figures_heading="The day", extra=extra,
                    results_note=note, trace={})
    write_report(path, report)
