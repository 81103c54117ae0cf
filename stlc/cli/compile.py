"""`stlc compile SPEC --plant PLANT`: the cheapest schedule that meets the spec, checked."""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from stlc.cli import main
from stlc.cli.common import FiniteFloat, err, guarded, out, rounding_option, set_option, split_sets
from stlc.cli.outputs import check_output, check_plot_suffix, writing
from stlc.fileio import STDOUT

if TYPE_CHECKING:
    from stlc.pipeline import Spec

PROGRESS_EVERY_S = 0.5
HINT_AFTER_S = 30.0  # a solve without --time-limit that runs this long is told how to stop it


def _show_spec_warnings(spec: Spec) -> None:
    """The lowering's warnings a compile should not hide (a window past the horizon is cut there)."""
    for d in spec.result_warnings:
        click.echo(d.render(spec.source.source), err=True)


@main.command()
@click.argument("spec", type=click.Path(dir_okay=False))
@click.option("--plant", "plant_path", required=True, type=click.Path(dir_okay=False), help="Plant file (TOML).")
@set_option
@rounding_option
@click.option("--solver", type=click.Choice(["highs", "scip", "cpsat"]), default="highs", show_default=True)
@click.option("--time-limit", "time_limit", type=FiniteFloat(min=0, min_open=True), metavar="S", help="Stop after S seconds with the best schedule (status timeout).")
@click.option("--margin", "margin", multiple=True, metavar="R|NAME=R", help="Require robustness >= R (may be negative); NAME=R for one requirement. Repeatable.")
@click.option("--maximize-robustness", is_flag=True, help="Maximise the smallest (robustness - margin) instead of minimising cost; exit 1 if even the best falls short.")
@click.option("--cost-cap", type=FiniteFloat(min=0), metavar="C", help="With --maximize-robustness: cost at most C.")
@click.option("-o", "--output", type=click.Path(dir_okay=False), help="Write schedule.json here (with --emit: the MILP).")
@click.option("--json", "as_json", is_flag=True, help="Print the schedule JSON instead of the report.")
@click.option("--plot", type=click.Path(dir_okay=False), metavar="FILE",
              help="Write a figure of the schedule and its response (.png, .svg or .pdf): the predicted AFR "
                   "response, or the --verify models' replay.")
@click.option("--emit", type=click.Choice(["milp"]), help="Print the MILP (text dump) and stop.")
@click.option("--verify", "verify_model", type=click.Choice(["nonlinear", "afr", "both"]),
              help="Replay the schedule on this model and report each requirement there (exit 1 if one fails).")
@click.option("--auto-margin", is_flag=True,
              help="With --verify: tighten the margins until the verifying model meets the spec (docs/verify.md).")
@click.option("--margin-tol", type=FiniteFloat(min=0, min_open=True), default=1e-3, show_default=True,
              metavar="R", help="With --auto-margin: how closely to bracket the smallest margin.")
@click.option("--force", is_flag=True,
              help="Build a model over the size budget (docs/compiler.md) after a warning, instead of refusing it.")
@click.option("--report", type=click.Path(dir_okay=False), metavar="FILE.html",
              help="Write a self-contained HTML report (docs/report.md); also when there is no schedule.")
@click.option("--lns/--no-lns", "lns", default=True, show_default=True,
              help="Min-cost HiGHS: a neighbourhood search in a second process beside the exact search, "
                   "the cheaper schedule wins (docs/performance.md); --no-lns: the exact search alone.")
@click.option("--lns-seconds", type=FiniteFloat(min=0), default=None, metavar="S",
              help="The longest the neighbourhood search runs [default: until --time-limit; without one, "
                   "until it stalls].")
@click.option("--split-chain", is_flag=True,
              help="Min-cost: solve by the exact split along the recovery's chain of literals, one settle step "
                   "range at a time, best bound first (docs/compiler.md); no LNS worker. Plain without a chain.")
@guarded
def compile(spec: str, plant_path: str, sets: tuple[str, ...], solver: str, time_limit: float | None,
            margin: tuple[str, ...], maximize_robustness: bool, cost_cap: float | None, output: str | None,
            as_json: bool, plot: str | None, emit: str | None, verify_model: str | None, auto_margin: bool,
            margin_tol: float, force: bool, report: str | None, rounding: str | None, lns: bool,
            lns_seconds: float | None, split_chain: bool) -> None:
    """Compile SPEC into the cheapest Boolean support schedule for PLANT.

    Exit 0 with a schedule (optimal, or timeout with the best found), 1 when the spec cannot
    be met (explained) or no schedule was found in time, 2 on bad input, 130 when interrupted
    (Ctrl-C: nothing is written). --time-limit bounds the whole command but a --verify replay
    (docs/compiler.md); a model over the size budget is refused (exit 2) unless --force.
    """
    started = time.perf_counter()  # --time-limit counts from here: loading, building and solving
    _check_options(cost_cap=cost_cap, maximize_robustness=maximize_robustness, auto_margin=auto_margin,
                   verify_model=verify_model, emit=emit, as_json=as_json, margin=margin, plot=plot, output=output,
                   inputs=(spec, plant_path))
    from stlc.cli.report import check_report_path, compile_report
    from stlc.pipeline import CompileOptions, check_compilable, load_plant, load_spec
    from stlc.pipeline.options import LnsOptions, margins_from_text

    if report is not None and emit is not None:
        raise click.UsageError("--emit milp prints the model and stops; it does not go with --report")
    check_report_path(report, (spec, plant_path), (output, plot))

    params, keys = split_sets(sets)
    plant = load_plant(plant_path, keys, undotted=params)  # f_nominal=50: a top-level plant key
    check_compilable(plant, verify_model)  # before the spec, the solver and any array of the horizon's length
    lowered = load_spec(spec, plant, params=params, rounding=rounding)
    _show_spec_warnings(lowered)
    try:
        margins = margins_from_text(margin, lowered.requirements)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--margin") from None
    # The replay a plot draws: the --verify models', or the AFR's fine grid (the prediction).
    replay_on = verify_model or ("afr" if plot is not None or report is not None else None)
    options = CompileOptions(solver=solver, time_limit_s=time_limit, margins=margins,
                             maximize_robustness=maximize_robustness, cost_cap=cost_cap,
                             verify=None if auto_margin else replay_on, force=force,
                             lns=LnsOptions(enabled=lns, lns_s=lns_seconds), split_chain=split_chain)
    if emit == "milp":
        _emit(lowered, plant, options, output)
        return
    # With --json or -o -, stdout carries the JSON alone: the tables go to stderr.
    piped = as_json or output == STDOUT
    printer = _ProgressPrinter(hint=time_limit is None and not auto_margin)
    try:
        res, time_limit, search = _solve(lowered, plant, options, auto_margin=auto_margin, verify_model=verify_model,
                                         margin_tol=margin_tol, as_json=piped, plot=plot or report, progress=printer,
                                         started_at=started)
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM (stlc.cli.signals): nothing is written
        from stlc.cli import signals

        printer.interrupted("terminated" if isinstance(exc, signals.Terminated) else "interrupted")
        sys.exit(signals.exit_code(exc))
    if res is not None and not auto_margin and not maximize_robustness:
        printer.finished(res.record)
    from stlc.report.compile import model_size

    def write_report(outcome: Any) -> None:
        if report is not None:
            compile_report(report, spec=lowered, plant=plant, outcome=outcome, search=search, time_limit=time_limit,
                           verified=verify_model is not None)
            err.print(f"report written to {report}", markup=False)

    if res is None:  # an auto-margin search without a passing schedule (its table said why)
        write_report(None)
        sys.exit(1)
    err.print(f"model: {model_size(res.model)}", markup=False)
    if res.schedule is None:
        _no_schedule(res, plant, time_limit=time_limit, as_json=as_json, plot=plot,
                     output=None if auto_margin else output)
        write_report(res)
        sys.exit(1)
    schedule = res.schedule
    _show(schedule, plant, as_json, err if piped else out)
    if res.short:  # only --maximize-robustness returns such a schedule: the best one, but it fails the spec
        err.print(f"the spec is not met: {', '.join(f'{q} {r:+.4g} < margin {schedule.margins.get(q, 0.0):g}' for q, r in res.short.items())}"
                  + (f" (the most robust schedule within --cost-cap {cost_cap:g})" if cost_cap is not None else ""),
                  markup=False)
        write_report(res)
        _save(output, schedule, as_json)
        sys.exit(1)
    holds = True
    if res.verification is not None:
        # With --json, stdout carries only the schedule JSON; the human verdicts go to stderr.
        # The auto-margin search already printed its verdicts; a bare compile shows the prediction.
        if verify_model is not None and not auto_margin:
            from stlc.cli.verify import print_verification

            print_verification(res.verification, lowered.path, plant.path, err if piped else None)
            holds = res.verification.holds
        if plot is not None:
            _plot(plot, res.verification, lowered, plant, schedule)
    write_report(res)
    # Written last: a replay or a figure that fails (exit 2 or 3) leaves no schedule behind,
    # a verdict that fails (exit 1) does; that schedule is the answer, and worth a look.
    _save(output, schedule, as_json)
    if not holds:
        sys.exit(1)


def _plot(plot: str, ver: Any, spec: Any, plant: Any, schedule: Any) -> None:
    from stlc.cli.report import plant_context
    from stlc.report.plot import figure_title, plot_verification

    names = plant.input_names
    title = figure_title(f"{Path(spec.path).name} on {plant.name}", status=schedule.status,
                         gap=schedule.solver.get("gap"),
                         sets={**(schedule.spec.get("params") or {}), **(schedule.plant.get("overrides") or {})})
    with writing(plot):
        plot_verification(plot, spec.core, ver, schedule.matrix(names), names, title=title,
                          **plant_context(plant.linear))
    err.print(f"plot written to {plot}", markup=False)


def _check_options(*, cost_cap: float | None, maximize_robustness: bool, auto_margin: bool, verify_model: str | None,
                   emit: str | None, as_json: bool, margin: tuple[str, ...], plot: str | None, output: str | None,
                   inputs: tuple[str, str]) -> None:
    """Every refusal that needs no file read: option combinations, and the output paths."""
    if cost_cap is not None and not math.isfinite(cost_cap):
        raise click.BadParameter(f"expected a finite cost, got {cost_cap}", param_hint="--cost-cap")
    if cost_cap is not None and not maximize_robustness:
        raise click.UsageError("--cost-cap needs --maximize-robustness")
    if auto_margin and (verify_model is None or verify_model == "both" or maximize_robustness):
        raise click.UsageError("--auto-margin needs --verify nonlinear (or afr), without --maximize-robustness")
    if as_json and output == STDOUT:
        raise click.UsageError("--json and -o - both print the schedule on standard output; give one of them")
    if emit is not None and (as_json or verify_model is not None):
        raise click.UsageError("--emit milp prints the model and stops; it does not go with --json or --verify")
    if (click.get_current_context().get_parameter_source("margin_tol") is not click.core.ParameterSource.DEFAULT
            and not auto_margin):
        raise click.UsageError("--margin-tol only applies with --auto-margin")
    if auto_margin and margin:
        raise click.UsageError("--auto-margin chooses the margins itself; drop --margin (or drop --auto-margin)")
    check_output(output, "-o", inputs)
    if plot is not None:
        if emit is not None:
            raise click.UsageError("--emit milp prints the model and stops; it does not go with --plot")
        check_plot_suffix(plot)
        check_output(plot, "--plot", inputs)
        if output and os.path.realpath(plot) == os.path.realpath(output):  # atomic_open follows links
            raise click.BadParameter("the plot and the schedule (-o) must be different files", param_hint="--plot")


def _emit(spec: Any, plant: Any, options: Any, output: str | None) -> None:
    """`--emit milp`: the model's text dump, on stdout or to -o."""
    from stlc.pipeline import emit_milp

    text = emit_milp(spec, plant, options)
    if output:  # -o with --emit: the dump goes to the file, not a schedule
        from stlc.fileio import atomic_write_text

        with writing(output):
            atomic_write_text(output, text)
        err.print(f"wrote the MILP to {output}", markup=False)
    else:
        click.echo(text, nl=False)


BAR_AFTER_S = 1.0  # a build that takes longer than this gets a progress bar


class _BuildProgress:
    """"building" on stderr, and a bar for a build that takes more than BAR_AFTER_S (a short one
    prints its one line only); closed when the solver starts, or on any way out."""

    def __init__(self) -> None:
        self.started = time.perf_counter()
        self.bar: Any = None
        self.task: Any = None

    def restart(self) -> None:
        self.close()
        self.started = time.perf_counter()

    def __call__(self, fraction: float) -> None:
        if self.bar is None:
            if fraction >= 1.0 or time.perf_counter() - self.started < BAR_AFTER_S:
                return
            from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn

            self.bar = Progress(TextColumn("  building"), BarColumn(), TaskProgressColumn(), TimeElapsedColumn(),
                                console=err, transient=True)
            self.task = self.bar.add_task("building", total=1.0)
            self.bar.start()
        self.bar.update(self.task, completed=fraction)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()
            self.bar = None


class _ProgressPrinter:
    """The solver's progress on stderr, at most every PROGRESS_EVERY_S; remembers the last report
    so that an interrupted solve can say what it had reached."""

    def __init__(self, *, hint: bool):
        self.hint = hint  # no --time-limit: say once, after HINT_AFTER_S, how to stop
        self.last: Any = None
        self.printed_at = 0.0
        self.shown: tuple[str, str, str] | None = None  # incumbent, bound, gap of the last line printed
        self.started = time.perf_counter()

    def __call__(self, p: Any) -> None:
        self.last = p
        now = time.perf_counter()
        if now - self.printed_at < PROGRESS_EVERY_S:
            return
        self.printed_at = now
        if self.hint and p.time_s >= HINT_AFTER_S:
            self.hint = False
            err.print("  (no --time-limit: this runs until the schedule is proven optimal; Ctrl-C stops it "
                      "without a schedule, --time-limit S stops it with the best one found)", markup=False)
        self._line(p.time_s, p.incumbent, p.bound, p.gap)

    def _line(self, time_s: float, incumbent: float | None, bound: float | None, gap: float | None) -> None:
        shown = ("-" if incumbent is None else f"{incumbent:g}", "-" if bound is None else f"{bound:g}",
                 "-" if gap is None else f"{100 * gap:.2f}%")
        self.shown = shown
        err.print(f"  {time_s:7.1f} s  incumbent {shown[0]}  bound {shown[1]}  gap {shown[2]}", markup=False,
                  highlight=False)

    def finished(self, record: Any) -> None:
        """The solve's final numbers as a last progress line, when lines were shown and the last
        one is not them (the solver ends after its last report): the report's gap is that line's."""
        if self.shown is None:
            return
        sv = record.solver
        final = ("-" if record.objective is None else f"{record.objective:g}",
                 "-" if sv.get("bound") is None else f"{sv['bound']:g}",
                 "-" if sv.get("gap") is None else f"{100 * sv['gap']:.2f}%")
        if final != self.shown:
            self._line(float(sv.get("time_s") or 0.0), record.objective, sv.get("bound"), sv.get("gap"))

    def interrupted(self, how: str = "interrupted") -> None:
        # HiGHS (through MathOpt) cannot be stopped with its incumbent, so an interrupted
        # solve has no schedule to write; say what it had reached and how to keep one.
        p = self.last
        reached = "" if p is None or p.incumbent is None else (
            f" (best cost seen {p.incumbent:g}" + ("" if p.bound is None else f", bound {p.bound:g}") + ")")
        err.print(f"{how} after {time.perf_counter() - self.started:.1f} s{reached}: no schedule written; "
                  "--time-limit S stops a solve with its best schedule", markup=False)


def _no_schedule(res: Any, plant: Any, *, time_limit: float | None, as_json: bool, plot: str | None,
                 output: str | None) -> None:
    """What a compile without a schedule says: why the spec is infeasible, or that time ran out;
    `-o` (when given) records the outcome."""
    from stlc.pipeline import CompileStatus
    from stlc.schedule import write_schedule

    if res.status is CompileStatus.INFEASIBLE and res.explanation is None:
        err.print("infeasible (no time left within --time-limit to look for the requirements that clash)",
                  markup=False)
    elif res.status is CompileStatus.INFEASIBLE:
        if res.explanation is not None:
            click.echo(res.explanation_text(), err=True)
            if as_json:
                import json

                click.echo(json.dumps({"status": "infeasible", **(res.explanation_dict() or {})}, indent=1))
    elif "ended the build" in str(res.record.solver.get("detail") or ""):
        err.print(f"the time limit of {time_limit:g} s ended the build, before any solve: no schedule; give a larger "
                  "--time-limit, or make the model smaller (a coarser schedule.ts, a shorter horizon)", markup=False)
    elif time_limit is None:
        err.print(f"the solver stopped without a schedule (status {res.status.value})", markup=False)
    else:
        err.print(f"no schedule found within the time limit of {time_limit:g} s; give a larger --time-limit",
                  markup=False)
    if plot is not None:
        err.print(f"no plot written to {plot}: there is no schedule", markup=False)
    if output:
        # A script that asked for -o finds the outcome there too (no inputs: nothing to verify).
        with writing(output):
            write_schedule(output, res.record)
        err.print(f"wrote {output} (status {res.status.value}, no schedule)", markup=False)


def _show(schedule: Any, plant: Any, as_json: bool, console: Any) -> None:
    """The schedule JSON on stdout, or the rich report on `console`."""
    if as_json:
        from stlc.schedule import to_json

        click.echo(to_json(schedule), nl=False)
    else:
        from stlc.report.compile import render

        console.print(render(schedule, units=plant.units, width=console.width))


def _save(output: str | None, schedule: Any, as_json: bool) -> None:
    from stlc.schedule import write_schedule

    if output:
        with writing(output):
            write_schedule(output, schedule)
        if not as_json and output != STDOUT:  # stdout carries only the JSON
            out.print(f"wrote {output}", markup=False)


def _solve(spec: Any, plant: Any, options: Any, *, auto_margin: bool, verify_model: str | None, margin_tol: float,
           as_json: bool, plot: str | None, progress: Any, started_at: float) -> tuple[Any, float | None, Any]:
    """The compile itself (or the auto-margin search of compiles), with what it says on stderr;
    returns the outcome (None when the search found no passing schedule), the time limit each
    compile had, and the search (None without --auto-margin). `plot`: a figure or report will
    draw the replay."""
    from stlc import pipeline
    from stlc.pipeline import Hooks, Stage

    building = _BuildProgress()

    def on_build(est: Any) -> None:
        if est.over_budget():  # only with --force: a refused one raised ModelTooLarge
            err.print(f"warning: the model is over the size budget ({'; '.join(est.over_budget())}); "
                      "building it anyway (--force)", markup=False)
        building.restart()
        err.print(f"building the model: about {est.variables:,} variables, {est.rows:,} rows, "
                  f"{est.nonzeros:,} nonzeros (T = {est.steps:,} steps x {est.inputs} inputs) ...", markup=False)

    def stage(s: Any, detail: str) -> None:
        if s is Stage.SOLVE:
            building.close()
            err.print(f"{options.solver}: solving ...", markup=False)
            if options.maximize_robustness:
                from stlc.pipeline.compiler import TIE_LIMIT_S

                err.print("maximising the smallest robustness, then the cheapest schedule that keeps it "
                          f"(that second solve: up to {options.time_limit_s or TIE_LIMIT_S:g} s)", markup=False)
        elif s is Stage.EXPLAIN:
            err.print("infeasible: looking for the requirements that clash ...", markup=False)
        elif s is Stage.VERIFY:
            if not spinner:  # made here: a compile without --verify imports none of rich's live display
                spinner.append(err.status("simulating ..."))
            spinner[0].update(f"simulating the {detail} model ...")
            spinner[0].start()

    spinner: list[Any] = []
    hooks = Hooks(progress=progress, stage=stage, on_build=on_build, build_progress=building)
    try:
        if not auto_margin:
            return pipeline.compile(spec, plant, options, hooks=hooks, started_at=started_at), options.time_limit_s, None
        from stlc.cli.margin_table import margin_table, on_step
        from stlc.pipeline import MarginOptions

        margin_options = MarginOptions(model=str(verify_model), tol=margin_tol,
                                       compile=dataclasses.replace(options, verify=verify_model if plot else None))
        if options.time_limit_s is None:
            err.print(f"auto-margin: each compile stops after {margin_options.time_limit_s:g} s with its best "
                      "schedule (--time-limit to change)", markup=False)
        err.print(f"auto-margin: compile, verify on the {verify_model} model, tighten (tolerance {margin_tol:g}) ...",
                  markup=False)
        search = pipeline.auto_margin(spec, plant, margin_options,
                                      hooks=Hooks(progress=progress, step=on_step([0])))
        (err if as_json else out).print(margin_table(search))
        return search.best, margin_options.time_limit_s, search
    finally:
        building.close()
        for status in spinner:
            status.stop()
