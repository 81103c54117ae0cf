"""`stlc sweep SWEEP.toml -o DIR` and `stlc sweep show DIR`: a study over operating points.

Dask and pyarrow are imported inside the commands, so that `stlc --help` and every other
command start without them.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import click
from rich.table import Table

from stlc.cli import main
from stlc.cli.common import Count, err, guarded, out
from stlc.cli.outputs import check_output, check_plot_suffix, writing


class _SweepGroup(click.Group):
    """`stlc sweep SWEEP.toml ...` runs a sweep (the `run` subcommand); `stlc sweep show DIR` shows one."""

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        if args and args[0] not in self.commands and not args[0].startswith("-"):
            args = ["run", *args]
        return super().parse_args(ctx, args)


@main.group(cls=_SweepGroup)
def sweep() -> None:
    """One spec over many operating points: `stlc sweep SWEEP.toml -o DIR`, then `stlc sweep show DIR`.

    The sweep file names the spec, the base plant and the axes (docs/sweep.md).
    """


@sweep.command("run")
@click.argument("sweep_file", metavar="SWEEP.toml", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "results", required=True, type=click.Path(file_okay=False),
              help="Results folder (a Parquet dataset, one part file per point); re-running adds the missing points.")
@click.option("--workers", type=Count(min=1), metavar="N",
              help="Worker processes of the local cluster [default: the number of cores].")
@click.option("--scheduler", metavar="ADDRESS", help="Run on the Dask cluster at ADDRESS (tcp://host:8786) instead.")
@click.option("--retry-failed", is_flag=True, help="Compute again the points whose row has status error.")
@guarded
def run(sweep_file: str, results: str, workers: int | None, scheduler: str | None, retry_failed: bool) -> None:
    """Compile (and verify) SWEEP.toml's every point, streaming each finished point into -o DIR.

    Exit 0 when every point has its row (a point that failed is a row with status error),
    2 on a bad sweep file or results folder, 130 when interrupted (143 on SIGTERM; the finished points stay).
    """
    from stlc.sweep.file import load_sweep
    from stlc.sweep.run import run_sweep

    if workers is not None and scheduler is not None:
        raise click.UsageError("--workers sizes the local cluster; with --scheduler the cluster has its own workers")
    check_output(f"{results.rstrip('/')}/_sweep.json", "-o", (sweep_file,))
    sw = load_sweep(sweep_file)
    printer = _Printer()
    try:
        res = run_sweep(sw, results, workers=workers, scheduler=scheduler, retry_failed=retry_failed,
                        on_progress=printer.update, on_start=printer.start)
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM (stlc.cli.signals): the finished points stay
        printer.stop()
        from stlc.sweep.store import done_keys

        err.print(f"interrupted: {printer.done} points written in this run ({len(done_keys(results))} in {results}); "
                  "run the same command again to compute the rest", markup=False)
        from stlc.cli import signals

        sys.exit(signals.exit_code(exc))
    printer.stop()
    rate = f", {60 * res.computed / res.wall_s:.1f} points/min" if res.computed and res.wall_s > 0 else ""
    where = f" on {res.workers} worker{'s' if res.workers != 1 else ''}" if res.computed else ""
    click.echo(f"{res.total} points: {res.skipped} already in {results}, {res.computed} computed"
               f"{f' ({res.failed} failed)' if res.failed else ''}{where} in {res.wall_s:.1f} s{rate}")
    if res.failed:
        click.echo(f"the failed points are rows with status error: stlc sweep show {results} shows their messages")


LOG_EVERY_S = 30.0  # without a terminal (a log file), a progress line this often


class _Printer:
    """The progress bar on stderr: points done, failed, running, and the ETA."""

    def __init__(self) -> None:
        self.progress: Any = None
        self.task: Any = None
        self.done = 0
        self.printed = time.perf_counter()

    def start(self, total: int, have: int, workers: int) -> None:
        if total == have:
            return
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        err.print(f"{total} points, {have} already done; {total - have} to compute on {workers} worker"
                  f"{'s' if workers != 1 else ''}", markup=False)
        self.progress = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(),
                                 TextColumn("failed {task.fields[failed]}  running {task.fields[running]}  "
                                            "ETA {task.fields[eta]}"), TimeElapsedColumn(), console=err,
                                 transient=False)
        self.task = self.progress.add_task("sweep", total=total - have, failed=0, running=0, eta="-")
        self.progress.start()

    def update(self, p: Any) -> None:
        if self.progress is None:
            return
        self.done = p.done
        eta = "-" if p.eta_s is None else time.strftime("%H:%M:%S", time.gmtime(p.eta_s))
        self.progress.update(self.task, completed=p.done, failed=p.failed, running=p.running, eta=eta)
        now = time.perf_counter()
        if not err.is_terminal and now - self.printed >= LOG_EVERY_S:  # a log file gets a line now and then
            self.printed = now
            err.print(f"  {p.done}/{p.todo} points, {p.failed} failed, {p.running} running, ETA {eta}", markup=False)

    def stop(self) -> None:
        if self.progress is not None:
            self.progress.stop()
            self.progress = None


@sweep.command("show")
@click.argument("results", metavar="RESULTS_DIR", type=click.Path(file_okay=False))
@click.option("--point", "points", multiple=True, metavar="KEY=VALUE",
              help="Only the points with this axis value (repeatable); one point: its schedule.")
@click.option("--plot", type=click.Path(dir_okay=False), metavar="FILE",
              help="Cost and feasibility over two axes, the feasibility boundary, the margin (.png, .svg, .pdf).")
@click.option("--x", "x_axis", metavar="AXIS", help="The plot's x axis [default: the first axis that varies].")
@click.option("--y", "y_axis", metavar="AXIS", help="The plot's y axis [default: the next one].")
@click.option("--export", type=click.Path(dir_okay=False), metavar="FILE",
              help="Write the point's schedule.json (one point, given by --point), for stlc verify.")
@click.option("--limit", type=Count(min=1), default=200, show_default=True, help="Rows shown in the table.")
@click.option("--report", type=click.Path(dir_okay=False), metavar="FILE.html",
              help="One self-contained HTML report of the points shown: the worst robustness per requirement, "
                   "every point, the figure.")
@guarded
def show(results: str, points: tuple[str, ...], plot: str | None, x_axis: str | None, y_axis: str | None,
         export: str | None, limit: int, report: str | None) -> None:
    """The results of a sweep: a table of the points, one point's schedule, a figure, a report."""
    from stlc.cli.report import check_report_path
    from stlc.sweep.store import read_manifest, read_table

    check_plot_suffix(plot)
    check_output(plot, "--plot")
    check_output(export, "--export")
    check_report_path(report, others=(plot, export))
    man = read_manifest(results)
    axes = [a["key"] for a in man["axes"]]
    reqs = list(man["requirements"])
    rows = read_table(results).to_pylist()
    wanted = _parse_points(points, axes)
    rows = sorted((r for r in rows if all(_matches(r.get(k), v) for k, v in wanted)),
                  key=lambda r: tuple(_order(r.get(k)) for k in axes))
    if not rows:
        raise click.BadParameter(f"no point of {results} has {', '.join(points)}", param_hint="--point")
    if export is not None:
        _export(export, rows, points)
    if len(rows) == 1 and points:
        _show_point(rows[0], axes, reqs)
    else:
        _print_wide(_table(rows, axes, reqs, limit, man))
    if plot is not None:
        _plot(plot, rows, axes, reqs, x_axis, y_axis, f"{Path(str(man.get('sweep'))).name} ({len(rows)} points)")
    if report is not None:
        from stlc.cli.study_report import sweep_report

        try:
            figure: tuple[str, str | None, list[str]] | None = _plot_axes(rows, axes, x_axis, y_axis)
        except click.UsageError:  # too many panels for one figure: the report goes without it
            figure = None
        sweep_report(report, results_dir=results, man=man, rows=rows, axes=axes, reqs=reqs, figure=figure)
        err.print(f"report written to {report}", markup=False)


def _parse_points(points: tuple[str, ...], axes: list[str]) -> list[tuple[str, Any]]:
    from stlc.plant.overrides import parse_value
    from stlc.plant.schema import did_you_mean

    out_: list[tuple[str, Any]] = []
    for p in points:
        key, eq, value = p.partition("=")
        key = key.strip()
        if not eq or not key:
            raise click.BadParameter(f"expected KEY=VALUE, got {p!r}", param_hint="--point")
        if key not in axes:
            raise click.BadParameter(f"{key!r} is not an axis of this sweep{did_you_mean(key, axes)} "
                                     f"(its axes: {', '.join(axes)})", param_hint="--point")
        out_.append((key, parse_value(value.strip())))
    return out_


def _matches(have: Any, want: Any) -> bool:
    if isinstance(have, bool) or isinstance(want, bool) or isinstance(have, str) or isinstance(want, str):
        return have == want or (isinstance(have, str) and str(want) == have)
    if isinstance(have, (int, float)) and isinstance(want, (int, float)):
        return math.isclose(have, want, rel_tol=1e-9, abs_tol=1e-12)
    return False


def _order(v: Any) -> tuple[int, Any]:
    return (0, v) if isinstance(v, (int, float)) and v is not None else (1, str(v))


def _fmt(v: Any, spec: str = "g") -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return format(v, spec)
    return str(v)


def _worst(r: dict[str, Any], prefix: str, reqs: list[str]) -> float | None:
    from stlc.sweep.plot import worst

    return worst(r, prefix, reqs)


def _status(r: dict[str, Any]) -> str:
    s = str(r.get("status"))
    color = {"optimal": "green", "feasible": "yellow", "timeout": "yellow"}.get(s, "red")
    if r.get("schedule") is None and s in ("timeout", "feasible"):
        color = "red"
    return f"[{color}]{s}[/]"


def _table(rows: list[dict[str, Any]], axes: list[str], reqs: list[str], limit: int, man: dict[str, Any]) -> Table:
    margins = bool(man.get("options", {}).get("auto_margin"))
    nonlinear = man.get("options", {}).get("verify") in ("nonlinear", "both")
    t = Table(title=f"{len(rows)} points of {man.get('sweep')}")
    for a in axes:  # a long dotted key is headed on two lines, split at its last dot
        head, dot, tail = a.rpartition(".")
        t.add_column(f"{head}.\n{tail}" if dot and len(a) > 12 else a, justify="right", no_wrap=True)
    cols = ["status", "cost", "effort", "start-ups", "solve \\[s]", "gap", "worst ρ\nAFR"]
    cols += ["worst ρ\nnonlinear"] if nonlinear else []
    cols += ["margin"] if margins else []
    for c in cols:
        t.add_column(c, justify="left" if c == "status" else "right", no_wrap=True)
    t.add_column("message", overflow="fold", min_width=20, max_width=80)
    for r in rows[:limit]:
        cells = [_fmt(r.get(a)) for a in axes]
        cells += [_status(r), _fmt(r.get("objective")), _fmt(r.get("effort")), _fmt(r.get("startups")),
                  _fmt(r.get("solve_s"), ".2f"), "-" if r.get("gap") is None else f"{100 * r['gap']:.1f}%",
                  _fmt(_worst(r, "rho_afr", reqs), "+.4f")]
        if nonlinear:
            w = _worst(r, "rho_nonlinear", reqs)
            cells.append("-" if w is None else f"[{'green' if w >= 0 else 'red'}]{w:+.4f}[/]")
        if margins:
            cells.append(_fmt(_worst(r, "margin", reqs), ".4f"))
        msg = str(r.get("message") or "")
        cells.append(msg.splitlines()[0][:200] if msg else "")
        t.add_row(*cells)
    if len(rows) > limit:
        t.caption = f"{len(rows) - limit} more rows (--limit, --point; pandas.read_parquet reads them all)"
    return t


def _print_wide(table: Table) -> None:
    """Numbers are never cut: on a console narrower than the table, its lines run past the edge."""
    from rich.text import Text

    cols = table.columns[:-1]  # all but the message, which folds
    widest = [max([Text.from_markup(line).cell_len for line in str(c.header).splitlines()]
                  + [Text.from_markup(str(cell)).cell_len for cell in c.cells]) for c in cols]
    need = sum(widest) + 3 * len(table.columns) + 1 + 20
    if need <= out.width:
        out.print(table)
        return
    from rich.console import Console

    Console(width=need, highlight=False, soft_wrap=False, emoji=False).print(table)  # Console.print caps width at its own


def _schedule(row: dict[str, Any]) -> Any:
    from stlc.schedule import Schedule

    data = json.loads(row["schedule"])
    return Schedule(**data)


def _show_point(r: dict[str, Any], axes: list[str], reqs: list[str]) -> None:
    out.print("point: " + ", ".join(f"{a} = {_fmt(r.get(a))}" for a in axes) + f"  (key {r['key']})", markup=False)
    if r.get("schedule") is None:
        out.print(f"status {r.get('status')}: {r.get('message') or 'no schedule'}", markup=False)
        return
    from stlc.report.compile import render

    s = _schedule(r)
    out.print(render(s, units=_units(s), width=out.width))
    t = Table(title="robustness per requirement")
    t.add_column("requirement")
    for c in ("AFR", "nonlinear", "margin"):
        t.add_column(c, justify="right")
    for q in reqs:
        t.add_row(q, *(_fmt(r.get(f"{p}.{q}"), "+.4f") for p in ("rho_afr", "rho_nonlinear", "margin")))
    out.print(t)


def _units(s: Any) -> dict[str, str]:
    """The plant's signal units (for the report), from the plant the schedule records; none if it is gone."""
    from stlc.errors import StlcError
    from stlc.plant.load import load_plant

    try:
        plant = load_plant(s.plant.get("abspath") or s.plant["path"],
                           overrides={k: str(v) for k, v in (s.plant.get("overrides") or {}).items()})
    except (StlcError, OSError, KeyError):
        return {}
    return {n: sig.unit for n, sig in plant.signals.items()}


def _export(path: str, rows: list[dict[str, Any]], points: tuple[str, ...]) -> None:
    from stlc.fileio import atomic_write_text

    if len(rows) != 1:
        raise click.BadParameter(f"{len(rows)} points match {' '.join(points) or '(no --point)'}; give --point "
                                 "KEY=VALUE for every axis that varies", param_hint="--export")
    r = rows[0]
    if r.get("schedule") is None:
        raise click.BadParameter(f"the point has no schedule (status {r.get('status')}); nothing to export",
                                 param_hint="--export")
    with writing(path):
        atomic_write_text(path, r["schedule"])
    err.print(f"wrote {path} (stlc verify {path} replays it)", markup=False)


def _plot(path: str, rows: list[dict[str, Any]], axes: list[str], reqs: list[str], x: str | None, y: str | None,
          title: str) -> None:
    from stlc.sweep.plot import plot_sweep

    x, y, rest = _plot_axes(rows, axes, x, y)
    with writing(path):
        plot_sweep(path, rows, x=x, y=y, others=rest, requirements=reqs, title=title)
    err.print(f"plot written to {path}", markup=False)


def _plot_axes(rows: list[dict[str, Any]], axes: list[str], x: str | None, y: str | None
               ) -> tuple[str, str | None, list[str]]:
    """The figure's x and y axes (as given, else the first that vary) and the rest (its panel rows)."""
    from stlc.plant.schema import did_you_mean
    from stlc.sweep.plot import MAX_FACETS, facets

    varying = [a for a in axes if len({json.dumps(r.get(a)) for r in rows}) > 1]
    for opt, given in (("--x", x), ("--y", y)):
        if given is not None and given not in axes:
            raise click.BadParameter(f"{given!r} is not an axis{did_you_mean(given, axes)}", param_hint=opt)
    if x is not None and x == y:
        raise click.BadParameter("--x and --y must be different axes", param_hint="--y")
    rest = [a for a in varying if a not in (x, y)]
    if x is None:
        x = rest.pop(0) if rest else (axes[0] if y != axes[0] else axes[-1])
    if y is None and rest:
        y = rest.pop(0)
    n = len(facets(rows, rest))
    if n > MAX_FACETS:
        raise click.UsageError(f"{', '.join(rest)} {'take' if len(rest) > 1 else 'takes'} {n} values besides the "
                               f"plot's axes; fix {'them' if len(rest) > 1 else 'it'} with --point KEY=VALUE "
                               f"(at most {MAX_FACETS} panels rows)")
    return x, y, rest
