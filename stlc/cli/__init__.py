"""The `stlc` command line: argument parsing, files and exit codes; no domain logic here."""

from __future__ import annotations

import importlib

import click

from stlc import __version__

# name -> (the module that registers it on `main`, the summary `stlc --help` lists). The modules
# are imported when their command runs, not to list them: together they import numpy, the DSL
# and rich, three times what `stlc --help` needs. tests/test_imports.py holds the summaries
# to the commands' own docstrings.
COMMANDS = {
    "compile": ("stlc.cli.compile", "Compile SPEC into the cheapest Boolean support schedule for PLANT."),
    "fmt": ("stlc.cli.lang", "Print SPEC in canonical form (comments kept)."),
    "lint": ("stlc.cli.lang", "Report errors and warnings in SPEC."),
    "monitor": ("stlc.cli.monitor", "Check every requirement of SPEC on TRACE: .csv with a header, .npz, .parquet, "
                                    ".arrow/.feather, or a COMTRADE record (.cfg beside its .dat, or .cff)."),
    "plant": ("stlc.cli.plant", "Inspect plant files (TOML): matrices, signals, responses, model reduction."),
    "replay": ("stlc.cli.replay", "Replay an operating day: each policy re-schedules over the day's conditions, and "
                                  "at each contingency the nonlinear microgrid runs the schedule in force from its "
                                  "trigger (docs/replay.md)."),
    "sweep": ("stlc.cli.sweep", "One spec over many operating points: `stlc sweep SWEEP.toml -o DIR`, then "
                                "`stlc sweep show DIR`."),
    "verify": ("stlc.cli.verify", "Replay SCHEDULE on the chosen model(s) and report each requirement's robustness."),
}


class _LazyGroup(click.Group):
    """A group whose commands are imported on first use."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(set(COMMANDS) | set(self.commands))

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in self.commands and cmd_name in COMMANDS:
            importlib.import_module(COMMANDS[cmd_name][0])  # registers itself on `main`
        return self.commands.get(cmd_name)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        names = self.list_commands(ctx)
        if not names:
            return
        limit = formatter.width - 6 - max(len(n) for n in names)
        rows = []
        for name in names:
            if name in self.commands:
                text = self.commands[name].get_short_help_str(limit)
            else:
                text = click.utils.make_default_short_help(COMMANDS[name][1], limit)
            rows.append((name, text))
        with formatter.section("Commands"):
            formatter.write_dl(rows)


@click.group(cls=_LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="stlc")
def main() -> None:
    """stlc: compile Signal Temporal Logic grid-code specs into verified control schedules."""
