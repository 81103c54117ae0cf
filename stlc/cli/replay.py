"""`stlc replay DAY.toml -o OUT_DIR`: both levels of the controller over an operating day.

Dask, pyarrow and matplotlib are imported inside the command, so that `stlc --help` and every
other command start without them.
"""

from __future__ import annotations

import json
import sys
import time
from typing import Any

import click
from rich.table import Table

from stlc.cli import main
from stlc.cli.common import Count, err, guarded, out
from stlc.cli.outputs import check_output

OUTPUTS = ("events.parquet", "reschedules.parquet", "summary.json", "day.png", "events.png")


class _Printer:
    """Progress on stderr: compiles and events done, and the time so far."""

    def __init__(self) -> None:
        self.progress: Any = None
        self.tasks: tuple[Any, Any] | None = None

    def start(self, compiles: int, events: int, workers: int) -> None:
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        err.print(f"{compiles} compiles and {events} events on {workers} worker{'s' if workers != 1 else ''}",
                  markup=False)
        self.progress = Progress(TextColumn("{task.description:<9}"), BarColumn(), MofNCompleteColumn(),
                                 TimeElapsedColumn(), console=err, transient=False)
        self.tasks = (self.progress.add_task("compiles", total=compiles),
                      self.progress.add_task("events", total=events))
        self.progress.start()

    def update(self, p: Any) -> None:
        if self.progress is not None and self.tasks is not None:
            self.progress.update(self.tasks[0], completed=p.compiles_done)
            self.progress.update(self.tasks[1], completed=p.events_done)

    def stop(self) -> None:
        if self.progress is not None:
            self.progress.stop()
            self.progress = None


def _num(x: float | None, fmt: str = ".4f") -> str:
    return "-" if x is None else format(x, fmt)


def summary_table(rows: list[Any]) -> Table:
    t = Table(title="policies side by side (nonlinear model, every event)", title_justify="left")
    for name, just in (("policy", "left"), ("re-schedules", "right"), ("kept previous", "right"),
                       ("solve s", "right"), ("mean age min", "right"), ("compliant", "right"),
                       ("rate", "right"), ("worst robustness", "right")):
        t.add_column(name, justify=just)  # type: ignore[arg-type]
    for r in rows:
        rate = "-" if r.rate is None else f"{100 * r.rate:.0f} %"
        t.add_row(r.policy, str(r.reschedules), str(r.failed), f"{r.solve_s:.1f}", _num(r.mean_age_min, ".0f"),
                  f"{r.compliant}/{r.events}", rate, _num(r.worst))
    return t


def events_table(rep: Any, rows: list[dict[str, Any]]) -> Table:
    labels = [p.name for p in rep.inputs.policies] + ["fresh"]
    t = Table(title="events: worst robustness under each schedule in force (✗ a requirement fails)",
              title_justify="left")
    t.add_column("event")
    t.add_column("time")
    t.add_column("step MW", justify="right")
    t.add_column("trigger")
    for lab in labels:
        t.add_column(lab, justify="right")
    for i, (ev, res) in enumerate(zip(rep.inputs.events, rep.events)):
        cells = []
        for lab in labels:
            r = next((x for x in rows if x["event"] == i and x["policy"] == lab), None)
            if r is None or r["worst"] is None:
                cells.append("error" if res.status != "ok" else "-")
            else:
                cells.append(f"{r['worst']:+.4f}{'' if r['holds'] else ' ✗'}")
        trig = "error" if res.status != "ok" else (f"{res.t_trigger:.3f} s" if res.fired else "no")
        t.add_row(ev.name, rows_clock(ev.time), f"{ev.load_step:g}", trig, *cells)
    return t


def rows_clock(t: float) -> str:
    from stlc.replay.times import clock

    return clock(t)


@main.command("replay")
@click.argument("day_file", metavar="DAY.toml", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(file_okay=False), metavar="OUT_DIR",
              help="Folder for events.parquet, reschedules.parquet, summary.json, day.png and events.png.")
@click.option("--workers", type=Count(min=1), metavar="N",
              help="Worker processes of the local cluster [default: the number of cores].")
@click.option("--scheduler", metavar="ADDRESS", help="Run on the Dask cluster at ADDRESS (tcp://host:8786) instead.")
@click.option("--no-plot", is_flag=True, help="Write the tables only.")
@click.option("--report", type=click.Path(dir_okay=False), metavar="FILE.html",
              help="One self-contained HTML report of the day: each policy's verdict, the policies side by side, "
                   "every event, the figures.")
@guarded
def replay(day_file: str, out_dir: str, workers: int | None, scheduler: str | None, no_plot: bool,
           report: str | None) -> None:
    """Replay an operating day: each policy re-schedules over the day's conditions, and at each
    contingency the nonlinear microgrid runs the schedule in force from its trigger (docs/replay.md).

    The two baselines (one schedule for the whole day, no support) always run. Exit 0 with the
    tables written, 2 on bad input (before any work), 130 when interrupted (nothing written).
    """
    from stlc.replay.plot import plot_day, plot_events
    from stlc.replay.run import plan, prepare, run_replay
    from stlc.replay.summary import summarize
    from stlc.replay.tables import event_rows, reschedule_rows, write_parquet

    if workers is not None and scheduler is not None:
        raise click.UsageError("--workers sizes the local cluster; with --scheduler the cluster has its own workers")
    for name in OUTPUTS:
        check_output(f"{out_dir.rstrip('/')}/{name}", "-o", (day_file,))
    from stlc.cli.report import check_report_path

    check_report_path(report, (day_file,), tuple(f"{out_dir.rstrip('/')}/{name}" for name in OUTPUTS))
    inputs = prepare(day_file)
    pl = plan(inputs)
    err.print(f"{day_file}: {len(inputs.conditions)} rows of conditions, {len(inputs.events)} events, "
              f"{len(inputs.policies)} policies (2 baselines); worst case {inputs.worst_case:g} MW", markup=False)
    printer = _Printer()
    t0 = time.perf_counter()
    try:
        rep = run_replay(inputs, workers=workers, scheduler=scheduler, on_progress=printer.update,
                         on_start=lambda n: printer.start(pl.compiles, len(inputs.events), n))
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM (stlc.cli.signals)
        from stlc.cli import signals

        printer.stop()
        err.print(f"{'terminated' if isinstance(exc, signals.Terminated) else 'interrupted'}: nothing written",
                  markup=False)
        sys.exit(signals.exit_code(exc))
    printer.stop()
    ev_rows, rs_rows = event_rows(rep), reschedule_rows(rep)
    summary = summarize(rep, ev_rows)
    from pathlib import Path

    from stlc.fileio import atomic_write_text

    d = Path(out_dir)
    write_parquet(d / "events.parquet", ev_rows)
    write_parquet(d / "reschedules.parquet", rs_rows)
    atomic_write_text(d / "summary.json", json.dumps({
        "day": inputs.day.path, "wall_s": rep.wall_s, "workers": rep.workers,
        "timings": timing_split(rep), "policies": [s.as_dict() for s in summary]}, indent=1) + "\n")
    if not no_plot:
        plot_day(d / "day.png", rep, rs_rows)
        plot_events(d / "events.png", rep, ev_rows)
    if report is not None:
        from stlc.cli.study_report import replay_report

        replay_report(report, rep=rep, ev_rows=ev_rows, rs_rows=rs_rows, summary=summary)
        err.print(f"report written to {report}", markup=False)
    out.print(events_table(rep, ev_rows))
    out.print(summary_table(summary))
    split = timing_split(rep)
    failed = [r for r in rep.events if r.status != "ok"]
    for r in failed:
        err.print(f"event {inputs.events[r.index].name}: not simulated: {r.message}", markup=False)
    bad = [k for k, c in rep.compiles.items() if c.status == "error"]
    for k in bad:
        err.print(f"a re-schedule failed with an error (its policies kept the previous schedule): "
                  f"{rep.compiles[k].message}", markup=False)
    click.echo(f"{pl.compiles} compiles, {len(inputs.events)} events on {rep.workers} worker"
               f"{'s' if rep.workers != 1 else ''} in {rep.wall_s:.1f} s (task time: compiles {split['compile_s']:.1f} s, "
               f"SMA {split['sma_s']:.1f} s, nonlinear {split['nonlinear_s']:.1f} s); wrote {out_dir}"
               f" ({time.perf_counter() - t0:.1f} s in all)")


def timing_split(rep: Any) -> dict[str, float]:
    """Task time by kind, summed over the workers: compiles (build + solve), SMA (the plants
    rebuilt at each state, in compiles and events), nonlinear runs, and the rest of the tasks."""
    c = list(rep.compiles.values())
    compile_s = sum(x.build_s + x.solve_s for x in c)
    sma_s = sum(x.sma_s for x in c) + sum(e.sma_s for e in rep.events)
    nonlinear_s = sum(e.nonlinear_s for e in rep.events)
    task_s = sum(x.total_s for x in c) + sum(e.total_s for e in rep.events)
    return {"compile_s": compile_s, "sma_s": sma_s, "nonlinear_s": nonlinear_s,
            "other_s": task_s - compile_s - sma_s - nonlinear_s, "task_s": task_s, "wall_s": rep.wall_s}
