"""`stlc lint` and `stlc fmt`: the language's own commands."""

from __future__ import annotations

import dataclasses
import difflib
import json
import sys

import click

from stlc.cli import main
from stlc.cli.common import FiniteFloat, guarded, out, rounding_option, set_option, split_sets, stdout_is_terminal
from stlc.dsl import format_spec, read_spec, read_spec_text
from stlc.dsl.check import lint_text
from stlc.errors import SpecError
from stlc.fileio import atomic_write_text


@main.command()
@click.argument("spec", type=click.Path(dir_okay=False))
@click.option("--plant", type=click.Path(dir_okay=False), help="Check signals, units, ts and horizon against this plant.")
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True,
              help="text: diagnostics with carets; json: {path, errors, warnings, diagnostics} for scripts.")
@click.option("--json", "as_json", is_flag=True, help="The same as --format json (as in monitor, verify, plant show).")
@set_option
@rounding_option
@click.option("--f-nominal", "f_nominal", type=FiniteFloat(min=0, min_open=True), metavar="HZ",
              help="The nominal frequency `cycles` count in, without --plant (with it: the plant's f_nominal).")
@guarded
def lint(spec: str, plant: str | None, fmt: str, as_json: bool, sets: tuple[str, ...], rounding: str | None,
         f_nominal: float | None) -> None:
    """Report errors and warnings in SPEC.

    Exit 0 when there is no error (warnings allowed), 1 when there is one, 2 on bad input
    (a missing file, a bad plant).
    """
    fmt = "json" if as_json else fmt
    params, keys = split_sets(sets)
    if keys and plant is None:
        raise click.BadParameter(f"{', '.join(keys)}: a plant key needs --plant", param_hint="--set")
    text = read_spec_text(spec)
    ts = horizon = units = None
    inputs: frozenset[str] = frozenset()
    taken: dict[str, str] = {}
    ranges = None
    feedthrough: frozenset[str] = frozenset()
    bases: dict[str, float] = {}
    if plant is not None:
        from stlc.pipeline.ranges import value_range
        from stlc.plant.load import MAX_STEPS, load_plant_offering  # only when asked: lint works without plants

        loaded = load_plant_offering(plant, overrides=keys, undotted=params)
        lp, taken = loaded.plant, loaded.taken
        ts, horizon = lp.ts, lp.steps
        units = {name: s.unit for name, s in lp.signals.items()}
        inputs = frozenset(u.name for u in lp.inputs if u.boolean)
        ranges = value_range(lp) if lp.steps <= MAX_STEPS else None  # no schedule that long: no ranges either
        feedthrough = frozenset(n for n, s in lp.signals.items() if any(float(v) != 0.0 for v in s.d))
        bases = {n: float(s.base) for n, s in lp.signals.items() if s.base is not None}
        mg = lp.data.microgrid if lp.data is not None else None
        if f_nominal is None and mg is not None:
            f_nominal = float(mg.f_nominal)
    report = lint_text(text, path=spec, ts=ts, horizon_steps=horizon, signal_units=units, params=params, inputs=inputs,
                       f_nominal=f_nominal, rounding=rounding, ranges=ranges, feedthrough=feedthrough,
                       bases=bases)
    if taken:  # --set f_nominal=50 set the plant's top-level key: no spec param needed (as in compile)
        kept = tuple(d for d in report.diagnostics
                     if not (d.code == "E102" and any(d.message.startswith(f"--set {n}:") for n in taken)))
        report = dataclasses.replace(report, diagnostics=kept)
    if fmt == "json":
        payload = {
            "path": spec,
            "errors": report.errors,
            "warnings": report.warnings,
            "diagnostics": [d.as_dict() for d in report.diagnostics],
        }
        click.echo(json.dumps(payload, indent=2))
    else:
        for d in report.diagnostics:
            click.echo(d.render(report.source))
        style = "red" if report.errors else ("yellow" if report.warnings else "green")
        summary = f"{spec}: {report.errors} error(s), {report.warnings} warning(s)"
        line = summary if report.diagnostics else f"{spec}: ok"
        if stdout_is_terminal():
            out.print(f"[{style}]{line}[/{style}]" if report.diagnostics else f"[green]{line}[/green]")
        else:  # no colour on a pipe, so plain text, without importing rich for it
            click.echo(line)
    sys.exit(1 if report.errors else 0)


@main.command()
@click.argument("spec", type=click.Path(dir_okay=False))
@click.option("--check", is_flag=True, help="Do not print; exit 1 (and show a diff) if SPEC is not formatted.")
@click.option("-w", "--write", is_flag=True, help="Rewrite SPEC in place (atomically).")
@click.option("--set", "sets", multiple=True, hidden=True)  # refused with the reason (docs/cli.md)
@click.option("--expand", is_flag=True,
              help="Print each schedule pattern (min_up, min_down, stays_off_after) as the STL it means; needs --ts or --plant.")
@click.option("--ts", type=FiniteFloat(), default=None, help="The sample time (s) for --expand's one-sample shifts.")
@click.option("--plant", type=click.Path(dir_okay=False), help="Take --expand's sample time from this plant.")
@guarded
def fmt(spec: str, check: bool, write: bool, sets: tuple[str, ...], expand: bool, ts: float | None,
        plant: str | None) -> None:
    """Print SPEC in canonical form (comments kept).

    Exit 0 on success, 1 when --check finds SPEC unformatted, 2 on a spec error.
    """
    if sets:
        raise click.UsageError(f"fmt prints the spec as written, so --set {sets[0]} would change nothing; --set "
                               "applies where a spec runs (lint, compile, verify, monitor), and a param's default "
                               "is changed by editing its `param` line")
    if check and write:
        raise click.UsageError("--check and --write exclude each other: --check never writes")
    if (ts is not None or plant is not None) and not expand:
        raise click.UsageError("--ts and --plant are for --expand")
    if expand and (check or write):
        raise click.UsageError("--expand prints a spec's meaning; it does not check or rewrite the file")
    if expand and (ts is None) == (plant is None):
        raise click.UsageError("--expand needs the sample time: give --ts SECONDS or --plant PLANT (one of them)")
    if ts is not None and not (ts > 0 and ts < float("inf")):
        raise click.BadParameter(f"{ts}: the sample time must be a positive number of seconds", param_hint="--ts")
    src, parsed = read_spec(spec)
    if expand:
        from stlc.dsl.expand import expand_patterns

        if plant is not None:
            from stlc.plant.load import load_plant

            ts = load_plant(plant).ts
        assert ts is not None
        try:
            parsed = expand_patterns(parsed, ts)
        except SpecError as exc:
            raise SpecError(exc.diagnostics, src) from None
    formatted = format_spec(parsed)
    if check:
        if formatted == src.text:
            click.echo(f"{spec}: formatted", err=True)
            return
        diff = difflib.unified_diff(src.text.splitlines(True), formatted.splitlines(True), spec, f"{spec} (formatted)")
        click.echo("".join(diff), nl=False)
        click.echo(f"{spec}: would reformat", err=True)
        sys.exit(1)
    if write:
        if formatted != src.text:
            # atomic_open rewrites what a symlink points to and keeps the file's mode; a read-only
            # spec, or one in a folder where no file can be created, is an error naming SPEC.
            atomic_write_text(spec, formatted)
        click.echo(f"{spec}: {'reformatted' if formatted != src.text else 'unchanged'}", err=True)
        return
    click.echo(formatted, nl=False)
