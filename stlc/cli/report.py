"""What the figures and HTML reports need from a plant or a spec that the report may not read
itself (it imports no plant or DSL): the unsupported response, the nominal frequency, the WTG
bases, the signals' units; and the HTML reports of compile, verify and monitor."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def plant_context(plant: Any) -> dict[str, Any]:
    """Keyword arguments of `stlc.report.plot.verification_figure` for `plant`."""
    from stlc.plant.model import simulate

    _, baseline = simulate(plant, np.zeros((len(plant.inputs), plant.steps)))
    mg = plant.data.microgrid if getattr(plant, "data", None) is not None else None
    nominal = {"df": mg.f_nominal} if mg is not None and "df" in plant.signals else {}
    bases = {f"{w.name}.dPg": w.base for w in mg.online} if mg is not None else {}
    return {"baseline": baseline, "nominal": nominal, "bases": bases,
            "units": {n: sig.unit for n, sig in plant.signals.items()}}


def spec_units(path: str) -> dict[str, str]:
    """Each signal's unit as the spec's own constants give it (stlc.dsl.signal_units): a
    monitored trace has no plant to say."""
    from stlc.dsl import parse_spec, read_spec_text
    from stlc.dsl.signal_units import signal_units

    try:
        tree = parse_spec(read_spec_text(path), path=path)
    except Exception:  # the spec was loaded already; a unit label is not worth a second error
        return {}
    return signal_units(tree)


# ---- --report FILE.html: the HTML report of compile, verify and monitor -----------------------

HTML_MAX_POINTS = 4_000  # points per curve in a report's figures (min/max envelope): a page, not a zoom


def check_report_path(path: str | None, inputs: tuple[str | None, ...] = (), others: tuple[str | None, ...] = ()) -> None:
    """Before any work: the report must end in .html and be writable, and not be another output."""
    import os

    import click

    from stlc.cli.outputs import check_output

    if path is None:
        return
    if not path.lower().endswith((".html", ".htm")):
        raise click.BadParameter("the report file must end in .html", param_hint="--report")
    check_output(path, "--report", inputs)
    for other in others:
        if other and os.path.realpath(other) == os.path.realpath(path):
            raise click.BadParameter(f"the report and {other} must be different files", param_hint="--report")


def reproduce_command() -> str:
    """The command line of the running click command, rebuilt from what was given on it
    (defaults left out), so the report says how to make it again."""
    import shlex

    import click

    ctx = click.get_current_context(silent=True)
    if ctx is None:  # called from Python, not from the command line
        import sys

        return shlex.join(sys.argv)
    names: list[str] = []
    c: click.Context | None = ctx
    while c is not None and c.parent is not None:  # the root's name is how stlc was started (python -m stlc)
        names.insert(0, str(c.info_name))
        c = c.parent
    words = ["stlc", *names]
    args: list[str] = []
    for param in ctx.command.params:
        if param.name is None:
            continue
        source = ctx.get_parameter_source(param.name)
        if source is None or source is click.core.ParameterSource.DEFAULT:
            continue
        value = ctx.params.get(param.name)
        if isinstance(param, click.Argument):
            args += [str(v) for v in value] if isinstance(value, (list, tuple)) else [str(value)]
            continue
        opt = max(param.opts, key=len)
        if getattr(param, "is_flag", False):
            if value:
                words.append(opt)
            continue
        for v in value if isinstance(value, (list, tuple)) else (value,):
            words += [opt, str(v)]
    return shlex.join(words + args)


def _digest(path: str | None) -> str:
    import hashlib

    if not path:
        return ""
    try:
        with open(path, "rb") as fh:
            return hashlib.file_digest(fh, "sha256").hexdigest()
    except OSError:
        return ""


def _spec_notes(spec_path: str, plant: Any, params: dict[str, str]) -> tuple[str, tuple[Any, ...]]:
    """The spec's text and its checker's warnings (with the plant's step and horizon when there is one)."""
    from stlc.dsl import read_spec_text
    from stlc.dsl.check import lint_text
    from stlc.report.document import Note

    text = read_spec_text(spec_path)
    opts: dict[str, Any] = {"params": params}
    if plant is not None:
        opts.update(ts=plant.ts, horizon_steps=plant.steps, signal_units={n: s.unit for n, s in plant.signals.items()},
                    inputs=frozenset(u.name for u in plant.inputs if u.boolean),
                    bases={n: float(s.base) for n, s in plant.signals.items() if s.base is not None})
        data = getattr(plant, "data", None)
        if data is not None and data.microgrid is not None:
            opts["f_nominal"] = float(data.microgrid.f_nominal)  # what the spec's `cycles` count in
    try:
        report = lint_text(text, path=spec_path, **opts)
    except Exception:  # the spec was loaded already; its notes are a courtesy
        return text, ()
    notes = tuple(Note(d.severity.value, d.code, d.message + "".join(f" ({n})" for n in d.notes), d.span.line,
                       d.span.col) for d in report.diagnostics)
    return text, notes


def _created() -> str:
    import datetime

    return datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M:%S UTC")


def _base(command: str, title: str, inputs: list[tuple[str, str | None]], sets: dict[str, Any]) -> dict[str, Any]:
    import os

    from stlc import __version__
    from stlc.report.document import InputFile

    return {"command": command, "title": title, "reproduce": reproduce_command(), "version": __version__,
            "created": _created(), "cwd": os.getcwd(),
            "inputs": tuple(InputFile(role, p, _digest(p)) for role, p in inputs if p),
            "sets": {k: str(v) for k, v in sets.items()}}


def _verification_figure(core: Any, plant: Any, ver: Any, inputs: Any, title: str) -> Any:
    import matplotlib.pyplot as plt

    from stlc.report.document import Figure
    from stlc.report.plot import figure_svg, verification_figure

    names = [u.name for u in plant.inputs]
    fig = verification_figure(core, ver, inputs, names, title=title, max_points=HTML_MAX_POINTS, **plant_context(plant))
    try:
        svg = figure_svg(fig)
    finally:
        plt.close(fig)
    models = " and ".join(ver.verdicts)
    failing = sorted({n for v in ver.verdicts.values() for n, r in v.monitor.requirements.items() if not r.satisfied})
    alt = (f"The response on the {models} model{'s' if len(ver.verdicts) > 1 else ''}, each signal the spec reads with "
           f"its limits, the unsupported response, the schedule and the WTG power; "
           + (f"shaded where {', '.join(failing)} fail{'s' if len(failing) == 1 else ''}." if failing
              else "no requirement fails."))
    caption = ("Signals the spec reads on each model (dashed grey: no support), limits dashed, shaded where a "
               "requirement fails (hatched: the second model), worst times marked (✕: failing, ○: holding); "
               "then the schedule and the WTG power.")
    return Figure(caption, alt, svg)


def write_report(path: str, report: Any) -> None:
    from stlc.cli.outputs import writing
    from stlc.fileio import atomic_write_text
    from stlc.report.html import render_html

    with writing(path):
        atomic_write_text(path, render_html(report))


def compile_report(path: str, *, spec: Any, plant: Any, outcome: Any = None, search: Any = None,
                   verified: bool = False, time_limit: float | None = None, failure: str = "") -> None:
    """The report of `stlc compile` from the pipeline's objects: `spec` and `plant` (its typed
    inputs), `outcome` (a CompileOutcome; None when an auto-margin search found none), `search`
    (the MarginOutcome of --auto-margin). The predicted robustness, the --verify models' when
    `verified`, or why there is no schedule."""
    import numpy as np

    from stlc.monitor import evaluate
    from stlc.report.document import (
        Note,
        Report,
        Result,
        margin_steps,
        monitor_results,
        requirement_rows,
        schedule_results,
        strips,
    )
    from stlc.report.plot import figure_title

    lin = plant.linear
    core = spec.core
    text = spec.source.text
    notes = tuple(Note(d.severity.value, d.code, d.message + "".join(f" ({n})" for n in d.notes), d.span.line,
                       d.span.col) for d in spec.warnings)
    base = _base("compile", f"{_name(spec.path)} on {lin.name}", [("spec", spec.path), ("plant", plant.path)],
                 {**spec.params, **plant.overrides})
    results: dict[str, dict[str, Any]] = {}
    figures: tuple[Any, ...] = ()
    record = outcome.record if outcome is not None else None
    solver = (record.solver if record is not None else {}) or {}
    sv: dict[str, Any] = {"name": solver.get("name", "?"),
                          "settings": {"time limit": f"{time_limit:g} s" if time_limit else "none"}}
    if record is not None:
        sv.update(status=record.status, gap=solver.get("gap"), bound=solver.get("bound"), detail=solver.get("detail"),
                  times={"build": solver.get("build_s"), "solve": solver.get("time_s"),
                         **({"explain": outcome.timings.explain_s} if outcome.timings.explain_s else {}),
                         **({"replay": outcome.timings.verify_s} if outcome.timings.verify_s else {})})
    schedule = outcome.schedule if outcome is not None else None
    ver = outcome.verification if outcome is not None else None
    details = ""
    if schedule is not None:
        predicted = schedule_results(schedule)
        sig = {k: np.asarray(v, dtype=float) for k, v in schedule.signals.items()}
        where = monitor_results(evaluate(core, sig, ts=lin.ts))  # worst times on the prediction
        results["predicted"] = {n: Result(r.robustness, r.satisfied, where[n].worst_time if n in where else None,
                                          where[n].first_violation if n in where and not r.satisfied else None,
                                          r.margin) for n, r in predicted.items()}
        if verified and ver is not None:
            for model, v in ver.verdicts.items():
                results[model] = monitor_results(v.monitor)
        inputs = schedule.matrix(plant.input_names)
        if ver is None:
            from stlc.pipeline.replay import make_models, verify_schedule

            ver = verify_schedule(core, lin, inputs, make_models(lin, "afr"))
        title = figure_title(base["title"], status=schedule.status, gap=solver.get("gap"), sets=base["sets"])
        figures = (_verification_figure(core, lin, ver, inputs, title),)
    elif outcome is not None and not failure:
        status = outcome.status.value
        if status == "infeasible":
            failure = "no schedule: the spec cannot be met on this plant (infeasible)"
            details = outcome.explanation_text()
        elif time_limit is not None:
            failure = f"no schedule found within the time limit of {time_limit:g} s"
        else:
            failure = f"the solver stopped without a schedule (status {status})"
    summary = ""
    if search is not None:
        summary = (f"Smallest passing margins found ({search.reason}); cost {search.objective:g}"
                   + (f", {search.added_cost:+g} over the untightened schedule" if search.added_cost is not None else "")
                   + "." if search.found and search.objective is not None else f"No passing margin: {search.reason}.")
        if not search.found and not failure and schedule is None:
            failure = f"no passing margin: {search.reason}"
    extra = {model: _sim_line(v) for model, v in ver.verdicts.items()} if verified and ver is not None else {}
    objective: dict[str, Any] = {}
    if schedule is not None:
        objective = {"cost": schedule.objective, "effort": schedule.effort, "startups": schedule.startups,
                     "mode": " — the most robust schedule" if schedule.mode == "max-robustness" else ""}
    report = Report(**base, models=tuple(results) or ("predicted",), requirements=requirement_rows(core, text, results),
                    spec_text=text, notes=notes, failure=failure, details=details, solver=sv,
                    model_size=dict(outcome.model) if outcome is not None else {}, objective=objective,
                    ts=lin.ts, t0=0.0, strips=strips(schedule) if schedule is not None else (), figures=figures,
                    margin_steps=margin_steps(search.steps) if search is not None else (), margin_summary=summary,
                    extra=extra)
    write_report(path, report)


def _sim_line(v: Any) -> str:
    d = v.sim.diagnostics
    parts = []
    if v.sim.t_trigger > 0:
        parts.append(f"trigger at {v.sim.t_trigger:.4f} s")
    if "equilibrium_residual" in d:
        parts.append(f"equilibrium residual {d['equilibrium_residual']:.1e}")
    if "wall_time" in d:
        parts.append(f"simulated in {d['wall_time']:.2f} s")
    return "; ".join(parts)


def _name(path: str) -> str:
    from pathlib import Path

    return Path(path).name


def verify_report(path: str, *, schedule_path: str, sf: Any, spec_path: str, plant_path: str, core: Any, plant: Any,
                  ver: Any, inputs: Any, sets: dict[str, Any]) -> None:
    """The report of `stlc verify`: each requirement on each model the schedule was replayed on."""
    from stlc.report.document import Report, matrix_strips, monitor_results, requirement_rows
    from stlc.report.plot import figure_title

    params = {k: str(v) for k, v in (sf.spec.get("params") or {}).items()}
    params.update({k: str(v) for k, v in sets.items() if k in params or "." not in k})
    text, notes = _spec_notes(spec_path, plant, {k: v for k, v in params.items()})
    base = _base("verify", f"{_name(schedule_path)} on {plant.name}",
                 [("schedule", schedule_path), ("spec", spec_path), ("plant", plant_path)], sets)
    results = {model: monitor_results(v.monitor) for model, v in ver.verdicts.items()}
    title = figure_title(base["title"], status=sf.status, gap=sf.solver.get("gap"), sets=sets)
    figures = (_verification_figure(core, plant, ver, inputs, title),)
    s_sv = sf.solver or {}
    sv = {"name": s_sv.get("name", "?"), "status": sf.status, "gap": s_sv.get("gap"), "bound": s_sv.get("bound"),
          "detail": "recorded in the schedule by stlc compile" + (f"; {s_sv['detail']}" if s_sv.get("detail") else ""),
          "times": {"build": s_sv.get("build_s"), "solve": s_sv.get("time_s")}}
    mism = "; ".join(f"max |{m.signal}| difference {m.models[0]} vs {m.models[1]}: {m.max_abs:.4g} at {m.at_time:.3f} s"
                     for m in ver.mismatches if m.signal == "df")
    extra = {model: _sim_line(v) for model, v in ver.verdicts.items()}
    if mism and len(ver.verdicts) > 1:
        last = list(ver.verdicts)[-1]
        extra[last] = "; ".join(x for x in (extra[last], mism) if x)
    report = Report(**base, models=tuple(results), requirements=requirement_rows(core, text, results), spec_text=text,
                    notes=notes, solver=sv, model_size=dict(sf.model or {}),
                    objective={"cost": sf.objective, "effort": sf.effort, "startups": sf.startups},
                    ts=plant.ts, t0=next(iter(ver.verdicts.values())).sim.t_trigger,
                    strips=matrix_strips([u.name for u in plant.inputs], inputs), figures=figures, extra=extra)
    write_report(path, report)


def monitor_report(path: str, *, spec_path: str, trace_path: str, core: Any, data: Any, result: Any,
                   params: dict[str, str]) -> None:
    """The report of `stlc monitor`: each requirement on the trace, the trace's statistics and
    its failing intervals."""
    from stlc.logic.formula import signals_of
    from stlc.report.document import (
        Figure,
        Report,
        failing_bounds,
        failing_intervals,
        monitor_results,
        requirement_rows,
        signal_stats,
    )
    from stlc.report.plot import figure_title
    from stlc.report.svgplot import trace_svg

    text, notes = _spec_notes(spec_path, None, params)
    units = spec_units(spec_path)
    base = _base("monitor", f"{_name(spec_path)} on {_name(trace_path)}", [("spec", spec_path), ("trace", trace_path)],
                 params)
    results = {"trace": monitor_results(result)}
    used: list[str] = []
    for req in core.requirements:
        used += [n for n in sorted(signals_of(req.formula)) if n not in used]
    verdicts = {name: (r.satisfied, r.worst_time) for name, r in result.requirements.items()}
    title = figure_title(base["title"], status="holds" if result.satisfied else "fails", sets=params)
    bounds = failing_bounds(core, data.signals, result)
    empty = {n for n, r in result.requirements.items() if not math.isfinite(float(r.robustness))}
    # drawn as SVG text, without matplotlib: a long recording's report costs little beyond the monitor
    svg, left_out = trace_svg(core, data.signals, ts=data.ts, t0=data.t0, verdicts=verdicts, title=title,
                              units=units, max_points=HTML_MAX_POINTS, bounds=bounds, inconclusive=empty)
    failing = [n for n, r in result.requirements.items() if not r.satisfied and n not in empty]
    caption = ("Each signal the spec reads, its limits dashed, shaded where a failing requirement's body fails, "
               "worst times marked (✕: failing, ○: holding)."
               + (f" Not shown (one panel per signal, at most {len(used) - len(left_out)}): {', '.join(left_out)}."
                  if left_out else "")
               + (f" Curves of {data.samples} samples are drawn as their min/max envelope." if data.samples > HTML_MAX_POINTS
                  else "")
               + (f" Inconclusive (±inf: an empty window, nothing to shade): {', '.join(sorted(empty))}." if empty
                  else ""))
    alt = (f"The trace's {', '.join(used[:6])} against the spec's limits; "
           + (f"shaded where {', '.join(failing)} fail." if failing else "no requirement fails."))
    intervals, total = failing_intervals(bounds, ts=data.ts, t0=data.t0)
    report = Report(**base, models=("trace",), requirements=requirement_rows(core, text, results), spec_text=text,
                    notes=notes, ts=data.ts, t0=data.t0, figures=(Figure(caption, alt, svg),),
                    trace={"path": trace_path, "samples": data.samples, "ts": data.ts, "t0": data.t0,
                           "t_end": data.t0 + (data.samples - 1) * data.ts, "resampled": data.resampled},
                    stats=signal_stats(data.signals, used, ts=data.ts, t0=data.t0, units=units),
                    intervals=intervals, intervals_total=total)
    write_report(path, report)
