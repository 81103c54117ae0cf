"""The `stlc` command line: argument parsing, files and exit codes; no domain logic here."""

from __future__ import annotations

import click

from stlc import __version__


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="stlc")
def main() -> None:
    """stlc: compile Signal Temporal Logic grid-code specs into verified control schedules."""


# Each command lives in its own module and registers itself on `main`.

from stlc.cli import compile as _compile  # noqa: E402,F401
from stlc.cli import lang as _lang  # noqa: E402,F401
from stlc.cli import monitor as _monitor  # noqa: E402,F401
from stlc.cli import plant as _plant  # noqa: E402,F401
from stlc.cli import replay as _replay  # noqa: E402,F401
from stlc.cli import sweep as _sweep  # noqa: E402,F401
from stlc.cli import verify as _verify  # noqa: E402,F401
