"""`stlc compile SPEC --plant PLANT`: the cheapest schedule that meets the spec, checked."""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
import sys
import time
from typing import Any

import click

from stlc.cli import main
from stlc.cli.common import FiniteFloat, err, guarded, out, set_option, split_sets
from stlc.cli.verify import check_output, check_plot_suffix, writing
from stlc.errors import PlantError

PROGRESS_EVERY_S = 0.5
AUTO_MARGIN_TIME_LIMIT_S = 60.0
EXPLAIN_MIN_S = 0.5  # with less of --time-limit left, an infeasible spec is not explained
HINT_AFTER_S = 30.0  # a solve without --time-limit that runs this long is told how to stop it


def _parse_margins(values: tuple[str, ...], requirements: list[str]) -> tuple[float, dict[str, float]]:
    """`--margin R` for all requirements, or `--margin NAME=R` per requirement (repeatable).

    Checked before any solve: a finite number, a requirement the spec has, each given once.
    """
    overall: float | None = None
    per: dict[str, float] = {}
    for v in values:
        name, eq, num = v.rpartition("=")
        name = name.strip()
        try:
            x = float(num)
        except ValueError:
            raise click.BadParameter(f"expected a number or NAME=NUMBER, got {v!r}", param_hint="--margin") from None
        if not math.isfinite(x):
            raise click.BadParameter(f"expected a finite number, got {v!r}", param_hint="--margin")
        if eq and not name:
            raise click.BadParameter(f"expected NAME=NUMBER, got {v!r} (no requirement name)", param_hint="--margin")
        if eq and name not in requirements:
            hint = difflib.get_close_matches(name, requirements, n=1)
            raise click.BadParameter(f"the spec has no requirement {name!r}"
                                     + (f"; did you mean {hint[0]!r}?" if hint else "")
                                     + f" (it has {', '.join(requirements)})", param_hint="--margin")
        if (name in per) if eq else (overall is not None):
            raise click.BadParameter(f"{'margin for ' + repr(name) if eq else 'the overall margin'} given twice",
                                     param_hint="--margin")
        if eq:
            per[name] = x
        else:
            overall = x
    return overall or 0.0, per


def _without_schedule(res, core, plant, spec: str, plant_path: str, solver: str, params: dict, keys: dict):
    """The schedule.json of a solve that found no schedule: its status, the model and solver, where from."""
    from stlc.compiler import file_sha256
    from stlc.schedule import Schedule

    sv = res.solve
    return Schedule(
        status="infeasible" if res.status.value == "infeasible" else "timeout", objective=None, effort=0,
        startups=0, ts=float(plant.ts), horizon=float(plant.horizon), inputs={}, signals={}, robustness={},
        solver={"name": solver, "time_s": float(sv.time_s), "gap": sv.gap, "bound": sv.bound,
                "build_s": float(res.build_time_s), "detail": sv.detail},
        model=res.model,
        spec={"path": core.path, "sha256": file_sha256(spec), "params": dict(params), "abspath": os.path.abspath(spec)},
        plant={"path": plant.path, "sha256": plant.sha256 or file_sha256(plant_path), "overrides": dict(keys),
               "abspath": os.path.abspath(plant_path)},
        margins=dict(res.encoding.margins))


def _show_spec_warnings(spec: str, plant: Any, params: dict[str, str]) -> None:
    """The lint warnings a compile should not hide (a window past the horizon is cut there)."""
    from stlc.dsl import read_spec_text
    from stlc.dsl.check import lint_text
    from stlc.source import Severity

    report = lint_text(read_spec_text(spec), path=spec, ts=plant.ts, horizon_steps=plant.steps,
                       signal_units={n: s.unit for n, s in plant.signals.items()}, params=params)
    for d in report.diagnostics:
        if d.severity is Severity.WARNING and d.code in ("W202", "W203", "W204", "W205"):
            click.echo(d.render(report.source), err=True)


@main.command()
@click.argument("spec", type=click.Path(dir_okay=False))
@click.option("--plant", "plant_path", required=True, type=click.Path(dir_okay=False), help="Plant file (TOML).")
@set_option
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
@guarded
def compile(spec: str, plant_path: str, sets: tuple[str, ...], solver: str, time_limit: float | None,
            margin: tuple[str, ...], maximize_robustness: bool, cost_cap: float | None, output: str | None,
            as_json: bool, plot: str | None, emit: str | None, verify_model: str | None, auto_margin: bool,
            margin_tol: float, force: bool) -> None:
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
    params, keys = split_sets(sets)
    plant = _load_plant(plant_path, keys, verify_model)
    core = _load_spec(spec, plant, params)
    base, per = _parse_margins(margin, [r.name for r in core.requirements])
    margins: dict[str, float] | float = {r.name: base for r in core.requirements} | per if per else base
    if emit == "milp":
        _emit(core, plant, margins, maximize_robustness, cost_cap, output, force)
        return
    printer = _ProgressPrinter(hint=time_limit is None and not auto_margin)
    try:
        res, time_limit = _solve(core, plant, spec_params=dict(params), plant_overrides=dict(keys), solver=solver,
                                 time_limit=time_limit, margins=margins, maximize_robustness=maximize_robustness,
                                 cost_cap=cost_cap, auto_margin=auto_margin, verify_model=verify_model,
                                 margin_tol=margin_tol, as_json=as_json, progress=printer, started_at=started,
                                 force=force)
    except KeyboardInterrupt:
        printer.interrupted()
        sys.exit(130)
    from stlc.report.compile import model_size

    err.print(f"model: {model_size(res.model)}", markup=False)
    if res.schedule is None:
        _no_schedule(res, core, plant, margins=margins, solver=solver, time_limit=time_limit, as_json=as_json,
                     plot=plot, started_at=started, output=None if auto_margin else output,
                     record=lambda: _without_schedule(res, core, plant, spec, plant_path, solver, params, keys))
        sys.exit(1)
    # Paths are recorded as typed; the absolute ones let `stlc verify` run from any folder.
    schedule = dataclasses.replace(
        res.schedule, spec={**res.schedule.spec, "abspath": os.path.abspath(spec)},
        plant={**res.schedule.plant, "abspath": os.path.abspath(plant_path)})
    _show(schedule, plant, as_json)
    short = {q: r for q, r in schedule.robustness.items() if r < schedule.margins.get(q, 0.0) - 1e-9}
    if short:  # only --maximize-robustness returns such a schedule: the best one, but it fails the spec
        err.print(f"the spec is not met: {', '.join(f'{q} {r:+.4g} < margin {schedule.margins.get(q, 0.0):g}' for q, r in short.items())}"
                  + (f" (the most robust schedule within --cost-cap {cost_cap:g})" if cost_cap is not None else ""),
                  markup=False)
        _save(output, schedule, as_json)
        sys.exit(1)
    holds = True
    if verify_model is not None and not auto_margin:
        from stlc.cli.robust import verify_compiled

        # With --json, stdout carries only the schedule JSON; the human verdicts go to stderr.
        holds = verify_compiled(core, plant, schedule, verify_model, err if as_json else None, plot=plot)
    elif plot is not None:
        from stlc.cli.robust import verify_compiled

        # The auto-margin search already printed its verdicts; a bare compile shows the prediction.
        verify_compiled(core, plant, schedule, str(verify_model) if auto_margin else "afr", plot=plot, table=False)
    # Written last: a replay or a figure that fails (exit 2 or 3) leaves no schedule behind,
    # a verdict that fails (exit 1) does; that schedule is the answer, and worth a look.
    _save(output, schedule, as_json)
    if not holds:
        sys.exit(1)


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


def _load_plant(plant_path: str, keys: dict[str, str], verify_model: str | None) -> Any:
    """The plant, refused before any spec or solve if it cannot be compiled or verified as asked."""
    from stlc.plant.load import check_schedulable, load_plant

    plant = load_plant(plant_path, overrides=keys)
    check_schedulable(plant, keys)  # before any array of the horizon's length
    if verify_model is not None:
        from stlc.verify import check_model_choice, make_models

        check_model_choice(plant, verify_model, "--verify")  # before the solve, not after it
        make_models(plant, verify_model)  # a model that cannot be initialised, too (milliseconds)
    continuous = [(i, u.name) for i, u in enumerate(plant.inputs) if not u.boolean]
    if continuous:  # say so before the spec and the solver, with the key to look at
        i, name = continuous[0]
        raise PlantError(f"input {name!r} is continuous (boolean = false); stlc compile schedules Boolean "
                         f"inputs only, so a plant to compile must have only boolean inputs"
                         + (f" ({len(continuous)} continuous: {', '.join(n for _, n in continuous)})" if len(continuous) > 1 else ""),
                         path=plant.path, key=f"input[{i}]")
    return plant


def _load_spec(spec: str, plant: Any, params: dict[str, str]) -> Any:
    from stlc.dsl import load_spec

    core = load_spec(spec, ts=plant.ts, params=params, signal_units={n: s.unit for n, s in plant.signals.items()})
    _show_spec_warnings(spec, plant, params)
    return core


def _emit(core: Any, plant: Any, margins: Any, maximize_robustness: bool, cost_cap: float | None,
          output: str | None, force: bool) -> None:
    """`--emit milp`: the model's text dump, on stdout or to -o (refused like its compile when
    the model is over the size budget)."""
    from stlc.encode import build_model, check_size, predict_size
    from stlc.milp import dump

    if not force:
        check_size(predict_size(core, plant, margins=margins), plant)

    enc = build_model(core, plant, margins=margins, maximize_robustness=maximize_robustness, cost_cap=cost_cap)
    text = dump(enc.model)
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
        gap = "-" if p.gap is None else f"{100 * p.gap:.2f}%"
        inc = "-" if p.incumbent is None else f"{p.incumbent:g}"
        bound = "-" if p.bound is None else f"{p.bound:g}"
        err.print(f"  {p.time_s:7.1f} s  incumbent {inc}  bound {bound}  gap {gap}", markup=False, highlight=False)

    def interrupted(self) -> None:
        # HiGHS (through MathOpt) cannot be stopped with its incumbent, so an interrupted
        # solve has no schedule to write; say what it had reached and how to keep one.
        p = self.last
        reached = "" if p is None or p.incumbent is None else (
            f" (best cost seen {p.incumbent:g}" + ("" if p.bound is None else f", bound {p.bound:g}") + ")")
        err.print(f"interrupted after {time.perf_counter() - self.started:.1f} s{reached}: no schedule written; "
                  "--time-limit S stops a solve with its best schedule", markup=False)


def _no_schedule(res: Any, core: Any, plant: Any, *, margins: Any, solver: str, time_limit: float | None,
                 as_json: bool, plot: str | None, output: str | None, record: Any, started_at: float) -> None:
    """What a solve without a schedule says: why the spec is infeasible, or that time ran out;
    `-o` (when given) records the outcome, from `record()`."""
    from stlc.schedule import write_schedule

    deadline = None if time_limit is None else started_at + time_limit
    if res.status.value == "infeasible" and deadline is not None and deadline - time.perf_counter() < EXPLAIN_MIN_S:
        err.print("infeasible (no time left within --time-limit to look for the requirements that clash)",
                  markup=False)
    elif res.status.value == "infeasible":
        from stlc.explain import explain_infeasible

        err.print("infeasible: looking for the requirements that clash ...", markup=False)
        ex = explain_infeasible(core, plant, margins=margins, solver=solver,
                                time_limit_s=max(5.0, (time_limit or 30.0) / 4), deadline=deadline)
        click.echo(ex.render(core, plant.ts), err=True)
        if as_json:
            import json

            click.echo(json.dumps({"status": "infeasible", **ex.as_dict(core, plant.ts)}, indent=1))
    elif "ended the build" in res.solve.detail:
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
            write_schedule(output, record())
        err.print(f"wrote {output} (status {res.status.value}, no schedule)", markup=False)


def _show(schedule: Any, plant: Any, as_json: bool) -> None:
    """The schedule JSON on stdout, or the rich report."""
    if as_json:
        from stlc.schedule import to_json

        click.echo(to_json(schedule), nl=False)
    else:
        from stlc.report.compile import render

        out.print(render(schedule, units={n: sig.unit for n, sig in plant.signals.items()}, width=out.width))


def _save(output: str | None, schedule: Any, as_json: bool) -> None:
    from stlc.schedule import write_schedule

    if output:
        with writing(output):
            write_schedule(output, schedule)
        if not as_json:  # stdout carries only the JSON
            out.print(f"wrote {output}", markup=False)


def _solve(core, plant, *, spec_params: dict, plant_overrides: dict, solver: str, time_limit: float | None,
           margins, maximize_robustness: bool, cost_cap: float | None, auto_margin: bool, verify_model,
           margin_tol: float, as_json: bool, progress, started_at: float, force: bool):
    """The compile itself (or the auto-margin search of compiles), with what it says on stderr;
    returns the result and the time limit each compile had."""
    from stlc.compiler import compile_schedule

    if auto_margin:
        from stlc.cli.robust import run_auto_margin

        if time_limit is None:
            # A tightened spec can take a solver minutes to prove optimal; the search needs
            # schedules, not proofs, so each compile gets a limit unless one is given.
            time_limit = AUTO_MARGIN_TIME_LIMIT_S
            err.print(f"auto-margin: each compile stops after {time_limit:g} s with its best schedule "
                      "(--time-limit to change)", markup=False)
        search = run_auto_margin(core, plant, model=str(verify_model), tol=margin_tol, solver=solver,
                                 time_limit_s=time_limit, spec_params=spec_params, plant_overrides=plant_overrides,
                                 console=err if as_json else None, progress=progress)
        if search.best is None:
            sys.exit(1)
        res = search.best
    else:
        building = _BuildProgress()

        def on_build(est: Any) -> None:
            if est.over_budget():  # only with --force: a refused one raised ModelTooLarge
                err.print(f"warning: the model is over the size budget ({'; '.join(est.over_budget())}); "
                          "building it anyway (--force)", markup=False)
            building.restart()
            err.print(f"building the model: about {est.variables:,} variables, {est.rows:,} rows, "
                      f"{est.nonzeros:,} nonzeros (T = {est.steps:,} steps x {est.inputs} inputs) ...", markup=False)

        def on_solve() -> None:
            building.close()
            err.print(f"{solver}: solving ...", markup=False)
            if maximize_robustness:
                from stlc.compiler import TIE_LIMIT_S

                err.print("maximising the smallest robustness, then the cheapest schedule that keeps it "
                          f"(that second solve: up to {time_limit or TIE_LIMIT_S:g} s)", markup=False)

        try:
            res = compile_schedule(core, plant, solver=solver, time_limit_s=time_limit, margins=margins,
                                   maximize_robustness=maximize_robustness, cost_cap=cost_cap, progress=progress,
                                   spec_params=spec_params, plant_overrides=plant_overrides, started_at=started_at,
                                   force=force, on_build=on_build, build_progress=building, on_solve=on_solve)
        finally:
            building.close()
    return res, time_limit
