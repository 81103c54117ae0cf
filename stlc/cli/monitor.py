"""`stlc monitor SPEC TRACE`: robustness of every requirement on a recorded trace."""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import sys
from contextlib import AbstractContextManager as ContextManager
from typing import TYPE_CHECKING

import click

from stlc.cli import main
from stlc.cli.common import FiniteFloat, err, guarded, out, rounding_option, split_sets, stderr_is_terminal
from stlc.errors import SpecError
from stlc.logic.formula import inputs_of, signals_of
from stlc.monitor import MonitorResult
from stlc.monitor.channels import ChannelMap, parse_nominal, parse_pairs
from stlc.monitor.rates import trace_with_rates
from stlc.monitor.trace import Trace, read_trace

if TYPE_CHECKING:
    from rich.table import Table

    from stlc.pipeline import Spec

# From this many samples on, a progress bar (stderr, when a terminal) shows the subformulas being computed;
# from this file size on, a spinner shows the file being read.
PROGRESS_SAMPLES = 500_000
PROGRESS_BYTES = 20_000_000


@main.command()
@click.argument("spec", type=click.Path(dir_okay=False))
@click.argument("trace", type=click.Path(dir_okay=False))
@click.option("--set", "sets", multiple=True, metavar="NAME=VALUE", help="Override a spec param (e.g. fc=0.4Hz). Repeatable.")
@click.option("--json", "as_json", is_flag=True, help="Print {requirement: {robustness, satisfied, verdict, worst_time, first_violation}}.")
@click.option("--time-column", default="t", show_default=True, metavar="NAME", help="The trace's time column.")
@click.option("--resample", is_flag=True, help="Resample a non-uniform trace linearly onto its median step.")
@click.option("--step", type=FiniteFloat(min=0, min_open=True), metavar="SECONDS",
              help="Resample the trace linearly onto this step, for a trace whose step does not divide the "
                   "spec's intervals (extremes between new samples can be missed).")
@click.option("--prefix", default="", metavar="PREFIX",
              help="Read signal s from column PREFIXs, e.g. 'nonlinear/' for the nonlinear model's columns of a "
                   "`stlc verify --csv` trace.")
@click.option("--signal", "signal_map", multiple=True, metavar="SIGNAL=CHANNEL",
              help="Read the spec's signal SIGNAL from the file's channel (column) CHANNEL, e.g. df=FREQ-1. Repeatable.")
@click.option("--nominal", "nominals", multiple=True, metavar="SIGNAL=VALUE",
              help="Subtract VALUE from SIGNAL, in the channel's units: --nominal df=60 makes a frequency in Hz "
                   "its deviation. Repeatable.")
@click.option("--plot", type=click.Path(dir_okay=False),
              help="Write a figure (.png, .svg or .pdf): each signal the spec reads, its thresholds, where requirements fail.")
@click.option("--report", type=click.Path(dir_okay=False), metavar="FILE.html",
              help="Write a self-contained HTML report (docs/report.md).")
@rounding_option
@click.option("--f-nominal", "f_nominal", type=FiniteFloat(min=0, min_open=True), metavar="HZ",
              help="The nominal frequency a spec's `cycles` count in (a trace has no plant to say it).")
@guarded
def monitor(spec: str, trace: str, sets: tuple[str, ...], as_json: bool, time_column: str, resample: bool,
            step: float | None, prefix: str, signal_map: tuple[str, ...], nominals: tuple[str, ...],
            plot: str | None, report: str | None, rounding: str | None, f_nominal: float | None) -> None:
    """Check every requirement of SPEC on TRACE: .csv with a header, .npz, .parquet, .arrow/.feather,
    or a COMTRADE record (.cfg beside its .dat, or .cff). docs/traces.md has the formats.

    Exit 0 when all requirements hold, 1 when one fails or is inconclusive (the trace ends before its
    windows do, docs/semantics.md), 2 on bad input.
    """
    from stlc.cli.outputs import check_output, check_plot_suffix, writing
    from stlc.pipeline.inputs import load_spec  # the DSL is only needed once the trace has been read

    params, keys = split_sets(sets)
    if keys:
        raise click.BadParameter(f"{', '.join(keys)}: monitor takes spec params only (no plant keys)", param_hint="--set")
    try:
        channels = ChannelMap(parse_pairs(signal_map, "--signal"), parse_nominal(nominals), prefix)
    except ValueError as exc:
        option, _, message = str(exc).partition(": ")
        raise click.BadParameter(message, param_hint=option) from None
    check_plot_suffix(plot)
    check_output(plot, "--plot", (spec, trace))
    from stlc.cli.report import check_report_path, monitor_report

    check_report_path(report, (spec, trace), (plot,))
    with _reading(trace):
        data = read_trace(trace, time_column=time_column, resample=resample, step=step, channels=channels)
    if data.resampled:
        err.print(f"{trace}: resampled linearly onto a step of {data.ts:g} s ({data.samples} samples)", soft_wrap=True, markup=False)
    try:
        lowered = load_spec(spec, ts=data.ts, params=params, rounding=rounding, f_nominal=f_nominal)
    except SpecError as exc:
        raise _step_noted(exc, data) from None
    for d in lowered.warnings:
        if d.code in ("W209", "W210"):  # a time rounded to the trace's samples: say which one was used
            click.echo(d.render(lowered.source.source), err=True)
    core = lowered.core
    data = trace_with_rates(data, {n for r in core.requirements for n in signals_of(r.formula)})  # rate(X): X's forward difference, plotted too
    result = _evaluate(lowered, data)
    from stlc.pipeline.monitoring import trace_warnings

    for d in trace_warnings(lowered, data):  # a trace shorter than the spec's windows or shifts
        click.echo(d.render(lowered.source.source), err=True)
    if as_json:
        click.echo(json.dumps({name: r.as_dict() for name, r in result.requirements.items()}, indent=2))
    else:
        out.print(f"{spec} on {data.path}: {data.samples} samples, ts = {data.ts:g} s", soft_wrap=True, markup=False)
        out.print(_table(result))
        _note_inconclusive(result, data)
        infinite = [name for name, r in result.requirements.items()
                    if not math.isfinite(r.robustness) and r.bounds is None]
        boolean = {r.name for r in core.requirements if inputs_of(r.formula)}
        empty = [name for name in infinite if name not in boolean]
        decided = [name for name in infinite if name in boolean]
        if decided:
            err.print(f"note: {', '.join(decided)}: ±inf is the verdict of a Boolean input or a schedule rule "
                      "(min_up, ...): +inf when it holds, -inf when not (docs/semantics.md, 2a)",
                      soft_wrap=True, markup=False)
        if empty:
            # -inf with no violation time reads like a monitor bug; it is an empty window.
            err.print(f"note: {', '.join(empty)}: ±inf comes from an empty window (one that starts past the trace's last "
                      f"sample at {data.t0 + (data.samples - 1) * data.ts:g} s): eventually/once give -inf, "
                      "always/historically +inf; no sample to point at", soft_wrap=True, markup=False)
    if plot is not None:
        from stlc.cli.report import spec_units
        from stlc.report.plot import MAX_PANELS, figure_title, plot_trace

        verdicts = {name: (r.satisfied, r.worst_time) for name, r in result.requirements.items()}
        title = figure_title(f"{spec} on {trace}", status="holds" if result.satisfied else "fails", sets=params)
        with writing(plot):
            left_out = plot_trace(plot, core, data.signals, ts=data.ts, t0=data.t0, verdicts=verdicts,
                                  title=title, units=spec_units(spec), inconclusive=_empty_windows(result))
        note = (f" (not shown, one panel per signal at most {MAX_PANELS}: {', '.join(left_out)})"
                if left_out else "")
        err.print(f"plot written to {plot}{note}", soft_wrap=True, markup=False)
    if report is not None:
        monitor_report(report, spec_path=spec, trace_path=trace, core=core, data=data, result=result, params=params)
        err.print(f"report written to {report}", soft_wrap=True, markup=False)
    sys.exit(0 if result.satisfied else 1)


def _note_inconclusive(result: MonitorResult, data: Trace) -> None:
    """Say why a requirement is inconclusive: its windows reach past the trace's end."""
    end = data.t0 + (data.samples - 1) * data.ts
    for name, r in result.requirements.items():
        if r.inconclusive and r.bounds is not None and r.judged_until is not None:
            lo, hi = r.bounds
            err.print(f"note: {name}: inconclusive: its windows reach {r.judged_until:g} s, the trace ends at {end:g} s, "
                      f"and the samples seen do not decide it (over every continuation its robustness lies in "
                      f"[{lo:.6g}, {hi:.6g}]; {r.robustness:.6g} is that of the part seen)",
                      soft_wrap=True, markup=False)


def _step_noted(exc: SpecError, data: Trace) -> SpecError:
    """E104 against a trace: say that the step is the trace's (a time column in ms is a common slip)."""
    note = f"note: the step {data.ts:g} s is the trace's ({data.path}: {data.samples} samples from t = {data.t0:g} s)"
    if data.ts >= 1:
        note += "; its time column must be in seconds"
    else:
        note += "; --step SECONDS resamples it onto a step that divides the intervals"
    diags = [dataclasses.replace(d, notes=d.notes + (note,)) if d.code == "E104" else d for d in exc.diagnostics]
    return SpecError(diags, exc.source)


def _reading(trace: str) -> ContextManager[object]:
    """A spinner (stderr, a terminal only) while a large trace file is read and checked."""
    if not stderr_is_terminal():
        return contextlib.nullcontext()
    try:
        large = os.path.getsize(trace) >= PROGRESS_BYTES
    except OSError:
        large = False  # read_trace reports the missing file
    return err.status(f"reading {trace}") if large else contextlib.nullcontext()


def _evaluate(spec: Spec, data: Trace) -> MonitorResult:
    from stlc.pipeline.monitoring import monitor

    if data.samples < PROGRESS_SAMPLES or not spec.core.requirements or not stderr_is_terminal():
        return monitor(spec, data)  # no bar on a pipe or a file: a transient one would leave nothing there
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn  # for long traces only

    columns = (TextColumn("monitoring"), BarColumn(), TextColumn("{task.completed}/{task.total} subformulas"), TimeElapsedColumn())
    with Progress(*columns, console=err, transient=True) as bar:
        task = bar.add_task("monitor", total=None)
        def update(done: int, total: int) -> None:
            return bar.update(task, completed=done, total=total)
        return monitor(spec, data, progress=update)


def _seconds(x: float | None) -> str:
    return "-" if x is None else f"{x:.10g}"


def _table(result: MonitorResult) -> Table:
    from rich.table import Table  # not for --json

    table = Table()
    for col, justify in (("requirement", "left"), ("robustness", "right"), ("verdict", "center"),
                         ("worst t (s)", "right"), ("fails from (s)", "right"), ("to (s)", "right")):
        table.add_column(col, justify=justify)  # type: ignore[arg-type]
    for name, r in result.requirements.items():
        verdict = ("[green]pass[/green]" if r.satisfied else "[yellow]inconclusive[/yellow]" if r.inconclusive
                   else "[red]FAIL[/red]")
        start, end = r.first_violation or (None, None)
        table.add_row(name, f"{r.robustness:.6g}", verdict, _seconds(r.worst_time), _seconds(start), _seconds(end))
    return table


def _empty_windows(result: MonitorResult) -> set[str]:
    """The requirements whose robustness is ±inf (an empty window): nothing to shade."""
    return {name for name, r in result.requirements.items() if not math.isfinite(float(r.robustness))}
